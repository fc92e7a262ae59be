"""``ebvs-sweep CONFIG.yaml --seeds 0-2 [key=v1,v2 ...]``: one ebvs-train run per combination.

Learning results are reported over training seeds, not as one best run: every combination of
the seeds and the comma-separated override values is an ``ebvs-train`` run with its own
folder (``runs/NAME-seedK[-key=value...]``, its log beside it), run in local worker
processes; the runs' evaluation curves are then gathered into one table (mean and spread of
the final success over seeds) and one PNG with the curves of all seeds::

    runs/NAME-sweep/summary.md    per combination: seeds, final success mean ± std, steps, wall
    runs/NAME-sweep/summary.json
    runs/NAME-sweep/curves.png    evaluation success against env steps, one line per seed

``--gather`` only gathers runs that exist (for example after an interrupted sweep). A sweep
in which a run failed still gathers the others, names the failed runs and exits with 1.

``--ray [ADDRESS]`` runs the sweep on Ray Tune instead (a local Ray runtime, or the cluster
at ADDRESS): every run is a trial of a grid search, asking for as many CPUs as its config's
subprocess envs, reporting each evaluation's success and env steps with a checkpoint; the
experiment lives in ``runs/NAME-sweep/tune``, and ``--resume`` restores it with Tune, whose
unfinished trials go on from their last checkpoint (``ebvs-train --resume``). The run folders
must be on a disk every node sees (one machine, or a shared ``runs_dir``).
"""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
import tempfile
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from ebvs_gym.configs import config_path
from ebvs_gym.train.cli import OneLineParser, train_config_help
from ebvs_gym.train.config import load_train_config
from tqdm import tqdm

from ebvs_gym.config import ConfigError

__all__ = ["Trial", "gather", "main", "parse_seeds", "plot_curves", "trials", "tune_trial"]

TUNE_POLL_S = 2.0  # how often a Tune trial looks for its run's new evaluations


