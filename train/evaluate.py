"""``ebvs-eval``: any policy on seeded episodes, with the paper's metrics (Table II).

Every episode's reset is seeded explicitly (``seed + i``), so every policy meets the same
scenes. Prints our Table II beside the paper's, writes every episode to JSON and CSV, and on
request an MP4 of the first episode and a PNG of the camera's path with the phases coloured.

Example::

    ebvs-eval --policy ebvs --episodes 20 --shape all --seed 0 --video out/episode.mp4
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import ebvs_gym
from ebvs_gym.sim import SHAPES
from train.agents import load_policy, policy_obs_mode

__all__ = ["PAPER_TABLE_II", "EpisodeResult", "main", "run_episode", "summarise"]

PAPER_COLUMNS = (
    "trials",
    "success_rate",
    "mean_grasp_error_mm",
    "max_grasp_error_mm",
    "max_n_switch",
)
# The paper's Table II (real UR10, 5 trials per shape): mean / max e_grasp (mm), max N_switch.
PAPER_TABLE_II = {
    shape: dict(zip(PAPER_COLUMNS, row, strict=True))
    for shape, row in {
        "triangle": (5, 1.0, 10.2, 16.0, 1),
        "rectangle": (5, 1.0, 14.0, 19.0, 1),
        "pentagon": (5, 1.0, 24.2, 45.5, 4),
        "all": (15, 1.0, 16.1, 45.5, 4),
    }.items()
}


# The paper counts N_switch while servoing; in the descent the corners leave the view and
# tracking is lost by design. Switches count while the cups stay above this share of their
# starting height.
SERVO_HEIGHT_FRACTION = 0.9


@dataclass
class EpisodeResult:
    """One episode's outcome, in the paper's terms."""

    shape: str
    seed: int
    success: bool
    grasp_error_mm: float
    n_switch: int  # tracking losses while servoing at the working height (the paper's N_switch)
    n_switch_total: int  # including those of the descent, where corners leave the view
    steps: int
    time_s: float
    wall_s: float
    failure: str
    frames_rendered: int
    path: list[tuple[float, float, int]] = field(default_factory=list, repr=False)


def run_episode(env: gym.Env, policy: Any, seed: int, frames: list | None = None) -> EpisodeResult:
    """Run one seeded episode; append composite frames to ``frames`` when given."""
    from policies import EBVSPolicy

    start = time.perf_counter()
    obs, info = env.reset(seed=seed)
    episode_start = np.ones(1, dtype=bool)
    state = None
    steps, done = 0, False
    path: list[tuple[float, float, int]] = []
    scene = env.unwrapped.scene
    servo_height = SERVO_HEIGHT_FRACTION * scene.cups_center()[2]
    n_switch_servo = 0
    while not done:
        action, state = policy.predict(
            obs, state=state, episode_start=episode_start, deterministic=True
        )
        episode_start[:] = False
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        done = terminated or truncated
        phase = int(policy.phase()) if isinstance(policy, EBVSPolicy) else -1
        cups = scene.cups_center()
        path.append((float(cups[0]), float(cups[1]), phase))
        if cups[2] >= servo_height:
            n_switch_servo = int(info["n_switch"])
        if frames is not None:
            frames.append(_annotated(env, policy, phase))
    dt = env.unwrapped.config.control_period_s
    return EpisodeResult(
        shape=info["shape"],
        seed=seed,
        success=bool(info["is_success"]),
        grasp_error_mm=float(info.get("grasp_error_mm", np.nan)),
        n_switch=n_switch_servo,
        n_switch_total=int(info["n_switch"]),
        steps=steps,
        time_s=steps * dt,
        wall_s=time.perf_counter() - start,
        failure=info["failure"],
        frames_rendered=int(info["frames_rendered"]),
        path=path,
    )


def _annotated(env: gym.Env, policy: Any, phase: int) -> np.ndarray:
    """The env's composite with the phase and the explore target written on a white strip."""
    import cv2

    from policies import Phase

    frame = env.render()
    lines = [f"phase: {Phase(phase).name.lower()}" if phase >= 0 else "trained agent"]
    target = getattr(policy, "explore_target", lambda: None)()
    if target is not None and phase == Phase.EXPLORE:
        lines.append(f"explore target p_vr: ({target[0]:+.2f}, {target[1]:+.2f}) m")
    height = 22 * len(lines) + 6
    frame[-height:] = 255
    for i, text in enumerate(lines):
        y = frame.shape[0] - height + 20 + 22 * i
        cv2.putText(frame, text, (8, y), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    return frame


def summarise(results: list[EpisodeResult]) -> dict[str, dict[str, float]]:
    """Table II rows per shape and over all shapes."""
    rows: dict[str, dict[str, float]] = {}
    groups = {s: [r for r in results if r.shape == s] for s in SHAPES}
    groups["all"] = results
    for name, group in groups.items():
        if not group:
            continue
        errors = np.array(
            [r.grasp_error_mm for r in group if r.success and np.isfinite(r.grasp_error_mm)]
        )
        times = [r.time_s for r in group if r.success]
        rows[name] = {
            "trials": len(group),
            "success_rate": float(np.mean([r.success for r in group])),
            "mean_grasp_error_mm": float(errors.mean()) if errors.size else float("nan"),
            "max_grasp_error_mm": float(errors.max()) if errors.size else float("nan"),
            "max_n_switch": int(max(r.n_switch for r in group)),
            "mean_n_switch": float(np.mean([r.n_switch for r in group])),
            "mean_time_to_grasp_s": float(np.mean(times)) if times else float("nan"),
            "mean_wall_s": float(np.mean([r.wall_s for r in group])),
        }
    return rows


def format_value(value: float, fmt: str) -> str:
    """``format(value, fmt)``, or '-' for NaN: a mean or max over no episodes (nothing grasped,
    or nothing succeeded)."""
    return "-" if isinstance(value, float) and math.isnan(value) else format(value, fmt)


def format_table(rows: dict[str, dict[str, float]], with_paper: bool = True) -> str:
    """A Markdown table of our Table II with the paper's numbers beside."""
    head = (
        "| shape | trials | success | mean e_grasp (mm) | max e_grasp (mm) | max N_switch "
        "| mean time to grasp (s) |"
    )
    lines = [head, "|" + "---|" * 7]
    for name, r in rows.items():
        paper = PAPER_TABLE_II.get(name) if with_paper else None

        def both(key: str, fmt: str, r: dict = r, paper: dict | None = paper) -> str:
            ours = format_value(r[key], fmt)
            return f"{ours} ({format_value(paper[key], fmt)})" if paper else ours

        lines.append(
            f"| {name} | {r['trials']} ({paper['trials'] if paper else '-'}) "
            f"| {both('success_rate', '.0%')} | {both('mean_grasp_error_mm', '.1f')} "
            f"| {both('max_grasp_error_mm', '.1f')} | {both('max_n_switch', 'd')} "
            f"| {format_value(r['mean_time_to_grasp_s'], '.1f')} |"
        )
    if with_paper:
        lines.append("")
        lines.append("Paper's values (real UR10, 5 trials per shape) in parentheses.")
    return "\n".join(lines)


def write_results(results: list[EpisodeResult], out_dir: Path) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    records = [{k: v for k, v in asdict(r).items() if k != "path"} for r in results]
    (out_dir / "episodes.json").write_text(json.dumps(records, indent=2))
    with open(out_dir / "episodes.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(records[0]))
        writer.writeheader()
        writer.writerows(records)
    (out_dir / "summary.json").write_text(json.dumps(summarise(results), indent=2))


def plot_path(result: EpisodeResult, env: gym.Env, path: Path) -> None:
    """PNG of the cups' path over the workspace, coloured by phase (paper's Fig. 6)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from policies import Phase

    scene = env.unwrapped.scene
    work = scene.workspace
    xy = np.array([(x, y) for x, y, _ in result.path])
    phases = np.array([p for _, _, p in result.path])
    fig, ax = plt.subplots(figsize=(6, 5))
    corner = (work.x_min, work.y_min)
    ax.add_patch(
        plt.Rectangle(corner, *work.size, fill=False, ls="--", color="grey", label="workspace")
    )
    for phase in Phase:
        sel = phases == phase
        if sel.any():
            ax.scatter(xy[sel, 0], xy[sel, 1], s=4, label=phase.name.lower())
    top = scene.object_top_center()
    ax.plot(*top[:2], "k*", ms=12, label="object")
    ax.set(
        xlabel="x (m)", ylabel="y (m)", aspect="equal", title=f"{result.shape}, seed {result.seed}"
    )
    ax.legend(loc="best", fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def write_video(frames: list[np.ndarray], path: Path, fps: int) -> None:
    import cv2

    path.parent.mkdir(parents=True, exist_ok=True)
    h, w = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
    if not writer.isOpened():
        raise RuntimeError(f"could not open {path} for writing an MP4")
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()


def evaluate(args: argparse.Namespace) -> list[EpisodeResult]:
    shapes = list(SHAPES) if args.shape == "all" else [args.shape]
    obs_mode = args.obs_mode or policy_obs_mode(args.policy) or "features"
    results: list[EpisodeResult] = []
    progress = tqdm(total=len(shapes) * args.episodes, desc="episodes", unit="ep")
    for shape in shapes:
        render = "rgb_array" if args.video else None
        env = gym.make(
            args.env, shape=shape, obs_mode=obs_mode, config=args.config, render_mode=render
        )
        policy = load_policy(args.policy, env)
        for i in range(args.episodes):
            frames = [] if (args.video and not results) else None
            result = run_episode(env, policy, seed=args.seed + i, frames=frames)
            results.append(result)
            if args.out:  # after every episode: an interrupted evaluation keeps what it did
                write_results(results, Path(args.out))
            if frames:
                write_video(frames, Path(args.video), fps=env.metadata["render_fps"])
            if args.plot and len(results) == 1:
                plot_path(result, env, Path(args.plot))
            progress.set_postfix(
                shape=shape, success=f"{np.mean([r.success for r in results]):.0%}"
            )
            progress.update()
        env.close()
    progress.close()
    return results


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ebvs-eval", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--policy", default="ebvs", help="'ebvs' or ALGO:PATH (e.g. ppo:runs/x/best_model.zip)"
    )
    parser.add_argument("--env", default="ebvs_gym/EBVSPick-v0", choices=ebvs_gym.ENV_IDS)
    parser.add_argument("--episodes", type=int, default=20, help="episodes per shape")
    parser.add_argument("--shape", default="all", choices=[*SHAPES, "all"])
    parser.add_argument("--seed", type=int, default=0, help="episode i is reset with seed + i")
    parser.add_argument("--config", default=None, help="env config: preset name or YAML path")
    parser.add_argument("--obs-mode", default=None, help="override the obs mode the policy needs")
    parser.add_argument(
        "--out", default="out/eval", help="folder for episodes.json/.csv, summary.json"
    )
    parser.add_argument("--video", default=None, help="MP4 of the first episode")
    parser.add_argument("--plot", default=None, help="PNG of the first episode's path")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.episodes < 1:
        raise SystemExit("--episodes must be at least 1")
    results = evaluate(args)
    print(format_table(summarise(results), with_paper=args.env.endswith("Pick-v0")))
    print(f"\nper-episode results: {args.out}/episodes.json, {args.out}/episodes.csv")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
