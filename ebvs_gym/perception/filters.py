"""The noise filter ahead of the detector: hot-pixel mask, then background-activity filter.

At v2e's noisy shot rate (5 Hz per pixel) a 240 x 180 sensor fires about 200 k noise events a
second, each a lone pixel in space and time, and a hot pixel looks like a permanent corner to
eHarris (DESIGN.md). Two per-event tests, compiled:

* hot-pixel mask: a pixel listed in the config, or one that fired more than
  ``hot_pixel_rate_hz`` times ``hot_pixel_window_us`` events in the current or the previous
  window of that length (windows at fixed multiples of it in event time), is dropped; its
  events support no neighbour.
* background-activity filter (spatio-temporal support, after Delbruck 2008): an event passes
  when at least ``min_support`` pixels of its 3 x 3 neighbourhood (itself included) fired an
  event of the same polarity within ``support_window_us`` before it. Every event, passed or
  not, refreshes its pixel's timestamp, so the first events of a real edge support the next
  ones. Counting the pixel itself and asking for the same polarity is what separates an edge
  (a burst of about C⁻¹ log-contrast events per pixel, one polarity along a moving edge) from
  shot noise (lone events of random polarity): on the synthetic polygons at 50 px/s the
  defaults keep 99 % of the signal and pass 1.3 % of 5 Hz shot noise (about half the signal
  at 10 px/s).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ebvs_gym.perception.config import FilterConfig

__all__ = ["NoiseFilter"]

_NEVER = np.int64(-(2**62))


@njit(cache=True, nogil=True)
def _filter_kernel(
    ts,
    xs,
    ys,
    ps,
    last_t,
    counts,
    window,
    static_mask,
    support_us,
    min_support,
    hot_count,
    hot_window_us,
    keep,
):  # pragma: no cover - compiled
    """counts[:, :, 0/1]: events in the previous/current hot-pixel window, ``window`` its index."""
    n_hot = 0
    for i in range(ts.size):
        t = ts[i]
        x = np.int64(xs[i])
        y = np.int64(ys[i])
        p = np.int64(ps[i])
        w = t // hot_window_us
        if w != window[y, x]:
            counts[y, x, 0] = counts[y, x, 1] if w == window[y, x] + 1 else 0
            counts[y, x, 1] = 0
            window[y, x] = w
        counts[y, x, 1] += 1
        if static_mask[y, x] or max(counts[y, x, 0], counts[y, x, 1]) > hot_count:
            keep[i] = False
            n_hot += 1
            continue
        # last_t is padded by one pixel on each side: no bounds checks.
        support = 0
        for dy in range(3):
            for dx in range(3):
                if t - last_t[p, y + dy, x + dx] <= support_us:
                    support += 1
        keep[i] = support >= min_support
        last_t[p, y + 1, x + 1] = t
    return n_hot


class NoiseFilter:
    """Hot-pixel mask and background-activity filter over a sensor of ``width`` x ``height``.

    Args:
        config: the filter's settings.
        width, height: sensor size in pixels.

    Raises:
        ValueError: when a configured hot pixel lies outside the sensor.
    """

    def __init__(self, config: FilterConfig, width: int, height: int) -> None:
        self.config = config
        self.width, self.height = width, height
        self._static = np.zeros((height, width), dtype=np.bool_)
        for x, y in config.hot_pixels:
            if x >= width or y >= height:
                raise ValueError(
                    f"FilterConfig.hot_pixels has ({x}, {y}) outside the {width} x {height} sensor"
                )
            self._static[y, x] = True
        self.reset()

    def reset(self) -> None:
        """Forget all history (the static mask stays)."""
        self._last_t = np.full((2, self.height + 2, self.width + 2), _NEVER, dtype=np.int64)
        self._counts = np.zeros((self.height, self.width, 2), dtype=np.int64)
        self._window = np.full((self.height, self.width), _NEVER, dtype=np.int64)
        self.n_hot_events = 0

    @property
    def hot_mask(self) -> np.ndarray:
        """(H, W) bool: pixels masked as hot: configured, or by their rate at their last event."""
        return self._static | (self._counts.max(axis=2) > self._hot_count)

    @property
    def _hot_count(self) -> float:
        return self.config.hot_pixel_rate_hz * self.config.hot_pixel_window_us * 1e-6

    def apply(self, events: np.ndarray) -> np.ndarray:
        """The mask (N,) bool of the events that pass, updating the filter's state.

        Args:
            events: validated, time-sorted events of EVENT_DTYPE inside the sensor.

        Returns:
            True for the events to keep.
        """
        keep = np.ones(events.size, dtype=np.bool_)
        if not self.config.enabled or events.size == 0:
            return keep
        cfg = self.config
        self.n_hot_events += _filter_kernel(
            events["t"],
            events["x"],
            events["y"],
            events["p"],
            self._last_t,
            self._counts,
            self._window,
            self._static,
            np.int64(cfg.support_window_us),
            cfg.min_support,
            self._hot_count,
            np.int64(cfg.hot_pixel_window_us),
            keep,
        )
        return keep
