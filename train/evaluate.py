"""``ebvs-eval``: any policy on seeded episodes, with the paper's metrics (Table II).

Every episode's reset is seeded explicitly (``seed + i``), so every policy meets the same
scenes. Prints our Table II beside the paper's (into ``--out`` too, as table.md), writes
every episode to JSON and CSV, and on request an MP4 of the first episode and a PNG of the
camera's path with the phases coloured. The paper's numbers stand beside ours for its task,
Pick (v0 and v1). An ``--out`` folder holds one evaluation: a past one is refused, or with
``--overwrite`` cleared first. `evaluate` is the same from Python.

Example::

    ebvs-eval --policy ebvs --episodes 20 --shape all --seed 0 --video out/episode.mp4
    ebvs-eval --policy ebvs --episodes 500 --workers 2     # the same records, two processes
    ebvs-eval --policy ebvs --episodes 500 --ray auto      # as Ray tasks on a running cluster
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from ebvs_gym.train.agents import SPEC_FORMS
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
from ebvs_gym.train.episodes import (
    EpisodeRunner,
    EpisodeTask,
    check_policy,
    obs_mode_for,
    open_episode_env,
    run_episode,
    run_episode_task,
)
from ebvs_gym.train.parallel import init_ray, run_tasks
from ebvs_gym.train.pictures import plot_path, write_video
from ebvs_gym.train.records import EVALUATION_MARKER, EpisodeResult, write_results
from ebvs_gym.train.tables import (
    PAPER_ENV_IDS,
    PAPER_TABLE_II,
    format_place_table,
    format_table,
    summarise,
    time_column,
)
from tqdm import tqdm

import ebvs_gym
from ebvs_gym.cli import kernels_cached
from ebvs_gym.envs.base import OBS_MODES
from ebvs_gym.envs.config import EnvConfig
from ebvs_gym.sim.shapes import PAPER_SHAPES, get_shape, shape_names

TABLE_FILE = "table.md"  # the printed table, beside the records in --out

# The names below stay importable from here, where they were before the split into
# episodes.py (running), records.py, tables.py and pictures.py.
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
    trust_pickle: bool = False,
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
        trust_pickle: let the policy's folder load what only unpickling loads, which runs
            any code its author put in it (an old ``NAME_vecnormalize.pkl``; docs/trust.md).

    Raises:
        EvaluationError: a bad argument or policy, an output that exists without
            ``overwrite``, a policy that needs a pickle without ``trust_pickle``.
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
    obs_mode = obs_mode_for(policy, obs_mode)
    render = "rgb_array" if video is not None else None
    if ray is not None:  # a cluster that is not there fails now, before an output is touched
        init_ray(ray, workers if workers > 1 else None)

    tasks = [
        EpisodeTask(
            policy,
            env_id,
            shape,
            seed + i,
            config,
            obs_mode,
            max_episode_steps,
            get_shape(shape),
            trust_pickle,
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


def build_parser() -> argparse.ArgumentParser:
    """The ``ebvs-eval`` command line."""
    parser = OneLineParser(prog="ebvs-eval", description=__doc__.split("\n\n")[0])
    add = parser.add_argument
    add("--policy", default="ebvs", help=policy_help(SPEC_FORMS))
    add("--env", default=ebvs_gym.ENV_IDS[0], choices=ebvs_gym.ENV_IDS, help="the task")
    add("--episodes", type=positive_int, default=20, help="episodes per shape")
    add(
        "--shape",
        default="all",
        choices=[*shape_names(), "all"],
        help="all: the paper's three shapes in turn",
    )
    add("--seed", type=non_negative_int, default=0, help="episode i is reset with seed + i")
    add("--config", help=env_config_help("env config over the env id's"))
    add("--obs-mode", choices=OBS_MODES, help="None: the run's config.yaml's, else features")
    add("--max-episode-steps", type=positive_int, help="time limit; None: the env id's")
    add(
        "--out",
        metavar="DIR",
        default="out/eval",
        help="for episodes.json/.csv, summary.json, table.md",
    )
    add("--video", metavar="MP4", help="MP4 of the first episode")
    add("--plot", metavar="FILE", help="PNG (or PDF, SVG, ...) of the first episode's path")
    add("--overwrite", action="store_true", help="clear a past --out, replace --video, --plot")
    add_parallel_options(parser)
    add_trust_pickle_option(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    """``ebvs-eval``: parse the command line, `evaluate`, print our Table II."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not kernels_cached():  # else the bar's first episode looks stuck, its ETA absurd
        print(
            "ebvs-eval: the first run compiles the event camera's and perception's kernels "
            "(about a minute, whatever the progress bar's ETA says); later runs load them "
            "from numba's cache",
            file=sys.stderr,
        )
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
            trust_pickle=args.trust_pickle,
        )
    except (EvaluationError, ImportError, ConnectionError) as exc:
        parser.error(str(exc))
    rows = summarise(results)
    if any(r.place_error_mm is not None for r in results):
        table = format_place_table(rows)
    else:
        table = format_table(
            rows, with_paper=args.env in PAPER_ENV_IDS, time_heading=time_column(args.env)
        )
    print(table)
    out = Path(args.out)
    (out / TABLE_FILE).write_text(table + "\n")
    print(f"\ntable: {out / TABLE_FILE} (its numbers: {out / 'summary.json'})")
    print(f"per-episode results: {out / 'episodes.json'}, {out / 'episodes.csv'}")
    if args.video is not None:
        print(f"video of the first episode: {args.video}")
    if args.plot is not None:
        print(f"path of the first episode: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
