"""Benchmark: corner recall over motion directions (issue 13, velocity-aware reliability).

Regular triangle, square, pentagon and hexagon (circumradius 30 px) cross the image centre
in 36 directions (every 10 degrees) at 50 and 150 px/s, with and without rotation
(0.5 rad/s), as exact synthetic event streams (`ebvs_gym.testing`), fed to the perception
pipeline in 20 ms chunks with the exact image-motion hint. At the end of each stream:

- recall: the share of true vertices within 2 px of a reported corner;
- worst error: the largest distance from a reported corner to its nearest vertex;
- N_switch: the pipeline's reversions from tracking to detection.

With ``--turn`` each stream starts with 0.6 s at 50 px/s in the direction that keeps every
corner firing best (the fewest corners `expected_silent`, then the largest least |cos|), so
that tracking starts on all of them, then turns to the tested direction: the env's case
(explore, then reach toward the object), where a corner the new motion silences is lost or
kept.

Each stream runs through the paper's tracking, the velocity-aware one
(``tracking.velocity_aware``) and the velocity-aware one with the corners of the newest
events' outline (``outline.enabled``, `ebvs_gym.perception.outline`). Prints the table per
shape, speed and rotation, and the cases that missed a vertex; ``--plot`` draws the recall
over the motion's direction per shape and perception::

    python bench/bench_corner_recall.py [--turn] [--plot docs/img/corner_recall.png]
"""

from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path

import numpy as np

from ebvs_gym.perception import EventPipeline, PerceptionConfig
from ebvs_gym.perception.tracking import expected_silent, motion_heading
from ebvs_gym.testing import Trajectory, chunks, image_motion, polygon_events, regular_polygon

SIDES = {"triangle": 3, "square": 4, "pentagon": 5, "hexagon": 6}
DIRECTIONS_DEG = range(0, 360, 10)
SPEEDS_PX_PER_S = (50.0, 150.0)
ROTATION_RAD_PER_S = (0.0, 0.5)
RADIUS_PX, TRAVEL_PX, MAX_DURATION_S, CHUNK_US = 30.0, 100.0, 1.5, 20_000
MATCH_PX = 2.0
TURN_AFTER_S, FIRST_SPEED_PX_PER_S = 0.6, 50.0


def unit(direction_rad: float) -> np.ndarray:
    return np.array([np.cos(direction_rad), np.sin(direction_rad)])


def firing_direction(template: np.ndarray) -> float:
    """The direction (rad, every degree) with the fewest corners expected silent, then the
    largest least |heading|."""
    cfg = PerceptionConfig().tracking

    def badness(angle: float) -> tuple[int, float]:
        v = np.tile(unit(angle), (len(template), 1))
        silent = expected_silent(template, v, cfg.silent_across_cos, cfg.silent_behind_cos)
        return int(silent.sum()), -float(np.abs(motion_heading(template, v)).min())

    return float(min(np.deg2rad(np.arange(360)), key=badness))


def case(
    sides: int, direction_deg: float, speed: float, omega: float, turn: bool = False
) -> tuple[np.ndarray, Trajectory, float]:
    """The template, its trajectory across the image centre and the stream's length (s)."""
    template = regular_polygon(sides, RADIUS_PX, 0.3)
    v = speed * unit(np.deg2rad(direction_deg))
    duration = min(MAX_DURATION_S, TRAVEL_PX / speed)
    centre = np.array([120.0, 90.0]) - 0.5 * duration * v  # where the tested motion starts
    if not turn:
        return template, Trajectory(tuple(centre), tuple(v), omega), duration
    first = FIRST_SPEED_PX_PER_S * unit(firing_direction(template))
    start = centre - TURN_AFTER_S * first
    phases = ((TURN_AFTER_S, tuple(v), omega),)
    return template, Trajectory(tuple(start), tuple(first), 0.0, phases), TURN_AFTER_S + duration


