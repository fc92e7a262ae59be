"""Where to explore: a back-and-forth sweep of the region in lanes as wide as the view.

The paper drives toward random virtual targets until the object shows up. Uniform random
targets leave 7 % of placements unseen after 20 s of a 30 s episode (and a coverage grid of
them 5 % after 16 s); lanes as wide as the camera's view of the table bring an object anywhere
in the region into view within 15 s at 0.15 m/s (ours; ``bench/bench_explore.py``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SweepPlan", "SweepProgress"]


class SweepPlan:
    """Waypoints of a boustrophedon sweep of an axis-aligned region by a rectangular view.

    Args:
        low, high: corners of the region (m, world xy) the view's centre must cover.
        past_border_m: how far the view's edge passes the region's border at the lane ends
            (0: it just reaches it), so that an object centred at the border is seen whole.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, past_border_m: float = 0.0):
        self.low = np.asarray(low, dtype=np.float64)
        self.high = np.asarray(high, dtype=np.float64)
        if self.low.shape != (2,) or np.any(self.high <= self.low):
            raise ValueError(f"need 2-D corners with low < high, got {low} and {high}")
        if not np.isfinite(past_border_m) or past_border_m < 0:
            raise ValueError(f"past_border_m must be finite and >= 0, got {past_border_m}")
        self.past_border_m = float(past_border_m)

    def waypoints(
        self, start_xy: np.ndarray, yaw_rad: float, half_extent_m: np.ndarray
    ) -> list[np.ndarray]:
        """The sweep's waypoints, starting at the lane end nearest ``start_xy``.

        Args:
            start_xy: where the view's centre is now (m, world).
            yaw_rad: heading of the view's first axis (the camera's x) in the world plane.
            half_extent_m: half the view's size along its own two axes (m), both > 0.

        Returns:
            Lane ends in visiting order; the view passes over every point of the region.
        """
        a, b = np.asarray(half_extent_m, dtype=np.float64)
        if a <= 0 or b <= 0:
            raise ValueError(f"half_extent_m must be positive, got {half_extent_m}")
        c, s = abs(np.cos(yaw_rad)), abs(np.sin(yaw_rad))
        lanes = min((self._lanes(across, a, b, c, s) for across in (0, 1)), key=lambda p: p[0])
        _, ends = lanes
        # Enter at the end nearest the view, then sweep the lanes in order away from it.
        options = [ends[0], ends[0][::-1], ends[-1], ends[-1][::-1]]
        first = int(np.argmin([np.linalg.norm(o[0] - start_xy) for o in options]))
        order = ends if first < 2 else ends[::-1]
        points, flip = [], first % 2 == 1
        for lane in order:
            points.extend(lane[::-1] if flip else lane)
            flip = not flip
        return points

    def _lanes(self, across: int, a: float, b: float, c: float, s: float):
        """(path length, lanes as pairs of ends) for lanes across world axis ``across``."""
        along = 1 - across
        # The view's axes make |cos|, |sin| with the across axis (a along its x, b along y).
        ca, sa = (c, s) if across == 0 else (s, c)
        # Half-width of the view along the across axis, through its centre: the lane width.
        u_max = min(a / ca if ca > 1e-9 else np.inf, b / sa if sa > 1e-9 else np.inf)
        extent = self.high[across] - self.low[across]
        n = max(1, int(np.ceil(extent / (2.0 * u_max) - 1e-9)))
        u = extent / (2.0 * n)
        # What the view keeps along the lane over the whole lane width: the lane-end inset.
        v = min(
            (a - u * ca) / sa if sa > 1e-9 else np.inf, (b - u * sa) / ca if ca > 1e-9 else np.inf
        )
        lo = self.low[along] + v - self.past_border_m
        hi = self.high[along] - v + self.past_border_m
        if lo > hi:
            lo = hi = (self.low[along] + self.high[along]) / 2.0
        ends = []
        for i in range(n):
            pair = np.zeros((2, 2))
            pair[:, across] = self.low[across] + (2 * i + 1) * u
            pair[:, along] = (lo, hi)
            ends.append(pair)
        return n * (hi - lo) + (n - 1) * 2.0 * u, ends


class SweepProgress:
    """Where a sweep of the region stands: the next waypoint for the view's centre.

    The v1 observations carry it (the search block), so that an agent without memory of its
    own knows where the search goes on; the scripted controller follows the same waypoints.
    A waypoint counts as reached within ``reached_m``; a finished sweep starts again from
    where the view is.
    """

    def __init__(self, plan: SweepPlan, reached_m: float = 0.03):
        self.plan, self.reached_m = plan, reached_m
        self.reset()

    def reset(self) -> None:
        self._waypoints: list[np.ndarray] = []

    def next_waypoint(
        self, view_xy: np.ndarray, yaw_rad: float, half_extent_m: np.ndarray
    ) -> np.ndarray:
        """The waypoint to head for (m, world), after dropping one the view has reached."""
        if self._waypoints and np.linalg.norm(self._waypoints[0] - view_xy) < self.reached_m:
            self._waypoints.pop(0)
        if not self._waypoints:
            self._waypoints = self.plan.waypoints(view_xy, yaw_rad, half_extent_m)
        return self._waypoints[0]
