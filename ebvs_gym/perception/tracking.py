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

Velocity-aware reliability (the paper's proposed remedy, its Discussion; ours, an option): an
edge parallel to the image motion fires no events, and one leading the motion fires the other
polarity than one trailing it, so a corner with a leading and a trailing edge is a line end to
a per-polarity detector and stops firing corner events. `motion_reliability` scores each
tracked corner from its velocity and the directions of its two edges; a check does not hold
an unreliable corner's silence or its missing peak against the tracking (the corner is carried
along by the motion hint meanwhile): an expected loss reverts nothing, costs no N_switch.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit

from ebvs_gym.perception.config import TrackingConfig

__all__ = ["CheckOutcome", "CornerTracker", "directed_distance", "motion_reliability"]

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


def motion_reliability(corners: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """How well the image motion keeps each corner of a convex polygon firing, in [-1, 1].

    An edge fires events of one polarity where it leads the motion and of the other where it
    trails, none where it is parallel to it; a corner detector that works per polarity (eHarris
    does) sees a corner only where both of its edges fire the same polarity. So a corner whose
    edges both lead (or both trail) fires, and one with a leading and a trailing edge is a line
    end to each polarity: silent. The score is the smaller component of the motion's unit
    vector along the two edges' outward normals, of the same sign: positive when both lead or
    both trail (1: the motion along the corner's bisector), negative when one leads and the
    other trails. A corner's edges run to its neighbours in angular order about the corners'
    mean.

    Args:
        corners: (K, 2) px.
        velocities: (K, 2) px/s, the image velocity at each corner.

    Returns:
        (K,) scores; all 1 with fewer than three corners (no polygon) or where a corner does
        not move.
    """
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    velocities = np.asarray(velocities, dtype=np.float64).reshape(-1, 2)
    scores = np.ones(len(corners))
    if len(corners) < 3:
        return scores
    centre = corners.mean(axis=0)
    order = np.argsort(np.arctan2(*(corners - centre).T[::-1]))
    ring, v = corners[order], velocities[order]
    following = np.roll(ring, -1, axis=0)
    normals = np.stack([following[:, 1] - ring[:, 1], ring[:, 0] - following[:, 0]], axis=1)
    outward = np.sign(((0.5 * (ring + following) - centre) * normals).sum(axis=1))
    normals *= (outward / np.maximum(np.hypot(*normals.T), 1e-12))[:, None]  # edge i -> i + 1
    speed = np.hypot(*v.T)
    unit = v / np.maximum(speed, 1e-12)[:, None]
    after = (normals * unit).sum(axis=1)  # along the edge from corner i to the next
    before = (np.roll(normals, 1, axis=0) * unit).sum(axis=1)  # and from the previous one
    both = np.maximum(np.minimum(after, before), np.minimum(-after, -before))
    scores[order] = np.where(speed > 1e-9, both, 1.0)
    return scores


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
                (`motion_reliability`): neither their missing peak nor their few updates fail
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
        differ = max(
            directed_distance(self.corners[held], peaks), directed_distance(strong, self.corners)
        )
        if differ > limit or (held.any() and updates[held].min() < cfg.min_corner_updates):
            self.failed_checks += 1
            return "fail"
        self.failed_checks = 0
        return "pass"

    @property
    def lost(self) -> bool:
        """True once the failures in a row reach ``max_failed_checks``."""
        return self.failed_checks >= self.config.max_failed_checks
