"""Grasp tolerance: inside which pose error a straight suction descent grasps and lifts.

Question (v1 Reach task): how far may the cups' centre be from the object's top-face centre
in the table plane (offset d), and how far may the cup axis be turned from the nearest grasp
direction (angle a, ``ebvs_gym.envs.task.signed_alignment_rad``), for a straight descent with
suction to grasp the object and lift it 10 cm? The Reach task's success test is set from the
answer: the largest region (offset <= D and angle <= A) where grasp success is >= 95 %.

Method, in the real env and MuJoCo physics (``gym.make("ebvs_gym/EBVSPick-v0", shape=S,
obs_mode="state", config={"action": {"reference": "cups"}})``: no event camera is simulated):

1. ``reset(seed=...)``: the env draws the object's size, position and yaw.
2. Servo: a proportional controller on the ground truth (``env.unwrapped.scene``), the camera
   at the working height, drives the cups to the pose "top-face centre + d at direction phi
   from the cup axis, cup axis turned by +-a from the grasp direction nearest to where it
   starts" (phi uniform, the sign of a random). The pose must be reached within 1 mm and
   0.5 deg, measured as the Reach task measures it (offset in the table plane, unsigned
   alignment angle); trials where it is not are reported and excluded.
3. Descend along the optical axis, suction on, no lateral command, like the scripted
   controller (``policies/ebvs.py``, ``_descend``): 0.1 m/s, 0.03 m/s in the last 4 cm above
   the true top, 0.01 m/s in the last 1 cm; stop as soon as a cup touches (the observation's
   cup contacts), wait up to 0.5 s for ``attached``, then lift at 0.08 m/s.
4. Success is the env's ``info["is_success"]`` (held by both cups, lifted 10 cm). Otherwise the
   outcome is the env's ``info["failure"]`` (object toppled, pushed out of the workspace, arm
   on the table) or one of: ``missed`` (no cup touched 1 cm below the top), ``one_cup`` (a
   cup touched but the pair did not attach within 0.5 s), ``dropped`` (attached, then let go
   before 10 cm), ``timeout``.

The grid is offsets x angles x shapes with ``--trials-per-cell`` seeds per cell, every trial
its own seed. An angle beyond half the smallest gap between a shape's grasp directions (the
pentagon's: 18 deg) is nearer another grasp direction, so that cell is left out (``-``).
Prints Markdown tables of success per (offset, angle) per shape and over all shapes, the
failures and the success by offset direction (along or across the cup axis) per offset, and
the recommended tolerance: the largest D and A of the grid such that every cell with offset
<= D and angle <= A has success >= 95 % over all shapes (the largest by D x A among the
maximal pairs, which are listed too). ``--out`` writes it all as JSON.

Run on one core (about 6 minutes beside a busy core, 864 trials; ``--quick``: a smaller
grid, about 20 s)::

    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 MUJOCO_GL=egl taskset -c 0 \\
        python bench/bench_grasp_tolerance.py [--trials-per-cell 6] [--quick] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from common import machine_line, warn_unless_one_core

import ebvs_gym  # noqa: F401  (registers the ids)
from ebvs_gym.envs.base import STATE_NAMES
from ebvs_gym.envs.task import alignment_error_rad, signed_alignment_rad
from ebvs_gym.sim import PAPER_SHAPES, Scene

ENV_ID = "ebvs_gym/EBVSPick-v0"
OFFSETS_MM = (0.0, 2.5, 5.0, 7.5, 10.0, 15.0, 20.0, 25.0, 30.0)
ANGLES_DEG = (0.0, 5.0, 10.0, 15.0, 20.0, 30.0)
QUICK_OFFSETS_MM = (0.0, 10.0, 30.0)
QUICK_ANGLES_DEG = (0.0, 15.0, 30.0)
TRIALS = 6  # about 6 minutes on one core beside a busy one
QUICK_TRIALS = 2
# Offset directions from the cup axis (|phi| folded to [0, 90] deg) in the direction table.
DIRECTION_BANDS_DEG = {
    "along (0-30)": (0.0, 30.0),
    "oblique (30-60)": (30.0, 60.0),
    "across (60-90)": (60.0, 90.0001),
}
SUCCESS_RATE = 0.95  # the Reach tolerance: grasp success at least this
POSE_STREAM = 0x6EA5  # spawn key of a trial's own draws (phi, sign of a), apart from the env's

# Servo to the pose (ours): P gain, done within these, checked against the tolerance.
SERVO_GAIN_PER_S = 4.0
SERVO_DONE_M = 3e-4
SERVO_DONE_DEG = 0.1
SERVO_MAX_STEPS = 500
POSE_TOLERANCE_M = 1e-3
POSE_TOLERANCE_DEG = 0.5
# Descent and lift (policies/ebvs.py's speeds; heights above the true top face).
DESCEND_SPEED_M_S = 0.10
APPROACH_HEIGHT_M = 0.04
APPROACH_SPEED_M_S = 0.03
CONTACT_HEIGHT_M = 0.01
CONTACT_SPEED_M_S = 0.01
MISSED_DEPTH_M = 0.01  # no cup touched this far below the top: the cups missed the object
ATTACH_WAIT_STEPS = 25  # 0.5 s at the 20 ms control period
LIFT_SPEED_M_S = 0.08
GRASP_MAX_STEPS = 600

DZ, CUP1, CUP2, ATTACHED = (
    STATE_NAMES.index(n) for n in ("object_dz", "cup1_contact", "cup2_contact", "attached")
)


@dataclass
class Trial:
    """One descent: the pose asked for, how well it was reached and what happened."""

    shape: str
    circumradius_mm: float  # the object's size, drawn by the env
    offset_mm: float
    angle_deg: float
    seed: int
    phi_deg: float  # direction of the offset from the cup axis
    sign: int  # which way the cup axis was turned from the grasp direction
    outcome: str  # "success", "servo_failed" or why the grasp failed
    offset_reached_mm: float  # the pose at the start of the descent (Reach's measures)
    angle_reached_deg: float
    contact_drift_mm: float | None  # cups' moved in the plane, descent start to first touch
    steps: int


def wrap_half_turn(angle: float) -> float:
    """An angle between lines, wrapped to [-π/2, π/2)."""
    return (angle + math.pi / 2) % math.pi - math.pi / 2


def max_alignment_deg(scene: Scene) -> float:
    """Half the smallest gap between the object's grasp directions (mod π), in degrees."""
    offsets = scene.object.vertices_xy() - scene.object.top_center()[:2]
    directions = np.sort(np.arctan2(offsets[:, 1], offsets[:, 0]) % np.pi)
    gaps = np.diff(np.append(directions, directions[0] + np.pi))
    return math.degrees(float(np.min(gaps[gaps > 1e-9]))) / 2