def score(
    configs: list[PerceptionConfig],
    sides: int,
    direction: float,
    speed: float,
    omega: float,
    turn: bool,
) -> list[tuple[float, float, int]]:
    """(recall, worst error px, n_switch) at the end of one stream, for each config."""
    template, trajectory, duration = case(sides, direction, speed, omega, turn)
    events = polygon_events(template, trajectory, duration)
    end_us = round(duration * 1e6) // CHUNK_US * CHUNK_US
    truth = trajectory.vertices(template, end_us * 1e-6)
    scores = []
    for config in configs:
        pipe = EventPipeline(config)
        for chunk, t in chunks(events, CHUNK_US, end_us):
            motion = image_motion(trajectory, (t - CHUNK_US) * 1e-6)
            pipe.process(chunk, until_us=t, motion=motion)
        corners = pipe.corners
        if not len(corners):
            scores.append((0.0, float("inf"), pipe.n_switch))
            continue
        d = np.hypot(*(corners[:, None, :] - truth[None]).transpose(2, 0, 1))
        recall = float(np.mean(d.min(axis=0) <= MATCH_PX))
        scores.append((recall, float(d.min(axis=1).max()), pipe.n_switch))
    return scores


def plot(recall: dict[tuple[str, str], np.ndarray], turn: bool, path: Path) -> None:
    """Recall over the motion's direction (mean over speeds and rotations), a panel per shape,
    a line per perception."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(SIDES), figsize=(4 * len(SIDES), 3.2), sharey=True)
    for ax, shape in zip(axes, SIDES, strict=True):
        for (key, name), values in recall.items():
            if name == shape:
                ax.plot(list(DIRECTIONS_DEG), 100 * values, "o-", ms=3, label=key)
        ax.set(title=shape, xlabel="direction of motion (deg)", xticks=range(0, 361, 90))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("corner recall (%)")
    axes[0].legend(loc="lower left")
    start = "after 0.6 s in the firing direction" if turn else "from rest"
    fig.suptitle(f"Corner recall at the end of the stream, {start}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--turn", action="store_true", help="first along the firing direction")
    parser.add_argument("--plot", type=Path, help="a picture of the recall over directions")
    args = parser.parse_args()
    paper = PerceptionConfig()
    configs = {
        "paper": paper,
        "velocity-aware": paper.merged({"tracking": {"velocity_aware": True}}),
        "with outline": paper.merged(
            {"tracking": {"velocity_aware": True}, "outline": {"enabled": True}}
        ),
    }
    print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, turn {args.turn}")
    cells = [f"{k} {c}" for k in configs for c in ("recall", "worst (px)", "N_switch")]
    columns = ["shape", "speed (px/s)", "rotation (rad/s)", "cases", *cells]
    print("| " + " | ".join(columns) + " |\n" + "|---" * len(columns) + "|")
    totals = {k: ([], []) for k in configs}
    by_direction = {(k, name): np.zeros(len(DIRECTIONS_DEG)) for k in configs for name in SIDES}
    misses = []
    for name, speed, omega in itertools.product(SIDES, SPEEDS_PX_PER_S, ROTATION_RAD_PER_S):
        runs = [
            score(list(configs.values()), SIDES[name], d, speed, omega, args.turn)
            for d in DIRECTIONS_DEG
        ]
        cells = []
        for k, key in enumerate(configs):
            recall, worst, switches = (np.array(c) for c in zip(*[r[k] for r in runs], strict=True))
            totals[key][0].extend(recall)
            totals[key][1].extend(worst)
            by_direction[key, name] += recall / (len(SPEEDS_PX_PER_S) * len(ROTATION_RAD_PER_S))
            cells += [f"{recall.mean():.1%}", f"{worst.max():.1f}", f"{switches.mean():.2f}"]
            misses += [
                (key, name, speed, omega, d, r)
                for d, r in zip(DIRECTIONS_DEG, recall, strict=True)
                if r < 1
            ]
        row = [name, f"{speed:.0f}", f"{omega:.1f}", str(len(runs)), *cells]
        print("| " + " | ".join(row) + " |", flush=True)
    for key, (recall, worst) in totals.items():
        print(f"\n{key}: recall {np.mean(recall):.2%}, worst error {np.max(worst):.1f} px")
    print("missed a vertex (config, shape, speed, rotation, direction, recall):")
    for key, name, speed, omega, d, r in misses:
        print(f"  {key}: {name} {speed:.0f} px/s {omega:.1f} rad/s {d} deg: {r:.0%}")
    if args.plot is not None:
        plot(by_direction, args.turn, args.plot)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
