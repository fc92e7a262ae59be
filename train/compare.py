"""``ebvs-compare``: the scripted controller and trained agents on the same seeds, one table.

Every policy is checked on every env before any episode runs. An ``--out`` folder holds one
comparison: a past one is refused, or with ``--overwrite`` cleared first. Each policy's
episodes go into a sub-folder of it as they end (`run_folder`), the table and the plot at the
end.

Example::

    ebvs-compare --policy ebvs --policy ppo:runs/ppo_reach_features/best_model.zip \\
        --env ebvs_gym/EBVSReach-v0 --episodes 20 --out out/compare
"""

from __future__ import annotations

import argparse
import itertools
import json
import re
import textwrap
from pathlib import Path

import numpy as np
from ebvs_gym.train.agents import (
    ENSEMBLE,
    SCRIPTED,
    SPEC_FORMS,
    ensemble_members,
    is_ensemble,
    is_scripted,
)
from ebvs_gym.train.artifacts import add_trust_pickle_option
from ebvs_gym.train.cli import (
    EvaluationError,
    OneLineParser,
    add_parallel_options,
    check_output,
    clear_output,
    env_config_help,
    non_negative_int,
    policy_help,
    positive_int,
)
from ebvs_gym.train.episodes import check_policy
from ebvs_gym.train.evaluate import evaluate
from ebvs_gym.train.records import EpisodeResult
from ebvs_gym.train.tables import format_value, places, summarise

import ebvs_gym
from ebvs_gym.sim.shapes import PAPER_SHAPES, shape_names

__all__ = ["build_parser", "main", "training"]

DEFAULT_ENV_IDS = ebvs_gym.ENV_IDS[:2]  # the v0 tasks
COMPARISON_MARKER = "compare.md"  # every comparison folder holds it (written at the end)

COLUMNS = ("policy", "task", "shape", "trials", "success", "mean e_grasp (mm)", "max e_grasp (mm)",
           "mean time (s)", "max N_switch", "train steps", "train wall (min)")  # fmt: skip
# A comparison with pick and place: its place errors beside the grasp's ('-' on other tasks).
PLACE_COLUMNS = (*COLUMNS[:7], "mean e_place (mm)", "max e_place (mm)", *COLUMNS[7:])
_GRASP_ERRORS = ("mean_grasp_error_mm", "max_grasp_error_mm")
_PLACE_ERRORS = ("mean_place_error_mm", "max_place_error_mm")
# The time to success: `summarise` gives the time to place instead where the task places.
_TIMES = ("mean_time_to_grasp_s", "mean_time_to_place_s")


def _algo_and_run(spec: str) -> tuple[str, Path]:
    """``ALGO:runs/NAME/model.zip`` -> (ALGO, runs/NAME)."""
    algo, path = spec.split(":", 1)
    return algo, Path(path).parent


def training(spec: str) -> tuple[str, str]:
    """Env steps and wall minutes a trained agent's run took (its run's summary.json: RL steps;
    an imitation run's minutes cover cloning and its evaluations, not the demonstrations), an
    ensemble's its members' together; ``("0 (scripted)", "-")`` for the script, ``("?", "?")``
    with no summary beside a model.

    Raises:
        EvaluationError: a summary.json that is not a run's (no ``env_steps`` and ``wall_s``).
    """
    if is_scripted(spec):
        return "0 (scripted)", "-"
    figures = _run_cost(spec)
    if figures is None:
        return "?", "?"
    steps, minutes = figures
    return f"{steps:,}", f"{minutes:.1f}"


def _run_cost(spec: str) -> tuple[int, float] | None:
    """(env steps, wall minutes to the tenth) of an agent's run, summed over an ensemble's
    members; None where a summary.json is missing."""
    if is_ensemble(spec):
        members = [_run_cost(member) for member in ensemble_members(spec)]
        if any(member is None for member in members):
            return None
        return sum(steps for steps, _ in members), sum(minutes for _, minutes in members)
    summary = _algo_and_run(spec)[1] / "summary.json"
    if not summary.exists():
        return None
    try:
        data = json.loads(summary.read_text())
        return int(data["env_steps"]), round(data["wall_s"] / 60, 1)
    except (ValueError, KeyError, TypeError):
        raise EvaluationError(
            f"{summary} (beside --policy {spec}) is not a run's summary.json with env_steps "
            "and wall_s, as ebvs-train writes it"
        ) from None


