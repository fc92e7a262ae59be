"""SAVE, the surface of active virtual events (paper Sec. II-A, II-E).

The virtual events are the object centroid p_voc, one per centroid update (every 10 ms of event
time), and the desired point p_cc. The contiguity count is the number of consecutive
centroid updates in which p_voc stayed within 2 px of the previous one; it resets when p_voc
jumps or is lost, and the centroid is valid from C_th = 3 on. With a motion hint the previous
p_voc is first moved along the flow, so a centroid that moves as the hint predicts stays
contiguous at any speed (ours).
"""

from __future__ import annotations

import cv2
import numpy as np
from numba import njit

__all__ = ["Contiguity", "SaveSurface"]

# Intensities of the SAVE image (uint8): distinct levels so one channel carries all three.
DESIRED_LEVEL = 96
CORNER_LEVEL = 160
CENTROID_LEVEL = 255


@njit(cache=True, nogil=True)
def _draw(img, corners, trail, t_us, trail_us):  # pragma: no cover - compiled
    """Corners as 3 x 3 squares, then the trail's virtual events fading with age."""
    height, width = img.shape
    for k in range(corners.shape[0]):
        cx = np.int64(np.rint(corners[k, 0]))
        cy = np.int64(np.rint(corners[k, 1]))
        for y in range(max(cy - 1, 0), min(cy + 1, height - 1) + 1):
            for x in range(max(cx - 1, 0), min(cx + 1, width - 1) + 1):
                img[y, x] = CORNER_LEVEL
    for k in range(trail.shape[0]):
        x = np.int64(np.rint(trail[k, 1]))
        y = np.int64(np.rint(trail[k, 2]))
        if 0 <= x < width and 0 <= y < height:
            age = (t_us - trail[k, 0]) / max(trail_us, 1)
            img[y, x] = np.uint8(min(max(CENTROID_LEVEL * (1.0 - age), 1.0), CENTROID_LEVEL))


class Contiguity:
    """The contiguity count of the centroid's virtual events.

    Args:
        radius_px: largest contiguous step between two updates.
    """

    def __init__(self, radius_px: float) -> None:
        self.radius_px = radius_px
        self.reset()

    def reset(self) -> None:
        """Count 0, no previous centroid."""
        self.count = 0
        self.previous: np.ndarray | None = None

    def update(self, point: np.ndarray | None, affine: np.ndarray | None = None) -> int:
        """One centroid update; returns the new count.

        Args:
            point: p_voc (2,), or None when the centroid is lost.
            affine: the (2, 3) image flow since the previous update, if known.
        """
        if point is None:
            self.reset()
            return 0
        point = np.asarray(point, dtype=np.float64)
        previous = self.previous
        if previous is not None and affine is not None:
            previous = affine[:, :2] @ previous + affine[:, 2]
        contiguous = previous is not None and np.hypot(*(point - previous)) <= self.radius_px
        self.count = self.count + 1 if contiguous else 0
        self.previous = point
        return self.count


class SaveSurface:
    """The centroid's recent virtual events, drawn with the desired point and the corners.

    Args:
        width, height: sensor size in pixels.
        trail_us: how long a virtual event stays on the image (fading linearly).
        period_us: centroid update period, which bounds the number of events kept.
    """

    def __init__(self, width: int, height: int, trail_us: int, period_us: int) -> None:
        self.width, self.height = width, height
        self.trail_us = trail_us
        self._capacity = max(1, trail_us // period_us + 1)
        self.reset()

    def reset(self) -> None:
        """No virtual events."""
        self._events = np.zeros((self._capacity, 3))  # (t, x, y) ring buffer
        self._count = 0

    def add(self, t_us: int, point: np.ndarray) -> None:
        """A virtual event of the centroid at ``point`` (x, y) px, time ``t_us``."""
        self._events[self._count % self._capacity] = (t_us, point[0], point[1])
        self._count += 1

    def events(self, t_us: int) -> np.ndarray:
        """The virtual events (n, 3) (t, x, y) younger than the trail, oldest first."""
        n = min(self._count, self._capacity)
        start = self._count - n
        ring = self._events[np.arange(start, self._count) % self._capacity]
        return ring[ring[:, 0] > t_us - self.trail_us]

    def image(self, t_us: int, desired: np.ndarray | None, corners: np.ndarray) -> np.ndarray:
        """The SAVE image (H, W) uint8.

        The desired point is a cross (level 96), the corners 3 x 3 squares (160), the
        centroid's virtual events dots fading from 255 with age over the trail.
        """
        img = np.zeros((self.height, self.width), dtype=np.uint8)
        if desired is not None:
            # Clipped: p_cc leaves the sensor close to contact, OpenCV wants int coordinates.
            centre = tuple(int(v) for v in np.clip(np.rint(desired), -10_000, 10_000))
            cv2.drawMarker(img, centre, DESIRED_LEVEL, cv2.MARKER_CROSS, 9, 1)
        _draw(
            img,
            np.asarray(corners, dtype=np.float64).reshape(-1, 2),
            self.events(t_us),
            float(t_us),
            self.trail_us,
        )
        return img