def pose_reached(scene: Scene) -> tuple[float, float]:
    """The offset (mm) and unsigned alignment angle (deg) as the Reach task measures them."""
    top = scene.object.top_center()
    offset = float(np.linalg.norm(scene.gripper.center()[:2] - top[:2]))
    angle = alignment_error_rad(scene.gripper.axis_yaw(), top[:2], scene.object.vertices_xy())
    return 1e3 * offset, math.degrees(angle)


def servo_action(
    scene: Scene, target_xy: np.ndarray, target_yaw: float, scales: np.ndarray
) -> tuple[np.ndarray, float, float]:
    """A P step toward the pose, suction off; returns the action, |xy error| (m), yaw error."""
    error = target_xy - scene.gripper.center()[:2]
    velocity = SERVO_GAIN_PER_S * error
    speed = float(np.linalg.norm(velocity))
    if speed > scales[0]:
        velocity *= scales[0] / speed
    psi = scene.camera_yaw()
    x_axis = np.array([math.cos(psi), math.sin(psi)])  # the camera's x and y in world xy
    y_axis = np.array([math.sin(psi), -math.cos(psi)])
    yaw_error = wrap_half_turn(target_yaw - scene.gripper.axis_yaw())
    wz = -SERVO_GAIN_PER_S * yaw_error  # the optical axis points down: +wz turns the yaw back
    twist = np.array([velocity @ x_axis, velocity @ y_axis, 0.0, wz]) / scales
    return np.append(np.clip(twist, -1.0, 1.0), -1.0), float(np.linalg.norm(error)), yaw_error


def descent_speed(obs: np.ndarray) -> float:
    """Speed along the optical axis above the true top face (m/s)."""
    height = -float(obs[DZ])
    if height > APPROACH_HEIGHT_M:
        return DESCEND_SPEED_M_S
    return APPROACH_SPEED_M_S if height > CONTACT_HEIGHT_M else CONTACT_SPEED_M_S


