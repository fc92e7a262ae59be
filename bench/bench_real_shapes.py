"""Perception on real recordings of shapes: the Event Camera Dataset's shapes excerpts.

    python bench/bench_real_shapes.py DIR [DIR ...] [--radius-px 5] [--repeats 5]
        [--config perception.yaml] [--marks bench/real_shapes] [--pictures docs/img]

Each DIR is a sequence directory as the Event Camera Dataset (Mueggler et al., IJRR 2017)
writes it: ``events.txt`` (``t x y p`` per line, t in seconds) and ``calib.txt`` (``fx fy cx cy
k1 k2 p1 p2 k3``) of a DAVIS240C (240 x 180). The 30,000-event excerpts of ``shapes_translation``
and ``shapes_rotation`` are in https://github.com/pbideau/Event-ST-PPP (``dataset/shapes_*/``);
their licence (CC BY-NC-SA) keeps them out of this repository: put them where you like and name
the directories. The vertices marked by hand are ours, in ``bench/real_shapes/<DIR's name>.yaml``
(``--marks`` names another folder of them).

For each sequence the paper's perception (`ebvs_gym.perception.EventPipeline`, the default
config or ``--config``'s overlay) runs over the whole excerpt, and the bench prints:

* the corners it reports at the excerpt's end against the marked vertices, which hold at that
  time (they were marked on the excerpt's last few milliseconds): one-to-one, nearest pairs
  first, within ``--radius-px``: hits, misses and mean error per shape; corners near no vertex
  are false (those on the curved shapes, which have no vertex, among them);
* the events per second it takes (CPU time, median of ``--repeats``) beside the recording's own
  rate and bench_perception's synthetic stream in the same run;
* how `ebvs_gym.perception.grouping` splits the corners into objects: each group's corners,
  whether it is closed, and the marked shapes its corners hit; and the group `select_group`
  chooses with no target and with each marked shape named.

The calibration is read and checked but not applied: the pipeline, like the paper's, works in
raw (distorted) pixels, and the marks are raw pixels too; it turns the radius into an angle.
With ``--pictures`` it writes ``real_shapes_<DIR's name>_{events,heatmap,groups}.png``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import yaml
from bench_perception import median_time, realistic_stream
from common import machine_line, warn_unless_one_core

from ebvs_gym.config import ConfigError
from ebvs_gym.events import EventFileError, event_image, load_events
from ebvs_gym.perception import EventPipeline, PerceptionConfig
from ebvs_gym.perception.config import GroupingConfig
from ebvs_gym.perception.grouping import (
    CornerGroup,
    TargetPrior,
    edge_image,
    group_corners,
    select_group,
)

SENSOR_SIZE = (240, 180)  # the DAVIS240C's, the paper's sensor
MARKS_DIR = Path(__file__).resolve().parent / "real_shapes"
SCALE = 2  # picture magnification


@dataclass(frozen=True)
class Calibration:
    """A pinhole camera with radial-tangential distortion, as ``calib.txt`` gives it."""

    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...]  # k1 k2 p1 p2 k3


def read_calibration(path: Path) -> Calibration:
    """``calib.txt``: one line of nine numbers, ``fx fy cx cy k1 k2 p1 p2 k3``.

    Raises:
        EventFileError: the file is missing or is not nine numbers with positive focal lengths.
    """
    if not path.is_file():
        raise EventFileError(f"{path}: no such file (the sequence's calibration)")
    fields = path.read_text().split()
    try:
        values = [float(v) for v in fields]
    except ValueError:
        values = []
    if len(values) != 9 or not np.all(np.isfinite(values)) or min(values[:2]) <= 0:
        raise EventFileError(
            f"{path}: expected one line 'fx fy cx cy k1 k2 p1 p2 k3' (nine numbers, focal "
            f"lengths positive), got {len(fields)} field(s)"
        )
    return Calibration(*values[:4], tuple(values[4:]))


def read_sequence(directory: Path) -> tuple[np.ndarray, Calibration]:
    """The events and calibration of one sequence directory (``events.txt``, ``calib.txt``).

    Raises:
        EventFileError: either file is missing or malformed (the message names the file, and
            for the events the line).
    """
    events, _ = load_events(directory / "events.txt", SENSOR_SIZE)
    if events.size == 0:
        raise EventFileError(f"{directory / 'events.txt'}: holds no events")
    return events, read_calibration(directory / "calib.txt")


@dataclass(frozen=True)
class Marks:
    """Vertices marked by hand (``bench/real_shapes/<sequence>.yaml``).

    Attributes:
        shapes: name -> (V, 2) vertices (x, y), raw pixels, at the excerpt's end.
        window_events: they were marked on the event image of the excerpt's last this many.
    """

    shapes: dict[str, np.ndarray]
    window_events: int


def read_marks(path: Path) -> Marks:
    """The marks file.

    Raises:
        ValueError: it is missing, lacks ``shapes`` or ``marked_on.last_events``, or a shape's
            vertices are not (V, 2) numbers.
    """
    if not path.is_file():
        raise ValueError(f"{path}: no marks for this sequence (<marks folder>/<name>.yaml)")
    data = yaml.safe_load(path.read_text()) or {}
    try:
        window = int(data["marked_on"]["last_events"])
        raw = data["shapes"]
    except (KeyError, TypeError):
        raise ValueError(f"{path}: needs 'shapes' and 'marked_on: {{last_events: N}}'") from None
    shapes = {}
    for name, vertices in raw.items():
        points = np.asarray(vertices, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0:
            raise ValueError(f"{path}: shape {name!r} needs a list of [x, y] vertices")
        shapes[name] = points
    return Marks(shapes, window)


@dataclass(frozen=True)
class Match:
    """Found corners against marked vertices.

    Attributes:
        hits: shape -> vertices with a corner within the radius.
        errors: shape -> those corners' distances (px).
        totals: shape -> vertices marked.
        n_false: corners near no vertex (each corner matches at most one vertex).
        owner: for each corner, the shape whose vertex it matched, or None.
    """

    hits: dict[str, int]
    errors: dict[str, list[float]]
    totals: dict[str, int]
    n_false: int
    owner: list[str | None]


def match_corners(corners: np.ndarray, shapes: dict[str, np.ndarray], radius_px: float) -> Match:
    """Pair corners with marked vertices one to one, nearest pairs first, within the radius."""
    names = [n for n, vertices in shapes.items() for _ in vertices]
    vertices = np.concatenate(list(shapes.values())) if shapes else np.empty((0, 2))
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    distance = np.hypot(*(corners[:, None] - vertices[None]).transpose(2, 0, 1))
    hits = {n: 0 for n in shapes}
    errors: dict[str, list[float]] = {n: [] for n in shapes}
    owner: list[str | None] = [None] * len(corners)
    used = np.zeros(len(vertices), bool)
    for flat in np.argsort(distance, axis=None, kind="stable"):
        i, j = np.unravel_index(flat, distance.shape)
        if distance[i, j] > radius_px:
            break
        if owner[i] is None and not used[j]:
            owner[i], used[j] = names[j], True
            hits[names[j]] += 1
            errors[names[j]].append(float(distance[i, j]))
    totals = {n: len(v) for n, v in shapes.items()}
    return Match(hits, errors, totals, sum(o is None for o in owner), owner)


def match_table(match: Match) -> str:
    """A Markdown table of the match: per shape, then all together."""
    lines = [
        "| shape | vertices | hits | misses | mean error px |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    rows = [(s, match.totals[s], match.hits[s], match.errors[s]) for s in match.totals]
    every = [e for errors in match.errors.values() for e in errors]
    rows.append(("all", sum(match.totals.values()), sum(match.hits.values()), every))
    for shape, total, hits, errors in rows:
        mean = f"{np.mean(errors):.2f}" if errors else "-"
        lines.append(f"| {shape} | {total} | {hits} | {total - hits} | {mean} |")
    lines.append(f"\nfalse corners (near no marked vertex): {match.n_false}")
    return "\n".join(lines)


def run_pipeline(events: np.ndarray, config: PerceptionConfig) -> EventPipeline:
    """The pipeline after the whole excerpt in one call (it is chunk-invariant)."""
    pipe = EventPipeline(config, *SENSOR_SIZE)
    pipe.process(events)
    return pipe


def events_per_second(events: np.ndarray, config: PerceptionConfig, repeats: int) -> float:
    """Events per CPU second of the pipeline over ``events`` (median of ``repeats``)."""
    pipe = EventPipeline(config, *SENSOR_SIZE)

    def run() -> None:
        pipe.reset()
        pipe.process(events)

    return events.size / median_time(run, repeats)


def groups_of(pipe: EventPipeline, window_us: int) -> list[CornerGroup]:
    """The pipeline's corners grouped over the edges of the last ``window_us``."""
    edges = edge_image(pipe.sae.latest, pipe.time_us, window_us)
    return group_corners(pipe.corners, edges, pipe.config.grouping)


