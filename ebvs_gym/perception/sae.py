"""SAE, the surface of active events: the latest timestamp of each pixel (paper Eq. 2).

Kept per polarity and for both together; the observation is its time surface
exp(-(t - SAE) / tau), 0 (below 1e-37) where a pixel never fired.
"""

from __future__ import annotations

import cv2
import numpy as np
from numba import njit

__all__ = ["NEVER_US", "SurfaceOfActiveEvents"]

NEVER_US = np.int64(-(2**62))  # the timestamp of a pixel that never fired


@njit(cache=True, nogil=True)
def _sae_kernel(ts, xs, ys, ps, per_polarity, latest):  # pragma: no cover - compiled
    for i in range(ts.size):
        per_polarity[ps[i], ys[i], xs[i]] = ts[i]
        latest[ys[i], xs[i]] = ts[i]


class SurfaceOfActiveEvents:
    """The latest event time of every pixel.

    Args:
        width, height: sensor size in pixels.
    """

    def __init__(self, width: int, height: int) -> None:
        self.width, self.height = width, height
        self.reset()

    def reset(self) -> None:
        """Every pixel back to 'never fired'."""
        self.per_polarity = np.full((2, self.height, self.width), NEVER_US, dtype=np.int64)
        self.latest = np.full((self.height, self.width), NEVER_US, dtype=np.int64)
        # Work buffers: a fresh frame-sized temporary per call costs more than the arithmetic.
        self._age = np.empty((self.height, self.width), dtype=np.int64)
        self._arg = np.empty((self.height, self.width), dtype=np.float32)

    def update(self, events: np.ndarray) -> None:
        """Stamp the pixels of time-sorted, validated events."""
        if events.size:
            _sae_kernel(
                events["t"], events["x"], events["y"], events["p"], self.per_polarity, self.latest
            )

    def time_surface(self, t_us: int, tau_us: float) -> np.ndarray:
        """exp(-(t - SAE) / tau) as float32 (H, W) in [0, 1]."""
        return self._time_surface(t_us, tau_us).copy()

    def time_surface_u8(
        self, t_us: int, tau_us: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """The time surface scaled to uint8 0..255 (H, W), written to ``out`` if given."""
        return cv2.convertScaleAbs(self._time_surface(t_us, tau_us), dst=out, alpha=255.0)

    def _time_surface(self, t_us: int, tau_us: float) -> np.ndarray:
        age = np.subtract(self.latest, np.int64(t_us), out=self._age)
        # Clamped at -87 tau, where exp(-87) is the smallest normal float32 (no slow denormals):
        # a pixel that never fired, or fired that long ago, reads 2e-38.
        np.maximum(age, np.int64(-87 * tau_us), out=age)
        arg = self._arg
        arg[:] = age
        arg *= np.float32(1.0 / tau_us)
        return cv2.exp(arg, dst=arg)