def servo(
    env: gym.Env, obs: np.ndarray, offset: np.ndarray, target_yaw: float, scales: np.ndarray
) -> tuple[np.ndarray, int, bool]:
    """From observation ``obs``, drive the cups to the top-face centre + offset, cup axis at
    ``target_yaw``.

    Returns:
        The last observation, the steps taken and whether the episode ended on the way.
    """
    scene: Scene = env.unwrapped.scene
    for steps in range(SERVO_MAX_STEPS):
        target_xy = scene.object.top_center()[:2] + offset
        action, xy_error, yaw_error = servo_action(scene, target_xy, target_yaw, scales)
        if xy_error < SERVO_DONE_M and abs(math.degrees(yaw_error)) < SERVO_DONE_DEG:
            return obs, steps, False
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            return obs, steps + 1, True
    return obs, SERVO_MAX_STEPS, False


def grasp(env: gym.Env, obs: np.ndarray, scales: np.ndarray) -> tuple[str, int, float | None]:
    """Descend with suction, stop at the first touch, wait for attached, lift.

    Returns:
        The outcome, the steps taken and the cups' drift in the plane from the start to the
        first touch (mm; None without a touch).
    """
    scene: Scene = env.unwrapped.scene
    start_xy = scene.gripper.center()[:2]
    drift = touched_at = None
    was_attached = False
    for k in range(GRASP_MAX_STEPS):
        if touched_at is None and (obs[CUP1] > 0.5 or obs[CUP2] > 0.5):
            touched_at = k
            drift = 1e3 * float(np.linalg.norm(scene.gripper.center()[:2] - start_xy))
        if obs[ATTACHED] > 0.5:
            was_attached = True
            vz = -LIFT_SPEED_M_S
        elif was_attached:
            return "dropped", k, drift
        elif touched_at is not None:
            if k - touched_at >= ATTACH_WAIT_STEPS:
                return "one_cup", k, drift
            vz = 0.0
        elif -obs[DZ] < -MISSED_DEPTH_M:
            return "missed", k, drift
        else:
            vz = descent_speed(obs)
        obs, _, terminated, truncated, info = env.step(np.array([0, 0, vz / scales[2], 0, 1.0]))
        if info["is_success"]:
            return "success", k + 1, drift
        if terminated or truncated:
            return info["failure"] or "timeout", k + 1, drift
    return "timeout", GRASP_MAX_STEPS, drift


def run_trial(env: gym.Env, offset_mm: float, angle_deg: float, seed: int) -> Trial:
    """Reset, servo to the pose, check it, descend with suction and lift; the outcome."""
    scene: Scene = env.unwrapped.scene
    scales = np.array(env.unwrapped.config.action.scales)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng([seed, POSE_STREAM])
    phi = float(rng.uniform(-math.pi, math.pi))
    sign = int(rng.choice((-1, 1)))
    top = scene.object.top_center()
    start_yaw = scene.gripper.axis_yaw()
    grasp_yaw = start_yaw + signed_alignment_rad(start_yaw, top[:2], scene.object.vertices_xy())
    target_yaw = grasp_yaw + sign * math.radians(angle_deg)
    direction = target_yaw + phi
    offset = 1e-3 * offset_mm * np.array([math.cos(direction), math.sin(direction)])

    obs, steps, ended = servo(env, obs, offset, target_yaw, scales)
    reached_mm, reached_deg = pose_reached(scene)
    miss = np.linalg.norm(scene.gripper.center()[:2] - scene.object.top_center()[:2] - offset)
    if ended or miss > POSE_TOLERANCE_M or abs(reached_deg - angle_deg) > POSE_TOLERANCE_DEG:
        outcome, grasp_steps, drift = "servo_failed", 0, None
    else:
        outcome, grasp_steps, drift = grasp(env, obs, scales)
    return Trial(
        env.unwrapped.task.current_shape,
        1e3 * scene.object.circumradius_m,
        offset_mm,
        angle_deg,
        seed,
        math.degrees(phi),
        sign,
        outcome,
        reached_mm,
        reached_deg,
        drift,
        steps + grasp_steps,
    )