def _hits_of(group: CornerGroup, match: Match) -> str:
    """The marked shapes a group's corners hit, and how many of each: "triangle 3, star 1"."""
    hit = [match.owner[i] for i in group.index if match.owner[i] is not None]
    return ", ".join(f"{s} {hit.count(s)}" for s in dict.fromkeys(hit)) or "-"


def groups_table(groups: list[CornerGroup], match: Match) -> str:
    """A Markdown table of the groups and the marked shapes their corners hit."""
    lines = [
        "| group | corners | centre px | size px | closed | marked vertices hit |",
        "| ---: | ---: | --- | ---: | --- | --- |",
    ]
    for k, group in enumerate(groups):
        centre = f"({group.centre[0]:.0f}, {group.centre[1]:.0f})"
        lines.append(
            f"| {k} | {len(group.corners)} | {centre} | {group.size_px:.1f} | "
            f"{'yes' if group.closed else 'no'} | {_hits_of(group, match)} |"
        )
    return "\n".join(lines)


def marked_prior(vertices: np.ndarray) -> TargetPrior:
    """What a robot would know of a marked shape: its vertex count and its size in the image
    (the largest distance of a vertex from their mean, as `CornerGroup.size_px`)."""
    size = float(np.hypot(*(vertices - vertices.mean(axis=0)).T).max())
    return TargetPrior(len(vertices), (size, size))


