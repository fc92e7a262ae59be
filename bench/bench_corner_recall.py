"""Benchmark: corner recall over motion directions (issue 13, velocity-aware reliability).

Regular triangle, square, pentagon and hexagon (circumradius 30 px) cross the image centre
in 36 directions (every 10 degrees) at 50 and 150 px/s, with and without rotation
(0.5 rad/s), as exact synthetic event streams (`ebvs_gym.testing`), fed to the perception
pipeline in 20 ms chunks with the exact image-motion hint. At the end of each stream:

- recall: the share of true vertices within 2 px of a reported corner;
- worst error: the largest distance from a reported corner to its nearest vertex;
- N_switch: the pipeline's reversions from tracking to detection.

Prints the table per shape, speed and rotation, and the cases that missed a vertex::

    MUJOCO_GL=egl python bench/bench_corner_recall.py [--set tracking.velocity_aware=true]
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np
import yaml

from ebvs_gym.perception import EventPipeline, PerceptionConfig
from ebvs_gym.testing import Trajectory, chunks, image_motion, polygon_events, regular_polygon

SIDES = {"triangle": 3, "square": 4, "pentagon": 5, "hexagon": 6}
DIRECTIONS_DEG = range(0, 360, 10)
SPEEDS_PX_PER_S = (50.0, 150.0)
ROTATION_RAD_PER_S = (0.0, 0.5)
RADIUS_PX, TRAVEL_PX, MAX_DURATION_S, CHUNK_US = 30.0, 100.0, 1.5, 20_000
MATCH_PX = 2.0


def case(
    sides: int, direction_deg: float, speed: float, omega: float
) -> tuple[np.ndarray, Trajectory, float]:
    """The template, its trajectory across the image centre and the stream's length (s)."""
    a = np.deg2rad(direction_deg)
    v = speed * np.array([np.cos(a), np.sin(a)])
    duration = min(MAX_DURATION_S, TRAVEL_PX / speed)
    start = np.array([120.0, 90.0]) - 0.5 * duration * v
    return (
        regular_polygon(sides, RADIUS_PX, 0.3),
        Trajectory(tuple(start), tuple(v), omega),
        duration,
    )


def score(config: PerceptionConfig, sides: int, direction: float, speed: float, omega: float):
    """(recall, worst error px, n_switch) of one stream at its end."""
    template, trajectory, duration = case(sides, direction, speed, omega)
    events = polygon_events(template, trajectory, duration)
    pipe = EventPipeline(config)
    end_us = round(duration * 1e6) // CHUNK_US * CHUNK_US
    for chunk, t in chunks(events, CHUNK_US, end_us):
        pipe.process(chunk, until_us=t, motion=image_motion(trajectory, (t - CHUNK_US) * 1e-6))
    truth, corners = trajectory.vertices(template, end_us * 1e-6), pipe.corners
    if not len(corners):
        return 0.0, float("inf"), pipe.n_switch
    d = np.hypot(*(corners[:, None, :] - truth[None]).transpose(2, 0, 1))
    return float(np.mean(d.min(axis=0) <= MATCH_PX)), float(d.min(axis=1).max()), pipe.n_switch


def overrides(pairs: list[str]) -> dict:
    """``a.b=value`` pairs as a nested mapping (values parsed as YAML)."""
    tree: dict = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        node = tree
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = yaml.safe_load(value)
    return tree


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--set", nargs="*", default=[], help="perception config key=value")
    args = parser.parse_args()
    config = PerceptionConfig().merged(overrides(args.set))
    print(
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, perception {args.set or 'defaults'}"
    )
    columns = ["shape", "speed (px/s)", "rotation (rad/s)", "cases", "recall", "worst error (px)"]
    print("| " + " | ".join([*columns, "mean N_switch"]) + " |\n" + "|---" * 7 + "|")
    misses, all_recall, all_worst = [], [], []
    for name, speed, omega in itertools.product(SIDES, SPEEDS_PX_PER_S, ROTATION_RAD_PER_S):
        rows = [score(config, SIDES[name], d, speed, omega) for d in DIRECTIONS_DEG]
        recall, worst, switches = (np.array(c) for c in zip(*rows, strict=True))
        misses += [
            (name, speed, omega, d, r) for d, r in zip(DIRECTIONS_DEG, recall, strict=True) if r < 1
        ]
        all_recall += list(recall)
        all_worst += list(worst)
        print(
            f"| {name} | {speed:.0f} | {omega:.1f} | {len(rows)} | {recall.mean():.1%} | "
            f"{worst.max():.1f} | {switches.mean():.2f} |",
            flush=True,
        )
    print(f"\nall: recall {np.mean(all_recall):.2%}, worst error {np.max(all_worst):.1f} px")
    print("missed a vertex (shape, speed, rotation, direction, recall):")
    for miss in misses:
        print(f"  {miss[0]} {miss[1]:.0f} px/s {miss[2]:.1f} rad/s {miss[3]} deg: {miss[4]:.0%}")


if __name__ == "__main__":
    main()
