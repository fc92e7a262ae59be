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

Refresh cadence: the score map is OpenCV's cornerHarris of the TOS (as float in [0, 1]),
recomputed every ``refresh_period_us`` of *event time* (default 10 ms), at the first event at
or after each multiple of the period; events before it are looked up in the previous map.
luvHarris recomputes it "as fast as possible" in another thread; a fixed event-time cadence
keeps the results independent of the machine and of how the stream is chunked. A refresh costs
the same whatever the event rate (a few hundred µs for the whole frame), so per event it is
cheap at the sensor's bandwidth and dominant on slow streams. It covers only the bounding box of
the pixels changed since the previous one, grown by the Harris support; events within that
support of the border are never corners.

Corner events are placed at their pixels. The Harris response of the TOS peaks about 2 px inside
a vertex, so luvHarris's corners are less accurate than eHarris's localised ones; its centroid,
by symmetry, much less so (``bench/bench_perception.py`` prints both).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from numba import njit

from ebvs_gym.config import Config, ConfigError, bounds, choices

__all__ = ["LuvHarrisConfig", "LuvHarrisDetector"]


@dataclass(frozen=True)
class LuvHarrisConfig(Config):
    """luvHarris (Glover et al. 2021): threshold-ordinal surface + OpenCV cornerHarris.

    Attributes:
        tos_kernel_size: side of the TOS update window (ours).
        tos_depth: a pixel survives about ``tos_kernel_size * tos_depth`` newer events around
            it before it is cleared (the authors' event-driven library: 2).
        block_size: cv2.cornerHarris block size (ours, with the aperture: the same 9 x 9
            support as eHarris).
        aperture_size: cv2.cornerHarris Sobel aperture (ours).
        harris_k: k of det - k tr^2 (0.04, as eHarris).
        threshold: an event is a corner when the Harris score at its pixel, of the TOS scaled to
            [0, 1], exceeds this (ours, tuned on the synthetic polygons).
        refresh_period_us: the score map is recomputed from the TOS every this much event time;
            luvHarris recomputes it "as fast as possible" in a thread, we use a fixed event-time
            cadence so results do not depend on the machine (ours).
    """

    # The bounds keep tos_kernel_size * tos_depth <= 240, below the uint8 TOS's 255.
    tos_kernel_size: int = field(default=7, metadata=bounds(3, 15))
    tos_depth: int = field(default=2, metadata=bounds(1, 16))
    block_size: int = field(default=5, metadata=bounds(2, 9))
    aperture_size: int = field(default=5, metadata=choices(3, 5, 7))
    harris_k: float = field(default=0.04, metadata=bounds(0.0, 0.25))
    threshold: float = field(default=1.0, metadata=bounds(0.0, 1e6))
    refresh_period_us: int = field(default=10_000, metadata=bounds(100, 1_000_000))

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.tos_kernel_size % 2 == 0:
            raise ConfigError(f"LuvHarrisConfig.tos_kernel_size={self.tos_kernel_size} must be odd")


@njit(cache=True, nogil=True, boundscheck=False)
def _tos_kernel(
    xs, ys, padded, k, floor, score, threshold, border, dirty, is_corner
):  # pragma: no cover - compiled
    """Update the TOS with events, look each up in the score map; dirty = [x0, y0, x1, y1].

    ``padded`` holds the TOS with k // 2 pixels above, below and left of the frame and
    ``lanes - k // 2`` right of it (``lanes``: its width less the frame's, at least k); frame
    pixel (x, y) is padded[y + k // 2, x + k // 2]. Pixels outside the frame are 0 and stay 0
    (below the floor: cleared; never above the centre), so the window about any event needs no
    clipping. Each window row is updated over ``lanes`` columns, those past the window written
    back unchanged: with unsigned indices (no wrap-around test) LLVM turns a row into a few
    SIMD byte operations.
    """
    half = k // 2
    height, width = score.shape
    stride = np.uint64(padded.shape[1])
    lanes = stride - np.uint64(width)  # unsigned, as the indices it adds to
    flat = padded.reshape(-1)
    k_u = np.uint64(k)
    floor_u8 = np.uint8(floor)
    centre_offset = np.uint64(half) * stride + np.uint64(half)
    for i in range(xs.size):
        x = np.intp(xs[i])
        y = np.intp(ys[i])
        top_left = np.uint64(y) * stride + np.uint64(x)  # of the window
        centre = flat[top_left + centre_offset]
        if centre < floor_u8:
            centre = np.uint8(0)
        for r in range(k):
            row = top_left + np.uint64(r) * stride
            for j in range(lanes):
                v = flat[row + j]
                w = v if v >= floor_u8 else np.uint8(0)
                w = w - np.uint8(1) if w > centre else w
                flat[row + j] = w if j < k_u else v
        flat[top_left + centre_offset] = 255
        dirty[0] = min(dirty[0], max(x - half, 0))
        dirty[1] = min(dirty[1], max(y - half, 0))
        dirty[2] = max(dirty[2], min(x + half + 1, width))
        dirty[3] = max(dirty[3], min(y + half + 1, height))
        inside = (border <= x) & (x < width - border) & (border <= y) & (y < height - border)
        is_corner[i] = inside & (score[y, x] > threshold)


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
        self._half = config.tos_kernel_size // 2
        # Columns the kernel updates per window row: one 8- or 16-byte SIMD operation.
        self._lanes = 8 if config.tos_kernel_size <= 8 else 16
        self.reset()

    def reset(self) -> None:
        """Forget all events."""
        h = self._half
        self._padded = np.zeros((self.height + 2 * h, self.width + self._lanes), np.uint8)
        self.score = np.zeros((self.height, self.width), dtype=np.float32)
        self._dirty = np.array([self.width, self.height, 0, 0], dtype=np.int64)
        self._next_refresh_us: int | None = None
        self.n_refreshes = 0

    @property
    def tos(self) -> np.ndarray:
        """(H, W) uint8 view of the threshold-ordinal surface."""
        h = self._half
        return self._padded[h : h + self.height, h : h + self.width]

    def detect(self, events: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which of the (validated, time-sorted) events are corners; updates the state.

        Returns:
            (N,) bool, and the (M, 2) float positions (x, y) px of the M corner events.
        """
        out = np.zeros(events.size, dtype=np.bool_)
        if events.size == 0:
            return out, np.empty((0, 2))
        period = self.config.refresh_period_us
        # Contiguous: searchsorted would copy a strided field on every call.
        ts = np.ascontiguousarray(events["t"])
        xs, ys = events["x"], events["y"]
        if self._next_refresh_us is None:
            self._next_refresh_us = (int(ts[0]) // period + 1) * period
        start = 0
        while True:
            # Events before the next refresh time are looked up in the current score map.
            stop = int(np.searchsorted(ts, self._next_refresh_us, side="left"))
            if stop > start:
                self._update(xs[start:stop], ys[start:stop], out[start:stop])
            if stop == events.size:
                break
            self._refresh()
            late = int(ts[stop])
            self._next_refresh_us += ((late - self._next_refresh_us) // period + 1) * period
            start = stop
        return out, np.stack([xs[out], ys[out]], axis=1).astype(np.float64)

    def _update(self, xs: np.ndarray, ys: np.ndarray, out: np.ndarray) -> None:
        cfg = self.config
        _tos_kernel(
            xs,
            ys,
            self._padded,
            cfg.tos_kernel_size,
            255 - cfg.tos_kernel_size * cfg.tos_depth,
            self.score,
            cfg.threshold,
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
