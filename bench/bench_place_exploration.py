"""Benchmark: what SAC + HER's exploration finds on EBVSPickAndPlace-v1 from the state.

HER relabels a transition's goal with where the object ended up (``achieved_goal``). That
teaches carrying only if exploration moves the object, and on this task the object moves
with the cups only once it is attached: both cups on its top face with the suction on. This
runs the state env under uniformly random actions (SAC's first ``learning_starts`` steps, and
what a wide Gaussian policy does early on) and prints the share of episodes in which a cup
touched the object, both did and the cups attached, how near the cups' centre came to the
object's top face (mm), and how far the object's centre moved from its start (the spread of
the goals HER relabels with, mm)::

    MUJOCO_GL=egl python bench/bench_place_exploration.py [--episodes 50] [--seed 0]
"""

from __future__ import annotations

import argparse

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import gymnasium as gym
import numpy as np
from common import machine_line


def explore(episodes: int, seed: int) -> dict[str, float]:
    """Shares of episodes with a touch, both cups touching, an attachment; the cups' closest
    approach to the object and its displacement (median and max over episodes, mm); the env
    steps run."""
    env = gym.make("ebvs_gym/EBVSPickAndPlace-v1", obs_mode="state")
    env.action_space.seed(seed)
    scene = env.unwrapped.scene
    touched = both = attached = steps = 0
    moved_mm, nearest_mm = [], []
    try:
        for episode in range(episodes):
            env.reset(seed=seed + episode)
            start = scene.object.top_center().copy()
            flags = np.zeros(3, bool)  # a touch, both cups, attached
            moved, nearest = 0.0, np.inf
            done = False
            while not done:
                _, _, terminated, truncated, _ = env.step(env.action_space.sample())
                done = terminated or truncated
                steps += 1
                contacts = scene.gripper.touches()
                flags |= (any(contacts), all(contacts), scene.gripper.attached())
                top = scene.object.top_center()
                moved = max(moved, float(np.linalg.norm(top - start)))
                nearest = min(nearest, float(np.linalg.norm(scene.gripper.center() - top)))
            touched, both, attached = touched + flags[0], both + flags[1], attached + flags[2]
            moved_mm.append(1e3 * moved)
            nearest_mm.append(1e3 * nearest)
    finally:
        env.close()
    return {
        "touched": touched / episodes,
        "both": both / episodes,
        "attached": attached / episodes,
        "nearest_median_mm": float(np.median(nearest_mm)),
        "nearest_min_mm": float(np.min(nearest_mm)),
        "moved_median_mm": float(np.median(moved_mm)),
        "moved_max_mm": float(np.max(moved_mm)),
        "steps": steps,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    print(machine_line())
    print(f"EBVSPickAndPlace-v1, state, uniform random actions, {args.episodes} episodes\n")
    print(
        "| a cup touched | both cups | attached | cups' nearest (median / min, mm) | "
        "object moved (median / max, mm) |"
    )
    print("| ---: | ---: | ---: | ---: | ---: |")
    r = explore(args.episodes, args.seed)
    print(
        f"| {r['touched']:.0%} | "
        f"{r['both']:.0%} | {r['attached']:.0%} | {r['nearest_median_mm']:.0f} / "
        f"{r['nearest_min_mm']:.0f} | {r['moved_median_mm']:.1f} / {r['moved_max_mm']:.1f} |"
    )
    print(f"\n{r['steps']} env steps")


if __name__ == "__main__":
    main()
