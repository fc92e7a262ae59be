"""SACE: the corner heat-map and its peaks (paper Eqs. 6-8).

Every corner event adds a Gaussian splat α exp(-0.5 d² / σ²) over a ±15 px window; the map
decays as exp(-r Δt) in event time; when its maximum exceeds the cap (2.8) the whole map is
scaled down so that the maximum equals the cap (impl); the object corners are its local
maxima (equal to their 10 x 10 dilation) at or above 0.7, the centroid their mean.

Decay and cap are applied lazily: the map is stored as ``G`` with a global scale,
H(t) = G · s_ref · exp(-r (t - t_ref)), so a decay or a rescale changes two numbers, and a splat
adds α / scale to ``G``. ``G`` only grows between renormalisations (which fold the scale back into
``G`` when it falls below 1e-12, and at every motion shift), so its running maximum is exact and
the cap costs nothing per event. The scale of a time is computed from (s_ref, t_ref) afresh,
never by accumulating factors, so the map does not depend on how often it is read. Each
renormalisation also sets to 0 the values of ``G`` at or below FLT_MIN / 1e-12 (1.2e-26 of the
scale): at any scale down to the renormalisation bound they would make subnormal values of H,
on which x86 arithmetic is about a hundred times slower (a few thousand of them made every
full-frame read five times slower), and H is never read at that level (peaks are at or above
the threshold, the uint8 image steps by a 91st of the cap).

With an image-motion hint the map is moved along the flow (cv2.warpAffine) at the pipeline's
fixed cadence; between two shifts a corner event is splatted where the flow puts it at the
last shift (a first-order back-propagation, see :meth:`CornerHeatMap.add`), and reading the map
moves a copy forward to the time read.

Dynamics worth knowing: while corner events keep coming, the cap, not the 0.6/s decay, sets
the map's memory (each splat on the strongest peak rescales the whole map by about
1 / (1 + α / 2.8)), so it spans tens of corner events: a moving corner leaves no long trail and
gives one peak at any speed, but without a hint the peak lags the corner by about 2 px, and a
corner firing less than about a quarter as many corner events as the strongest one stays
below 0.7. The 10 x 10 dilation window is OpenCV's, anchored at (5, 5): -5..+4 px.
"""

from __future__ import annotations

import cv2
import numpy as np
from numba import njit

from ebvs_gym.perception.config import HeatMapConfig

__all__ = ["CornerHeatMap"]

_SUBSTEPS = 8  # splat centres are quantised to 1/8 px (only off-integer with a motion hint)
_RENORM_BELOW = 1e-12
_FLUSH_TO_ZERO = float(np.finfo(np.float32).tiny) / _RENORM_BELOW  # see the module docstring
_ROW_STEP = 32  # floats per step of the splat's compiled (SIMD) row loop


