"""The event camera model: linear-intensity frames in, DVS events out.

Per pixel (v2e and ESIM):

1. Response: ``L = log(I + eps)`` above the lin-log knee ``I_k`` (``linlog_intensity``) and its
   tangent line below it, ``L = log(I_k + eps) + (I - I_k) / (I_k + eps)``: continuous, with a
   continuous slope, and linear in the dark, so the 1/255 steps of a quantised dark pixel do
   not each cross a threshold.
2. Photoreceptor low-pass: first order, ``tau dL_lp/dt = L - L_lp``, with a cut-off that scales
   with intensity as in v2e, ``f_c(I) = f_c (255 I + 20) / 275``, discretised exactly for an
   input held at the new frame's value over the interval.
3. Events: the pixel keeps a reference level. Between two frames ``L_lp`` is interpolated
   linearly; each time it moves one threshold (``C_on`` up, ``C_off`` down, drawn per pixel at
   reset with mismatch ``sigma``) away from the reference, an event fires at the interpolated
   crossing time, rounded to the microsecond, and the reference moves by that threshold.
4. Leak (v2e): the reference drifts down at ``leak_rate * C_on`` per second, so a still pixel
   fires ON events at about the leak rate; the drift enters the crossing arithmetic, so leak
   events are ordinary crossings. Each pixel's leak phase is random at reset.
5. Refractory period: a pixel fires nothing for ``refractory_us`` after an event. A crossing
   that falls inside it is *delayed* to the end of the period, not dropped, and the reference
   moves only when the event is emitted; a crossing delayed past the frame stays pending, and
   fires in a later step only if the signal is still past it then. So the reference never
   moves without an event, the events of a pixel always account for its log change (to within
   a threshold, plus what is pending), and their spacing is never below the period: a change
   is only ever late, not lost or counted twice.
6. Shot noise (Poisson, per pixel, both polarities alike) and hot pixels (ON events at a
   constant rate, random phase) add events that do not move the reference; they obey the
   refractory period too (a noise event inside it is dropped).

The per-pixel loops are compiled with numba; the whole-frame response and the low-pass gain
(the logarithm and exponential, vectorised) are numpy. Events of all pixels are sorted by
time with a stable sort, ties in pixel raster order (then firing order): the same seed and
frames give identical events.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral

import numpy as np
from numba import njit

from ebvs_gym.camera.config import DVSConfig
from ebvs_gym.events import EVENT_DTYPE

__all__ = ["EventSimulator", "EventSimulatorStats", "log_response"]

# v2e's photoreceptor bandwidth model: the cut-off scales as (DN + 20) / 275 of full scale,
# DN being the 8-bit intensity, so a black pixel keeps 20/275 of the bandwidth.
_LOWPASS_FLOOR_DN = 20.0
_FULL_SCALE_DN = 255.0
# "Never fired" for the refractory check; far enough from int64's limits that adding a
# refractory period cannot overflow.
_NEVER_US = -(1 << 50)


def log_response(intensity: np.ndarray, log_eps: float, linlog_intensity: float) -> np.ndarray:
    """The pixel's lin-log response to linear intensity.

    ``log(I + eps)`` at and above ``linlog_intensity``; below it, the tangent line of that
    curve at the knee (continuous, continuous slope).

    Args:
        intensity: linear intensity, any shape, in [0, 1].
        log_eps: the offset inside the logarithm.
        linlog_intensity: the knee; 0 gives a pure ``log(I + eps)``.

    Returns:
        The response, same shape, float32 for float32 input (else float64).
    """
    intensity = np.asarray(intensity)
    out = np.empty(intensity.shape, np.result_type(intensity.dtype, np.float32))
    _log_part_into(intensity, log_eps, linlog_intensity, out)
    _add_linear_part(out.reshape(-1), intensity.reshape(-1), linlog_intensity, log_eps)
    return out


def _log_part_into(intensity: np.ndarray, log_eps: float, knee: float, out: np.ndarray) -> None:
    """``log(max(I, knee) + eps)`` into ``out``: the response but for its linear part."""
    ftype = out.dtype.type
    np.maximum(intensity, ftype(knee), out=out)
    out += ftype(log_eps)
    np.log(out, out=out)


@njit(cache=True, inline="always")
def _linlog(log_part, intensity, knee, log_eps):
    """The response from its log part: add the tangent line's drop below the knee."""
    return log_part + min(intensity - knee, 0.0) / (knee + log_eps)


