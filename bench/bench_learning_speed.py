"""Benchmark: what a learner's env costs, by version and by who acts.

For the "features" env of Reach v0 and v1 (and v1 rendering every frame of the whole sensor,
as v0 does: ``sampling.skip_empty_views`` and ``render_object_region`` off; and v1 with
every whole frame of the object's motion bound, ``render_object_region`` off), one process
on one core, the same seeded episodes under three kinds of actions: uniform random ones (a
new learner), the scripted expert's, and a trained agent's (``--agent ALGO:PATH``,
optional). Prints env steps per second, simulated seconds per wall second, and frames and
events per step: the event camera's cost grows with the motion an action makes (a frame per
pixel of image motion)::

    MUJOCO_GL=egl LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 taskset -c 0 \\
        python bench/bench_learning_speed.py [--steps 300] [--agent ppo:runs/x/best_model.zip]
"""

from __future__ import annotations

import argparse
import time

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import gymnasium as gym
import numpy as np
from common import machine_line
from ebvs_gym.train.agents import load_policy

VARIANTS = {  # label: (env id, env config laid over the id's defaults)
    "EBVSReach-v0": ("ebvs_gym/EBVSReach-v0", {}),
    "EBVSReach-v1, every frame": (
        "ebvs_gym/EBVSReach-v1",
        {"sampling": {"skip_empty_views": False, "render_object_region": False}},
    ),
    "EBVSReach-v1, whole frames": (
        "ebvs_gym/EBVSReach-v1",
        {"sampling": {"render_object_region": False}},
    ),
    "EBVSReach-v1": ("ebvs_gym/EBVSReach-v1", {}),
}


def measure(
    env_id: str, config: dict, actor: str, steps: int, agent: str | None
) -> dict[str, float]:
    """Steps/s, simulated s per wall s, frames and events per step over ``steps`` steps."""
    env = gym.make(env_id, obs_mode="features", config=config)
    policy = None if actor == "random" else load_policy("ebvs" if actor == "expert" else agent, env)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    start = True
    frames = events = 0
    policy_s = 0.0
    began = time.perf_counter()
    for i in range(steps):
        tick = time.perf_counter()
        if policy is None:
            action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        else:
            action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        policy_s += time.perf_counter() - tick
        obs, _, terminated, truncated, info = env.step(action)
        start = False
        events += info["n_events"]
        if terminated or truncated:
            frames += info["frames_rendered"]
            obs, _ = env.reset(seed=i + 1)
            start = True
    frames += info["frames_rendered"] if not start else 0
    wall = time.perf_counter() - began - policy_s  # the env's time, not the actor's
    dt = env.unwrapped.config.control_period_s
    env.close()
    return {
        "steps_per_s": steps / wall,
        "sim_s_per_wall_s": steps * dt / wall,
        "frames_per_step": frames / steps,
        "events_per_step": events / steps,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=300, help="steps per env and actor")
    parser.add_argument("--agent", default=None, help="a trained agent, ALGO:PATH (v1 only)")
    args = parser.parse_args(argv)
    print(machine_line())
    print("| env | actions | env steps/s | simulated s / wall s | frames/step | events/step |")
    print("|---|---|---|---|---|---|")
    for label, (env_id, config) in VARIANTS.items():
        actors = ["random", "expert"] + (["agent"] if args.agent and env_id.endswith("v1") else [])
        for actor in actors:
            r = measure(env_id, config, actor, args.steps, args.agent)
            print(
                f"| {label} | {actor} | {r['steps_per_s']:.1f} "
                f"| {r['sim_s_per_wall_s']:.2f} | {r['frames_per_step']:.1f} "
                f"| {r['events_per_step']:.0f} |"
            )


if __name__ == "__main__":
    main()
