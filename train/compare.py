"""``ebvs-compare``: the scripted controller and trained agents on the same seeds, one table.

Example::

    ebvs-compare --policy ebvs --policy ppo:runs/ppo_reach_features/best_model.zip \\
        --env ebvs_gym/EBVSReach-v0 --episodes 20 --out out/compare
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import ebvs_gym
from ebvs_gym.sim import SHAPES
from train.evaluate import EpisodeResult, evaluate, format_value, summarise

__all__ = ["main", "training_steps"]

COLUMNS = ("policy", "task", "shape", "trials", "success", "mean e_grasp (mm)", "max e_grasp (mm)",
           "mean time (s)", "max N_switch", "train steps")  # fmt: skip
_ERRORS_AND_TIME = ("mean_grasp_error_mm", "max_grasp_error_mm", "mean_time_to_grasp_s")


def _algo_and_run(spec: str) -> tuple[str, Path]:
    """``ALGO:runs/NAME/model.zip`` -> (ALGO, runs/NAME)."""
    algo, path = spec.split(":", 1)
    return algo, Path(path).parent


def training_steps(spec: str) -> str:
    """Env steps a trained agent used (from its run's summary.json); '-' for the script."""
    if spec == "ebvs":
        return "0 (scripted)"
    summary = _algo_and_run(spec)[1] / "summary.json"
    if summary.exists():
        return f"{json.loads(summary.read_text())['env_steps']:,}"
    return "?"


def policy_label(spec: str) -> str:
    """A short name for a plot: 'ebvs', or the algorithm and the run's folder."""
    if ":" not in spec:
        return spec
    algo, run = _algo_and_run(spec)
    return f"{algo} {run.name}"


def table_rows(spec: str, env_id: str, results: list[EpisodeResult]) -> list[list[str]]:
    rows = []
    for shape, r in summarise(results).items():
        errors_and_time = [format_value(r[key], ".1f") for key in _ERRORS_AND_TIME]
        rows.append([
            spec, env_id.split("/")[-1], shape, str(r["trials"]), f"{r['success_rate']:.0%}",
            *errors_and_time, str(r["max_n_switch"]), training_steps(spec),
        ])  # fmt: skip
    return rows


def markdown(rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def plot(rows: list[list[str]], path: Path) -> None:
    """Bar chart of success rate per policy and task (over all shapes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    overall = [r for r in rows if r[2] == "all"]
    labels = [f"{policy_label(r[0])}\n{r[1]}" for r in overall]
    success = [float(r[4].rstrip("%")) for r in overall]
    fig, ax = plt.subplots(figsize=(max(4, 1.6 * len(overall)), 3.5))
    ax.bar(range(len(overall)), success, color="tab:blue")
    ax.set_xticks(range(len(overall)), labels, fontsize=7)
    ax.set(ylabel="success rate (%)", ylim=(0, 105), title="same seeds, same scenes")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ebvs-compare", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--policy", action="append", required=True, help="'ebvs' or ALGO:PATH; repeat"
    )
    parser.add_argument(
        "--env", action="append", choices=ebvs_gym.ENV_IDS, help="repeat; default: the v0 ids"
    )
    parser.add_argument("--episodes", type=int, default=10, help="episodes per shape")
    parser.add_argument("--shape", default="all", choices=[*SHAPES, "all"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--config", default=None, help="env config: preset name or YAML path")
    parser.add_argument("--out", default="out/compare")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[list[str]] = []
    for env_id in args.env or list(ebvs_gym.ENV_IDS[:2]):
        for spec in args.policy:
            run = argparse.Namespace(
                policy=spec, env=env_id, episodes=args.episodes, shape=args.shape, seed=args.seed,
                config=args.config, obs_mode=None, video=None, plot=None, out=None,
            )  # fmt: skip
            rows += table_rows(spec, env_id, evaluate(run))
    text = markdown(rows)
    (out / "compare.md").write_text(text + "\n")
    plot(rows, out / "compare.png")
    print(text)
    print(f"\nwritten: {out / 'compare.md'}, {out / 'compare.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