def policy_label(spec: str) -> str:
    """A short name for a plot: 'ebvs' (with its YAML's stem), the algorithm and the run's
    folder, or 'ensemble' and its YAML's folder."""
    if spec == SCRIPTED:
        return spec
    if is_scripted(spec):
        return f"{SCRIPTED} {Path(spec.split(':', 1)[1]).stem}"
    if is_ensemble(spec):  # its folder, as an agent's run
        return f"{ENSEMBLE} {Path(spec.split(':', 1)[1]).parent.name}"
    algo, run = _algo_and_run(spec)
    return f"{algo} {run.name}"


def run_folder(index: int, env_id: str, spec: str) -> str:
    """The sub-folder of ``--out`` that holds one policy's episodes on one env, e.g.
    ``1-ppo_bc_reach_v1_features-EBVSReach-v1``: written as they end, so an interrupted
    comparison keeps what it ran."""
    label = re.sub(r"[^A-Za-z0-9_.-]+", "_", policy_label(spec))
    return f"{index}-{label}-{env_id.split('/')[-1]}"


def table_rows(
    spec: str, env_id: str, results: list[EpisodeResult], place: bool = False
) -> list[list[str]]:
    """One row per shape (and "all") of `COLUMNS`, or of `PLACE_COLUMNS` with ``place``: the
    place errors over the episodes whose object came to rest after a release, the time to
    success (the place's on pick and place) over the successes."""
    rows = []
    for shape, r in summarise(results).items():
        time_key = next(key for key in _TIMES if key in r)
        keys = [*_GRASP_ERRORS, *(_PLACE_ERRORS if place else ()), time_key]
        figures = [format_value(r.get(key, float("nan")), ".1f") for key in keys]
        rows.append([
            spec, env_id.split("/")[-1], shape, str(r["trials"]), f"{r['success_rate']:.0%}",
            *figures, str(r["max_n_switch"]), *training(spec),
        ])  # fmt: skip
    return rows


def markdown(rows: list[list[str]], place: bool = False) -> str:
    """The rows under `COLUMNS`, or `PLACE_COLUMNS` with ``place``."""
    columns = PLACE_COLUMNS if place else COLUMNS
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


# The panels of compare.png: a column over all shapes, and its axis label.
PANELS = (("success", "success rate (%)"), ("mean e_grasp (mm)", "mean grasp error (mm)"),
          ("mean time (s)", "mean time to success (s)"))  # fmt: skip


def overall_figures(rows: list[list[str]], columns: tuple[str, ...]) -> dict[str, list[float]]:
    """Each panel's column over all shapes, one number per policy and task (NaN where the
    table has '-': nothing grasped, or no grasp on that task)."""
    overall = [r for r in rows if r[2] == "all"]
    return {
        column: [
            float("nan")
            if r[columns.index(column)] == "-"
            else float(r[columns.index(column)].rstrip("%"))
            for r in overall
        ]
        for column, _ in PANELS
    }


