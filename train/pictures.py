"""Pictures of an episode: a composite frame with its phase (`annotated_frame`), an MP4 of
the frames (`write_video`), the cups' path coloured by phase (`plot_path`, the paper's
Fig. 6)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

if TYPE_CHECKING:
    from ebvs_gym.train.records import EpisodeResult

__all__ = ["annotated_frame", "plot_path", "write_video"]


def annotated_frame(env: gym.Env, policy: Any, phase: int) -> np.ndarray:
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
