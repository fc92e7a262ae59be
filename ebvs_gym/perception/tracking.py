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

Velocity-aware reliability (the paper's proposed remedy, its Discussion; ours, an option): how
many corner events a corner fires depends on the image motion and the edges that meet at it.
Measured with eHarris on exact streams of regular pentagons and hexagons in 36 directions,
a corner heading across the motion (one edge leading, the other trailing: opposite
polarities, a line end to each) or trailing straight behind it fires a fraction of the
others' events, often none; one leading the motion fires most. `expected_silent` flags
those corners from their velocity and heading; a check does not hold their silence or their
missing peak against the tracking (the corner is carried along by the motion hint
meanwhile): an expected loss reverts nothing and costs no N_switch. A silence ends too, and
an object comes into view a vertex at a time: a strong peak that no tracked corner is near
and that lies outside the tracked corners' polygon is a vertex the tracking lacks; it joins
the tracking instead of failing the check.
"""

from __future__ import annotations

from typing import Literal

import cv2
import numpy as np
from numba import njit

from ebvs_gym.perception.config import TrackingConfig

__all__ = [
    "CheckOutcome",
    "CornerTracker",
    "directed_distance",
    "expected_silent",
    "motion_heading",
]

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


def nearest_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) the distance from each point of ``a`` (N, 2) to its nearest point of ``b`` (M, 2);
    infinite where ``b`` is empty."""
    if len(b) == 0:
        return np.full(len(a), np.inf)
    return np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1]).min(axis=1)


def directed_distance(a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance from a point of ``a`` (N, 2) to its nearest point of ``b`` (M, 2).

    0 when ``a`` is empty, infinite when only ``b`` is.
    """
    return float(nearest_distance(a, b).max()) if len(a) else 0.0


def motion_heading(corners: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """The cosine between each corner's image velocity and the direction it points in (from
    the corners' mean to it): 1 leading the motion, 0 across it, -1 trailing straight behind.

    Args:
        corners: (K, 2) px.
        velocities: (K, 2) px/s, the image velocity at each corner.

    Returns:
        (K,) cosines; 1 with fewer than three corners (no polygon) or where a corner does not
        move.
    """
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    velocities = np.asarray(velocities, dtype=np.float64).reshape(-1, 2)
    if len(corners) < 3:
        return np.ones(len(corners))
    points = corners - corners.mean(axis=0)
    norms = np.hypot(*points.T) * np.hypot(*velocities.T)
    cosines = (points * velocities).sum(axis=1) / np.maximum(norms, 1e-12)
    return np.where(norms > 1e-9, cosines, 1.0)


def expected_silent(
    corners: np.ndarray, velocities: np.ndarray, across_cos: float, behind_cos: float
) -> np.ndarray:
    """(K,) bool: the corners the motion is expected to silence, heading across it
    (|cos| < ``across_cos``: one edge leads and the other trails, so each polarity sees a
    line end) or trailing straight behind (cos < ``behind_cos``), as measured with eHarris
    on exact streams of regular polygons (``bench/bench_corner_recall.py``, docs/design.md)."""
    heading = motion_heading(corners, velocities)
    return (np.abs(heading) < across_cos) | (heading < behind_cos)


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
        if len(self.corners) == 0:  # not tracking: nothing to move
            return
        self.corners = self.corners @ affine[:, :2].T + affine[:, 2]
        self._at_last_check = self._at_last_check @ affine[:, :2].T + affine[:, 2]

    def check(
        self,
        peaks: np.ndarray,
        values: np.ndarray,
        hint_speed_px_per_s: float | None,
        unreliable: np.ndarray | None = None,
    ) -> CheckOutcome:
        """Compare the tracked corners with heat-map ``peaks`` (M, 2); counts failures.

        Args:
            peaks: fresh heat-map peaks.
            values: their heat-map values (M,).
            hint_speed_px_per_s: image speed at the corners from a motion hint; None estimates
                it from the tracked corners' own motion since the previous check.
            unreliable: (K,) bool, the tracked corners the motion is expected to silence
                (`expected_silent`): neither their missing peak nor their few updates fail
                the check. None: every corner is held to both.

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
        held = np.ones(len(self.corners), bool) if unreliable is None else ~unreliable
        missing = self._missing_vertices(strong, limit) if cfg.velocity_aware else strong[:0]
        differ = max(
            directed_distance(self.corners[held], peaks),
            directed_distance(strong, np.vstack([self.corners, missing])),
        )
        failed = differ > limit or (held.any() and updates[held].min() < cfg.min_corner_updates)
        self._join(missing)
        if failed:
            self.failed_checks += 1
            return "fail"
        self.failed_checks = 0
        return "pass"

    def _missing_vertices(self, strong: np.ndarray, limit: float) -> np.ndarray:
        """The ``strong`` peaks farther than ``limit`` from every tracked corner and farther
        than the gate outside the tracked corners' polygon: vertices the tracking lacks."""
        if len(self.corners) < 3 or len(strong) == 0:
            return strong[:0]
        far = strong[nearest_distance(strong, self.corners) > limit]
        if len(far) == 0:
            return far
        hull = cv2.convexHull(self.corners.astype(np.float32))
        inside = [cv2.pointPolygonTest(hull, (float(x), float(y)), True) for x, y in far]
        return far[np.asarray(inside).reshape(-1) < -self.config.gate_px]

    def _join(self, corners: np.ndarray) -> None:
        """Track ``corners`` too, from this check on."""
        new = np.zeros(len(corners), dtype=np.int64)
        self.corners = np.vstack([self.corners, corners])
        self.update_counts = np.concatenate([self.update_counts, new])
        self._at_last_check = np.vstack([self._at_last_check, corners])
        self._counts_at_last_check = np.concatenate([self._counts_at_last_check, new])

    @property
    def lost(self) -> bool:
        """True once the failures in a row reach ``max_failed_checks``."""
        return self.failed_checks >= self.config.max_failed_checks