@njit(cache=True)
def _add_linear_part(out, intensity, knee, log_eps):
    for i in range(out.size):
        out[i] = _linlog(out[i], intensity[i], knee, log_eps)


@dataclass
class EventSimulatorStats:
    """Counters since the last reset.

    Attributes:
        frames: frames consumed (the reset frame included).
        events: events emitted, noise included.
        noise_events: shot-noise and hot-pixel events emitted (leak events are crossings of
            a drifting reference and count as ordinary events).
    """

    frames: int = 0
    events: int = 0
    noise_events: int = 0


class EventSimulator:
    """A DVS event camera fed with linear-intensity frames (see the module docstring).

    Args:
        config: the pixel model.
        width: sensor width in pixels.
        height: sensor height in pixels.
        seed: seed of the simulator's own random generator (mismatch, leak rates and phase,
            hot pixels, shot noise); None draws one from the OS.

    Raises:
        TypeError: ``config`` is not a :class:`DVSConfig`.
        ValueError: a size that is not a positive integer below 65536.

    Example::

        sim = EventSimulator(DVSConfig.preset("default"), width=240, height=180, seed=0)
        sim.reset(frame0, t_us=0)
        events = sim.step(frame1, t_us=1000)  # sorted by t, all in (0, 1000]
    """

    def __init__(self, config: DVSConfig, width: int, height: int, seed: int | None = None) -> None:
        if not isinstance(config, DVSConfig):
            raise TypeError(f"config must be a DVSConfig, got {type(config).__name__}")
        for name, value in (("width", width), ("height", height)):
            if not isinstance(value, Integral) or not 0 < value <= np.iinfo(np.uint16).max:
                raise ValueError(f"{name} must be a positive integer below 65536, got {value!r}")
        self.config = config
        self.width = int(width)
        self.height = int(height)
        self.stats = EventSimulatorStats()
        self._rng = np.random.default_rng(seed)
        self._t_us: int | None = None  # time of the last frame; None before reset
        self._t_reset_us = 0
        n = self.width * self.height
        # Per-pixel state, flat in raster order.
        # float32 like the frames: numpy's mixed float32/float64 loops cost several times more.
        self._lp = np.empty(n, np.float32)  # low-passed log intensity at the last frame
        self._lp_prev = np.empty(n, np.float32)  # ... at the one before (swapped each step)
        # The reference without the leak drift: the reference at time t is
        # ref - drift * (t - t_reset), so a pixel that does not fire is never written, and
        # float32 holds it (it only moves by thresholds). float32 wherever precision allows,
        # so that a frame's working set stays in cache next to the renderer's.
        self._ref = np.empty(n, np.float32)
        self._thr_on = np.empty(n, np.float32)
        self._thr_off = np.empty(n, np.float32)
        self._drift_per_us = np.zeros(n, np.float32)  # leak: reference drift, log units/µs
        self._t_last = np.empty(n, np.int64)  # each pixel's last event, µs
        self._hot = np.empty(0, np.int64)  # raster indices of the hot pixels, ascending
        self._hot_phase_us = np.empty(0, np.float64)
        # Shot-noise arrivals drawn ahead (times in µs, float; marks 2 * pixel + polarity),
        # up to _shot_last_us.
        self._shot_t = np.empty(0, np.float64)
        self._shot_mark = np.empty(0, np.int64)
        self._shot_last_us = 0.0
        # Scratch, reused every frame: a 240 x 180 float array is past malloc's mmap threshold,
        # so a temporary per operation would cost a page-faulting allocation each.
        self._log = np.empty(n, np.float32)
        self._scratch = np.empty(n, np.float32)
        self._active = np.empty(n, np.bool_)  # pixels past a threshold this frame
        self._out_pixel = np.empty(4096, np.int64)  # events in raster order, grown as needed
        self._out_t = np.empty(4096, np.int64)
        self._out_p = np.empty(4096, np.int8)

    @property
    def threshold_on(self) -> np.ndarray:
        """Per-pixel ON thresholds, (H, W) float32, read-only (drawn at reset)."""
        return self._read_only(self._thr_on)

    @property
    def threshold_off(self) -> np.ndarray:
        """Per-pixel OFF thresholds, (H, W) float32, read-only (drawn at reset)."""
        return self._read_only(self._thr_off)

    @property
    def hot_pixel_mask(self) -> np.ndarray:
        """(H, W) bool, True at the hot pixels drawn at reset."""
        mask = np.zeros(self.width * self.height, bool)
        mask[self._hot] = True
        return mask.reshape(self.height, self.width)

    def reset(self, frame: np.ndarray, t_us: int, seed: int | None = None) -> None:
        """Start a new stream: reference levels from ``frame``, fresh per-pixel draws.

        Args:
            frame: float32 (H, W) linear intensity in [0, 1].
            t_us: the frame's time in microseconds.
            seed: when given, reseeds the simulator's random generator first.

        Raises:
            ValueError: a bad frame (shape, dtype, NaN, range).
            TypeError: ``t_us`` is not an integer.
        """
        intensity = self._checked(frame)
        t_us = self._check_time(t_us, after=None)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        cfg, rng, n = self.config, self._rng, self.width * self.height
        self._thr_on[:] = self._draw_thresholds(cfg.contrast_threshold_on, n)
        self._thr_off[:] = self._draw_thresholds(cfg.contrast_threshold_off, n)
        self._lp[:] = log_response(intensity, cfg.log_eps, cfg.linlog_intensity)
        self._ref[:] = self._lp
        self._drift_per_us[:] = 0.0
        if cfg.leak_rate_hz > 0.0:
            rate_hz = cfg.leak_rate_hz * np.maximum(
                1.0 + cfg.leak_rate_jitter_fraction * rng.standard_normal(n), 0.0
            )
            self._drift_per_us[:] = rate_hz * self._thr_on * 1e-6
            # Random leak phase (v2e): a still pixel's reference sits anywhere in its ON band.
            self._ref -= rng.random(n) * self._thr_on
        n_hot = round(cfg.hot_pixel_fraction * n) if cfg.hot_pixel_rate_hz > 0.0 else 0
        self._hot = np.sort(rng.choice(n, size=n_hot, replace=False)).astype(np.int64)
        self._hot_phase_us = rng.random(n_hot) * (1e6 / cfg.hot_pixel_rate_hz if n_hot else 0.0)
        self._t_last[:] = _NEVER_US
        self._shot_t = np.empty(0, np.float64)
        self._shot_mark = np.empty(0, np.int64)
        self._shot_last_us = float(t_us)
        self._t_us = self._t_reset_us = t_us
        self.stats = EventSimulatorStats(frames=1)

    def step(self, frame: np.ndarray, t_us: int) -> np.ndarray:
        """Consume the next frame; return the events since the previous one.

        Args:
            frame: float32 (H, W) linear intensity in [0, 1] at time ``t_us``.
            t_us: the frame's time in microseconds, after the previous frame's.

        Returns:
            Events (:data:`ebvs_gym.events.EVENT_DTYPE`) sorted by ``t``, every ``t`` in
            ``(t_prev, t_us]``; a new array.

        Raises:
            ValueError: step before reset, a bad frame, or ``t_us`` not after the last frame.
            TypeError: ``t_us`` is not an integer.
        """
        if self._t_us is None:
            raise ValueError("EventSimulator.step called before reset(frame, t_us)")
        intensity = self._checked(frame)
        t_prev = self._t_us
        t_us = self._check_time(t_us, after=t_prev)
        cfg = self.config
        log_part = self._log
        _log_part_into(intensity, cfg.log_eps, cfg.linlog_intensity, log_part)
        lp_old, lp_new = self._lp, self._lp_prev
        filtered = cfg.photoreceptor_cutoff_hz > 0.0
        gain = self._scratch  # -alpha of the low-pass step, when filtered
        if filtered:
            # Exact first-order step for the input held over dt: alpha = 1 - exp(-2 pi f_c dt),
            # f_c = cutoff (255 I + 20) / 275 (v2e).
            scale = -2.0 * math.pi * cfg.photoreceptor_cutoff_hz * 1e-6 * (t_us - t_prev)
            scale /= _FULL_SCALE_DN + _LOWPASS_FLOOR_DN
            np.multiply(intensity, np.float32(scale * _FULL_SCALE_DN), out=gain)
            gain += np.float32(scale * _LOWPASS_FLOOR_DN)
            np.expm1(gain, out=gain)
        t_rel = t_us - self._t_reset_us
        _filter_and_test(
            log_part, intensity, cfg.linlog_intensity, cfg.log_eps, gain, filtered, lp_old,
            lp_new, self._ref, self._thr_on, self._thr_off, self._drift_per_us, t_rel,
            self._active,
        )  # fmt: skip
        self._lp, self._lp_prev = lp_new, lp_old
        noise_pix, noise_t, noise_p = self._noise(t_prev, t_us)
        self._active[noise_pix] = True
        active = np.flatnonzero(self._active)
        capacity = noise_pix.size + _crossing_bound(
            active, lp_new, self._ref, self._thr_on, self._thr_off, self._drift_per_us, t_rel
        )
        if capacity > self._out_t.size:
            size = max(capacity, 2 * self._out_t.size)
            self._out_pixel, self._out_t = np.empty(size, np.int64), np.empty(size, np.int64)
            self._out_p = np.empty(size, np.int8)
        n_events, n_noise = _fire(
            active, lp_old, lp_new, self._ref, self._thr_on, self._thr_off,
            self._drift_per_us, self._t_last, self._t_reset_us, t_prev, t_us, cfg.refractory_us,
            noise_pix, noise_t, noise_p, self._out_pixel, self._out_t, self._out_p,
        )  # fmt: skip
        events = np.empty(n_events, EVENT_DTYPE)
        span = t_us - t_prev
        if span <= max(_COUNTING_SORT_SPAN_US, 16 * n_events):
            _pack_by_time(
                self._out_pixel, self._out_t, self._out_p, t_prev, span, self.width, events
            )
        else:  # a long step with few events: a comparison sort is cheaper than the bins
            order = np.argsort(self._out_t[:n_events], kind="stable")
            _pack(order, self._out_pixel, self._out_t, self._out_p, self.width, events)
        self._t_us = t_us
        self.stats.frames += 1
        self.stats.events += n_events
        self.stats.noise_events += n_noise
        return events

    def _draw_thresholds(self, nominal: float, n: int) -> np.ndarray:
        sigma = self.config.threshold_mismatch_sigma
        if sigma == 0.0:
            return np.full(n, nominal)
        drawn = nominal + sigma * self._rng.standard_normal(n)
        return np.maximum(drawn, self.config.min_contrast_threshold)

    def _noise(self, t_prev: int, t_us: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Shot-noise and hot-pixel events in (t_prev, t_us], sorted by (pixel, t)."""
        cfg, rng = self.config, self._rng
        n_pix = self.width * self.height
        parts = []
        if cfg.shot_noise_rate_hz > 0.0:
            # The pixels' Poisson processes merged: one process at n_pix times the rate, each
            # arrival at a uniformly drawn pixel. Arrivals are drawn ahead in blocks, so a step
            # that none falls in costs one comparison.
            rate_per_us = cfg.shot_noise_rate_hz * n_pix * 1e-6
            while self._shot_last_us <= t_us:
                block = max(4096, math.ceil(2 * rate_per_us * (t_us - t_prev)))
                times = self._shot_last_us + np.cumsum(rng.exponential(1 / rate_per_us, block))
                self._shot_last_us = float(times[-1])
                self._shot_t = np.concatenate([self._shot_t, times])
                marks = rng.integers(0, 2 * n_pix, block)  # one draw for pixel and polarity
                self._shot_mark = np.concatenate([self._shot_mark, marks])
            count = int(np.searchsorted(self._shot_t, t_us, side="right"))
            if count:
                # ceil maps an arrival in (t_prev, t_us] to an integer microsecond in it.
                time = np.ceil(self._shot_t[:count]).astype(np.int64)
                marks = self._shot_mark[:count]
                parts.append((marks >> 1, time, (marks & 1).astype(np.int8)))
                self._shot_t = self._shot_t[count:]
                self._shot_mark = self._shot_mark[count:]
        if self._hot.size:
            period_us = 1e6 / cfg.hot_pixel_rate_hz
            first_us = self._t_reset_us + self._hot_phase_us  # first firing of each hot pixel
            k_first = np.floor((t_prev - first_us) / period_us) + 1.0
            k_last = np.floor((t_us - first_us) / period_us)
            counts = np.maximum(k_last - k_first + 1.0, 0.0).astype(np.int64)
            which = np.repeat(np.arange(self._hot.size), counts)
            nth = np.arange(which.size) - np.repeat(np.cumsum(counts) - counts, counts)
            # ceil maps a firing time in (t_prev, t_us] to an integer microsecond in it.
            time = np.ceil(first_us[which] + (k_first[which] + nth) * period_us)
            parts.append((self._hot[which], time.astype(np.int64), np.ones(which.size, np.int8)))
        if not parts:
            return _NO_NOISE
        pixel, time, polarity = (np.concatenate(a) for a in zip(*parts, strict=True))
        return _sort_by_pixel_then_time(pixel, time, polarity, n_pix)

    def _checked(self, frame: np.ndarray) -> np.ndarray:
        """The frame as a flat float32 array, after checking shape, dtype and values."""
        shape = (self.height, self.width)
        if not isinstance(frame, np.ndarray):
            raise ValueError(f"frame must be a numpy array, got {type(frame).__name__}")
        if frame.shape != shape or frame.dtype != np.float32:
            raise ValueError(
                f"frame must be float32 of shape (H, W) = {shape}, "
                f"got {frame.dtype} of shape {frame.shape}"
            )
        low, high = frame.min(), frame.max()  # a NaN propagates into both
        if not (low >= 0.0 and high <= 1.0):
            n_nan = int(np.isnan(frame).sum())
            if n_nan:
                raise ValueError(f"frame has {n_nan} NaN pixel(s)")
            raise ValueError(f"frame intensity must lie in [0, 1], got [{low}, {high}]")
        return frame.ravel()

    @staticmethod
    def _check_time(t_us: int, after: int | None) -> int:
        if isinstance(t_us, bool) or not isinstance(t_us, Integral):
            raise TypeError(f"t_us must be an integer (microseconds), got {t_us!r}")
        t_us = int(t_us)
        if after is not None and t_us <= after:
            raise ValueError(f"t_us={t_us} must be after the previous frame's time {after}")
        return t_us

    def _read_only(self, flat: np.ndarray) -> np.ndarray:
        view = flat.reshape(self.height, self.width)
        view.flags.writeable = False
        return view


_NO_NOISE = (np.empty(0, np.int64), np.empty(0, np.int64), np.empty(0, np.int8))
# Steps up to this long sort their events by counting per microsecond (bins of 4 bytes).
_COUNTING_SORT_SPAN_US = 1 << 16


@njit(cache=True)
def _filter_and_test(
    log_part, intensity, knee, log_eps, gain, filtered, lp_old, lp_new, ref, thr_on, thr_off,
    drift_per_us, t_rel, past,
):  # fmt: skip
    """The response, its low-pass step, and which pixels are then past a threshold.

    The response L is ``log_part`` plus its linear part; ``lp_new = lp_old + alpha (L -
    lp_old)`` with ``gain = -alpha`` when ``filtered``, else ``lp_new = L``; ``past[i]`` is
    whether pixel i is past a threshold ``t_rel`` after reset. Numpy computes the
    transcendental ``log_part`` and ``gain``; this loop, branch-free so that it vectorises,
    does the rest in one pass over the state instead of eight.
    """
    for i in range(lp_new.size):
        log_now = _linlog(log_part[i], intensity[i], knee, log_eps)
        if filtered:
            lp_new[i] = lp_old[i] - gain[i] * (log_now - lp_old[i])
        else:
            lp_new[i] = log_now
        d1 = lp_new[i] - ref[i] + drift_per_us[i] * t_rel
        past[i] = (d1 >= thr_on[i]) | (d1 <= -thr_off[i])


@njit(cache=True)
def _crossing_bound(active, lp_new, ref, thr_on, thr_off, drift_per_us, t_rel):
    """An upper bound of the crossings the ``active`` pixels fire this frame."""
    bound = 0
    for i in active:
        d1 = lp_new[i] - ref[i] + drift_per_us[i] * t_rel
        # Each crossing moves the reference one threshold toward D1, never past it; the one
        # more covers rounding where D1 is within an ulp of a level.
        bound += int(abs(d1) / min(thr_on[i], thr_off[i])) + 1
    return bound


@njit(cache=True)
def _fire(
    active, lp_old, lp_new, ref, thr_on, thr_off, drift_per_us, t_last, t_reset, t_prev, t_cur,
    refractory_us, noise_pix, noise_t, noise_p, out_pixel, out_t, out_p,
):  # fmt: skip
    """Threshold crossings of the active pixels, merged per pixel with their noise events.

    Works in D = L_lp - reference, linear in time between the frames (the leak drift of the
    reference folded in: ``ref`` is the reference at ``t_reset``). Updates ``ref`` and
    ``t_last`` in place; writes the events in pixel raster order (time order within a pixel)
    to ``out_*``, which hold :func:`_crossing_bound` plus the noise events.

    Returns:
        (number of events, number of noise events among them).
    """
    dt = t_cur - t_prev
    k = 0
    j = 0
    n_noise = 0
    for i in active:
        d0 = lp_old[i] - ref[i] + drift_per_us[i] * (t_prev - t_reset)
        d1 = lp_new[i] - ref[i] + drift_per_us[i] * (t_cur - t_reset)
        c_on = thr_on[i]
        c_off = thr_off[i]
        slope = d1 - d0
        while j < noise_pix.size and noise_pix[j] < i:
            j += 1
        offset = 0.0  # reference moves emitted so far this frame
        tl = t_last[i]
        while True:
            have_signal = False
            level = 0.0
            pol = 0
            ts = 0.0
            if d1 >= offset + c_on:
                have_signal = True
                level = offset + c_on
                pol = 1
            elif d1 <= offset - c_off:
                have_signal = True
                level = offset - c_off
            if have_signal:
                # D0 past the level already means a crossing left pending by the refractory
                # period: it is due at once, whichever way D moves now (interpolating would
                # time it where D comes back to the level, or at the frame's end).
                pending = d0 >= level if pol == 1 else d0 <= level
                s = 0.0 if pending or slope == 0.0 else (level - d0) / slope
                s = min(max(s, 0.0), 1.0)
                ts = max(t_prev + s * dt, float(tl + refractory_us))
                have_signal = ts <= t_cur
            have_noise = j < noise_pix.size and noise_pix[j] == i
            if not have_signal and not have_noise:
                break
            if have_noise and (not have_signal or noise_t[j] < ts):
                j += 1
                if noise_t[j - 1] < tl + refractory_us:
                    continue  # inside the refractory period: the pixel cannot fire
                tl = noise_t[j - 1]
                out_p[k] = noise_p[j - 1]
                n_noise += 1
            else:
                # Round to the microsecond, inside (t_prev, t_cur]; tl + refractory_us is an
                # integer <= ts, so the rounded spacing keeps the refractory period.
                tl = min(max(np.int64(np.rint(ts)), t_prev + 1), t_cur)
                out_p[k] = pol
                offset = level
            out_t[k] = tl
            out_pixel[k] = i
            k += 1
        ref[i] += offset
        t_last[i] = tl
    return k, n_noise


@njit(cache=True)
def _sort_by_pixel_then_time(pixel, time, polarity, n_pix):
    """Noise events sorted by (pixel, time), stable.

    A few are insertion-sorted; many are placed by a counting sort by pixel, then each
    pixel's few events insertion-sorted by time (linear for a hot pixel's, already in order).
    """
    n = pixel.size
    if n <= 64:
        order = np.arange(n)
        group_start = np.zeros(1, np.int64)  # one group: sort by (pixel, time)
        pixel_of_group = np.zeros(n, np.int64)
    else:
        group_start = np.zeros(n_pix + 1, np.int64)
        for k in range(n):
            group_start[pixel[k] + 1] += 1
        for b in range(n_pix):
            group_start[b + 1] += group_start[b]
        slot = group_start[:-1].copy()
        order = np.empty(n, np.int64)
        for k in range(n):
            order[slot[pixel[k]]] = k
            slot[pixel[k]] += 1
        pixel_of_group = pixel
    for m in range(1, n):  # insertion sort within each group, stable
        k = order[m]
        first = group_start[pixel_of_group[k]]
        j = m
        while j > first and (pixel[order[j - 1]], time[order[j - 1]]) > (pixel[k], time[k]):
            order[j] = order[j - 1]
            j -= 1
        order[j] = k
    return pixel[order], time[order], polarity[order]


@njit(cache=True, inline="always")
def _put(events, m, pixel, t, p, width):
    events[m].t = t
    events[m].x = pixel % width
    events[m].y = pixel // width
    events[m].p = p


@njit(cache=True)
def _pack(order, pixel, t, p, width, events):
    """events[m] = event order[m], the raster index split into (x, y)."""
    for m in range(order.size):
        _put(events, m, pixel[order[m]], t[order[m]], p[order[m]], width)


@njit(cache=True)
def _pack_by_time(pixel, t, p, t_prev, span, width, events):
    """Pack the events stably sorted by time: a counting sort over the span's microseconds.

    Times lie in (t_prev, t_prev + span]; there are ``events.size`` of them.
    """
    start = np.zeros(span + 1, np.int32)  # per microsecond: its first slot in events
    for k in range(events.size):
        start[t[k] - t_prev] += 1
    total = 0
    for b in range(span + 1):
        count = start[b]
        start[b] = total
        total += count
    for k in range(events.size):
        b = t[k] - t_prev
        _put(events, start[b], pixel[k], t[k], p[k], width)
        start[b] += 1
