"""The noise filter ahead of the detector: hot-pixel mask, then background-activity filter.

At v2e's noisy shot rate (5 Hz per pixel) a 240 x 180 sensor fires about 200 k noise events a
second, each a lone pixel in space and time, and a hot pixel looks like a permanent corner to
eHarris. Two per-event tests, compiled:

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

# The state is int32, its times and window indices counted from a base time (a multiple of the
# hot-pixel window): half the memory of int64, and on noise, at random pixels, the filter waits
# on memory more than it computes (5-30 % faster on the bench stream, the more so the busier the
# machine's caches). The base moves to the batch when its times would not fit; a time or window
# older than 2^30 us (18 min) before the base reads as _OLD, which is outside any support window
# (at most 1 s) and any hot-pixel window (at most 100 s): the tests give what the exact values
# would.
_OLD = -(2**30)
_REBASE_AFTER_US = 2**30  # move the base when a batch starts this long after it
_MAX_AFTER_US = 2**31 - 1  # the latest time after the base that int32 holds
_COUNT_MAX = 2**31 - 1  # counts saturate here, above any hot-pixel count (at most 1e8)


@njit(cache=True, nogil=True)
def _filter_kernel(
    ts,
    xs,
    ys,
    ps,
    base_us,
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
    """Times from ``base_us`` (a multiple of ``hot_window_us``, no event before it or
    ``_MAX_AFTER_US`` after it); counts[:, :, 0/1]: events in the previous/current hot-pixel
    window, ``window`` its index (0 at the base)."""
    n_hot = 0
    w = np.int64(0)
    w_end = np.int64(-1)
    for i in range(ts.size):
        t = ts[i] - base_us
        x = np.int64(xs[i])
        y = np.int64(ys[i])
        p = np.int64(ps[i])
        if t >= w_end:  # a new hot-pixel window: divide once per window, not per event
            w = t // hot_window_us
            w_end = (w + 1) * hot_window_us
        if w != window[y, x]:
            counts[y, x, 0] = counts[y, x, 1] if w == window[y, x] + 1 else 0
            counts[y, x, 1] = 0
            window[y, x] = w
        if counts[y, x, 1] < _COUNT_MAX:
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
        self._last_t = np.full((2, self.height + 2, self.width + 2), _OLD, dtype=np.int32)
        self._counts = np.zeros((self.height, self.width, 2), dtype=np.int32)
        self._window = np.full((self.height, self.width), _OLD, dtype=np.int32)
        self._base_us: int | None = None  # set by the first event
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
            events: validated events of EVENT_DTYPE inside the sensor, sorted by time and
                none before those of earlier calls.

        Returns:
            True for the events to keep.
        """
        keep = np.ones(events.size, dtype=np.bool_)
        if not self.config.enabled or events.size == 0:
            return keep
        cfg = self.config
        ts = events["t"]
        start = 0
        while start < events.size:
            first, base = int(ts[start]), self._base_us
            if base is None or not 0 <= first - base <= _REBASE_AFTER_US:
                base = self._rebase(first)
            stop = events.size
            if int(ts[-1]) - base > _MAX_AFTER_US:  # over 35 minutes in one batch
                stop = int(np.searchsorted(ts, base + _MAX_AFTER_US, side="right"))
            self.n_hot_events += _filter_kernel(
                ts[start:stop],
                events["x"][start:stop],
                events["y"][start:stop],
                events["p"][start:stop],
                np.int64(base),
                self._last_t,
                self._counts,
                self._window,
                self._static,
                np.int64(cfg.support_window_us),
                cfg.min_support,
                self._hot_count,
                np.int64(cfg.hot_pixel_window_us),
                keep[start:stop],
            )
            start = stop
        return keep

    def _rebase(self, t_us: int) -> int:
        """Count the state from the hot-pixel window holding ``t_us`` on; returns the base."""
        window_us = self.config.hot_pixel_window_us
        base = t_us // window_us * window_us
        if self._base_us is not None:
            shift = base - self._base_us
            for state, by in ((self._last_t, shift), (self._window, shift // window_us)):
                state[:] = np.clip(state.astype(np.int64) - by, _OLD, _MAX_AFTER_US)
        self._base_us = base
        return base
