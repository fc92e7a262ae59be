"""Benchmark: what a scene preset costs the event camera: events and frames per control step.

The scripted EBVS controller (``--policy ebvs``, its defaults) runs the same seeded episodes
(seeds 0 .. N-1, the shapes of the paper in turn, as ``ebvs-eval --shape all`` does) on the
plain table and on each preset named (default: ``clutter``; presets compose with ``+``), and
for each prints the events per step and the frames rendered per step over all steps, the
wall time per step, and the successes. The seeds place the same objects on every preset
(distractors are drawn after them), but the controller's path may differ where perception
sees the distractors. Run::

    MUJOCO_GL=egl python bench/bench_clutter.py [--episodes 6] [--env ebvs_gym/EBVSPick-v0] \\
        [--configs clutter v1+clutter]
"""

from __future__ import annotations

import argparse

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
from common import machine_line
from ebvs_gym.train.episodes import obs_mode_for, open_episode_env, run_episode

from ebvs_gym.sim.shapes import PAPER_SHAPES


def measure(env_id: str, config: str | None, episodes: int) -> dict[str, float]:
    """Totals over the episodes (`run_episode`, as ebvs-eval runs them): steps, the events
    perception was given (the reset's included), frames, wall seconds, successes."""
    totals = dict(steps=0, events=0, frames=0, wall_s=0.0, successes=0, distractors=0)
    for seed in range(episodes):
        shape = PAPER_SHAPES[seed % len(PAPER_SHAPES)]
        env, policy = open_episode_env(
            "ebvs", env_id, shape, config, obs_mode_for("ebvs", None), None, None
        )
        try:
            result = run_episode(env, policy, seed)
            totals["distractors"] += len(env.unwrapped.scene.distractors)
            totals["steps"] += result.steps
            totals["events"] += env.unwrapped.perception.n_events
            totals["wall_s"] += result.wall_s
            totals["frames"] += result.frames_rendered
            totals["successes"] += result.success
        finally:
            env.close()
    return totals


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--env", default="ebvs_gym/EBVSPick-v0")
    parser.add_argument("--configs", nargs="+", default=["clutter"], help="presets beside plain")
    args = parser.parse_args(argv)
    print(machine_line())
    print(f"{args.env}, EBVS controller, seeds 0-{args.episodes - 1}, shapes {PAPER_SHAPES}\n")
    print("| scene | events/step | frames/step | ms/step | distractors/episode | successes |")
    print("| --- | ---: | ---: | ---: | ---: | ---: |")
    for config in (None, *args.configs):
        t = measure(args.env, config, args.episodes)
        steps = t["steps"]
        print(
            f"| {config or 'plain'} | {t['events'] / steps:.0f} | {t['frames'] / steps:.2f} | "
            f"{1e3 * t['wall_s'] / steps:.1f} | {t['distractors'] / args.episodes:.1f} | "
            f"{t['successes']}/{args.episodes} |"
        )


if __name__ == "__main__":
    main()
