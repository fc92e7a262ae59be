"""Corner tracking by moving average, and its periodic re-check (paper Eq. 11, Sec. II-C).

Each corner event moves the nearest tracked corner: p ← (1 - w) p + w p_hc, w = 0.1 (paper),
when it lies within ``gate_px`` of it (ours: a stray corner event far from every corner would
otherwise drag one across the image). Every 0.3 s of event time the tracked corners are compared
with fresh heat-map peaks: the check fails when the two sets differ by more than the
threshold, that is when a tracked corner has no peak near it, or a strong peak (a fraction of
the strongest) has no tracked corner near it, and also when a tracked corner was hardly
updated since the previous check (ours); the threshold grows with image speed, and a check
with too few corner events since the previous one is skipped. Consecutive
failures revert to detection; the pipeline counts each reversion as one N_switch.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit

from ebvs_gym.perception.config import TrackingConfig

__all__ = ["CheckOutcome", "CornerTracker", "directed_distance"]

CheckOutcome = Literal["pass", "fail", "skip"]


@njit(cache=True, nogil=True)
def _track_kernel(corners, xs, ys, weight, gate_sq, counts):  # pragma: no cover - compiled
    """Moving-average update of the nearest corner per event; returns the events used."""
    used = 0
    for i in range(xs.size):
        best = -1
        best_d = gate_sq
        for j in range(corners.shape[0]):
            dx = xs[i] - corners[j, 0]
            dy = ys[i] - corners[j, 1]
            d = dx * dx + dy * dy
            if d <= best_d and (best < 0 or d < best_d):
                best_d = d
                best = j
        if best >= 0:
            corners[best, 0] += weight * (xs[i] - corners[best, 0])
            corners[best, 1] += weight * (ys[i] - corners[best, 1])
            counts[best] += 1
            used += 1
    return used


def directed_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance from a point of ``a`` (N, 2) to its nearest point of ``b`` (M, 2).

    0 when ``a`` is empty, infinite when only ``b`` is.
    """
    if len(a) == 0:
        return 0.0
    if len(b) == 0:
        return float("inf")
    d = np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])
    return float(d.min(axis=1).max())


class CornerTracker:
    """The tracked corners and the state of their re-check.

    Args:
        config: the tracking settings.
    """

    def __init__(self, config: TrackingConfig) -> None:
        self.config = config
        self.stop()

    def stop(self) -> None:
        """Leave tracking (no corners)."""
        self.active = False
        self.corners = np.empty((0, 2))
        self.update_counts = np.empty(0, dtype=np.int64)
        self.failed_checks = 0
        self.next_check_us = 0
        self._evidence = 0
        self._at_last_check = self.corners
        self._counts_at_last_check = self.update_counts

    def start(self, corners: np.ndarray, t_us: int) -> None:
        """Start tracking ``corners`` (K, 2) at time ``t_us``; the first check is one period on."""
        self.active = True
        self.corners = np.array(corners, dtype=np.float64).reshape(-1, 2)
        self.update_counts = np.zeros(len(self.corners), dtype=np.int64)
        self.failed_checks = 0
        self.next_check_us = t_us + self.config.recheck_period_us
        self._evidence = 0
        self._at_last_check = self.corners.copy()
        self._counts_at_last_check = self.update_counts.copy()

    def update(self, xs: np.ndarray, ys: np.ndarray) -> int:
        """Move the nearest corners toward corner events at (xs, ys); returns the events used.

        Every corner event counts as evidence for the next check, used or not.
        """
        self._evidence += len(xs)
        if not self.active or len(xs) == 0 or len(self.corners) == 0:
            return 0
        cfg = self.config
        return int(
            _track_kernel(
                self.corners,
                np.asarray(xs, np.float64),
                np.asarray(ys, np.float64),
                cfg.update_weight,
                cfg.gate_px * cfg.gate_px,
                self.update_counts,
            )
        )

    def transform(self, affine: np.ndarray) -> None:
        """Move the tracked corners (and the check's reference) by a (2, 3) affine map."""
        self.corners = self.corners @ affine[:, :2].T + affine[:, 2]
        self._at_last_check = self._at_last_check @ affine[:, :2].T + affine[:, 2]

    def check(
        self, peaks: np.ndarray, values: np.ndarray, hint_speed_px_per_s: float | None
    ) -> CheckOutcome:
        """Compare the tracked corners with heat-map ``peaks`` (M, 2); counts failures.

        Args:
            peaks: fresh heat-map peaks.
            values: their heat-map values (M,).
            hint_speed_px_per_s: image speed at the corners from a motion hint; None estimates
                it from the tracked corners' own motion since the previous check.

        Returns:
            The outcome; after it, ``failed_checks`` counts the failures in a row.
        """
        cfg = self.config
        period_s = cfg.recheck_period_us * 1e-6
        if hint_speed_px_per_s is None:
            moved = np.hypot(*(self.corners - self._at_last_check).T)
            speed = float(moved.max()) / period_s if moved.size else 0.0
        else:
            speed = float(hint_speed_px_per_s)
        self._at_last_check = self.corners.copy()
        updates = self.update_counts - self._counts_at_last_check
        self._counts_at_last_check = self.update_counts.copy()
        evidence, self._evidence = self._evidence, 0
        if evidence < cfg.min_check_corner_events:
            return "skip"
        limit = cfg.recheck_threshold_px + cfg.recheck_speed_gain_s * speed
        strong = peaks[values >= cfg.recheck_peak_fraction * values.max()] if len(peaks) else peaks
        differ = max(
            directed_distance(self.corners, peaks), directed_distance(strong, self.corners)
        )
        if differ > limit or (updates.size and updates.min() < cfg.min_corner_updates):
            self.failed_checks += 1
            return "fail"
        self.failed_checks = 0
        return "pass"

    @property
    def lost(self) -> bool:
        """True once the failures in a row reach ``max_failed_checks``."""
        return self.failed_checks >= self.config.max_failed_checks