@dataclass(frozen=True)
class Trial:
    """One run of the sweep: its overrides and the combination it belongs to."""

    name: str
    group: str  # the combination without the seed
    seed: int
    overrides: tuple[str, ...]


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` or ``"0,3,7"`` as a list of seeds."""
    try:
        if "-" in text:
            low, high = (int(v) for v in text.split("-", 1))
            seeds = list(range(low, high + 1))
        else:
            seeds = [int(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(f"--seeds {text!r} must be a range (0-4) or a list (0,3,7)") from None
    if not seeds:
        raise ConfigError(f"--seeds {text!r} names no seed")
    return seeds


def trials(name: str, seeds: list[int], grid: list[str]) -> list[Trial]:
    """Every combination of the seeds and the grid's ``key=v1,v2`` values."""
    axes = []
    for item in grid:
        key, sep, values = item.partition("=")
        if not sep or not values:
            raise ConfigError(f"grid entry {item!r} must be key=value[,value...]")
        axes.append([f"{key}={v}" for v in values.split(",")])
    out = []
    for combo in itertools.product(*axes):
        group = "-".join([name, *combo]).replace("/", "_")
        for seed in seeds:
            run = f"{name}-seed{seed}" + "".join(f"-{c}" for c in combo).replace("/", "_")
            out.append(Trial(run, group, seed, (*combo, f"seed={seed}", f"name={run}")))
    return out


def _start(
    config: Path, trial: Trial, extra: list[str], resume: bool, runs_dir: Path
) -> subprocess.Popen:
    """Start the trial's ``ebvs-train`` run, its output into ``runs_dir/NAME.log``."""
    command = [sys.executable, "-m", "ebvs_gym.train.train", str(config), *trial.overrides, *extra]
    command += ["--no-progress", "--resume" if resume else "--overwrite"]
    log = runs_dir / f"{trial.name}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "a" if resume else "w") as fh:
        return subprocess.Popen(command, stdout=fh, stderr=subprocess.STDOUT)


def _run(config: Path, trial: Trial, extra: list[str], resume: bool, runs_dir: Path) -> int:
    return _start(config, trial, extra, resume, runs_dir).wait()


def tune_trial(params: dict[str, Any]) -> None:
    """A Ray Tune trainable: one ``ebvs-train`` run, each new evaluation reported to Tune
    (``success``, ``env_steps``) with a checkpoint; restored by Tune, it resumes the run."""
    from ray import tune

    trial = Trial(**{**params["trial"], "overrides": tuple(params["trial"]["overrides"])})
    runs_dir = Path(params["runs_dir"])
    resume = tune.get_checkpoint() is not None
    process = _start(Path(params["config"]), trial, params["extra"], resume, runs_dir)
    reported = 0
    while True:
        code = process.poll()
        curve = _curve(runs_dir / trial.name, written=code is None)
        if curve is not None and len(curve[0]) > reported:
            reported = len(curve[0])
            with tempfile.TemporaryDirectory() as folder:
                run = {"run_dir": str(runs_dir / trial.name), "env_steps": int(curve[0][-1])}
                (Path(folder) / "run.json").write_text(json.dumps(run))
                metrics = {"success": float(curve[1][-1]), "env_steps": int(curve[0][-1])}
                tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(folder))
        if code is not None:
            break
        time.sleep(TUNE_POLL_S)
    if code != 0:
        raise RuntimeError(f"{trial.name} failed: see {runs_dir / trial.name}.log")


def _sweep_on_tune(
    config: Path, todo: list[Trial], extra: list[str], resume: bool, runs_dir: Path,
    out: Path, cpus: int, address: str,
) -> list[str]:  # fmt: skip
    """Every trial on Ray Tune, the experiment in ``out/tune``; returns the names of the
    trials that failed."""
    from ebvs_gym.train.parallel import init_ray

    init_ray(address)  # before Ray's first import: it chooses its interface then
    from ray import tune

    storage = out.resolve()
    path = storage / "tune"
    trainable = tune.with_resources(tune_trial, {"cpu": cpus})
    if resume and tune.Tuner.can_restore(str(path)):
        tuner = tune.Tuner.restore(str(path), trainable, resume_errored=True)
    else:
        params = {
            "trial": tune.grid_search([asdict(t) for t in todo]),
            "config": str(config.resolve()),
            "extra": list(extra),
            "runs_dir": str(runs_dir.resolve()),
        }
        run_config = tune.RunConfig(name="tune", storage_path=str(storage), verbose=1)
        tuner = tune.Tuner(trainable, param_space=params, run_config=run_config)
    results = tuner.fit()
    return [r.config["trial"]["name"] for r in results if r.error is not None]


def _curve(run_dir: Path, written: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
    """The run's evaluation success against env steps, or None before its first evaluation
    (or, ``written`` while the run is still writing the file, if read half written)."""
    log = run_dir / "eval" / "evaluations.npz"
    if not log.exists():
        return None
    try:
        with np.load(log) as data:
            return data["timesteps"], data["successes"].mean(axis=1)
    except (EOFError, OSError, ValueError, KeyError, zipfile.BadZipFile):
        if written:
            return None  # SB3 rewrites it in place: read it whole at the next poll
        raise


def gather(runs_dir: Path, groups: dict[str, list[Trial]]) -> dict[str, dict]:
    """Per combination: the seeds' final evaluation success, its mean and spread."""
    rows = {}
    for group, members in groups.items():
        finals, steps, walls, seeds = [], [], [], []
        for trial in members:
            curve = _curve(runs_dir / trial.name)
            if curve is None:
                continue
            summary = runs_dir / trial.name / "summary.json"
            info = json.loads(summary.read_text()) if summary.exists() else {}
            finals.append(float(curve[1][-1]))
            steps.append(int(curve[0][-1]))
            walls.append(float(info.get("wall_s", np.nan)))
            seeds.append(trial.seed)
        if finals:
            rows[group] = {
                "seeds": seeds,
                "final_success": finals,
                "mean": float(np.mean(finals)),
                "std": float(np.std(finals)),
                "env_steps": int(np.median(steps)),
                "mean_wall_s": float(np.nanmean(walls)),
            }
    return rows


def _rounds_curve(run_dir: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """An imitation-only run's success after each cloning round: each DAgger round's own
    rollouts (the learner as the round found it), then the final evaluation; else None."""
    pretrain, final = run_dir / "pretrain" / "summary.json", _curve(run_dir)
    if not pretrain.exists() or final is None or final[0][-1] > 0:
        return None
    rounds = json.loads(pretrain.read_text()).get("rounds", [])
    success = [r["success_rate"] for r in rounds] + [float(final[1][-1])]
    return np.arange(len(success)), np.array(success)


def _cloning_curve(run_dir: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """A cloning run's validation action error (MSE) after each epoch, from its
    pretrain.csv; None without one."""
    log = run_dir / "pretrain" / "pretrain.csv"
    if not log.exists():
        return None
    table = np.genfromtxt(log, delimiter=",", names=True, ndmin=1)
    return table["epoch"], table["val_action_mse"]


def plot_curves(runs_dir: Path, groups: dict[str, list[Trial]], path: Path) -> None:
    """Evaluation success against env steps, every seed of every combination; for runs that
    only imitate, against the cloning rounds (DAgger's rollouts, then the final evaluation),
    or, with no DAgger round, the validation action error over the cloning epochs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    trials = [(group, trial) for group, members in groups.items() for trial in members]
    rounds = {t.name: _rounds_curve(runs_dir / t.name) for _, t in trials}
    by_round = all(curve is not None for curve in rounds.values())
    # Cloning alone, no DAgger round: one evaluation each, so its epochs are the curve.
    by_epoch = by_round and all(len(curve[0]) == 1 for curve in rounds.values())
    fig, ax = plt.subplots(figsize=(7, 4))
    for colour, (group, members) in enumerate(groups.items()):
        for k, trial in enumerate(members):
            run_dir = runs_dir / trial.name
            if by_epoch:
                curve = _cloning_curve(run_dir)
            else:
                curve = rounds[trial.name] if by_round else _curve(run_dir)
            if curve is not None:
                label = group if k == 0 else None
                style = "-" if by_epoch else "o-"
                ax.plot(*curve, style, ms=3, color=f"C{colour}", alpha=0.8, label=label)
    if by_epoch:
        ax.set(xlabel="cloning epoch", ylabel="validation action error (MSE)", yscale="log")
    else:
        xlabel = "after cloning (0) and after each DAgger round; the last: the final evaluation"
        ax.set(xlabel=xlabel if by_round else "env steps", ylabel="evaluation success rate")
        ax.set_ylim(-0.05, 1.05)
    if by_round:
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_title("one line per training seed", fontsize=9)
    if ax.get_legend_handles_labels()[0]:  # not when no run has evaluated yet
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), fontsize=8, frameon=False)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def format_summary(rows: dict[str, dict]) -> str:
    lines = [
        "| runs | seeds | final success, mean ± std | per seed | env steps | mean wall (min) |",
        "|---|---|---|---|---|---|",
    ]
    for group, r in rows.items():
        per_seed = ", ".join(f"{v:.0%}" for v in r["final_success"])
        lines.append(
            f"| {group} | {len(r['seeds'])} | {r['mean']:.0%} ± {r['std']:.0%} | {per_seed} "
            f"| {r['env_steps']:,} | {r['mean_wall_s'] / 60:.1f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="ebvs-sweep", description=__doc__.split("\n\n")[0])
    parser.add_argument("config", help=train_config_help())
    parser.add_argument("grid", nargs="*", help="key=v1,v2 overrides; each value a combination")
    parser.add_argument("--seeds", default="0-2", help="training seeds: 0-4 or 0,3,7")
    parser.add_argument("--workers", type=int, default=1, help="runs at once (local processes)")
    parser.add_argument("--set", nargs="*", default=[], help="key=value for every run")
    parser.add_argument(
        "--resume", action="store_true", help="resume each run's checkpoint (else: rerun it)"
    )
    parser.add_argument("--gather", action="store_true", help="only gather existing runs")
    parser.add_argument(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="run the trials on Ray Tune: on a cluster's ADDRESS, or a local Ray runtime",
    )
    args = parser.parse_args(argv)
    try:
        args.config = config_path("train", args.config)  # a name: the shipped file
        cfg = load_train_config(args.config, args.set)
        todo = trials(cfg.name, parse_seeds(args.seeds), args.grid)
        if args.workers < 1:
            raise ConfigError("--workers must be at least 1")
    except ConfigError as exc:
        parser.error(str(exc))
    runs_dir = Path(cfg.runs_dir)
    out = runs_dir / f"{cfg.name}-sweep"
    failed: list[str] = []
    if args.ray is not None and not args.gather:
        cpus = cfg.n_envs if cfg.vec_env == "subproc" else 1
        try:
            failed = _sweep_on_tune(
                args.config, todo, args.set, args.resume, runs_dir, out, cpus, args.ray
            )
        except (ImportError, ConnectionError) as exc:
            parser.error(str(exc))
    elif not args.gather:
        with ThreadPoolExecutor(args.workers) as pool, tqdm(total=len(todo), unit="run") as bar:
            jobs = [
                pool.submit(_run, args.config, t, args.set, args.resume, runs_dir) for t in todo
            ]
            for trial, job in zip(todo, jobs, strict=True):
                if job.result() != 0:
                    failed.append(trial.name)
                bar.update()
    groups: dict[str, list[Trial]] = {}
    for trial in todo:
        groups.setdefault(trial.group, []).append(trial)
    rows = gather(runs_dir, groups)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(rows, indent=2))
    (out / "summary.md").write_text(format_summary(rows) + "\n")
    plot_curves(runs_dir, groups, out / "curves.png")
    print(format_summary(rows))
    print(f"\ncurves of every seed: {out / 'curves.png'}")
    for name in failed:
        print(f"{name} failed: see {runs_dir / name}.log", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
