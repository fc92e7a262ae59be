"""luvHarris: a faster corner detector from the literature (Glover et al., "luvHarris: a
practical corner detector for event-cameras", IEEE TPAMI 2021).

Per event only a cheap update of the threshold-ordinal surface (TOS) and a look-up:

* TOS update (as in the authors' event-driven library): in the k x k window about the event,
  every pixel below 255 - k·depth is cleared, every pixel brighter than the event's pixel (its
  value before the event, itself cleared if below that floor) loses one level, and the event's
  pixel becomes 255. A pixel so survives about k·depth newer events around it: edges a few
  pixels thick, independent of speed, without a time constant.
* the event is a corner when the Harris score at its pixel, in a score map of the TOS, exceeds
  the threshold.

The score map is OpenCV's cornerHarris of the TOS (as float in [0, 1]), recomputed from the
TOS every ``refresh_period_us`` of event time (luvHarris recomputes it "as fast as possible" in
another thread; a fixed event-time cadence keeps the results independent of the machine). A
refresh covers only the bounding box of the pixels changed since the previous one, grown by the
Harris support. Events within the Harris support of the border are never corners.

Corner events are placed at their pixels. The Harris response of the TOS peaks about 2 px inside
a vertex, so luvHarris's corners are less accurate than eHarris's localised ones; its centroid,
by symmetry, much less so (``bench/bench_perception.py`` prints both).
"""

from __future__ import annotations

import cv2
import numpy as np
from numba import njit

from ebvs_gym.perception.config import LuvHarrisConfig

__all__ = ["LuvHarrisDetector"]


@njit(cache=True, nogil=True)
def _tos_kernel(
    xs, ys, tos, score, threshold, half, floor, border, dirty, is_corner
):  # pragma: no cover - compiled
    """Update the TOS with events, look each up in the score map; dirty = [x0, y0, x1, y1]."""
    height, width = tos.shape
    for i in range(xs.size):
        x = np.int64(xs[i])
        y = np.int64(ys[i])
        centre = np.int64(tos[y, x])
        if centre < floor:
            centre = 0
        r0 = max(y - half, 0)
        r1 = min(y + half, height - 1)
        c0 = max(x - half, 0)
        c1 = min(x + half, width - 1)
        for r in range(r0, r1 + 1):
            for c in range(c0, c1 + 1):
                v = np.int64(tos[r, c])
                if v < floor:
                    v = 0
                if v > centre:
                    v -= 1
                tos[r, c] = v
        tos[y, x] = 255
        dirty[0] = min(dirty[0], c0)
        dirty[1] = min(dirty[1], r0)
        dirty[2] = max(dirty[2], c1 + 1)
        dirty[3] = max(dirty[3], r1 + 1)
        inside = border <= x < width - border and border <= y < height - border
        is_corner[i] = inside and score[y, x] > threshold


class LuvHarrisDetector:
    """luvHarris over a sensor of ``width`` x ``height`` (both polarities together).

    Args:
        config: the detector's settings.
        width, height: sensor size in pixels.
    """

    def __init__(self, config: LuvHarrisConfig, width: int, height: int) -> None:
        self.config = config
        self.width, self.height = width, height
        # The score of a pixel depends on the TOS within this many pixels of it.
        self.support = config.block_size // 2 + config.aperture_size // 2
        self.reset()

    def reset(self) -> None:
        """Forget all events."""
        self.tos = np.zeros((self.height, self.width), dtype=np.uint8)
        self.score = np.zeros((self.height, self.width), dtype=np.float32)
        self._dirty = np.array([self.width, self.height, 0, 0], dtype=np.int64)
        self._next_refresh_us: int | None = None
        self.n_refreshes = 0

    def detect(self, events: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which of the (validated, time-sorted) events are corners; updates the state.

        Returns:
            (N,) bool, and the (M, 2) float positions (x, y) px of the M corner events.
        """
        out = np.zeros(events.size, dtype=np.bool_)
        if events.size == 0:
            return out, np.empty((0, 2))
        period = self.config.refresh_period_us
        ts = events["t"]
        if self._next_refresh_us is None:
            self._next_refresh_us = (int(ts[0]) // period + 1) * period
        start = 0
        while start < events.size:
            # Events before the next refresh time are looked up in the current score map.
            stop = int(np.searchsorted(ts, self._next_refresh_us, side="left"))
            if stop > start:
                self._update(events[start:stop], out[start:stop])
                start = stop
            if start < events.size:
                self._refresh()
                late = int(ts[start])
                self._next_refresh_us += ((late - self._next_refresh_us) // period + 1) * period
        return out, np.stack([events["x"][out], events["y"][out]], axis=1).astype(np.float64)

    def _update(self, events: np.ndarray, out: np.ndarray) -> None:
        cfg = self.config
        _tos_kernel(
            events["x"],
            events["y"],
            self.tos,
            self.score,
            cfg.threshold,
            cfg.tos_kernel_size // 2,
            255 - cfg.tos_kernel_size * cfg.tos_depth,
            self.support,
            self._dirty,
            out,
        )

    def refresh_all(self) -> None:
        """Recompute the whole score map (for benchmarks and after loading a TOS)."""
        self._dirty[:] = (0, 0, self.width, self.height)
        self._refresh()

    def _refresh(self) -> None:
        """Recompute the score map where the TOS changed since the last refresh."""
        x0, y0, x1, y1 = (int(v) for v in self._dirty)
        if x1 <= x0:
            return
        m = self.support
        # Scores change within m of a changed pixel, and need the TOS within m of those.
        ox0, oy0 = max(x0 - m, 0), max(y0 - m, 0)
        ox1, oy1 = min(x1 + m, self.width), min(y1 + m, self.height)
        ix0, iy0 = max(ox0 - m, 0), max(oy0 - m, 0)
        ix1, iy1 = min(ox1 + m, self.width), min(oy1 + m, self.height)
        cfg = self.config
        # On 8-bit input OpenCV scales the derivatives by 1/255: the score of the TOS in [0, 1].
        harris = cv2.cornerHarris(
            self.tos[iy0:iy1, ix0:ix1], cfg.block_size, cfg.aperture_size, cfg.harris_k
        )
        self.score[oy0:oy1, ox0:ox1] = harris[oy0 - iy0 : oy1 - iy0, ox0 - ix0 : ox1 - ix0]
        self._dirty[:] = (self.width, self.height, 0, 0)
        self.n_refreshes += 1
