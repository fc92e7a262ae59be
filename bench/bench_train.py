"""Benchmark: training throughput, env steps per second, of a shipped training config.

Figure (target): "Training throughput (env steps per second, PPO on surfaces / features, 2
envs, 2 CPU cores)". The run is a config of ``configs/train/`` as shipped (by default
``ppo_reach_surfaces.yaml``: 2 subprocess envs, 64 x 48 surfaces, NatureCNN), built by
``ebvs-train``'s own functions; one rollout and update first (worker start-up, GL contexts,
numba dispatch), then ``--rollouts`` timed rollouts with their PPO updates. Prints env steps
and simulated seconds per second of wall time over the timed part.

``--versus KEY=VALUE`` (repeatable, ``ebvs-train``'s override syntax) measures a second
variant of the config in the same run, alternating the two ``--rounds`` times, and prints the
medians and their ratio; ``--versus-checkout PATH`` instead measures the config as shipped
with the package of another checkout (say, a worktree of main), each round a fresh process
per checkout (``common.import_from_checkout``; the subprocess envs follow it)::

    MUJOCO_GL=egl LP_NUM_THREADS=1 OMP_NUM_THREADS=1 python bench/bench_train.py \\
        [--config ppo_reach_v1_features] [--rollouts 3] \\
        [--versus env_config.sampling.skip_empty_views=false | --versus-checkout ../main] \\
        [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from common import THIS_CHECKOUT, import_from_checkout, machine_line, run_in_checkout

import_from_checkout()  # before ebvs_gym, here and in the subprocess envs (they re-run this)

# isort: split
from ebvs_gym.train.config import TrainConfig, load_train_config  # noqa: E402
from ebvs_gym.train.train import build_model, check_config, make_envs  # noqa: E402

import ebvs_gym  # noqa: E402, F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

CONFIGS = Path(__file__).parents[1] / "configs" / "train"


def rates(cfg: TrainConfig, rollouts: int) -> dict[str, float]:
    """Env steps per wall second and per CPU second of this process (all of the work with
    ``vec_env=dummy``) over ``rollouts`` rollouts and updates, after one untimed."""
    algo = check_config(cfg)
    envs = make_envs(cfg, cfg.n_envs, cfg.seed, cfg.vec_env)
    try:
        model = build_model(cfg, algo, envs, resume=False)
        rollout = cfg.algo_kwargs["n_steps"] * cfg.n_envs
        model.learn(rollout)  # warm-up, not timed
        wall, cpu = time.perf_counter(), time.process_time()
        model.learn(rollout * rollouts, reset_num_timesteps=False)
        steps = rollout * rollouts
        return {
            "steps_per_s": steps / (time.perf_counter() - wall),
            "steps_per_cpu_s": steps / (time.process_time() - cpu),
        }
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
    parser.add_argument(
        "--versus-checkout",
        type=Path,
        default=None,
        metavar="PATH",
        help="the package of this checkout measured in the same run (instead of --versus)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="overrides of every variant (vec_env=dummy: all the work in one process, timed "
        "by its CPU too)",
    )
    parser.add_argument("--rounds", type=int, default=1, help="alternations of the variants")
    parser.add_argument("--json", action="store_true", help="one measurement, as a JSON line")
    args = parser.parse_args(argv)  # fmt: skip
    if args.versus and args.versus_checkout:
        parser.error("--versus and --versus-checkout measure different things: give one")
    variants = {"as shipped": []} | ({"versus": args.versus} if args.versus else {})
    measured: dict[str, list[dict[str, float]]] = {"as shipped": [], "versus": []}
    with tempfile.TemporaryDirectory() as runs:
        configs = {
            name: load_train_config(
                CONFIGS / f"{args.config}.yaml", [f"runs_dir={runs}", *args.set, *o]
            )
            for name, o in variants.items()
        }
        if args.json:
            print(json.dumps(rates(configs["as shipped"], args.rollouts)))
            return
        one = ["--json", "--config", args.config, "--rollouts", str(args.rollouts)]
        one += [f"--set={o}" for o in args.set]
        for _ in range(args.rounds):
            if args.versus_checkout:
                for name, root in (("as shipped", THIS_CHECKOUT), ("versus", args.versus_checkout)):
                    out = run_in_checkout(root.resolve(), Path(__file__), one)
                    measured[name].append(json.loads(out.splitlines()[-1]))
            else:
                for name, cfg in configs.items():
                    measured[name].append(rates(cfg, args.rollouts))
    print(machine_line())
    cfg = configs["as shipped"]
    dt = cfg.resolved_env_config().control_period_s
    rollout = cfg.algo_kwargs["n_steps"] * cfg.n_envs
    print(
        f"{args.config} ({cfg.env_id}, {cfg.obs_mode}), {cfg.n_envs} {cfg.vec_env} envs, "
        f"{args.rollouts} rollouts of {rollout} steps with their updates, median of "
        f"{args.rounds} round(s):"
    )
    labels = {"as shipped": f"as shipped ({THIS_CHECKOUT})"} if args.versus_checkout else {}
    labels["versus"] = str(args.versus_checkout) if args.versus_checkout else " ".join(args.versus)
    one_process = cfg.vec_env == "dummy" or cfg.n_envs == 1
    keys = ("steps_per_s", "steps_per_cpu_s") if one_process else ("steps_per_s",)
    medians = {
        name: {k: statistics.median(r[k] for r in runs) for k in keys}
        for name, runs in measured.items()
        if runs
    }
    for name, runs in measured.items():
        if not runs:
            continue
        rate = medians[name]["steps_per_s"]
        rounds = " ".join(f"{r['steps_per_s']:.1f}" for r in runs)
        line = f"  {labels.get(name, name)}: {rate:.1f} env steps/s (rounds: {rounds})"
        if one_process:
            cpu = " ".join(f"{r['steps_per_cpu_s']:.1f}" for r in runs)
            line += f", {medians[name]['steps_per_cpu_s']:.1f} per CPU s (rounds: {cpu})"
        print(f"{line}, {rate * dt:.2f} simulated s per wall s")
    if "versus" in medians:
        ratios = ", ".join(
            f"{medians['as shipped'][k] / medians['versus'][k]:.2f} ({k})" for k in keys
        )
        print(f"  ratio (as shipped / versus): {ratios}")


if __name__ == "__main__":
    main()