def choices_table(
    groups: list[CornerGroup], match: Match, marks: Marks, config: GroupingConfig
) -> str:
    """A Markdown table of the group `select_group` chooses with no target (the nearest the
    view's centre) and with each marked shape of three or more vertices named."""
    lines = ["| target | chosen group | its marked vertices hit |", "| --- | ---: | --- |"]
    named = {n: marked_prior(v) for n, v in marks.shapes.items() if len(v) >= 3}
    for name, target in {"none (nearest the centre)": None, **named}.items():
        chosen = select_group(
            groups,
            ((SENSOR_SIZE[0] - 1) / 2, (SENSOR_SIZE[1] - 1) / 2),
            target,
            reject_open=config.reject_open,
            size_tolerance=config.size_tolerance,
        )
        if chosen is None:
            lines.append(f"| {name} | - | - |")
            continue
        k = next(i for i, g in enumerate(groups) if g is chosen)
        lines.append(f"| {name} | {k} | {_hits_of(chosen, match)} |")
    return "\n".join(lines)


# -- pictures ----------------------------------------------------------------------------------
_GROUP_COLOURS = [  # BGR, distinct on white and on the event colours
    (0, 140, 0),
    (200, 0, 200),
    (0, 130, 230),
    (140, 90, 0),
    (0, 0, 170),
    (160, 160, 0),
    (90, 0, 140),
    (60, 60, 60),
]


def _enlarge(image: np.ndarray) -> np.ndarray:
    h, w = image.shape[:2]
    return cv2.resize(image, (w * SCALE, h * SCALE), interpolation=cv2.INTER_NEAREST)


def _at(point: np.ndarray) -> tuple[int, int]:
    """A pixel's centre in the enlarged picture."""
    return tuple(round((v + 0.5) * SCALE) for v in point)


def _mark_vertices(image: np.ndarray, shapes: dict[str, np.ndarray]) -> None:
    for vertices in shapes.values():
        for v in vertices:
            cv2.drawMarker(image, _at(v), (0, 0, 0), cv2.MARKER_CROSS, 4 * SCALE, 1)


def _faded_events(window: np.ndarray) -> np.ndarray:
    image = event_image(window, SENSOR_SIZE)[..., ::-1]  # BGR
    return _enlarge(cv2.addWeighted(image, 0.35, np.full_like(image, 255), 0.65, 0.0))


def write_pictures(
    prefix: Path, pipe: EventPipeline, window: np.ndarray, marks: Marks, groups: list[CornerGroup]
) -> list[Path]:
    """The event image of the marking window with the marks (black crosses), the heat-map with
    the corners found (green rings), and the groups over the faded event image (each group a
    colour, its hull thick when closed, thin when open; the marks on top); PNGs
    ``prefix_*.png``."""
    events = _enlarge(event_image(window, SENSOR_SIZE)[..., ::-1])
    _mark_vertices(events, marks.shapes)
    heat = _enlarge(cv2.applyColorMap(pipe.surfaces()[1], cv2.COLORMAP_INFERNO))
    for corner in pipe.corners:
        cv2.circle(heat, _at(corner), 3 * SCALE, (80, 255, 80), 1, cv2.LINE_AA)
    grouped = _faded_events(window)
    for k, group in enumerate(groups):
        colour = _GROUP_COLOURS[k % len(_GROUP_COLOURS)]
        hull = cv2.convexHull(group.corners.astype(np.float32)).reshape(-1, 2)
        if len(hull) >= 2:
            points = np.array([_at(p) for p in hull], np.int32)
            cv2.polylines(grouped, [points], True, colour, 2 if group.closed else 1, cv2.LINE_AA)
        for corner in group.corners:
            cv2.circle(grouped, _at(corner), 2 * SCALE, colour, -1, cv2.LINE_AA)
    _mark_vertices(grouped, marks.shapes)
    paths = []
    for name, image in (("events", events), ("heatmap", heat), ("groups", grouped)):
        path = Path(f"{prefix}_{name}.png")
        cv2.imwrite(str(path), image, [cv2.IMWRITE_PNG_COMPRESSION, 9])
        paths.append(path)
    return paths