def plot(rows: list[list[str]], path: Path, columns: tuple[str, ...] = COLUMNS) -> None:
    """Bar charts of the success rate, the mean grasp error and the mean time to success per
    policy and task (over all shapes): the table's three questions side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    overall = [r for r in rows if r[2] == "all"]
    # Long run names wrap at their underscores; the first policy on top.
    labels = [f"{textwrap.fill(policy_label(r[0]).replace('_', ' '), 22)}\n{r[1]}" for r in overall]
    figures = overall_figures(rows, columns)
    height = 1.2 + 0.55 * len(overall)
    fig, axes = plt.subplots(1, len(PANELS), figsize=(11.5, height), sharey=True)
    rows_at = np.arange(len(overall))[::-1]
    for ax, (column, label) in zip(axes, PANELS, strict=True):
        values = figures[column]
        bars = ax.barh(rows_at, np.nan_to_num(values), color="tab:blue")
        texts = ["-" if np.isnan(v) else f"{v:.0f} %" if column == "success" else f"{v:.1f}"
                 for v in values]  # fmt: skip
        ax.bar_label(bars, labels=texts, padding=2, fontsize=8)
        right = 125 if column == "success" else 1.25 * max(np.nanmax([*values, 0.0]), 1e-9)
        ax.set(xlabel=label, xlim=(0, right))
        if column == "success":
            ax.set_xticks([0, 25, 50, 75, 100])
    axes[0].set_yticks(rows_at, labels, fontsize=8)
    fig.suptitle("same seeds, same scenes")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    """The ``ebvs-compare`` command line."""
    parser = OneLineParser(prog="ebvs-compare", description=__doc__.split("\n\n")[0])
    add = parser.add_argument
    # No defaults shown for the two repeated options: --policy is required, --env says its own.
    add(
        "--policy",
        action="append",
        required=True,
        default=argparse.SUPPRESS,
        help=f"{policy_help(SPEC_FORMS)}; repeat",
    )
    add(
        "--env",
        action="append",
        choices=ebvs_gym.ENV_IDS,
        default=argparse.SUPPRESS,
        help=f"repeat (default: {' and '.join(DEFAULT_ENV_IDS)})",
    )
    add("--episodes", type=positive_int, default=10, help="episodes per shape")
    add(
        "--shape",
        default="all",
        choices=[*shape_names(), "all"],
        help="all: the paper's three shapes in turn",
    )
    add("--seed", type=non_negative_int, default=0, help="episode i is reset with seed + i")
    add("--config", help=env_config_help("env config over the env ids'"))
    add("--max-episode-steps", type=positive_int, help="time limit; None: the env id's")
    add("--out", metavar="DIR", default="out/compare", help="for compare.md and compare.png")
    add("--overwrite", action="store_true", help="clear a past comparison's --out")
    add_parallel_options(parser)
    add_trust_pickle_option(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """``ebvs-compare``: parse the command line, check every policy on every env, `evaluate`
    each on the same seeds and write one table."""
    parser = build_parser()
    args = parser.parse_args(argv)
    env_ids = getattr(args, "env", DEFAULT_ENV_IDS)
    runs = list(itertools.product(env_ids, args.policy))
    shapes = list(PAPER_SHAPES) if args.shape == "all" else [args.shape]
    out = Path(args.out)
    evaluated: list[tuple[str, str, list[EpisodeResult]]] = []
    try:
        check_output("--out", out, args.overwrite, COMPARISON_MARKER)
        for env_id, spec in runs:  # a bad policy fails now, not after the others' episodes
            check_policy(spec, env_id, config=args.config, trust_pickle=args.trust_pickle)
            training(spec)
        clear_output(out, folder=True)
        for k, (env_id, spec) in enumerate(runs):
            results = evaluate(
                spec,
                env_id,
                shapes,
                args.episodes,
                seed=args.seed,
                config=args.config,
                max_episode_steps=args.max_episode_steps,
                out=out / run_folder(k, env_id, spec),  # every episode kept as it ends
                workers=args.workers,
                ray=args.ray,
                trust_pickle=args.trust_pickle,
            )
            evaluated.append((spec, env_id, results))
    except (EvaluationError, ImportError, ConnectionError) as exc:
        parser.error(str(exc))
    place = any(places(results) for _, _, results in evaluated)
    rows = [row for run in evaluated for row in table_rows(*run, place=place)]
    text = markdown(rows, place=place)
    (out / COMPARISON_MARKER).write_text(text + "\n")
    plot(rows, out / "compare.png", PLACE_COLUMNS if place else COLUMNS)
    print(text)
    print(f"\nwritten: {out / COMPARISON_MARKER}, {out / 'compare.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