def _kernel_table(sigma_sq: float, radius: int) -> np.ndarray:
    """1-D Gaussian taps (substeps + 1, n) for centre offsets -1/2 .. 1/2 px.

    Taps 0 .. 2 radius are the Gaussian's, then zeros up to n, a multiple of ``_ROW_STEP``. The
    splat adds whole padded rows (adding 0 leaves a pixel unchanged): its compiled row loop runs
    ``_ROW_STEP`` floats a step in SIMD and a remainder one float at a time, so the default 31
    taps would all go the slow way (the splat is a third faster padded).
    """
    offsets = (np.arange(_SUBSTEPS + 1) - _SUBSTEPS // 2) / _SUBSTEPS
    d = np.arange(-radius, radius + 1)[None, :] - offsets[:, None]
    taps = np.exp(-0.5 * d * d / sigma_sq).astype(np.float32)
    width = -(-taps.shape[1] // _ROW_STEP) * _ROW_STEP
    return np.pad(taps, ((0, 0), (0, width - taps.shape[1])))


@njit(cache=True, nogil=True, fastmath=True)
def _splat_kernel(
    g, xs, ys, ts, alpha, table, radius, scale, t_ref, decay_per_us, cap
):  # pragma: no cover - compiled
    """Splat corner events into G; ``scale`` = [s_ref, max G], ``t_ref`` = [t_ref]."""
    height, width = g.shape
    half = _SUBSTEPS // 2
    # G is never negative, so its float32 bit patterns order as int32 do, and an integer
    # maximum vectorises where a float one (NaN rules) does not.
    bits = g.view(np.int32)
    one = np.zeros(1, dtype=np.float32)
    one_bits = one.view(np.int32)
    for i in range(xs.size):
        t = ts[i]
        f = scale[0] * np.exp(-decay_per_us * (t - t_ref[0]))
        if f < _RENORM_BELOW:
            flat = g.reshape(-1)
            for j in range(flat.size):
                v = flat[j] * np.float32(f)
                flat[j] = v if v > _FLUSH_TO_ZERO else np.float32(0.0)
            scale[1] *= f
            scale[0] = 1.0
            t_ref[0] = t
            f = 1.0
        inc = np.float32(alpha / f)
        cx = np.int64(np.floor(xs[i] + 0.5))
        cy = np.int64(np.floor(ys[i] + 0.5))
        qx = np.int64(np.rint((xs[i] - cx) * _SUBSTEPS)) + half
        qy = np.int64(np.rint((ys[i] - cy) * _SUBSTEPS)) + half
        r0 = max(cy - radius, 0)
        r1 = min(cy + radius, height - 1)
        c0 = max(cx - radius, 0)
        c1 = min(cx + radius, width - 1)  # the window's last column
        c2 = min(cx - radius + table.shape[1] - 1, width - 1)  # that of the padded taps
        kx = table[qx, c0 - cx + radius : c2 - cx + radius + 1]
        best = np.int32(0)
        for r in range(r0, r1 + 1):
            wy = inc * table[qy, r - cy + radius]
            row = g[r, c0 : c2 + 1]
            for c in range(row.size):
                row[c] += wy * kx[c]
            # The maximum over the window only: a pixel past it may exceed the running maximum
            # by a rounding (renormalisations round G and the maximum apart). Masked, not cut
            # short, so this loop too runs whole SIMD steps.
            row_bits = bits[r, c0 : c2 + 1]
            for c in range(row_bits.size):
                v = row_bits[c] if c <= c1 - c0 else np.int32(0)
                best = v if v > best else best
        one_bits[0] = best
        top = max(scale[1], np.float64(one[0]))
        scale[1] = top
        if f * top > cap:
            scale[0] = cap / top
            t_ref[0] = t


@njit(cache=True, nogil=True, inline="always")
def _is_window_max(g, scale, x, y, lo, hi):  # pragma: no cover - compiled
    """No pixel of the window x-lo..x+hi, y-lo..y+hi (clipped to the frame) exceeds (x, y) in
    H = G · scale (float32 products, as numpy's)."""
    height, width = g.shape
    v = g[y, x] * scale
    for r in range(max(y - lo, 0), min(y + hi, height - 1) + 1):
        for c in range(max(x - lo, 0), min(x + hi, width - 1) + 1):
            if g[r, c] * scale > v:
                return False
    return True


@njit(cache=True, nogil=True)
def _window_maxima(g, scale, xs, ys, window):  # pragma: no cover - compiled
    """Keep the candidates (raster order) equal to their ``window`` x ``window`` dilation in
    H = G · scale.

    The window is OpenCV's, anchored at window // 2 (offsets -(window // 2) .. window - 1 -
    window // 2), clipped to the frame as by cv2.dilate's default border. The 3 x 3
    neighbourhood (inside any window of 3 or more) is tried first: it rules out almost every
    candidate on a slope.
    """
    lo = window // 2
    hi = window - 1 - lo
    keep = np.empty(xs.size, dtype=np.bool_)
    for i in range(xs.size):
        keep[i] = _is_window_max(g, scale, xs[i], ys[i], 1, 1) and _is_window_max(
            g, scale, xs[i], ys[i], lo, hi
        )
    return xs[keep], ys[keep]


@njit(cache=True, nogil=True)
def _select_peaks(g, scale, xs, ys, window, subpixel):  # pragma: no cover - compiled
    """The peaks of H = G · scale among the candidates (raster order): by value, one per
    plateau, refined.

    The peaks are the candidates equal to their dilation. Peaks closer than window // 2
    (Chebyshev) are ties within one dilation window: the first in (value, raster) order stands
    for them. The refinement is the vertex of the parabola through each peak and its two
    neighbours, per axis.
    """
    xs, ys = _window_maxima(g, scale, xs, ys, window)
    reach = window // 2
    height, width = g.shape
    values = np.empty(xs.size)
    for i in range(xs.size):
        values[i] = g[ys[i], xs[i]] * scale
    order = np.argsort(-values, kind="mergesort")
    keep = np.ones(xs.size, dtype=np.bool_)
    for a in range(xs.size):
        if not keep[a]:
            continue
        i = order[a]
        for b in range(a + 1, xs.size):
            j = order[b]
            if abs(xs[i] - xs[j]) <= reach and abs(ys[i] - ys[j]) <= reach:
                keep[b] = False
    n = 0
    for a in range(xs.size):
        n += keep[a]
    points = np.zeros((n, 2))
    out_values = np.empty(n)
    k = 0
    for a in range(xs.size):
        if not keep[a]:
            continue
        i = order[a]
        x = xs[i]
        y = ys[i]
        points[k, 0] = x
        points[k, 1] = y
        out_values[k] = values[i]
        if subpixel and 0 < x < width - 1 and 0 < y < height - 1:
            c = np.float64(g[y, x] * scale)
            for axis in range(2):
                lo = np.float64((g[y, x - 1] if axis == 0 else g[y - 1, x]) * scale)
                hi = np.float64((g[y, x + 1] if axis == 0 else g[y + 1, x]) * scale)
                curv = lo + hi - 2.0 * c
                if curv < 0.0:
                    points[k, axis] += min(max(0.5 * (lo - hi) / curv, -0.5), 0.5)
        k += 1
    return points, out_values


def _least_reaching(threshold: np.float32, scale: np.float32) -> np.float32:
    """The least float32 g with g · scale >= threshold in float32 (the product is monotone)."""
    g = np.float32(threshold / scale)
    while g * scale < threshold:
        g = np.nextafter(g, np.float32(np.inf))
    while np.nextafter(g, np.float32(0.0)) * scale >= threshold:
        g = np.nextafter(g, np.float32(0.0))
    return g


class CornerHeatMap:
    """The lazily decayed corner heat-map over a sensor of ``width`` x ``height``.

    Args:
        config: the heat-map's settings.
        width, height: sensor size in pixels.
    """

    def __init__(self, config: HeatMapConfig, width: int, height: int) -> None:
        self.config = config
        self.width, self.height = width, height
        self._table = _kernel_table(config.sigma_sq_px2, config.window_radius_px)
        self.reset()

    def reset(self) -> None:
        """An empty map."""
        # float32: G spans at most 1e12 between renormalisations, 7 digits are plenty.
        self._g = np.zeros((self.height, self.width), dtype=np.float32)
        self._work = np.empty((self.height, self.width), dtype=np.float32)
        self._scale = np.array([1.0, 0.0])  # s_ref, running max of G
        self._t_ref = np.zeros(1, dtype=np.int64)

    def add(self, xs: np.ndarray, ys: np.ndarray, ts: np.ndarray) -> None:
        """Splat corner events at (x, y) px in the map's frame, at times ``ts`` (sorted, µs).

        With a motion hint the pipeline passes positions moved back along the flow to the last
        shift, u - (t - t_shift) (t + A (u - c)): first order, exact to (Δt |A|)² with Δt at
        most one update period (10 ms).
        """
        if len(xs):
            cfg = self.config
            _splat_kernel(
                self._g,
                np.asarray(xs, dtype=np.float64),
                np.asarray(ys, dtype=np.float64),
                np.asarray(ts, dtype=np.int64),
                cfg.alpha,
                self._table,
                cfg.window_radius_px,
                self._scale,
                self._t_ref,
                cfg.decay_rate_per_s * 1e-6,
                cfg.rescale_max,
            )

    def scale_at(self, t_us: int) -> float:
        """The factor that turns the stored G into H at time ``t_us``."""
        dt = float(t_us - int(self._t_ref[0]))
        return float(self._scale[0] * np.exp(-self.config.decay_rate_per_s * 1e-6 * dt))

    def image(self, t_us: int, affine: np.ndarray | None = None) -> np.ndarray:
        """H at time ``t_us`` as float32 (H, W), moved by the (2, 3) ``affine`` if given."""
        return self.image_buffer(t_us, affine).copy()

    def image_buffer(self, t_us: int, affine: np.ndarray | None = None) -> np.ndarray:
        """As :meth:`image`, in a work buffer that the next call overwrites (copy to keep)."""
        h = np.multiply(self._g, np.float32(self.scale_at(t_us)), out=self._work)
        if affine is not None:
            h = cv2.warpAffine(
                h,
                affine,
                (self.width, self.height),
                flags=cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_CONSTANT,
                borderValue=0.0,
            )
        return h

    def max_value(self, t_us: int) -> float:
        """The map's maximum at ``t_us``."""
        return float(self._scale[1]) * self.scale_at(t_us)

    @property
    def empty(self) -> bool:
        """G is 0 everywhere: its running maximum is (every splat raises it above 0)."""
        return self._scale[1] == 0.0

    def shift(self, t_us: int, affine: np.ndarray) -> None:
        """Move the stored map by the (2, 3) ``affine`` at time ``t_us`` (renormalising it).

        An empty map stays empty, so only its reference time moves (what the warp of zeros
        gives, without the warp: a learner's view is mostly empty).
        """
        if not self.empty:
            self._g = self.image(t_us, affine)
            cv2.threshold(self._g, _FLUSH_TO_ZERO, 0.0, cv2.THRESH_TOZERO, dst=self._g)
            self._scale[:] = (1.0, float(self._g.max()))
        self._scale[0] = 1.0
        self._t_ref[0] = t_us

    def peaks(
        self, t_us: int, affine: np.ndarray | None = None, threshold: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Local maxima of H (equal to their dilation) at or above ``threshold`` (None: the
        config's ``peak_threshold``).

        Peak pixels of one plateau (ties inside one dilation window) count once. With
        ``subpixel`` each peak is refined by a quadratic fit to its 3 x 3 neighbourhood.

        Returns:
            Points (K, 2) float64 (x, y) px and their values (K,), strongest first.
        """
        cfg = self.config
        threshold = cfg.peak_threshold if threshold is None else threshold
        none = np.empty((0, 2)), np.empty(0)
        if self.empty:
            return none
        if affine is None:
            if self.max_value(t_us) < threshold:
                return none  # the running maximum is exact between shifts
            # H = G · scale in float32 is never formed: only the candidates' windows need it.
            g, scale = self._g, np.float32(self.scale_at(t_us))
        else:
            g, scale = self.image_buffer(t_us, affine), np.float32(1.0)
        # The pixels at or above the threshold (H >= it where G >= the least G that reaches
        # it) are a few hundred: the dilation is evaluated at those only.
        least = _least_reaching(np.float32(threshold), scale)
        found = cv2.findNonZero(cv2.compare(g, float(least), cv2.CMP_GE))
        if found is None:
            return none
        found = found.reshape(-1, 2).astype(np.int64)  # (x, y) rows, in raster order
        return _select_peaks(g, scale, found[:, 0], found[:, 1], cfg.peak_window_px, cfg.subpixel)
