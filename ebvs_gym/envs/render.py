"""The composite picture `render()` returns (the scene, and what the controller sees), and
the window that shows it in ``render_mode="human"``."""

from __future__ import annotations

import importlib.util
import os
from functools import lru_cache

import cv2
import numpy as np
from gymnasium.error import DependencyNotInstalled

from ebvs_gym.events import OFF_COLOUR, ON_COLOUR, event_image
from ebvs_gym.perception.save import CORNER_LEVEL, DESIRED_LEVEL

__all__ = ["HumanWindow", "composite_view", "save_image"]

# The markers drawn over the events and the heat-map (RGB), each with a black outline.
CORNER_COLOUR = (60, 230, 60)  # detected corners a cross, tracked corners a square
CENTROID_COLOUR = (255, 40, 255)  # p_voc, a filled dot
DESIRED_COLOUR = (0, 230, 255)  # p_cc, a ring
TARGET_COLOUR = (255, 140, 0)  # pick and place's target on the scene, a cross in a ring
BACKGROUND = (24, 24, 32)  # the SAVE panel's empty pixels
SCALE = 2  # each tile is the sensor's size, magnified this much
_FONT = cv2.FONT_HERSHEY_SIMPLEX
_TEXT = 0.45  # font scale of titles and legends, at the magnified size
_ROW = 17  # legend row height (px)
_WHITE, _GREY, _BLACK = (255, 255, 255), (150, 150, 150), (0, 0, 0)


@lru_cache(maxsize=1)
def _save_lut() -> np.ndarray:
    """(256, 1, 3) uint8: the SAVE image's levels (`ebvs_gym.perception.save`) as colours.

    0 is the dark background, 96 the desired point (cyan), 160 the corners (green); every
    other level is a virtual event of the centroid, magenta fading with age from 255 (newest)
    to half as bright (oldest), so that the whole trail shows (one whose level happens to
    be 96 or 160 takes that mark's colour).
    """
    level = np.arange(256, dtype=np.float64)[:, None] / 255.0
    weight = 0.5 + 0.5 * level  # old virtual events stay visible
    lut = np.asarray(BACKGROUND) * (1.0 - weight) + np.asarray(CENTROID_COLOUR) * weight
    lut[0] = BACKGROUND
    lut[DESIRED_LEVEL] = DESIRED_COLOUR
    lut[CORNER_LEVEL] = CORNER_COLOUR
    return np.round(lut).astype(np.uint8).reshape(256, 1, 3)


@lru_cache(maxsize=2)
def _trail_bar(width: int) -> np.ndarray:
    """(10, width, 3): the centroid trail's colours from the newest (left) to the oldest."""
    levels = np.linspace(255, 1, width).round().astype(np.uint8)
    levels[np.isin(levels, (CORNER_LEVEL, DESIRED_LEVEL))] += 1  # not the marks' colours
    return np.tile(_save_lut()[levels].reshape(1, width, 3), (10, 1, 1))


def save_image(save: np.ndarray) -> np.ndarray:
    """An RGB picture (H, W, 3) of a SAVE image (H, W) uint8, which is all but empty as it is.

    Each virtual event is one pixel: they are grown to 3 x 3 (a maximum filter, so the newest
    event wins where they overlap) and coloured by level (`_save_lut`) on a dark background.
    """
    grown = cv2.dilate(save, np.ones((3, 3), np.uint8))
    return cv2.LUT(cv2.cvtColor(grown, cv2.COLOR_GRAY2RGB), _save_lut())


def _shade(image: np.ndarray, y0: int, y1: int, alpha: float = 0.6) -> None:
    """Darken rows y0:y1 of ``image`` in place, a backdrop for white text."""
    band = image[max(y0, 0) : y1]
    cv2.convertScaleAbs(band, dst=band, alpha=1.0 - alpha)


def _text(image: np.ndarray, text: str, org: tuple[int, int], colour=_WHITE) -> int:
    """Write ``text`` with its baseline at ``org``; returns the x just after it."""
    cv2.putText(image, text, org, _FONT, _TEXT, colour, 1, cv2.LINE_AA)
    return org[0] + cv2.getTextSize(text, _FONT, _TEXT, 1)[0][0]


