"""Benchmark: where the scripted controller's time to the attach goes, and what overlapping
its phases would gain (issue 23, part 2: a bound on what an agent correcting it could win).

The controller (its defaults, or ``--policy-config``) on seeded ``ebvs_gym/EBVSPick-v1``
episodes, features: the controller's phase at each step until the cups attach, and with
``--lower`` a share of v1's vertical speed (the action's vz, in [0, 1]) added to its reach and
align while the cups are above ``--floor`` (m above the table): the descent started while it
still reaches. Prints one line per episode (success, time to the attach, e_grasp, steps per
phase) and the means: success, e_grasp, time to the attach (``ebvs-eval``'s time to grasp is
this and the lift), seconds per phase::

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
) -> tuple[bool, float | None, float | None, Counter]:
    """One episode: success, time to the attach (s) and e_grasp (mm), or None without an
    attach, and the steps in each phase before it."""
    obs, _ = env.reset(seed=seed)
    scene, period = env.unwrapped.scene, env.unwrapped.config.control_period_s
    phases: Counter = Counter()
    attach_s = error_mm = None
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
            attach_s, error_mm = step * period, float(info["grasp_error_mm"])
        if terminated or truncated:
            break
    return bool(info.get("is_success")), attach_s, error_mm, phases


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
    successes, times, errors, phases = 0, [], [], Counter()
    for shape in SHAPES:
        env = gym.make("ebvs_gym/EBVSPick-v1", shape=shape, obs_mode="features")
        period = env.unwrapped.config.control_period_s
        for i in range(args.episodes):
            policy = EBVSPolicy.from_env(env, config)  # a fresh controller per episode
            ok, attach_s, error_mm, steps = run_episode(
                env, policy, args.seed + i, args.lower, args.floor
            )
            successes += ok
            phases.update(steps)
            if attach_s is not None:
                times.append(attach_s)
                errors.append(error_mm)
            per_phase = " ".join(f"{name.lower()} {n}" for name, n in steps.items())
            attach = "none" if attach_s is None else f"{attach_s:.1f} s"
            error = "-" if error_mm is None else f"{error_mm:.1f} mm"
            print(f"{shape} {args.seed + i}: success {ok}, attach {attach}, e_grasp {error}, "
                  f"steps: {per_phase}", flush=True)  # fmt: skip
        env.close()
    n = len(SHAPES) * args.episodes
    seconds = ", ".join(f"{name.lower()} {k * period / n:.1f}" for name, k in phases.items())
    print(f"lower {args.lower} above {args.floor} m, settings {args.policy_config or 'defaults'}:")
    print(f"  success {successes}/{n}, mean e_grasp {np.mean(errors):.2f} mm, mean time to the "
          f"attach {np.mean(times):.2f} s; s per phase before it: {seconds}")  # fmt: skip


if __name__ == "__main__":
    main()
