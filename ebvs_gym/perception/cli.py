"""``ebvs-perceive``: the perception layers over a recording, written to an MP4.

    ebvs-perceive RECORDING --out video.mp4 [--sensor-size W H] [--window-ms 30]
                  [--config perception.yaml] [--scale 2]

RECORDING is an ``.npz``, Event Camera Dataset ``.txt`` or ``.aedat4`` file
(:func:`ebvs_gym.events.load_events`). Each video frame shows one window of events: the event
frame (ON red, OFF blue), the SACE heat-map with its peaks, and the SAVE image with the object
corners (green), the centroid (red), each panel titled; the title bars give the time since the
recording's first event, the mode (detection or tracking) and N_switch. The video plays in
real time (one frame per window) unless ``--fps`` says otherwise.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from ebvs_gym.cli import OneLineParser, unwritable
from ebvs_gym.config import ConfigError
from ebvs_gym.events import (
    OFF_COLOUR,
    ON_COLOUR,
    EventFileError,
    SensorSizeUnknownError,
    event_image,
    load_events,
)
from ebvs_gym.perception.config import PerceptionConfig
from ebvs_gym.perception.pipeline import EventPipeline

__all__ = ["composite_frame", "main", "time_label"]

_ON, _OFF = ON_COLOUR[::-1], OFF_COLOUR[::-1]  # BGR, as OpenCV writes videos
_CORNER = (80, 255, 80)
_CENTROID = (40, 40, 255)
_WHITE = (255, 255, 255)


def time_label(time_us: int | None, start_us: int) -> str:
    """The time a frame shows: seconds since the recording's first event, ``start_us``
    (recordings stamp events in epoch or device microseconds, which tell a reader nothing)."""
    if time_us is None:
        return "t = -"
    return f"t = {(time_us - start_us) * 1e-6:.3f} s"


def _title(
    panel: np.ndarray, pieces: list[tuple[str, tuple[int, int, int]]], scale: int, right: str = ""
) -> None:
    """A grey title bar over the top of ``panel``, its text in coloured ``pieces``, and
    ``right`` at its right end."""
    font, size = cv2.FONT_HERSHEY_SIMPLEX, 0.35 * scale
    bar = panel[: 13 * scale]
    cv2.addWeighted(bar, 0.3, np.full_like(bar, 70), 0.7, 0.0, dst=bar)  # grey, also on black
    cv2.line(panel, (0, 0), (0, panel.shape[0] - 1), (110, 110, 110), 1)  # the panels' border
    baseline = 9 * scale + 1
    x = 3 * scale
    for text, colour in pieces:
        cv2.putText(panel, text, (x, baseline), font, size, colour, 1, cv2.LINE_AA)
        x += cv2.getTextSize(text, font, size, 1)[0][0]
    if right:
        width = cv2.getTextSize(right, font, size, 1)[0][0]
        org = (panel.shape[1] - width - 3 * scale, baseline)
        cv2.putText(panel, right, org, font, size, _WHITE, 1, cv2.LINE_AA)


def composite_frame(
    pipe: EventPipeline, window: np.ndarray, scale: int = 2, start_us: int = 0
) -> np.ndarray:
    """One video frame (H·scale, 3·W·scale, 3) uint8 BGR for the pipeline's current state.

    Each panel has a title naming it and its colours: the events (ON red, OFF blue), the SACE
    heat-map and the SAVE image with the corners (green rings) and the centroid (red cross);
    the time since ``start_us``, the mode (detection or tracking) and N_switch.

    Args:
        pipe: the pipeline, after processing ``window``.
        window: the events of the frame's window (for the event frame).
        scale: integer magnification of each panel.
        start_us: the time the shown time counts from, the recording's first event.
    """
    h, w = pipe.height, pipe.width
    events = event_image(window, (w, h), background=(0, 0, 0))[..., ::-1]  # BGR
    surfaces = pipe.surfaces()
    heat = cv2.applyColorMap(surfaces[1], cv2.COLORMAP_INFERNO)
    save = cv2.cvtColor(surfaces[2], cv2.COLOR_GRAY2BGR)
    panels = [
        cv2.resize(p, (w * scale, h * scale), interpolation=cv2.INTER_NEAREST)
        for p in (events, heat, save)
    ]
    corners, centroid = pipe.corners, pipe.centroid
    for x, y in corners * scale:
        for panel in panels[1:]:
            cv2.circle(panel, (round(x), round(y)), 3 * scale, _CORNER, 1)
    if centroid is not None:
        centre = tuple(round(v) for v in centroid * scale)
        for panel in panels:
            cv2.drawMarker(panel, centre, _CENTROID, cv2.MARKER_CROSS, 6 * scale, 1)
    mode = "tracking" if pipe.tracking else "detection"
    time = time_label(pipe.time_us, start_us)
    _title(
        panels[0], [("events ", _WHITE), ("ON", _ON), (" / ", _WHITE), ("OFF", _OFF)], scale, time
    )
    marks = [(", ", _WHITE), ("corners", _CORNER), (", ", _WHITE), ("centroid", _CENTROID)]
    _title(panels[1], [("SACE heat-map", _WHITE), *marks], scale)
    _title(panels[2], [("SAVE", _WHITE)], scale, f"{mode}, N_switch={pipe.n_switch}")
    return np.concatenate(panels, axis=1)


def _parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="ebvs-perceive",
        formatter_class=argparse.HelpFormatter,  # the help says the defaults itself
        description="Run the perception layers (SAE, SACE, SAVE) over an event recording and "
        "write an MP4 of the event frame, heat-map, corners and centroid.",
    )
    parser.add_argument(
        "recording", type=Path, help=".npz, .txt (Event Camera Dataset) or .aedat4 event file"
    )
    parser.add_argument("--out", type=Path, required=True, help="the MP4 to write")
    parser.add_argument(
        "--sensor-size",
        type=int,
        nargs=2,
        metavar=("W", "H"),
        help="sensor size when the file does not give it",
    )
    parser.add_argument(
        "--window-ms",
        type=float,
        default=30.0,
        help="events per video frame, in ms (default 30, the paper's)",
    )
    parser.add_argument("--config", type=Path, help="YAML overlay of PerceptionConfig")
    parser.add_argument("--scale", type=int, default=2, help="panel magnification (default 2)")
    parser.add_argument("--fps", type=float, help="video frame rate (default: real time)")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (0 on success, 2 on bad input)."""
    args = _parser().parse_args(argv)
    if args.window_ms <= 0 or args.scale < 1 or (args.fps is not None and args.fps <= 0):
        print("ebvs-perceive: --window-ms, --scale and --fps must be positive", file=sys.stderr)
        return 2
    problem = unwritable(args.out)
    if problem is not None:
        print(f"ebvs-perceive: --out {args.out}: {problem}", file=sys.stderr)
        return 2
    try:
        events, (width, height) = load_events(
            args.recording, tuple(args.sensor_size) if args.sensor_size else None
        )
        config = PerceptionConfig.from_yaml(args.config) if args.config else PerceptionConfig()
    except SensorSizeUnknownError:
        print(
            f"ebvs-perceive: {args.recording} does not give the sensor size: pass "
            "--sensor-size W H",
            file=sys.stderr,
        )
        return 2
    except (EventFileError, ConfigError) as exc:
        print(f"ebvs-perceive: {exc}", file=sys.stderr)
        return 2
    if events.size == 0:
        print(f"ebvs-perceive: {args.recording} holds no events", file=sys.stderr)
        return 2
    pipe = EventPipeline(config, width=width, height=height)
    window_us = max(1, round(args.window_ms * 1000))
    t0 = int(events["t"][0])
    ends = np.arange(t0 + window_us, int(events["t"][-1]) + window_us + 1, window_us)
    cuts = np.searchsorted(events["t"], ends, side="right")
    fps = args.fps or 1000.0 / args.window_ms
    size = (3 * width * args.scale, height * args.scale)
    writer = cv2.VideoWriter(str(args.out), cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
    if not writer.isOpened():
        print(f"ebvs-perceive: cannot write {args.out}", file=sys.stderr)
        return 2
    pipe.reset(start_us=t0)
    start = 0
    try:
        for stop, end in tqdm(
            zip(cuts, ends, strict=True), total=len(ends), unit="frame", desc=args.recording.name
        ):
            window = events[start:stop]
            pipe.process(window, until_us=int(end))
            writer.write(composite_frame(pipe, window, args.scale, start_us=t0))
            start = stop
    finally:
        writer.release()
    print(
        f"{args.out}: {len(ends)} frames, {events.size} events, "
        f"{pipe.n_corner_events} corner events, N_switch={pipe.n_switch}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
