"""eHarris: the paper's per-event Harris corner detector (Mueggler et al. 2017, paper Sec. II-B).

For every event, per polarity:

1. the local binary surface Σ_b: the 9 x 9 patch centred on the event, 1 at the newest N
   distinct pixels of that polarity (their latest events), 0 elsewhere. "Newest" is by arrival
   order, not timestamp, so equal timestamps are ordered as they came (the per-pixel queues of
   upstream eHarris do the same); the patch is scored only once it holds N pixels, and events
   within 4 pixels of the border are never corners;
2. gradients I_x, I_y of Σ_b by the 5 x 5 Sobel kernel (binomial smoothing [1 4 6 4 1] times
   the derivative [-1 -2 0 2 1]) on the 5 x 5 positions where it fits in the patch;
3. the Harris matrix H_m = Σ Gu(e) ∇I ∇Iᵀ with a 5 x 5 Gaussian window Gu, σ = 1;
4. the score det(H_m) - k tr(H_m)² and the test score > HC_th.

Score normalisation (that of upstream eHarris and of the authors' implementation, so their
thresholds compare): the Sobel kernel is divided by its largest coefficient (12) and the
Gaussian window sums to one. On this scale the band of a moving edge (the newest events, two
pixels thick) scores about -3.6, an isolated pixel 0.09, a one-pixel-thin L 2.3, the
two-pixel-thick L of a moving corner 11.6 and a filled quadrant 14.4: the paper's HC_th = 5
keeps corners whose second edge is clearly there. :func:`binary_patch_score` gives the score
of any patch.

With ``localize`` (ours) a corner event is placed at the least-squares point where the gradient
lines of its patch meet (Förstner's corner operator, the principle of cv2.cornerSubPix), all 25
gradient samples weighted equally, clipped to the patch: an event on either edge within a few
pixels of the vertex so reports the vertex.

The per-event loop is compiled. The N-th newest pixel is selected among the patch's pixels no
older than a lower bound cached from the previous selections around it (exact: if at least N
pixels are that new, the N-th newest is too), and the separable Sobel filter reads precomputed
tables of the 512 possible 9-pixel rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ebvs_gym.config import Config, bounds

__all__ = ["EHarrisConfig", "EHarrisDetector", "binary_patch_score"]


@dataclass(frozen=True)
class EHarrisConfig(Config):
    """eHarris (Mueggler et al. 2017 as adapted by the paper, Sec. II-B).

    The binary patch is 9 x 9 and the Sobel kernel 5 x 5 (paper), fixed.

    Attributes:
        queue_size: the newest N events (distinct pixels) of the patch, per polarity, make the
            binary surface (paper N = 20; impl 25).
        threshold: HC_th on the normalised score (paper 5; impl 4; upstream eHarris 8). The
            score normalisation is that of upstream eHarris: Sobel divided by its largest
            coefficient, Gaussian window (sigma 1) summing to one; see ``eharris.py``.
        harris_k: k of det - k tr^2 (paper, impl: 0.04).
        localize: place a corner event where the gradient lines of its binary patch meet (the
            least-squares point of Förstner's operator, as in cv2.cornerSubPix) instead of at
            the event's pixel (ours: the event lies anywhere on the two edges within 3 px of
            the vertex; this halves the error on the synthetic polygons).
    """

    queue_size: int = field(default=20, metadata=bounds(2, 81))
    threshold: float = field(default=5.0, metadata=bounds(0.0, 1e6))
    harris_k: float = field(default=0.04, metadata=bounds(0.0, 0.25))
    localize: bool = True


PATCH = 9  # side of the binary patch (paper)
_R = PATCH // 2
_SMOOTH = np.array([1, 4, 6, 4, 1], dtype=np.int64)
_DERIV = np.array([-1, -2, 0, 2, 1], dtype=np.int64)
_SOBEL_MAX = 12.0  # largest |coefficient| of outer(_SMOOTH, _DERIV)


def _row_tables() -> tuple[np.ndarray, np.ndarray]:
    """Row filter outputs (512, 5) of every 9-pixel binary row: derivative, smoothing."""
    bits = (np.arange(512)[:, None] >> np.arange(PATCH)[None, :]) & 1
    windows = np.stack([bits[:, j : j + 5] for j in range(5)], axis=1)  # (512, 5 outputs, 5 taps)
    return (windows @ _DERIV).astype(np.int16), (windows @ _SMOOTH).astype(np.int16)


def _gaussian_window() -> np.ndarray:
    g = np.exp(-0.5 * (np.arange(5) - 2.0) ** 2)
    w = np.outer(g, g)
    return w / w.sum()


_TAB_D, _TAB_S = _row_tables()
_WINDOW = _gaussian_window()


@njit(cache=True, nogil=True, inline="always")
def _gradients(masks, tab_d, tab_s, i, j):  # pragma: no cover - compiled
    """I_x, I_y (times 12) of the binary patch at gradient sample (i, j), 0..4 each.

    The row pass of the separable Sobel is read from the row tables, the column pass applies
    smoothing [1 4 6 4 1] for I_x and the derivative [-1 -2 0 2 1] for I_y.
    """
    m0, m1, m2, m3, m4 = masks[i], masks[i + 1], masks[i + 2], masks[i + 3], masks[i + 4]
    ix = tab_d[m0, j] + 4 * tab_d[m1, j] + 6 * tab_d[m2, j] + 4 * tab_d[m3, j] + tab_d[m4, j]
    iy = -tab_s[m0, j] - 2 * tab_s[m1, j] + 2 * tab_s[m3, j] + tab_s[m4, j]
    return ix, iy


@njit(cache=True, nogil=True, inline="always")
def _score(masks, k, tab_d, tab_s, window):  # pragma: no cover - compiled
    """Harris score of the binary patch given by its 9 row masks (bit c = column c)."""
    a = 0.0
    b = 0.0
    c = 0.0
    for i in range(5):
        for j in range(5):
            ix, iy = _gradients(masks, tab_d, tab_s, i, j)
            w = window[i, j]
            a += w * (ix * ix)
            b += w * (ix * iy)
            c += w * (iy * iy)
    scale = 1.0 / (_SOBEL_MAX * _SOBEL_MAX)
    a *= scale
    b *= scale
    c *= scale
    return a * c - b * b - k * (a + c) * (a + c)


@njit(cache=True, nogil=True, inline="always")
def _corner_point(masks, tab_d, tab_s, loc):  # pragma: no cover - compiled
    """Where the gradient lines of the patch meet, least squares, relative to its centre.

    Solves (Σ g gᵀ) q = Σ g gᵀ p over the 25 gradient samples p (equal weights: a vertex a few
    pixels off the centre is seen mostly through the outer samples); (0, 0) when the lines are
    parallel, clipped to the patch.
    """
    la = 0
    lb = 0
    lc = 0
    bx = 0
    by = 0
    for i in range(5):
        for j in range(5):
            ix, iy = _gradients(masks, tab_d, tab_s, i, j)
            xx = ix * ix
            xy = ix * iy
            yy = iy * iy
            la += xx
            lb += xy
            lc += yy
            bx += xx * (j - 2) + xy * (i - 2)
            by += xy * (j - 2) + yy * (i - 2)
    det = float(la) * lc - float(lb) * lb
    if det > 1e-9 * float(la + lc) * (la + lc) and det > 0.0:
        loc[0] = min(max((lc * bx - lb * by) / det, -_R), _R)
        loc[1] = min(max((la * by - lb * bx) / det, -_R), _R)
    else:
        loc[0] = 0.0
        loc[1] = 0.0


@njit(cache=True, nogil=True, inline="always")
def _kth_smallest(a, n, k):  # pragma: no cover - compiled
    """The k-th smallest (0-based) of a[:n] (reorders a[:n]).

    A partial selection sort for small k (the usual case, the lower bound leaves a few extra
    candidates), else Hoare's selection.
    """
    if k < 8:
        for s in range(k + 1):
            best = s
            for j in range(s + 1, n):
                if a[j] < a[best]:
                    best = j
            tmp = a[s]
            a[s] = a[best]
            a[best] = tmp
        return a[k]
    lo = 0
    hi = n - 1
    while lo < hi:
        pivot = a[(lo + hi) >> 1]
        i = lo
        j = hi
        while i <= j:
            while a[i] < pivot:
                i += 1
            while a[j] > pivot:
                j -= 1
            if i <= j:
                tmp = a[i]
                a[i] = a[j]
                a[j] = tmp
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:
            break
    return a[k]


@njit(cache=True, nogil=True, inline="always")
def _gather(patch, lower, vals):  # pragma: no cover - compiled
    m = 0
    for j in range(PATCH * PATCH):
        if patch[j] >= lower:
            vals[m] = patch[j]
            m += 1
    return m


@njit(cache=True, nogil=True)
def _eharris_kernel(
    xs,
    ys,
    ps,
    seq,
    bound,
    counter,
    n_queue,
    threshold,
    k,
    tab_d,
    tab_s,
    window,
    localize,
    is_corner,
    offsets,
):  # pragma: no cover - compiled
    """eHarris over events; ``seq`` holds arrival numbers, ``bound`` the cached lower bounds."""
    height = seq.shape[1]
    width = seq.shape[2]
    patch = np.empty(PATCH * PATCH, dtype=np.int64)
    vals = np.empty(PATCH * PATCH, dtype=np.int64)
    masks = np.zeros(PATCH, dtype=np.int64)
    loc = np.zeros(2)
    for i in range(xs.size):
        x = np.int64(xs[i])
        y = np.int64(ys[i])
        p = np.int64(ps[i])
        counter += 1
        seq[p, y, x] = counter
        if x < _R or y < _R or x >= width - _R or y >= height - _R:
            continue
        filled = 0
        for dy in range(PATCH):
            for dx in range(PATCH):
                v = seq[p, y - _R + dy, x - _R + dx]
                patch[dy * PATCH + dx] = v
                filled += v > 0
        if filled < n_queue:
            continue
        # A lower bound of the N-th newest: the largest cached near the event (any bound with
        # N pixels at least as new is one); else every filled pixel.
        lower = np.int64(1)
        for dy in range(3):
            for dx in range(3):
                lower = max(lower, bound[p, y - 1 + dy, x - 1 + dx])
        m = _gather(patch, lower, vals)
        if m < n_queue:
            m = _gather(patch, 1, vals)
        newest = _kth_smallest(vals, m, m - n_queue)
        bound[p, y, x] = newest
        for dy in range(PATCH):
            row = 0
            for dx in range(PATCH):
                if patch[dy * PATCH + dx] >= newest:
                    row |= 1 << dx
            masks[dy] = row
        if _score(masks, k, tab_d, tab_s, window) > threshold:
            is_corner[i] = True
            if localize:
                _corner_point(masks, tab_d, tab_s, loc)
                offsets[i, 0] = loc[0]
                offsets[i, 1] = loc[1]
    return counter


@njit(cache=True, nogil=True)
def _patch_score_kernel(patch, k, tab_d, tab_s, window, loc):  # pragma: no cover - compiled
    masks = np.zeros(PATCH, dtype=np.int64)
    for r in range(PATCH):
        row = 0
        for c in range(PATCH):
            if patch[r, c]:
                row |= 1 << c
        masks[r] = row
    _corner_point(masks, tab_d, tab_s, loc)
    return _score(masks, k, tab_d, tab_s, window)


def binary_patch_score(patch: np.ndarray, harris_k: float = 0.04) -> tuple[float, np.ndarray]:
    """eHarris score of a 9 x 9 binary patch (rows y, columns x), on the normalised scale.

    Returns:
        The score, and where the gradient lines meet (dx, dy) px from the patch centre.

    Raises:
        ValueError: when the patch is not 9 x 9.
    """
    patch = np.asarray(patch)
    if patch.shape != (PATCH, PATCH):
        raise ValueError(f"patch must be {PATCH} x {PATCH}, got {patch.shape}")
    loc = np.zeros(2)
    score = _patch_score_kernel(patch.astype(np.bool_), harris_k, _TAB_D, _TAB_S, _WINDOW, loc)
    return float(score), loc


class EHarrisDetector:
    """eHarris over a sensor of ``width`` x ``height``; state is the per-polarity ordinal SAE.

    Args:
        config: the detector's settings.
        width, height: sensor size in pixels.
    """

    def __init__(self, config: EHarrisConfig, width: int, height: int) -> None:
        self.config = config
        self.width, self.height = width, height
        self.reset()

    def reset(self) -> None:
        """Forget all events."""
        # Arrival number of the latest event of each pixel and polarity (0: none): the SAE in
        # the ordinal form that "newest N" needs; and the selection's cached lower bounds.
        self._seq = np.zeros((2, self.height, self.width), dtype=np.int64)
        self._bound = np.zeros((2, self.height, self.width), dtype=np.int64)
        self._counter = 0

    def detect(self, events: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which of the (validated, time-sorted) events are corners; updates the state.

        Returns:
            (N,) bool, and the (M, 2) float positions (x, y) px of the M corner events: their
            pixels, or with ``localize`` the corners found in their patches.
        """
        is_corner = np.zeros(events.size, dtype=np.bool_)
        offsets = np.zeros((events.size, 2))
        if events.size:
            cfg = self.config
            self._counter = _eharris_kernel(
                events["x"],
                events["y"],
                events["p"],
                self._seq,
                self._bound,
                np.int64(self._counter),
                cfg.queue_size,
                cfg.threshold,
                cfg.harris_k,
                _TAB_D,
                _TAB_S,
                _WINDOW,
                cfg.localize,
                is_corner,
                offsets,
            )
        positions = np.stack([events["x"][is_corner], events["y"][is_corner]], axis=1)
        return is_corner, positions.astype(np.float64) + offsets[is_corner]
