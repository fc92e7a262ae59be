"""Benchmark: how fast event-based servoing can go (issue 13, "Speed").

The scripted controller on the same seeded episodes at each servo speed: the planar speed
limit v (the env's action scale and the controller's explore and reach speeds), every other
speed of the controller and the env's angular and axial limits scaled by v / 0.15 m/s (the
default's planar speed), the angular ones at most 3 rad/s (the configs' bound); the contact
speed stays (a suction cup meets the object gently).
Each speed's configs are written as YAML beside its episodes (``SPEED/policy.yaml``, run as
``--policy ebvs:SPEED/policy.yaml``; ``SPEED/env.yaml``), so any row can be rerun with
``ebvs-eval``. Prints a Markdown table per speed and shape (success, mean and max grasp
error, N_switch, mean time to grasp, frames rendered per simulated second) and writes it with
a plot to ``--out``::

    MUJOCO_GL=egl python bench/bench_servo_speed.py --speeds 0.1 0.2 0.3 0.4 0.5 \\
        --episodes 20 --workers 2 [--env ebvs_gym/EBVSPick-v0] [--out out/speed]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import ebvs_gym  # noqa: F401  (sets MUJOCO_GL=egl when unset, before mujoco is imported)

# isort: split
import numpy as np
import yaml
from common import machine_line
from ebvs_gym.train.evaluate import evaluate
from ebvs_gym.train.records import EpisodeResult
from ebvs_gym.train.tables import summarise

DEFAULT_SPEED_M_S = 0.15  # EBVSPolicyConfig's explore and reach speeds, the env's planar limit
# The controller's speeds at the default planar speed, each scaled with it.
POLICY_SPEEDS = {
    "explore_speed_m_s": 0.15,
    "explore_slow_speed_m_s": 0.04,
    "reach_speed_m_s": 0.15,
    "align_speed_rad_s": 0.4,
    "descend_speed_m_s": 0.10,
    "approach_speed_m_s": 0.03,
    "lift_speed_m_s": 0.08,
}
ENV_LIMITS = {  # the env's action scales at the default (EnvConfig.action)
    "max_planar_speed_m_s": 0.15,
    "max_axial_speed_m_s": 0.10,
    "max_angular_speed_rad_s": 0.6,
}


MAX_ANGULAR_RAD_S = 3.0  # the bound of ActionConfig.max_angular_speed_rad_s and align_speed_rad_s


def speed_configs(speed_m_s: float) -> tuple[dict[str, float], dict[str, dict[str, float]]]:
    """The controller's and the env's configs for a planar servo speed (m/s)."""
    scale = speed_m_s / DEFAULT_SPEED_M_S

    def scaled(speeds: dict[str, float]) -> dict[str, float]:
        return {
            key: round(min(value * scale, MAX_ANGULAR_RAD_S) if "rad" in key else value * scale, 6)
            for key, value in speeds.items()
        }

    return scaled(POLICY_SPEEDS), {"action": scaled(ENV_LIMITS)}


def speed_rows(speed: float, results: list[EpisodeResult]) -> list[list[str]]:
    """The table's rows of one speed: one per shape and "all"."""
    rows = []
    frames_per_s = {
        shape: np.mean([r.frames_rendered / r.time_s for r in results if shape in (r.shape, "all")])
        for shape in {r.shape for r in results} | {"all"}
    }
    for shape, s in summarise(results).items():
        rows.append([
            f"{speed:.2f}", shape, str(int(s["trials"])), f"{s['success_rate']:.0%}",
            f"{s['mean_grasp_error_mm']:.1f}", f"{s['max_grasp_error_mm']:.1f}",
            f"{s['mean_n_switch']:.2f}", str(int(s["max_n_switch"])),
            f"{s['mean_time_to_grasp_s']:.1f}", f"{frames_per_s[shape]:.0f}",
        ])  # fmt: skip
    return rows


HEADER = [
    "planar speed (m/s)", "shape", "trials", "success", "mean e_grasp (mm)", "max e_grasp (mm)",
    "mean N_switch", "max N_switch", "mean time to grasp (s)", "frames / sim s",
]  # fmt: skip


def markdown(rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    return "\n".join([*lines, *("| " + " | ".join(r) + " |" for r in rows)])


def plot(summaries: dict[float, dict[str, dict[str, float]]], path: Path) -> None:
    """Success, grasp error and time to grasp over the servo speed, per shape."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    speeds = sorted(summaries)
    shapes = list(summaries[speeds[0]])
    panels = [
        ("success_rate", "success", 100.0, "%"),
        ("mean_grasp_error_mm", "mean grasp error", 1.0, "mm"),
        ("mean_time_to_grasp_s", "mean time to grasp", 1.0, "s"),
        ("mean_n_switch", "mean N_switch", 1.0, "per episode"),
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.4))
    for ax, (key, title, scale, unit) in zip(axes, panels, strict=True):
        for shape in shapes:
            values = [scale * summaries[v][shape][key] for v in speeds]
            ax.plot(speeds, values, "o-", label=shape, lw=2.5 if shape == "all" else 1.2)
        ax.set(title=title, xlabel="planar servo speed (m/s)", ylabel=unit)
        ax.grid(alpha=0.3)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.1, 0.2, 0.3, 0.4, 0.5])
    parser.add_argument("--episodes", type=int, default=20, help="per shape and speed")
    parser.add_argument("--shapes", nargs="+", default=["triangle", "rectangle", "pentagon"])
    parser.add_argument("--env", default="ebvs_gym/EBVSPick-v0")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("out/speed"))
    args = parser.parse_args()
    print(machine_line())
    rows, summaries = [], {}
    for speed in args.speeds:
        folder = args.out / f"{speed:.2f}"
        folder.mkdir(parents=True, exist_ok=True)
        policy, env = speed_configs(speed)
        (folder / "policy.yaml").write_text(yaml.safe_dump(policy))
        (folder / "env.yaml").write_text(yaml.safe_dump(env))
        results = evaluate(
            f"ebvs:{folder / 'policy.yaml'}", args.env, args.shapes, args.episodes,
            seed=args.seed, config=str(folder / "env.yaml"), out=folder / "episodes",
            overwrite=True, workers=args.workers,
        )  # fmt: skip
        summaries[speed] = summarise(results)
        rows += speed_rows(speed, results)
        print(markdown(speed_rows(speed, results)), flush=True)
    table = markdown(rows)
    (args.out / "speed.md").write_text(table + "\n")
    (args.out / "speed.json").write_text(json.dumps({str(k): v for k, v in summaries.items()}))
    plot(summaries, args.out / "speed.png")
    print(f"\n{table}\n\n{args.out}/speed.md, {args.out}/speed.png")


if __name__ == "__main__":
    main()