def _title(image: np.ndarray, title: str, right: str = "") -> int:
    """A title bar over the top of a panel, and ``right`` at its right end; returns the x
    where the bar's legend may start."""
    _shade(image, 0, _ROW + 5)
    end = _text(image, title, (5, _ROW))
    if right:
        width = cv2.getTextSize(right, _FONT, _TEXT, 1)[0][0]
        _text(image, right, (image.shape[1] - width - 5, _ROW))
    return end + 16


def _point(p: np.ndarray) -> tuple[int, int]:
    """Sensor pixel coordinates to the magnified tile's (the centre of the pixel's block)."""
    q = np.rint(np.clip(np.asarray(p, dtype=np.float64) * SCALE + (SCALE - 1) / 2, -1e4, 1e4))
    return int(q[0]), int(q[1])


def _corner(image: np.ndarray, centre: tuple[int, int], tracked: bool) -> None:
    if tracked:
        x, y = centre
        cv2.rectangle(image, (x - 5, y - 5), (x + 5, y + 5), _BLACK, 3)
        cv2.rectangle(image, (x - 5, y - 5), (x + 5, y + 5), CORNER_COLOUR, 1)
    else:
        cv2.drawMarker(image, centre, _BLACK, cv2.MARKER_CROSS, 13, 3)
        cv2.drawMarker(image, centre, CORNER_COLOUR, cv2.MARKER_CROSS, 13, 1)


def _centroid(image: np.ndarray, centre: tuple[int, int]) -> None:
    cv2.circle(image, centre, 5, _BLACK, -1, cv2.LINE_AA)
    cv2.circle(image, centre, 4, CENTROID_COLOUR, -1, cv2.LINE_AA)


def _desired(image: np.ndarray, centre: tuple[int, int]) -> None:
    cv2.circle(image, centre, 9, _BLACK, 3, cv2.LINE_AA)
    cv2.circle(image, centre, 9, DESIRED_COLOUR, 1, cv2.LINE_AA)


def _target(image: np.ndarray, centre_px: np.ndarray, ring_px: np.ndarray) -> None:
    """The place target on the scene panel: a cross in its tolerance ring (both outlined)."""
    centre = _point(centre_px)
    ring = np.rint(np.asarray(ring_px, dtype=float) * SCALE + (SCALE - 1) / 2).astype(np.int32)
    for colour, width in ((_BLACK, 3), (TARGET_COLOUR, 1)):
        cv2.polylines(image, [ring.reshape(-1, 1, 2)], True, colour, width, cv2.LINE_AA)
        cv2.drawMarker(image, centre, colour, cv2.MARKER_CROSS, 12, width + 1, cv2.LINE_AA)


def _swatch(image: np.ndarray, x: int, y: int, colour) -> int:
    """A filled square of ``colour`` with its bottom at the text baseline ``y``."""
    cv2.rectangle(image, (x, y - 10), (x + 10, y), colour, -1)
    cv2.rectangle(image, (x, y - 10), (x + 10, y), _WHITE, 1)
    return x + 15


def _marker_legend(image: np.ndarray, y: int, tracking: bool | None) -> None:
    """Two legend rows (baselines y and y + _ROW) naming the markers; the kind of corner
    not drawn now is greyed."""
    detected = _GREY if tracking else _WHITE
    tracked = _GREY if tracking is not None and not tracking else _WHITE
    _corner(image, (13, y - 5), tracked=False)
    _text(image, "detected corners", (26, y), detected)
    _corner(image, (183, y - 5), tracked=True)
    _text(image, "tracked corners", (196, y), tracked)
    y += _ROW
    _centroid(image, (13, y - 5))
    _text(image, "centroid p_voc", (26, y))
    _desired(image, (183, y - 5))
    _text(image, "desired point p_cc", (196, y))


@lru_cache(maxsize=4)
def _colour_bar(width: int, colormap: int) -> np.ndarray:
    ramp = np.tile(np.linspace(0, 255, width).astype(np.uint8), (10, 1))
    return cv2.applyColorMap(ramp, colormap)[..., ::-1].copy()


