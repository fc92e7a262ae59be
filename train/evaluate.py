"""``ebvs-eval``: any policy on seeded episodes, with the paper's metrics (Table II).

Every episode's reset is seeded explicitly (``seed + i``), so every policy meets the same
scenes. Prints our Table II beside the paper's, writes every episode to JSON and CSV, and on
request an MP4 of the first episode and a PNG of the camera's path with the phases coloured.
The paper's numbers stand beside ours for its task, Pick (v0 and v1). An ``--out`` folder holds
one evaluation: a past one is refused, or with ``--overwrite`` cleared first. `evaluate` is
the same from Python.

Example::

    ebvs-eval --policy ebvs --episodes 20 --shape all --seed 0 --video out/episode.mp4
    ebvs-eval --policy ebvs --episodes 500 --workers 2     # the same records, two processes
    ebvs-eval --policy ebvs --episodes 500 --ray auto      # as Ray tasks on a running cluster
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shutil
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import gymnasium as gym
import numpy as np
from ebvs_gym.train.agents import (
    SPEC_FORMS,
    PolicyError,
    PolicyPredictor,
    load_policy,
    policy_obs_mode,
    run_agent_view,
    run_env_config,
)
from ebvs_gym.train.parallel import init_ray, run_tasks
from tqdm import tqdm

import ebvs_gym
from ebvs_gym.config import ConfigError
from ebvs_gym.envs.base import OBS_MODES, UnsupportedShapeError
from ebvs_gym.envs.config import EnvConfig, load_env_config
from ebvs_gym.sim.shapes import PAPER_SHAPES, Shape, get_shape, register_shape, shape_names

__all__ = [
    "PAPER_ENV_IDS",
    "PAPER_TABLE_II",
    "EpisodeResult",
    "EpisodeRunner",
    "EpisodeTask",
    "EvaluationError",
    "check_output",
    "check_policy",
    "clear_output",
    "evaluate",
    "main",
    "open_episode_env",
    "run_episode",
    "run_episode_task",
    "summarise",
]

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


# The tasks of the paper's Table II (v1 is v0 made learnable: the same task and metrics).
PAPER_ENV_IDS = ("ebvs_gym/EBVSPick-v0", "ebvs_gym/EBVSPick-v1")
EVALUATION_MARKER = "episodes.json"  # every evaluation folder holds it (from the first episode)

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


class EvaluationError(ValueError):
    """A bad argument of `evaluate`: ``ebvs-eval`` and ``ebvs-compare`` print it as one line
    and exit 2."""


def run_episode(env: gym.Env, policy: Any, seed: int, frames: list | None = None) -> EpisodeResult:
    """Run one seeded episode; append composite frames to ``frames`` when given."""
    from ebvs_gym.policies import EBVSPolicy

    start = time.perf_counter()
    obs, info = env.reset(seed=seed)
    episode_start = np.ones(1, dtype=bool)
    state = None
    steps, done = 0, False
    path: list[tuple[float, float, int]] = []
    scene = env.unwrapped.scene
    servo_height = SERVO_HEIGHT_FRACTION * scene.gripper.center()[2]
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
        cups = scene.gripper.center()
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
    """The env's composite over a white strip with the phase and the explore target."""
    import cv2
    from ebvs_gym.policies import Phase

    picture = env.render()
    lines = [f"phase: {Phase(phase).name.lower()}" if phase >= 0 else "trained agent"]
    target = getattr(policy, "explore_target", lambda: None)()
    if target is not None and phase == Phase.EXPLORE:
        lines.append(f"explore target p_vr: ({target[0]:+.2f}, {target[1]:+.2f}) m")
    # Below the picture, not over it, and of one height so that every frame is the same size.
    frame = np.full((picture.shape[0] + 30, *picture.shape[1:]), 255, np.uint8)
    frame[: picture.shape[0]] = picture
    y = frame.shape[0] - 9
    text = "    ".join(lines)
    cv2.putText(frame, text, (8, y), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    return frame


def summarise(results: list[EpisodeResult]) -> dict[str, dict[str, float]]:
    """Table II rows per shape and over all shapes."""
    rows: dict[str, dict[str, float]] = {}
    names = dict.fromkeys([*shape_names(), *(r.shape for r in results)])  # the registry's order
    groups = {s: [r for r in results if r.shape == s] for s in names}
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
    # The paper's "all" is over its three shapes: beside ours only where ours is too.
    paper_rows = dict(PAPER_TABLE_II)
    if not set(rows) - {"all"} <= set(PAPER_SHAPES):
        del paper_rows["all"]
    shown = False
    for name, r in rows.items():
        paper = paper_rows.get(name) if with_paper else None
        shown = shown or paper is not None

        def both(key: str, fmt: str, r: dict = r, paper: dict | None = paper) -> str:
            ours = format_value(r[key], fmt)
            return f"{ours} ({format_value(paper[key], fmt)})" if paper else ours

        lines.append(
            f"| {name} | {r['trials']} ({paper['trials'] if paper else '-'}) "
            f"| {both('success_rate', '.0%')} | {both('mean_grasp_error_mm', '.1f')} "
            f"| {both('max_grasp_error_mm', '.1f')} | {both('max_n_switch', 'd')} "
            f"| {format_value(r['mean_time_to_grasp_s'], '.1f')} |"
        )
    if shown:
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
    """PNG of the cups' path over the workspace, coloured by phase (paper's Fig. 6), a close-up
    of its end near the object, and a timeline of the phases.

    Align, descend and lift happen within millimetres of the object, under its marker in the
    map: the close-up shows where, and the timeline gives each phase a row against time.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ebvs_gym.policies import Phase

    scene = env.unwrapped.scene
    work = scene.workspace
    xy = np.array([(x, y) for x, y, _ in result.path]).reshape(-1, 2)
    phases = np.array([p for _, _, p in result.path], dtype=int)
    dt = env.unwrapped.config.control_period_s
    times = dt * np.arange(1, len(phases) + 1)
    colours = {phase: f"C{i}" for i, phase in enumerate(Phase)}
    shown = [phase for phase in Phase if (phases == phase).any()]
    top = scene.object.top_center()[:2]
    fig, axes = plt.subplot_mosaic(
        [["map", "legend"], ["map", "zoom"], ["time", "time"]],
        figsize=(8, 7.5),
        width_ratios=(3, 2),
        height_ratios=(2, 2, 1.5) if shown else (2, 2, 0.01),
    )
    ax, zoom, timeline = axes["map"], axes["zoom"], axes["time"]

    near = np.isin(phases, [Phase.CALIBRATE, Phase.ALIGN, Phase.DESCEND, Phase.LIFT])
    if not near.any():  # a trained agent, or no grasp tried: the path's last tenth
        near[-max(1, len(near) // 10) :] = True
    offset = 1000.0 * (xy - top)  # the close-up is in mm from the object
    reach = np.abs(offset[near]).max() if len(xy) else 0.0
    half = float(np.clip(1.3 * reach, 10.0, 100.0))  # the close-up's half width (mm)
    ax.add_patch(
        plt.Rectangle(
            (work.x_min, work.y_min), *work.size, fill=False, ls="--", color="grey",
            label="workspace",
        )
    )  # fmt: skip
    zoom.plot(*offset.T, "-", color="0.8", lw=0.8, zorder=1)  # the order of the steps
    for axis, points, size in ((ax, xy, 4), (zoom, offset, 14)):
        centre = top if axis is ax else (0.0, 0.0)
        axis.plot(*centre, "*", ms=16, mfc="none", mec="k", zorder=1, label="object (at the end)")
        for phase in shown:
            sel = phases == phase
            axis.scatter(
                points[sel, 0], points[sel, 1], s=size, color=colours[phase], zorder=2,
                label=phase.name.lower(),
            )  # fmt: skip
        if not shown and len(xy):  # a trained agent: no phases
            axis.scatter(*points.T, s=size, c="C0", zorder=2, label="cups")
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal")
    ax.set_title(f"{result.shape}, seed {result.seed}: the cups' path")
    zoom.set(
        xlim=(-half, half),
        ylim=(-half, half),
        aspect="equal",
        xlabel="x - object (mm)",
        ylabel="y - object (mm)",
        title="close-up at the object",
    )
    handles, labels = ax.get_legend_handles_labels()
    legend = axes["legend"].legend(handles, labels, loc="center", fontsize=8, title="cups' path")
    for handle in legend.legend_handles:
        if hasattr(handle, "set_sizes"):
            handle.set_sizes([20])  # the phases' dots, larger than in the map
    axes["legend"].set_axis_off()
    if shown:
        for row, phase in enumerate(shown):
            steps = (phases == phase).astype(np.int8)
            starts = np.flatnonzero(np.diff(steps, prepend=0) == 1)
            ends = np.flatnonzero(np.diff(steps, append=0) == -1)
            spans = [
                (times[a] - dt, times[b] - times[a] + dt) for a, b in zip(starts, ends, strict=True)
            ]
            timeline.broken_barh(spans, (row - 0.4, 0.8), color=colours[phase])
        timeline.set_yticks(range(len(shown)), [phase.name.lower() for phase in shown])
        timeline.set(xlabel="time (s)", xlim=(0, times[-1]), title="phase against time")
        timeline.set_ylim(len(shown) - 0.5, -0.5)
        timeline.grid(axis="x", alpha=0.3)
    else:
        timeline.set_axis_off()
    fig.tight_layout()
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


def evaluate(
    policy: str,
    env_id: str,
    shapes: Sequence[str],
    episodes: int,
    seed: int = 0,
    config: EnvConfig | Mapping[str, Any] | str | Path | None = None,
    obs_mode: str | None = None,
    max_episode_steps: int | None = None,
    out: str | Path | None = None,
    video: str | Path | None = None,
    plot: str | Path | None = None,
    overwrite: bool = False,
    progress: bool = True,
    workers: int = 1,
    ray: str | None = None,
) -> list[EpisodeResult]:
    """Run ``policy`` on seeded episodes of every shape in turn and return their results.

    Every argument is checked, and the policy loaded, before an output is touched or an
    episode run. The errors name the command line's options (``ebvs-eval`` passes them on).
    Each episode is one task carrying its seed (`ebvs_gym.train.parallel`): the records are
    the same, to the digit, whether they run here, on local workers or on Ray.

    Args:
        policy: ``ebvs`` (the scripted controller) or ``ALGO:PATH`` (a trained SB3 zip).
        env_id: an EBVS env id, e.g. ``ebvs_gym/EBVSPick-v0``.
        shapes: the shapes evaluated in turn, each a registered one
            (`ebvs_gym.sim.shapes.shape_names`).
        episodes: episodes per shape; episode ``i`` is reset with ``seed + i``.
        seed: the first episode's seed for every shape.
        config: a preset name, YAML path, mapping or EnvConfig, over the id's defaults.
        obs_mode: the observations fed; None: the run's ``config.yaml``, else ``features``.
        max_episode_steps: the time limit; None keeps the id's.
        out: a folder for episodes.json/.csv and summary.json, written after every episode;
            None: no files.
        video: an MP4 of the first episode.
        plot: a picture (PNG, PDF, ...) of the first episode's path.
        overwrite: clear ``out`` (a past evaluation's) and replace ``video`` and ``plot``
            instead of refusing them.
        progress: show a progress bar with the running success rate.
        workers: episodes at once in local worker processes (1: in this one); with ``ray``,
            the CPUs of a local Ray runtime.
        ray: run the episodes as Ray tasks: ``"local"`` starts a Ray runtime here, an
            address joins that cluster; None: no Ray.

    Raises:
        EvaluationError: a bad argument or policy, an output that exists without
            ``overwrite``.
        ImportError, ConnectionError: ``ray`` without Ray installed, or no cluster there.
    """
    _check_arguments(shapes, episodes, seed, max_episode_steps)
    if workers < 1:
        raise EvaluationError(f"--workers {workers}: must be at least 1")
    out, video, plot = (None if p is None else Path(p) for p in (out, video, plot))
    if video is not None and video.suffix.lower() != ".mp4":
        raise EvaluationError(f"--video {video}: the video is an MP4, name it NAME.mp4")
    if plot is not None:
        _check_plot_format(plot)
    named = (("--out", out, EVALUATION_MARKER), ("--video", video, None), ("--plot", plot, None))
    outputs = [(option, path, marker) for option, path, marker in named if path is not None]
    for option, path, marker in outputs:
        check_output(option, path, overwrite, marker)
    obs_mode = _obs_mode(policy, obs_mode)
    render = "rgb_array" if video is not None else None
    if ray is not None:  # a cluster that is not there fails now, before an output is touched
        init_ray(ray, workers if workers > 1 else None)

    tasks = [
        EpisodeTask(
            policy, env_id, shape, seed + i, config, obs_mode, max_episode_steps, get_shape(shape)
        )
        for shape in shapes
        for i in range(episodes)
    ]
    runner = EpisodeRunner()
    first_env, _ = runner.open(tasks[0], render)  # the policy loads here, before any output
    for _, path, marker in outputs:  # only now that the arguments and the policy are good
        clear_output(path, folder=marker is not None)
    done: dict[int, EpisodeResult] = {}
    bar = tqdm(total=len(tasks), desc="episodes", unit="ep", disable=not progress)

    def finished(index: int, result: EpisodeResult) -> None:
        done[index] = result
        results = [done[i] for i in sorted(done)]
        if out is not None:  # after every episode: an interrupted run keeps what it did
            write_results(results, out)
        if plot is not None and index == 0:
            plot_path(result, first_env, plot)
        bar.set_postfix(shape=result.shape, success=f"{np.mean([r.success for r in results]):.0%}")
        bar.update()

    def retried(indices: list[int], why: str) -> None:
        names = ", ".join(f"{tasks[i].shape} seed {tasks[i].seed}" for i in indices)
        tqdm.write(f"ran again, {why}: {names}")

    try:
        rest = list(range(len(tasks)))
        if video is not None or plot is not None:  # pictured here, where its env is
            frames = None if video is None else []
            finished(0, runner.run(tasks[0], frames))
            if frames is not None:
                write_video(frames, video, fps=first_env.metadata["render_fps"])
            rest = rest[1:]
        if workers == 1 and ray is None:
            for i in rest:
                finished(i, runner.run(tasks[i]))
        else:
            runner.close()  # the workers open their own
            todo = [tasks[i] for i in rest]
            for k, result in run_tasks(
                run_episode_task, todo, workers=workers, ray=ray, on_retry=retried
            ):
                finished(rest[k], result)
    finally:
        runner.close()
        bar.close()
    return [done[i] for i in sorted(done)]


@dataclass(frozen=True)
class EpisodeTask:
    """One seeded episode of an evaluation: everything a worker needs to run it, the shape's
    registry entry too (a shape registered in the calling process is unknown to a fresh one).
    """

    policy: str
    env_id: str
    shape: str
    seed: int
    config: EnvConfig | Mapping[str, Any] | str | Path | None
    obs_mode: str
    max_episode_steps: int | None
    shape_entry: Shape


class EpisodeRunner:
    """Runs episode tasks, keeping the env and policy of the last kind of task open."""

    def __init__(self) -> None:
        self._key: tuple | None = None
        self._opened: tuple[gym.Env, PolicyPredictor] | None = None

    def open(self, task: EpisodeTask, render_mode: str | None = None):
        """The env and policy for ``task``, opened unless the last task's are the same."""
        key = (task.policy, task.env_id, task.shape, repr(task.config), task.obs_mode,
               task.max_episode_steps, render_mode)  # fmt: skip
        if key != self._key:
            self.close()
            self._opened = open_episode_env(
                task.policy, task.env_id, task.shape, task.config, task.obs_mode,
                task.max_episode_steps, render_mode,
            )  # fmt: skip
            self._key = key
        return self._opened

    def run(self, task: EpisodeTask, frames: list | None = None) -> EpisodeResult:
        """Run ``task``'s episode (filming it into ``frames`` when given)."""
        env, agent = self.open(task, render_mode=None if frames is None else "rgb_array")
        return run_episode(env, agent, seed=task.seed, frames=frames)

    def close(self) -> None:
        if self._opened is not None:
            self._opened[0].close()
        self._key = self._opened = None


_WORKER_RUNNER = EpisodeRunner()  # a worker process's own, kept across its tasks


def run_episode_task(task: EpisodeTask) -> EpisodeResult:
    """Run one episode task in a worker process (see `ebvs_gym.train.parallel`)."""
    if task.shape not in shape_names():
        register_shape(task.shape_entry)
    return _WORKER_RUNNER.run(task)


def check_policy(
    policy: str,
    env_id: str,
    config: EnvConfig | Mapping[str, Any] | str | Path | None = None,
    obs_mode: str | None = None,
) -> None:
    """Raise the error `evaluate` would raise for ``policy`` on ``env_id``, running nothing.

    Raises:
        EvaluationError: a bad policy, env id, config or obs mode, or a policy that cannot
            take the env's observations.
    """
    env, _ = open_episode_env(
        policy, env_id, PAPER_SHAPES[0], config, _obs_mode(policy, obs_mode), None, None
    )
    env.close()


def _check_arguments(
    shapes: Sequence[str], episodes: int, seed: int, max_episode_steps: int | None
) -> None:
    """Raise EvaluationError for shapes, counts or seeds that make no evaluation."""
    if not shapes or not set(shapes) <= set(shape_names()):
        names = ", ".join(shape_names())
        raise EvaluationError(f"shapes {list(shapes)}: each must be one of {names}")
    if episodes < 1:
        raise EvaluationError(f"episodes must be at least 1, got {episodes}")
    if seed < 0:
        raise EvaluationError(f"seed must be at least 0, got {seed}")
    if max_episode_steps is not None and max_episode_steps < 1:
        raise EvaluationError(f"max_episode_steps must be at least 1, got {max_episode_steps}")


def _check_plot_format(plot: Path) -> None:
    """Raise EvaluationError where matplotlib cannot write ``plot``'s format."""
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    if plot.suffix[1:].lower() not in formats:
        raise EvaluationError(
            f"--plot {plot}: matplotlib writes no {plot.suffix or 'suffix-less'} file; name it "
            f"NAME.png (or {', '.join(f'.{f}' for f in sorted(formats) if f != 'png')})"
        )


def _obs_mode(policy: str, obs_mode: str | None) -> str:
    """The obs mode given, else the one the policy needs, else "features"."""
    try:
        return obs_mode or policy_obs_mode(policy) or "features"
    except PolicyError as exc:
        raise EvaluationError(str(exc)) from None


def open_episode_env(
    policy: str,
    env_id: str,
    shape: str,
    config: EnvConfig | Mapping[str, Any] | str | Path | None,
    obs_mode: str,
    max_episode_steps: int | None,
    render_mode: str | None,
) -> tuple[gym.Env, PolicyPredictor]:
    """The env of one shape and the policy loaded for it (EvaluationError for what fails)."""
    if env_id not in ebvs_gym.ENV_IDS:
        raise EvaluationError(f"env {env_id!r} is not one of {', '.join(ebvs_gym.ENV_IDS)}")
    if obs_mode not in OBS_MODES:
        raise EvaluationError(f"obs mode {obs_mode!r} is not one of {', '.join(OBS_MODES)}")
    try:
        trained_on = run_env_config(policy)  # an agent's sizes and presets travel with it
        if trained_on is not None:
            config = load_env_config(config, base=trained_on)
        env = gym.make(
            env_id,
            shape=shape,
            obs_mode=obs_mode,
            config=config,
            render_mode=render_mode,
            max_episode_steps=max_episode_steps,
        )
    except ConfigError as exc:
        named = isinstance(config, (str, Path)) and str(config) not in str(exc)
        where = f"--config {config}: " if named else ""
        raise EvaluationError(f"{where}{exc}") from None
    except (PolicyError, UnsupportedShapeError) as exc:
        raise EvaluationError(str(exc)) from None
    try:
        env = run_agent_view(policy, env)
        return env, load_policy(policy, env)
    except PolicyError as exc:
        env.close()
        raise EvaluationError(str(exc)) from None


def check_output(option: str, path: Path, overwrite: bool, marker: str | None = None) -> None:
    """Refuse to replace a past run's output silently.

    Args:
        option: the command line's name for ``path``, e.g. ``--out``.
        path: a file, or a folder where ``marker`` is given.
        overwrite: allow replacing ``path``.
        marker: the file every run writes into its folder; with ``overwrite``, a non-empty
            folder holding none is no past run's and is refused too (clearing it could lose
            other work).

    Raises:
        EvaluationError: ``path`` exists (as a non-empty folder) without ``overwrite``, is a
            folder where a file goes or the other way round, or is no past run's folder.
    """
    folder = marker is not None
    if not path.exists() or (folder and path.is_dir() and not any(path.iterdir())):
        return
    if folder and not path.is_dir():
        raise EvaluationError(f"{option} {path} is a file: name a folder")
    if not folder and path.is_dir():
        raise EvaluationError(f"{option} {path} is a folder: name a file")
    if not overwrite:
        what = "is not empty (a folder holds one run)" if folder else "exists"
        raise EvaluationError(
            f"{option} {path} {what}: pass --overwrite to replace it, or choose another {option}"
        )
    if folder and not (path / marker).is_file():
        raise EvaluationError(
            f"{option} {path} holds no {marker}, so no past run: --overwrite does not clear "
            f"it; choose an empty or new {option}"
        )


def clear_output(path: Path, folder: bool) -> None:
    """Empty ``path`` (made where missing) if ``folder``, else remove it where it exists."""
    if not folder:
        path.unlink(missing_ok=True)
        return
    path.mkdir(parents=True, exist_ok=True)
    for entry in path.iterdir():
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()


class OneLineParser(argparse.ArgumentParser):
    """argparse with every option's default in ``--help`` and errors on one line of stderr
    (no usage block), exit status 2."""

    def __init__(self, **kwargs: Any):
        super().__init__(formatter_class=argparse.ArgumentDefaultsHelpFormatter, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1."""
    if not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 (an integer), got {text!r}")
    return int(text)


def non_negative_int(text: str) -> int:
    """An argparse type: an integer of at least 0."""
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"must be at least 0 (an integer), got {text!r}")
    return int(text)


def build_parser() -> argparse.ArgumentParser:
    """The ``ebvs-eval`` command line."""
    parser = OneLineParser(prog="ebvs-eval", description=__doc__.split("\n\n")[0])
    add = parser.add_argument
    add("--policy", default="ebvs", help=SPEC_FORMS)
    add("--env", default=ebvs_gym.ENV_IDS[0], choices=ebvs_gym.ENV_IDS, help="the task")
    add("--episodes", type=positive_int, default=20, help="episodes per shape")
    add(
        "--shape",
        default="all",
        choices=[*shape_names(), "all"],
        help="all: the paper's three shapes in turn",
    )
    add("--seed", type=non_negative_int, default=0, help="episode i is reset with seed + i")
    add("--config", help="env config over the env id's: preset name or YAML path")
    add("--obs-mode", choices=OBS_MODES, help="None: the run's config.yaml's, else features")
    add("--max-episode-steps", type=positive_int, help="time limit; None: the env id's")
    add("--out", metavar="DIR", default="out/eval", help="for episodes.json/.csv, summary.json")
    add("--video", metavar="MP4", help="MP4 of the first episode")
    add("--plot", metavar="FILE", help="PNG (or PDF, SVG, ...) of the first episode's path")
    add("--overwrite", action="store_true", help="clear a past --out, replace --video, --plot")
    add_parallel_options(parser)
    return parser


def add_parallel_options(parser: argparse.ArgumentParser) -> None:
    """``--workers N`` and ``--ray [ADDRESS]``, shared by ebvs-eval and ebvs-compare."""
    add = parser.add_argument
    add("--workers", type=positive_int, default=1, help="episodes at once, local processes")
    add(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="episodes as Ray tasks: on a cluster's ADDRESS, or a local Ray runtime",
    )


def main(argv: list[str] | None = None) -> int:
    """``ebvs-eval``: parse the command line, `evaluate`, print our Table II."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        results = evaluate(
            args.policy,
            args.env,
            list(PAPER_SHAPES) if args.shape == "all" else [args.shape],
            args.episodes,
            seed=args.seed,
            config=args.config,
            obs_mode=args.obs_mode,
            max_episode_steps=args.max_episode_steps,
            out=args.out,
            video=args.video,
            plot=args.plot,
            overwrite=args.overwrite,
            workers=args.workers,
            ray=args.ray,
        )
    except (EvaluationError, ImportError, ConnectionError) as exc:
        parser.error(str(exc))
    print(format_table(summarise(results), with_paper=args.env in PAPER_ENV_IDS))
    print(f"\nper-episode results: {args.out}/episodes.json, {args.out}/episodes.csv")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