def folded_deg(phi_deg: float) -> float:
    """A direction from the cup axis folded to [0, 90] deg (the cup pair's symmetries)."""
    return abs((phi_deg + 90.0) % 180.0 - 90.0)


def rate_text(successes: int, trials: int, percent: bool) -> str:
    if trials == 0:
        return "-"
    text = f"{successes}/{trials}"
    return f"{100 * successes / trials:.0f} % ({text})" if percent else text


def success_table(
    counts: dict[tuple[float, float], tuple[int, int]],
    offsets: tuple[float, ...],
    angles: tuple[float, ...],
    percent: bool,
) -> str:
    """Markdown: one row per offset, one column per angle, successes / trials."""
    lines = [
        "| offset (mm) \\ angle (deg) | " + " | ".join(f"{a:g}" for a in angles) + " |",
        "| ---: |" + " ---: |" * len(angles),
    ]
    for d in offsets:
        cells = " | ".join(rate_text(*counts[d, a], percent) for a in angles)
        lines.append(f"| {d:g} | {cells} |")
    return "\n".join(lines)


def maximal_regions(
    counts: dict[tuple[float, float], tuple[int, int]],
    offsets: tuple[float, ...],
    angles: tuple[float, ...],
) -> list[tuple[float, float]]:
    """The maximal (D, A) of the grid with every cell d <= D, a <= A at >= SUCCESS_RATE.

    A cell without a valid trial fails the test.
    """

    def good(d: float, a: float) -> bool:
        successes, trials = counts[d, a]
        return trials > 0 and successes >= SUCCESS_RATE * trials

    regions = []  # per D, the largest A (it shrinks as D grows)
    for i, d in enumerate(offsets):
        inside = [
            a
            for j, a in enumerate(angles)
            if all(good(dd, aa) for dd in offsets[: i + 1] for aa in angles[: j + 1])
        ]
        if inside:
            regions.append((d, inside[-1]))
    larger_d = [*regions[1:], None]
    return [r for r, nxt in zip(regions, larger_d, strict=True) if nxt is None or nxt[1] < r[1]]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--trials-per-cell",
        type=int,
        default=None,
        help=f"seeds per (shape, offset, angle); default {TRIALS}, {QUICK_TRIALS} with --quick",
    )
    parser.add_argument("--quick", action="store_true", help="a smaller grid (a smoke run)")
    parser.add_argument("--seed", type=int, default=0, help="first seed; each trial its own")
    parser.add_argument("--out", type=Path, default=None, help="write the results as JSON")
    args = parser.parse_args(argv)
    trials_per_cell = args.trials_per_cell
    if trials_per_cell is None:
        trials_per_cell = QUICK_TRIALS if args.quick else TRIALS
    if trials_per_cell < 1:
        parser.error(f"--trials-per-cell must be >= 1, got {trials_per_cell}")
    offsets = QUICK_OFFSETS_MM if args.quick else OFFSETS_MM
    angles = QUICK_ANGLES_DEG if args.quick else ANGLES_DEG
    warn_unless_one_core()
    machine = machine_line()

    start = time.perf_counter()
    trials: list[Trial] = []
    limits: dict[str, float] = {}
    seed = args.seed
    for shape in PAPER_SHAPES:
        env = gym.make(
            ENV_ID, shape=shape, obs_mode="state", config={"action": {"reference": "cups"}}
        )
        env.reset(seed=seed)
        limits[shape] = max_alignment_deg(env.unwrapped.scene)
        for d in offsets:
            for a in angles:
                if a > limits[shape] + 1e-6:
                    continue
                for _ in range(trials_per_cell):
                    trials.append(run_trial(env, d, a, seed))
                    seed += 1
        env.close()
        n = sum(t.shape == shape for t in trials)
        print(f"{shape}: {n} trials, {time.perf_counter() - start:.0f} s so far", flush=True)
    wall_s = time.perf_counter() - start

    valid = [t for t in trials if t.outcome != "servo_failed"]
    excluded = [t for t in trials if t.outcome == "servo_failed"]
    per_shape: dict[str, dict[tuple[float, float], tuple[int, int]]] = {}
    for shape in (*PAPER_SHAPES, "all"):
        per_shape[shape] = {}
        for d in offsets:
            for a in angles:
                cell = [
                    t
                    for t in valid
                    if t.offset_mm == d and t.angle_deg == a and shape in (t.shape, "all")
                ]
                per_shape[shape][d, a] = (sum(t.outcome == "success" for t in cell), len(cell))
    regions = maximal_regions(per_shape["all"], offsets, angles)
    recommended = max(regions, key=lambda r: (r[0] * r[1], r[0]), default=None)
    each_shape = [maximal_regions(per_shape[s], offsets, angles) for s in PAPER_SHAPES]

    print(machine)
    print(
        f"{len(trials)} trials ({trials_per_cell} per cell), {len(excluded)} excluded (servo), "
        f"{wall_s:.0f} s wall ({1e3 * wall_s / max(len(trials), 1):.0f} ms a trial); "
        f"largest angle per shape: " + ", ".join(f"{s} {limits[s]:.1f} deg" for s in PAPER_SHAPES)
    )
    for shape in PAPER_SHAPES:
        print(f"\n### Grasp success, {shape} (successes/trials)\n")
        print(success_table(per_shape[shape], offsets, angles, percent=False))
    print("\n### Grasp success, all shapes\n")
    print(success_table(per_shape["all"], offsets, angles, percent=True))

    kinds = sorted({t.outcome for t in valid} - {"success"})
    failures = {d: Counter(t.outcome for t in valid if t.offset_mm == d) for d in offsets}
    print("\n### Failures by offset (all shapes and angles)\n")
    print("| offset (mm) | trials | " + " | ".join(kinds) + " |")
    print("| ---: | ---: |" + " ---: |" * len(kinds))
    for d in offsets:
        cells = " | ".join(str(failures[d][k]) for k in kinds)
        print(f"| {d:g} | {sum(failures[d].values())} | {cells} |")
    print("\n### Success by offset direction from the cup axis (all shapes and angles)\n")
    print("| offset (mm) | " + " | ".join(DIRECTION_BANDS_DEG) + " |")
    print("| ---: |" + " ---: |" * len(DIRECTION_BANDS_DEG))
    for d in offsets:
        cells = []
        for lo, hi in DIRECTION_BANDS_DEG.values():
            band = [t for t in valid if t.offset_mm == d and lo <= folded_deg(t.phi_deg) < hi]
            cells.append(rate_text(sum(t.outcome == "success" for t in band), len(band), True))
        print(f"| {d:g} | " + " | ".join(cells) + " |")
    for t in excluded:
        print(
            f"excluded: {t.shape} d={t.offset_mm:g} mm a={t.angle_deg:g} deg seed {t.seed}: "
            f"reached {t.offset_reached_mm:.2f} mm, {t.angle_reached_deg:.2f} deg"
        )
    drifts = [t.contact_drift_mm for t in valid if t.contact_drift_mm is not None]
    if drifts:
        print(f"cups' drift in the plane, descent start to first touch: max {max(drifts):.2f} mm")

    print(
        "\nmaximal regions (offset <= D mm, angle <= A deg, every cell >= 95 %): "
        + (", ".join(f"({d:g}, {a:g})" for d, a in regions) or "none")
    )
    for shape, shape_regions in zip(PAPER_SHAPES, each_shape, strict=True):
        print(
            f"  {shape} alone: "
            + (", ".join(f"({d:g}, {a:g})" for d, a in shape_regions) or "none")
        )
    if recommended is None:
        print("recommended tolerance: none (the aligned, centred cell is below 95 %)")
    else:
        print(
            f"recommended tolerance: offset <= {recommended[0]:g} mm, "
            f"angle <= {recommended[1]:g} deg"
        )

    if args.out is not None:
        report = {
            "machine": machine,
            "wall_s": wall_s,
            "trials_per_cell": trials_per_cell,
            "success_rate": SUCCESS_RATE,
            "offsets_mm": list(offsets),
            "angles_deg": list(angles),
            "max_angle_deg": limits,
            "cells": {
                shape: [
                    {"offset_mm": d, "angle_deg": a, "successes": s, "trials": n}
                    for (d, a), (s, n) in counts.items()
                ]
                for shape, counts in per_shape.items()
            },
            "maximal_regions": [{"offset_mm": d, "angle_deg": a} for d, a in regions],
            "recommended": None
            if recommended is None
            else {"offset_mm": recommended[0], "angle_deg": recommended[1]},
            "trials": [asdict(t) for t in trials],
        }
        args.out.write_text(json.dumps(report, indent=1) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