def composite_view(
    scene_rgb: np.ndarray,
    events: np.ndarray | None,
    surfaces: np.ndarray,
    corners: np.ndarray,
    centroid: np.ndarray | None,
    desired: np.ndarray | None,
    sensor_size: tuple[int, int],
    caption: str = "",
    *,
    time_s: float | None = None,
    tracking: bool | None = None,
    target: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """A 2 x 2 mosaic, each tile at sensor size, scaled 2x: scene | events / heat-map | SAVE.

    Each panel has a title bar holding its colours' legend. Over the events and the heat-map
    the corners are green crosses while detected on the heat-map, green squares while
    tracked, the centroid p_voc a magenta dot and the desired point p_cc a cyan ring; their
    legend is at the foot of the scene panel, so that none hides what the sensor sees. The
    SAVE image, one pixel per virtual event, is grown and coloured (`save_image`).

    Args:
        caption: the scene panel's title ("scene (overview camera)" when empty).
        time_s: the simulated time, written in the scene panel's title bar (None: none).
        tracking: whether the corners are tracked (True) or detected (False); None: unknown,
            drawn as detected.
        target: pick and place's target in the scene panel: its centre (2,) and a ring
            around it (N, 2), in the scene camera's pixels (at sensor size); drawn orange, a
            cross in the ring, named in the legend. None: none.
    """
    width, height = sensor_size
    size = (SCALE * width, SCALE * height)
    on = 0 if events is None else int(np.count_nonzero(events["p"] == 1))
    off = 0 if events is None else len(events) - on
    mosaic = np.empty((2 * height, 2 * width, 3), np.uint8)  # at sensor size, then magnified
    mosaic[:height, :width] = scene_rgb
    mosaic[:height, width:] = event_image(events, sensor_size)
    mosaic[height:, :width] = cv2.applyColorMap(surfaces[1], cv2.COLORMAP_INFERNO)[..., ::-1]
    mosaic[height:, width:] = save_image(surfaces[2])
    picture = cv2.resize(mosaic, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
    w, h = size
    scene, frame = picture[:h, :w], picture[:h, w:]  # views: drawing on them draws on it
    heat, save = picture[h:, :w], picture[h:, w:]
    corner_points = [_point(c) for c in np.asarray(corners, dtype=float).reshape(-1, 2)]
    for tile in (frame, heat):
        for c in corner_points:
            _corner(tile, c, tracked=bool(tracking))
        if centroid is not None:
            _centroid(tile, _point(centroid))
        if desired is not None:
            _desired(tile, _point(desired))

    if target is not None:
        _target(scene, *target)
    clock = "" if time_s is None else f"t = {time_s:.2f} s (sim)"
    _title(scene, caption or "scene (overview camera)", clock)
    bottom = size[1] - 6  # the marker legend's last baseline
    rows = 3 if target is None else 4
    _shade(scene, bottom - rows * _ROW - 2, size[1])
    if target is not None:
        x = _swatch(scene, 5, bottom - 3 * _ROW, TARGET_COLOUR)
        _text(scene, "place target, 20 mm ring", (x, bottom - 3 * _ROW))
    _text(scene, "markers on the events and the heat-map:", (5, bottom - 2 * _ROW))
    _marker_legend(scene, bottom - _ROW, tracking)

    x = _title(frame, "events of this step")
    x = _swatch(frame, x, _ROW, ON_COLOUR)
    x = _text(frame, f"ON {on}", (x, _ROW))
    x = _swatch(frame, x + 12, _ROW, OFF_COLOUR)
    _text(frame, f"OFF {off}", (x, _ROW))

    mode = {None: "", True: ", tracking", False: ", detecting"}[tracking]
    x = _title(heat, f"SACE heat-map{mode}")
    x = _text(heat, "0", (x, _ROW))
    heat[_ROW - 10 : _ROW, x + 5 : x + 105] = _colour_bar(100, cv2.COLORMAP_INFERNO)
    _text(heat, "cap", (x + 110, _ROW))

    x = _title(save, "SAVE")
    x = _swatch(save, x, _ROW, DESIRED_COLOUR)
    x = _text(save, "p_cc", (x, _ROW))
    x = _swatch(save, x + 10, _ROW, CORNER_COLOUR)
    x = _text(save, "corners", (x, _ROW))
    x = _text(save, "p_voc trail: new", (x + 10, _ROW))
    save[_ROW - 10 : _ROW, x + 5 : x + 65] = _trail_bar(60)
    _text(save, "old", (x + 70, _ROW))

    return picture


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