# -- the report --------------------------------------------------------------------------------
def report(
    name: str,
    sequence: tuple[np.ndarray, Calibration, Marks],
    config: PerceptionConfig,
    radius_px: float,
    repeats: int,
    pictures: Path | None,
) -> None:
    """Print one sequence's figures; with ``pictures``, write its pictures there (the groups
    over the marking window's edges)."""
    events, calib, marks = sequence
    span_s = (events["t"][-1] - events["t"][0]) * 1e-6
    print(f"\n## {name}\n")
    print(
        f"{events.size} events over {span_s * 1e3:.1f} ms ({events.size / span_s / 1e6:.2f} M "
        f"events/s recorded); calibration fx={calib.fx:.1f} fy={calib.fy:.1f} px, "
        f"k1={calib.distortion[0]:.3f} (not applied: raw pixels; {radius_px:g} px = "
        f"{np.degrees(radius_px / calib.fx):.2f} deg at the centre)"
    )
    pipe = run_pipeline(events, config)
    match = match_corners(pipe.corners, marks.shapes, radius_px)
    print(
        f"\ncorners at the excerpt's end: {len(pipe.corners)} ({pipe.n_filtered_events} events "
        f"filtered, {pipe.n_corner_events} corner events, mode "
        f"{'tracking' if pipe.tracking else 'detection'}); matched within {radius_px:g} px:\n"
    )
    print(match_table(match))
    window = events[-marks.window_events :]
    marking_us = int(window["t"][-1] - window["t"][0])
    for label, window_us in (
        ("the default", config.grouping.edge_window_us),
        ("the marking window's", marking_us),
    ):
        groups = groups_of(pipe, window_us)
        print(f"\ngroups over the edges of {label} {window_us / 1e3:.1f} ms: {len(groups)}\n")
        print(groups_table(groups, match))
        print("\nthe group chosen (closed before open, then by the target):\n")
        print(choices_table(groups, match, marks, config.grouping))
    rate = events_per_second(events, config, repeats)
    print(
        f"\npipeline: {rate / 1e6:.2f} M events/s (CPU, median of {repeats}), "
        f"{rate / (events.size / span_s):.1f}x the recording's rate"
    )
    if pictures is not None:
        for path in write_pictures(pictures / f"real_shapes_{name}", pipe, window, marks, groups):
            print(f"wrote {path} ({path.stat().st_size / 1e3:.0f} kB)")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directories", type=Path, nargs="+", metavar="DIR")
    parser.add_argument("--radius-px", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--config", type=Path, help="YAML overlay of PerceptionConfig")
    parser.add_argument(
        "--marks", type=Path, default=MARKS_DIR, help="folder of <sequence>.yaml marks"
    )
    parser.add_argument("--pictures", type=Path, help="folder to write the PNGs to")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.radius_px <= 0:
        parser.error("--repeats must be at least 1 and --radius-px positive")
    try:
        config = PerceptionConfig.from_yaml(args.config) if args.config else PerceptionConfig()
    except ConfigError as exc:
        raise SystemExit(f"bench_real_shapes: {exc}") from None
    sequences = {}
    for directory in args.directories:
        try:  # all read before any is timed: a missing or malformed file fails at once
            events, calib = read_sequence(directory)
            sequences[directory.name] = (
                events,
                calib,
                read_marks(args.marks / f"{directory.name}.yaml"),
            )
        except (EventFileError, ValueError) as exc:
            raise SystemExit(f"bench_real_shapes: {exc}") from None
    print(machine_line())
    warn_unless_one_core()
    synthetic = realistic_stream()
    rate = events_per_second(synthetic, config, args.repeats)
    print(
        f"reference: the pipeline on bench_perception's synthetic stream: {rate / 1e6:.2f} M "
        f"events/s (CPU, median of {args.repeats}; {synthetic.size} events)"
    )
    for name, sequence in sequences.items():
        report(name, sequence, config, args.radius_px, args.repeats, args.pictures)


if __name__ == "__main__":
    main()
