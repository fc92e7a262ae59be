"""Benchmark: where the scripted controller's time to the attach goes, and what overlapping
its phases would gain (issue 23, part 2: a bound on what an agent correcting it could win).

The controller (its defaults, or ``--policy-config``) on seeded ``ebvs_gym/EBVSPick-v1``
episodes, features: the controller's phase at each step until the cups attach, and with
``--lower`` a share of v1's vertical speed (the action's vz, in [0, 1]) added to its reach and
align while the cups are above ``--floor`` (m above the table): the descent started while it
still reaches. Prints one line per episode (success, time to the attach, e_grasp, steps per
phase) and the means: success, e_grasp, time to the attach (``ebvs-eval``'s time to grasp is
this and the lift), seconds per phase; then what of e_grasp a correction could remove: the
cups' offset from the top face's centre at the attach in the camera frame, its mean over the
episodes and its least-squares line in the object's height offset from the nominal one (the
controller's p_cc assumes the nominal height), and the mean e_grasp left once each is taken
off::

    MUJOCO_GL=egl python bench/bench_controller_slack.py [--episodes 20] [--seed 0] \\
        [--lower 1.0 --floor 0.30] [--policy-config SETTINGS.yaml]
"""

from __future__ import annotations

import argparse
from collections import Counter

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import gymnasium as gym
import numpy as np
from common import machine_line
from ebvs_gym.policies import EBVSPolicy, EBVSPolicyConfig, Phase

SHAPES = ("triangle", "rectangle", "pentagon")
LOWERED = (Phase.REACH, Phase.ALIGN)
VZ = 2  # the action's vz entry (v1's free axes: vx, vy, vz, wz, then suction)


def run_episode(
    env: gym.Env, policy: EBVSPolicy, seed: int, lower: float, floor_m: float
) -> tuple[bool, float | None, np.ndarray | None, Counter]:
    """One episode: success, time to the attach (s), or None without an attach, the grasp
    row at the attach (`grasp_row`), or None, and the steps in each phase before it."""
    obs, _ = env.reset(seed=seed)
    scene, period = env.unwrapped.scene, env.unwrapped.config.control_period_s
    phases: Counter = Counter()
    attach_s = grasp = None
    info: dict = {}
    for step in range(env.spec.max_episode_steps):
        action, _ = policy.predict(obs)
        if attach_s is None:
            phases[policy.phase().name] += 1
        if lower and policy.phase() in LOWERED and scene.gripper.center()[2] > floor_m:
            action = action.copy()
            action[VZ] = np.clip(action[VZ] + lower, -1.0, 1.0)
        obs, _, terminated, truncated, info = env.step(action)
        if attach_s is None and "grasp_error_mm" in info:
            attach_s, grasp = step * period, grasp_row(env, float(info["grasp_error_mm"]))
        if terminated or truncated:
            break
    return bool(info.get("is_success")), attach_s, grasp, phases


def grasp_row(env: gym.Env, error_mm: float) -> np.ndarray:
    """(e_grasp, the cups' offset from the top face's centre along the camera's x and y, the
    object's height offset from the nominal one), all in mm."""
    unwrapped = env.unwrapped
    scene = unwrapped.scene
    offset = np.zeros(3)
    offset[:2] = scene.gripper.center()[:2] - scene.object.top_center()[:2]
    rotation, _ = scene.sensor_pose()
    height = scene.object.top_center()[2] - unwrapped.config.task.nominal_height_m
    return np.array([error_mm, *(1000.0 * rotation.T @ offset)[:2], 1000.0 * height])


def correctable(rows: np.ndarray) -> str:
    """What of the mean e_grasp a correction of the cups' offset would remove (`grasp_row`s)."""
    error, offset, height = rows[:, 0], rows[:, 1:3], rows[:, 3]
    bias = offset.mean(axis=0)
    design = np.column_stack([np.ones_like(height), height])
    line, *_ = np.linalg.lstsq(design, offset, rcond=None)
    left = np.linalg.norm(offset - design @ line, axis=1).mean()
    return (
        f"  e_grasp {error.mean():.2f} mm; the offset's mean (camera x, y) {bias.round(2)} mm, "
        f"{np.linalg.norm(offset - bias, axis=1).mean():.2f} mm left without it; its slope in "
        f"the height offset {line[1].round(3)} mm/mm (height offsets {height.min():.1f} to "
        f"{height.max():.1f} mm), {left:.2f} mm left without both"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20, help="episodes per shape")
    parser.add_argument("--seed", type=int, default=0, help="episode i has seed + i")
    parser.add_argument("--lower", type=float, default=0.0, help="vz added in reach and align")
    parser.add_argument("--floor", type=float, default=0.30, help="cups' height (m) it stops at")
    parser.add_argument("--policy-config", default=None, help="the controller's settings (YAML)")
    args = parser.parse_args()
    if not 0.0 <= args.lower <= 1.0:
        parser.error(f"--lower must lie in [0, 1] (a share of v1's vz limit), not {args.lower}")
    config = EBVSPolicyConfig.from_yaml(args.policy_config) if args.policy_config else None
    print(machine_line())
    successes, times, grasps, phases = 0, [], [], Counter()
    for shape in SHAPES:
        env = gym.make("ebvs_gym/EBVSPick-v1", shape=shape, obs_mode="features")
        period = env.unwrapped.config.control_period_s
        for i in range(args.episodes):
            policy = EBVSPolicy.from_env(env, config)  # a fresh controller per episode
            ok, attach_s, grasp, steps = run_episode(
                env, policy, args.seed + i, args.lower, args.floor
            )
            successes += ok
            phases.update(steps)
            if attach_s is not None:
                times.append(attach_s)
                grasps.append(grasp)
            per_phase = " ".join(f"{name.lower()} {n}" for name, n in steps.items())
            attach = "none" if attach_s is None else f"{attach_s:.1f} s"
            error = "-" if grasp is None else f"{grasp[0]:.1f} mm"
            print(f"{shape} {args.seed + i}: success {ok}, attach {attach}, e_grasp {error}, "
                  f"steps: {per_phase}", flush=True)  # fmt: skip
        env.close()
    n, grasps = len(SHAPES) * args.episodes, np.array(grasps).reshape(-1, 4)  # none: (0, 4)
    seconds = ", ".join(f"{name.lower()} {k * period / n:.1f}" for name, k in phases.items())
    print(f"lower {args.lower} above {args.floor} m, settings {args.policy_config or 'defaults'}:")
    print(f"  success {successes}/{n}, mean e_grasp {grasps[:, 0].mean():.2f} mm, mean time to "
          f"the attach {np.mean(times):.2f} s; s per phase before it: {seconds}")  # fmt: skip
    if len(grasps) > 2:  # a line in the height offset needs three attaches
        print(correctable(grasps))


if __name__ == "__main__":
    main()
