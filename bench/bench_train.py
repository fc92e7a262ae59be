"""Benchmark: training throughput, env steps per second, PPO on event surfaces, 2 envs.

Figure (issue): "Training throughput (env steps per second, PPO on surfaces, 2 envs, 2 CPU
cores)". The run is ``configs/train/ppo_reach_surfaces.yaml`` as shipped (2 subprocess
envs, 64 x 48 surfaces, NatureCNN), built by ``ebvs-train``'s own functions; one rollout and
update first (worker start-up, GL contexts, numba dispatch), then ``--rollouts`` timed
rollouts with their PPO updates. Prints steps per second of wall time over the timed part::

    MUJOCO_GL=egl LP_NUM_THREADS=1 OMP_NUM_THREADS=1 python bench/bench_train.py [--rollouts 3]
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

CONFIG = Path(__file__).parents[1] / "configs" / "train" / "ppo_reach_surfaces.yaml"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rollouts", type=int, default=3)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as runs:
        cfg = load_train_config(CONFIG, [f"runs_dir={runs}"])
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
    print(
        f"PPO on surfaces (64 x 48), {cfg.n_envs} {cfg.vec_env} envs: "
        f"{rollout * args.rollouts / wall:.1f} env steps/s "
        f"({args.rollouts} rollouts of {rollout} steps with their updates, {wall:.1f} s)"
    )


if __name__ == "__main__":
    main()
