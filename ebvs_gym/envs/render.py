"""The composite picture `render()` returns (the scene, and what the controller sees), and
the window that shows it in ``render_mode="human"``."""

from __future__ import annotations

import importlib.util
import os

import cv2
import numpy as np
from gymnasium.error import DependencyNotInstalled

__all__ = ["HumanWindow", "composite_view", "event_frame"]

ON_COLOUR = (255, 80, 40)  # RGB: ON events red, OFF events blue, as in most DVS viewers
OFF_COLOUR = (40, 120, 255)


def event_frame(events: np.ndarray | None, sensor_size: tuple[int, int]) -> np.ndarray:
    """An RGB image of a batch of events: ON red, OFF blue, on white."""
    width, height = sensor_size
    image = np.full((height, width, 3), 255, np.uint8)
    if events is not None and len(events):
        on = events["p"] == 1
        image[events["y"][on], events["x"][on]] = ON_COLOUR
        image[events["y"][~on], events["x"][~on]] = OFF_COLOUR
    return image


def _label(image: np.ndarray, text: str) -> np.ndarray:
    colour = (0, 0, 0) if image[:20, :100].mean() > 100 else (255, 255, 255)
    cv2.putText(image, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv2.LINE_AA)
    return image


def composite_view(
    scene_rgb: np.ndarray,
    events: np.ndarray | None,
    surfaces: np.ndarray,
    corners: np.ndarray,
    centroid: np.ndarray | None,
    desired: np.ndarray | None,
    sensor_size: tuple[int, int],
    caption: str = "",
) -> np.ndarray:
    """A 2 x 2 mosaic, each tile at sensor size, scaled 2x: scene | events / heat-map | SAVE.

    Corners are drawn as green crosses, the centroid p_voc as a red dot and the desired point
    p_cc as a blue ring.
    """
    heat = cv2.applyColorMap(surfaces[1], cv2.COLORMAP_INFERNO)[..., ::-1].copy()
    save = cv2.cvtColor(255 - surfaces[2], cv2.COLOR_GRAY2RGB)
    tiles = [
        _label(np.ascontiguousarray(scene_rgb), caption or "scene"),
        _label(event_frame(events, sensor_size), "events (step)"),
        _label(heat, "SACE heat-map"),
        _label(save, "SAVE"),
    ]
    for tile in tiles[1:]:
        for x, y in np.asarray(corners, dtype=float).reshape(-1, 2):
            cv2.drawMarker(tile, (round(x), round(y)), (0, 200, 0), cv2.MARKER_CROSS, 9, 1)
        if centroid is not None:
            cv2.circle(tile, (round(centroid[0]), round(centroid[1])), 3, (220, 0, 0), -1)
        if desired is not None:
            cv2.circle(tile, (round(desired[0]), round(desired[1])), 5, (0, 0, 220), 1)
    mosaic = np.vstack([np.hstack(tiles[:2]), np.hstack(tiles[2:])])
    return cv2.resize(mosaic, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)


class HumanWindow:
    """A pygame window showing each composite picture at the env's frame rate.

    Raises:
        DependencyNotInstalled: no pygame (the ``video`` extra).
        RuntimeError: no display to open a window on (no ``DISPLAY`` or ``WAYLAND_DISPLAY``,
            and no ``SDL_VIDEODRIVER`` chosen).
    """

    DISPLAY_VARIABLES = ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")

    @classmethod
    def available(cls) -> bool:
        """Whether a window can open here: pygame installed and a display to open it on."""
        has_pygame = importlib.util.find_spec("pygame") is not None
        return has_pygame and any(os.environ.get(v) for v in cls.DISPLAY_VARIABLES)

    def __init__(self, fps: float):
        try:
            import pygame
        except ImportError:
            raise DependencyNotInstalled(
                "render_mode='human' needs pygame: pip install -e '.[video]'"
            ) from None
        if not any(os.environ.get(v) for v in self.DISPLAY_VARIABLES):
            raise RuntimeError(
                "render_mode='human' needs a display to open a window on (DISPLAY and "
                "WAYLAND_DISPLAY are unset): use render_mode='rgb_array', and "
                "gymnasium.wrappers.RecordVideo to film the env"
            )
        self._pygame, self._fps = pygame, fps
        self._window = self._clock = None

    def show(self, picture: np.ndarray) -> None:
        """Draw an RGB picture (H, W, 3), keeping the window responsive and the frame rate."""
        pygame = self._pygame
        if self._window is None:
            pygame.display.init()
            pygame.display.set_caption("ebvs-gym")
            self._window = pygame.display.set_mode(picture.shape[1::-1])
            self._clock = pygame.time.Clock()
        pygame.event.pump()
        self._window.blit(pygame.surfarray.make_surface(picture.swapaxes(0, 1)), (0, 0))
        pygame.display.flip()
        self._clock.tick(self._fps)

    def close(self) -> None:
        if self._window is not None:
            self._pygame.display.quit()
            self._window = None
