"""Benchmark: how long exploring takes to bring an object anywhere in the region into view.

Kinematics only (no rendering, no perception): the view's centre moves at the explore speed
toward its next target, starting where the env starts (the home pose), and the time is taken
when the object's centre first lies in the view of the table at the working height. Two
strategies on the same placements, uniform over the sampling region:

* the paper's: random virtual targets drawn uniformly over the region;
* ours: the lanes of :class:`ebvs_gym.envs.search.SweepPlan`.

Prints median, 95th percentile and maximum over the placements (an episode lasts 30 s, of
which reach, align, descend and lift take about 10 s)::

    python bench/bench_explore.py [--placements 2000]
"""

from __future__ import annotations

import argparse

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import numpy as np
from common import machine_line
from ebvs_gym.policies import EBVSPolicyConfig, ServoGeometry

from ebvs_gym.envs.search import SweepPlan


def time_to_see(
    objects: np.ndarray, targets, start: np.ndarray, half: np.ndarray, speed: float, dt: float
) -> np.ndarray:
    """Seconds until each object's centre is in the (world-aligned) view; inf if never."""
    found = np.full(len(objects), np.inf)
    position, elapsed = start.copy(), 0.0
    for target in targets:
        while True:
            inside = np.all(np.abs(objects - position) <= half, axis=1) & np.isinf(found)
            found[inside] = elapsed
            step = target - position
            distance = np.linalg.norm(step)
            if distance < 1e-9 or elapsed > 60.0:
                break
            position = position + step / distance * min(speed * dt, distance)
            elapsed += dt
        if elapsed > 60.0 or not np.isinf(found).any():
            break
    return found


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--placements", type=int, default=2000)
    args = parser.parse_args(argv)
    geometry, config = ServoGeometry.nominal(), EBVSPolicyConfig()
    low, high = geometry.explore_region
    depth = geometry.working_height_m - geometry.nominal_object_height_m  # the camera at it
    half = geometry.view_half_extent_m(depth)
    start = np.array([0.7, 0.0])  # the home pose's view centre
    rng = np.random.default_rng(0)
    objects = rng.uniform(low, high, (args.placements, 2))
    speed, dt = config.explore_speed_m_s, config.control_period_s
    sweep = SweepPlan(low, high)

    def sweeps():  # sweep after sweep, each from where the last ended
        position = start
        while True:
            points = sweep.waypoints(position, 0.0, half)
            yield from points
            position = points[-1]

    def random_targets():
        while True:
            yield rng.uniform(low, high)

    print(machine_line())
    print(
        f"view {2 * half[0]:.2f} m x {2 * half[1]:.2f} m, region {high - low} m, "
        f"{speed} m/s, {args.placements} placements"
    )
    for name, targets in (("random targets (paper)", random_targets()), ("sweep (ours)", sweeps())):
        t = time_to_see(objects, targets, start, half, speed, dt)
        print(
            f"{name:24s} median {np.median(t):5.1f} s   p95 {np.percentile(t, 95):5.1f} s   "
            f"max {t.max():5.1f} s   unseen after 20 s: {np.mean(t > 20) * 100:4.1f} %"
        )


if __name__ == "__main__":
    main()
