"""Benchmark: the grasp error a hand-eye error leaves, without and with ``ebvs-calibrate``
(issue 13, "Alignment uncertainty").

For each case (a sensor offset along the `misaligned` preset's direction, a tilt of the
optical axis about the camera's x, or a named preset), the controller first calibrates
(`ebvs_gym.train.calibrate.calibrate`: ``--calibration-episodes`` seeded episodes from seed
100000, their median correction), then picks the same seeded episodes of every shape with
the calibrated p_cc and with the correction. Each case's env and policy YAMLs are written
under ``--out`` (``CASE/env.yaml``, ``CASE/policy.yaml``), so any row reruns with
``ebvs-eval --config CASE/env.yaml --policy ebvs:CASE/policy.yaml``. Prints a Markdown
table and writes it, ``cases.json`` and a plot to ``--out``::

    MUJOCO_GL=egl python bench/bench_calibration.py --episodes 5 --workers 2 [--out out/calib]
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
from ebvs_gym.train.calibrate import calibrate, policy_yaml
from ebvs_gym.train.evaluate import evaluate
from ebvs_gym.train.tables import summarise

from ebvs_gym.envs.config import load_env_config
from ebvs_gym.sim.shapes import PAPER_SHAPES

PICK = "ebvs_gym/EBVSPick-v0"
DIRECTION = np.array([0.0045, -0.004]) / np.hypot(0.0045, -0.004)  # misaligned's, camera frame
OFFSETS_MM = (2.0, 4.0, 6.0, 8.0, 10.0)
TILTS_DEG = (0.5, 1.0, 1.5, 2.0, 3.0)


def cases() -> dict[str, dict]:
    """Each case's env config overlay, by name."""
    found = {}
    for mm in OFFSETS_MM:
        offset = [*np.round(DIRECTION * mm / 1000, 6).tolist(), 0.0]
        found[f"offset {mm:g} mm"] = {"scene": {"camera": {"sensor_offset_m": offset}}}
    for deg in TILTS_DEG:
        found[f"tilt {deg:g} deg"] = {"scene": {"camera": {"sensor_tilt_deg": [deg, 0.0]}}}
    found["misaligned (preset)"] = load_env_config("misaligned").to_dict()
    return found


def run_case(name: str, overlay: dict, args: argparse.Namespace) -> dict:
    """Calibrate, then evaluate without and with the correction; the case's row."""
    folder = Path(args.out) / name.replace(" ", "_").replace("(", "").replace(")", "")
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "env.yaml").write_text(yaml.safe_dump(overlay, sort_keys=False))
    measured = calibrate(PICK, folder / "env.yaml", args.calibration_episodes, seed=100_000)
    found = np.array([m for m in measured if m is not None])
    correction = np.median(found, axis=0)
    (folder / "policy.yaml").write_text(yaml.safe_dump(policy_yaml("ebvs", correction)))
    row = {"case": name, "measured": len(found), "correction_mm": (1000 * correction).tolist()}
    for label, policy in (("without", "ebvs"), ("with", f"ebvs:{folder / 'policy.yaml'}")):
        results = evaluate(
            policy,
            PICK,
            PAPER_SHAPES,
            args.episodes,
            seed=0,
            config=folder / "env.yaml",
            out=folder / label,
            overwrite=True,
            workers=args.workers,
        )
        row[label] = summarise(results)["all"]
    return row


def table(rows: list[dict]) -> str:
    lines = [
        "| case | correction (mm) | success without / with | mean e_grasp without / with "
        "(mm) | max e_grasp without / with (mm) |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        w, c = r["without"], r["with"]
        x, y = r["correction_mm"]
        lines.append(
            f"| {r['case']} | ({x:+.1f}, {y:+.1f}) | {100 * w['success_rate']:.0f}% / "
            f"{100 * c['success_rate']:.0f}% | {w['mean_grasp_error_mm']:.1f} / "
            f"{c['mean_grasp_error_mm']:.1f} | {w['max_grasp_error_mm']:.1f} / "
            f"{c['max_grasp_error_mm']:.1f} |"
        )
    return "\n".join(lines)


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True, layout="constrained")
    for ax, prefix, values, unit in (
        (axes[0], "offset", OFFSETS_MM, "sensor offset (mm)"),
        (axes[1], "tilt", TILTS_DEG, "optical axis tilt (deg)"),
    ):
        chosen = [r for r in rows if r["case"].startswith(prefix)]
        for label, style in (("without", "o-"), ("with", "s-")):
            mean = [r[label]["mean_grasp_error_mm"] for r in chosen]
            worst = [r[label]["max_grasp_error_mm"] for r in chosen]
            line = ax.plot(values, mean, style, label=f"{label} ebvs-calibrate: mean")[0]
            ax.plot(values, worst, style, color=line.get_color(), alpha=0.4, label="max")
        ax.set(xlabel=unit, title=f"hand-eye {prefix}")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("grasp error (mm)")
    axes[1].legend(fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=5, help="per shape and condition")
    parser.add_argument("--calibration-episodes", type=int, default=5)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--only", nargs="*", help="case names to run (default: all)")
    parser.add_argument("--out", default="out/calibration")
    args = parser.parse_args()
    print(machine_line())
    rows = [
        run_case(name, overlay, args)
        for name, overlay in cases().items()
        if not args.only or name in args.only
    ]
    text = table(rows)
    print(text)
    out = Path(args.out)
    (out / "table.md").write_text(text + "\n")
    (out / "cases.json").write_text(json.dumps(rows, indent=1))
    if len(rows) == len(cases()):
        plot(rows, out / "calibration.png")
        print(f"plot: {out / 'calibration.png'}")


if __name__ == "__main__":
    main()
