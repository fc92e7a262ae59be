"""Benchmark: training throughput, env steps per second, of a shipped training config.

Figure (issue): "Training throughput (env steps per second, PPO on surfaces / features, 2
envs, 2 CPU cores)". The run is a config of ``configs/train/`` as shipped (by default
``ppo_reach_surfaces.yaml``: 2 subprocess envs, 64 x 48 surfaces, NatureCNN), built by
``ebvs-train``'s own functions; one rollout and update first (worker start-up, GL contexts,
numba dispatch), then ``--rollouts`` timed rollouts with their PPO updates. Prints env steps
and simulated seconds per second of wall time over the timed part::

    MUJOCO_GL=egl LP_NUM_THREADS=1 OMP_NUM_THREADS=1 python bench/bench_train.py \
        [--config ppo_reach_v1_features] [--rollouts 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
from common import machine_line

from train.config import load_train_config
from train.train import build_model, check_config, make_envs

CONFIGS = Path(__file__).parents[1] / "configs" / "train"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default="ppo_reach_surfaces", help="a configs/train/ name")
    parser.add_argument("--rollouts", type=int, default=3)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as runs:
        cfg = load_train_config(CONFIGS / f"{args.config}.yaml", [f"runs_dir={runs}"])
        algo = check_config(cfg)
        envs = make_envs(cfg, cfg.n_envs, cfg.seed, cfg.vec_env)
        try:
            model = build_model(cfg, algo, envs, resume=False)
            rollout = cfg.algo_kwargs["n_steps"] * cfg.n_envs
            model.learn(rollout)  # warm-up, not timed
            start = time.perf_counter()
            model.learn(rollout * args.rollouts, reset_num_timesteps=False)
            wall = time.perf_counter() - start
        finally:
            envs.close()
    print(machine_line())
    rate = rollout * args.rollouts / wall
    dt = cfg.resolved_env_config().control_period_s
    print(
        f"{args.config} ({cfg.env_id}, {cfg.obs_mode}), {cfg.n_envs} {cfg.vec_env} envs: "
        f"{rate:.1f} env steps/s, {rate * dt:.2f} simulated s per wall s "
        f"({args.rollouts} rollouts of {rollout} steps with their updates, {wall:.1f} s)"
    )


if __name__ == "__main__":
    main()
