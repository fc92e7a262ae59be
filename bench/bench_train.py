"""Benchmark: training throughput, env steps per second, of a shipped training config.

Figure (target): "Training throughput (env steps per second, PPO on surfaces / features, 2
envs, 2 CPU cores)". The run is a config of ``configs/train/`` as shipped (by default
``ppo_reach_surfaces.yaml``: 2 subprocess envs, 64 x 48 surfaces, NatureCNN), built by
``ebvs-train``'s own functions; one rollout and update first (worker start-up, GL contexts,
numba dispatch), then ``--rollouts`` timed rollouts with their PPO updates. Prints env steps
and simulated seconds per second of wall time over the timed part.

``--versus KEY=VALUE`` (repeatable, ``ebvs-train``'s override syntax) measures a second
variant of the config in the same run, alternating the two ``--rounds`` times, and prints the
medians and their ratio::

    MUJOCO_GL=egl LP_NUM_THREADS=1 OMP_NUM_THREADS=1 python bench/bench_train.py \\
        [--config ppo_reach_v1_features] [--rollouts 3] \\
        [--versus env_config.sampling.skip_empty_views=false] [--rounds 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
from common import machine_line
from ebvs_gym.train.config import TrainConfig, load_train_config
from ebvs_gym.train.train import build_model, check_config, make_envs

CONFIGS = Path(__file__).parents[1] / "configs" / "train"


def steps_per_s(cfg: TrainConfig, rollouts: int) -> float:
    """Env steps per wall second over ``rollouts`` rollouts and updates, after one untimed."""
    algo = check_config(cfg)
    envs = make_envs(cfg, cfg.n_envs, cfg.seed, cfg.vec_env)
    try:
        model = build_model(cfg, algo, envs, resume=False)
        rollout = cfg.algo_kwargs["n_steps"] * cfg.n_envs
        model.learn(rollout)  # warm-up, not timed
        start = time.perf_counter()
        model.learn(rollout * rollouts, reset_num_timesteps=False)
        return rollout * rollouts / (time.perf_counter() - start)
    finally:
        envs.close()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--config", default="ppo_reach_surfaces", help="a configs/train/ name")
    parser.add_argument("--rollouts", type=int, default=3, help="timed rollouts per round")
    parser.add_argument(
        "--versus",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="overrides of a second variant measured in the same run",
    )
    parser.add_argument("--rounds", type=int, default=1, help="alternations of the variants")
    args = parser.parse_args(argv)  # fmt: skip
    variants = {"as shipped": []} | ({"versus": args.versus} if args.versus else {})
    rates: dict[str, list[float]] = {name: [] for name in variants}
    with tempfile.TemporaryDirectory() as runs:
        configs = {
            name: load_train_config(CONFIGS / f"{args.config}.yaml", [f"runs_dir={runs}", *o])
            for name, o in variants.items()
        }
        for _ in range(args.rounds):
            for name, cfg in configs.items():
                rates[name].append(steps_per_s(cfg, args.rollouts))
    print(machine_line())
    cfg = configs["as shipped"]
    dt = cfg.resolved_env_config().control_period_s
    rollout = cfg.algo_kwargs["n_steps"] * cfg.n_envs
    print(
        f"{args.config} ({cfg.env_id}, {cfg.obs_mode}), {cfg.n_envs} {cfg.vec_env} envs, "
        f"{args.rollouts} rollouts of {rollout} steps with their updates, median of "
        f"{args.rounds} round(s):"
    )
    for name, values in rates.items():
        rate = statistics.median(values)
        label = name if name == "as shipped" else " ".join(args.versus)
        print(f"  {label}: {rate:.1f} env steps/s, {rate * dt:.2f} simulated s per wall s")
    if args.versus:
        ratio = statistics.median(rates["as shipped"]) / statistics.median(rates["versus"])
        print(f"  ratio (as shipped / versus): {ratio:.2f}")


if __name__ == "__main__":
    main()
