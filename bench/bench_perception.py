"""Perception throughput and detector accuracy on synthetic polygon streams.

Run on one core::

    LP_NUM_THREADS=1 NUMBA_NUM_THREADS=1 taskset -c 0 python bench/bench_perception.py

Prints medians of several repeats: eHarris and luvHarris alone (events per second), luvHarris at
the sensor's bandwidth, the whole pipeline (filter, detector, heat-map, tracking, SAVE) on a
realistic stream in env-step chunks (20 ms), ``surfaces()``, the outline's corners
(``outline.enabled``) against none on one stream, the object grouping (``grouping.enabled``)
against none on a scene of two polygons and texture, and the accuracy of both detectors
on the same streams. Times are CPU time of this process (``time.process_time``): on a shared
machine wall time also counts other processes' turns on the core.

luvHarris refreshes its score map every ``refresh_period_us`` of event time (10 ms), whatever
the event rate: on the ~0.1-0.3 M events/s streams here a refresh is paid per few thousand
events, at the DAVIS240C's 12 M events/s per 120 k. The bandwidth figure replays the realistic
stream (noise included, unfiltered) with its timestamps compressed to 12 M events per second of
event time, so each event carries the refresh cost it would carry at that rate.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ebvs_gym.perception import EventPipeline, PerceptionConfig
from ebvs_gym.perception.eharris import EHarrisDetector
from ebvs_gym.perception.grouping import TargetPrior, edge_image, group_corners, select_group
from ebvs_gym.perception.luvharris import LuvHarrisDetector
from ebvs_gym.testing import (
    SHAPES,
    Trajectory,
    add_noise,
    chunks,
    image_motion,
    polygon_case,
    polygon_events,
    regular_polygon,
    scene_events,
    texture_strokes,
)

CHUNK_US = 20_000  # one env step
SENSOR_RATE_EV_PER_S = 12e6  # the DAVIS240C's bandwidth (the paper, Section III-A)


def realistic_stream(seed: int = 0, duration_s: float = 2.0) -> np.ndarray:
    """Three polygons moving and turning at 50-100 px/s, with v2e "noisy" shot noise and hot
    pixels."""
    templates = [
        regular_polygon(3, 25, 0.2),
        regular_polygon(4, 22, 0.5),
        regular_polygon(5, 20, 0.1),
    ]
    trajectories = [
        Trajectory((50, 50), (60.0, 25.0), 0.8),
        Trajectory((180, 60), (-50.0, 40.0), -1.0),
        Trajectory((110, 140), (70.0, -45.0), 0.5),
    ]
    clean = polygon_events(templates, trajectories, duration_s)
    rng = np.random.default_rng(seed)
    hot = np.stack([rng.integers(0, 240, 4), rng.integers(0, 180, 4)], axis=1)
    return add_noise(
        clean, rng, shot_rate_hz=5.0, hot_pixels=hot, t_range_us=(0, int(duration_s * 1e6))
    )


def at_rate(events: np.ndarray, rate_ev_per_s: float) -> np.ndarray:
    """A copy of the events with time scaled about the first so that they arrive at
    ``rate_ev_per_s`` per second of event time; order and pixels are kept."""
    out = events.copy()
    t0, span_us = out["t"][0], out["t"][-1] - out["t"][0]
    new_span_us = events.size / rate_ev_per_s * 1e6
    out["t"] = t0 + ((out["t"] - t0) * (new_span_us / span_us)).astype(np.int64)
    return out


def median_time(fn, repeats: int) -> float:
    """Median CPU seconds of ``fn`` over ``repeats`` runs, after one warm-up run."""
    fn()  # compile and warm the caches
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return float(np.median(times))


def bench_detectors(events: np.ndarray, repeats: int) -> None:
    detectors = PerceptionConfig().detector
    period_us = detectors.luvharris.refresh_period_us
    span_s = (events["t"][-1] - events["t"][0]) * 1e-6
    cases = (
        ("eharris", EHarrisDetector(detectors.eharris, 240, 180)),
        ("luvharris", LuvHarrisDetector(detectors.luvharris, 240, 180)),
        # The per-event path alone: TOS update and look-up, one score map for the whole run.
        (
            "luvharris per-event path",
            LuvHarrisDetector(detectors.luvharris.replace(refresh_period_us=1_000_000), 240, 180),
        ),
    )
    for name, det in cases:

        def run(det=det):
            det.reset()
            det.detect(events)

        t = median_time(run, repeats)
        refreshes = (
            f", {det.n_refreshes} score-map refreshes" if isinstance(det, LuvHarrisDetector) else ""
        )
        print(
            f"{name:25s} alone: {events.size / t / 1e6:6.2f} M events/s "
            f"({events.size} events over {span_s:.1f} s{refreshes}, median of {repeats})"
        )
    det = LuvHarrisDetector(detectors.luvharris, 240, 180)
    det.detect(events)
    refresh = median_time(det.refresh_all, repeats * 20)
    print(
        f"luvharris score-map refresh (full frame): {refresh * 1e6:.0f} us, every "
        f"{period_us / 1000:.0f} ms of event time: {refresh * 1e6 / period_us * 100:.1f} % of "
        f"a core in real time, {refresh * 1e9 / (SENSOR_RATE_EV_PER_S * period_us * 1e-6):.1f} "
        "ns per event at 12 M events/s"
    )


def bench_sensor_bandwidth(events: np.ndarray, repeats: int) -> None:
    """luvHarris on ``events`` replayed at the sensor's bandwidth, refreshes included."""
    fast = at_rate(events, SENSOR_RATE_EV_PER_S)
    det = LuvHarrisDetector(PerceptionConfig().detector.luvharris, 240, 180)

    def run():
        det.reset()
        det.detect(fast)

    t = median_time(run, repeats * 4)
    span_ms = (fast["t"][-1] - fast["t"][0]) * 1e-3
    print(
        f"luvharris at 12 M events/s of event time: {fast.size / t / 1e6:6.2f} M events/s "
        f"(realistic stream incl. noise, unfiltered, time compressed: {fast.size} events over "
        f"{span_ms:.1f} ms, {det.n_refreshes} score-map refreshes, one every "
        f"{det.config.refresh_period_us / 1000:.0f} ms of event time; median of {repeats * 4})"
    )


def bench_pipeline(events: np.ndarray, repeats: int) -> None:
    ends = np.arange(CHUNK_US, int(events["t"][-1]) + CHUNK_US, CHUNK_US)
    cuts = np.searchsorted(events["t"], ends, side="right")
    for name in ("eharris", "luvharris"):
        pipe = EventPipeline(PerceptionConfig().merged({"detector": {"name": name}}))

        def run(pipe=pipe):
            pipe.reset()
            start = 0
            for stop, end in zip(cuts, ends, strict=True):
                pipe.process(events[start:stop], until_us=int(end))
                start = stop

        t = median_time(run, repeats)
        print(
            f"{name:10s} pipeline, 20 ms chunks: {events.size / t / 1e6:6.2f} M events/s "
            f"({events.size} events incl. noise, {pipe.n_filtered_events} filtered, "
            f"{pipe.n_corner_events} corner events)"
        )
    ts = []
    for _ in range(300):
        t0 = time.perf_counter()
        pipe.surfaces()
        ts.append(time.perf_counter() - t0)
    print(f"surfaces() 240 x 180: {np.median(ts) * 1e3:.3f} ms (median of 300)")


def bench_outline(repeats: int) -> None:
    """The outline's cost: a hexagon at 150 px/s in 20 ms chunks with the motion hint, the
    corners read after every chunk (as the env does), with and without ``outline.enabled``."""
    template = regular_polygon(6, 30.0, 0.3)
    trajectory = Trajectory((70.0, 90.0), (150.0, 20.0))
    events = polygon_events(template, trajectory, 0.66)
    aware = PerceptionConfig().merged({"tracking": {"velocity_aware": True}})
    times, reported = {}, {}
    for enabled in (False, True):
        pipe = EventPipeline(aware.merged({"outline": {"enabled": enabled}}))

        def run(pipe=pipe, enabled=enabled):
            pipe.reset()
            reported[enabled] = []
            for chunk, t in chunks(events, CHUNK_US, 660_000):
                pipe.process(chunk, until_us=t, motion=image_motion(trajectory, t * 1e-6))
                reported[enabled].append(len(pipe.corners))

        times[enabled] = median_time(run, repeats) / (660_000 // CHUNK_US)
    print(
        f"pipeline + corners per 20 ms chunk, hexagon at 150 px/s: {times[False] * 1e3:.2f} ms, "
        f"with the outline {times[True] * 1e3:.2f} ms ({times[True] / times[False]:.2f}x); "
        f"corners at the end {reported[False][-1]} / {reported[True][-1]} of 6"
    )


def bench_grouping(repeats: int) -> None:
    """The grouping's cost: a triangle, a square and six texture strokes under a camera moving
    at 50 px/s, in 20 ms chunks, the corners read after every chunk (as the env does), with and
    without ``grouping.enabled`` (the square named); and one grouping and choice alone on the
    final heat-map's peaks (what each centroid update pays, every 10 ms)."""
    triangle = regular_polygon(3, 25.0, 0.3) + np.array([70.0, 90.0])
    square = regular_polygon(4, 32.0, 0.1) + np.array([165.0, 95.0])
    strokes = texture_strokes(np.random.default_rng(0), 6, avoid=[triangle, square])
    events = scene_events([triangle, square, *strokes], (20.3, 45.7), 1.0)
    times, reported = {}, {}
    for enabled in (False, True):
        pipe = EventPipeline(PerceptionConfig().merged({"grouping": {"enabled": enabled}}))
        pipe.set_target(TargetPrior(4, (28.0, 36.0)))

        def run(pipe=pipe, enabled=enabled):
            pipe.reset()
            reported[enabled] = []
            for chunk, t in chunks(events, CHUNK_US, 1_000_000):
                pipe.process(chunk, until_us=t)
                reported[enabled].append(len(pipe.corners))

        times[enabled] = median_time(run, repeats) / (1_000_000 // CHUNK_US)
    config = pipe.config.grouping
    peaks = pipe.heatmap.peaks(pipe.time_us)[0]

    def choose():
        for _ in range(100):
            edges = edge_image(pipe.sae.latest, pipe.time_us, config.edge_window_us)
            groups = group_corners(peaks, edges, config)
            select_group(groups, (119.5, 89.5), pipe.target, reject_open=True)

    alone = median_time(choose, repeats) / 100
    print(
        f"pipeline + corners per 20 ms chunk, two polygons and texture: {times[False] * 1e3:.2f} "
        f"ms, with the grouping {times[True] * 1e3:.2f} ms ({times[True] / times[False]:.2f}x); "
        f"corners at the end {reported[False][-1]} / {reported[True][-1]} (the square's 4); "
        f"one grouping and choice of {len(peaks)} peaks {alone * 1e3:.3f} ms"
    )


def accuracy() -> None:
    print("\naccuracy on the test streams (50 px/s, with the motion hint; errors in px):")
    print(
        f"{'case':22s} {'detector':9s} {'events <=2px':>12s} {'ev. median':>10s} "
        f"{'corner err':>10s} {'p95':>5s} {'centroid max':>12s} {'precision':>9s}"
    )
    detectors = PerceptionConfig().detector
    for shape in SHAPES:
        for motion in ("translation", "rotation"):
            template, traj, duration = polygon_case(shape, motion)
            events = polygon_events(template, traj, duration)
            t_eval = 0.5 if motion == "translation" else 1.25
            for name in ("eharris", "luvharris"):
                det = (
                    EHarrisDetector(detectors.eharris, 240, 180)
                    if name == "eharris"
                    else LuvHarrisDetector(detectors.luvharris, 240, 180)
                )
                is_corner, pos = det.detect(events)
                truth = np.array(
                    [traj.vertices(template, t * 1e-6) for t in events["t"][is_corner]]
                )
                ev_err = np.hypot(*(pos[:, None, :] - truth).transpose(2, 0, 1)).min(axis=1)
                pipe = EventPipeline(PerceptionConfig().merged({"detector": {"name": name}}))
                errs, cerrs, good, reported = [], [], 0, 0
                for chunk, end in chunks(events, CHUNK_US, int(duration * 1e6)):
                    pipe.process(
                        chunk, until_us=end, motion=image_motion(traj, (end - CHUNK_US) * 1e-6)
                    )
                    if end < t_eval * 1e6 or not len(pipe.corners):
                        continue
                    vert, corners = traj.vertices(template, end * 1e-6), pipe.corners
                    d = np.hypot(*(corners[:, None, :] - vert[None]).transpose(2, 0, 1))
                    errs.extend(d.min(axis=0))
                    good += int((d.min(axis=1) <= 2.0).sum())
                    reported += len(corners)
                    cerrs.append(np.hypot(*(corners.mean(axis=0) - vert.mean(axis=0))))
                print(
                    f"{shape + ' ' + motion:22s} {name:9s} {np.mean(ev_err <= 2) * 100:11.0f}% "
                    f"{np.median(ev_err):10.2f} {np.mean(errs):10.2f} "
                    f"{np.percentile(errs, 95):5.2f} {np.max(cerrs):12.2f} "
                    f"{good / max(reported, 1) * 100:8.0f}%"
                )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-accuracy", action="store_true")
    args = parser.parse_args()
    noisy = realistic_stream()
    clean_templates = [regular_polygon(n, 30, 0.3) for n in (3, 4, 5)]
    clean = polygon_events(
        clean_templates,
        [
            Trajectory((60, 60), (60.0, 20.0)),
            Trajectory((170, 60), (-40.0, 50.0), 1.0),
            Trajectory((120, 130), (50.0, -40.0), -0.8),
        ],
        2.0,
    )
    bench_detectors(clean, args.repeats)
    bench_sensor_bandwidth(noisy, args.repeats)
    bench_pipeline(noisy, args.repeats)
    bench_outline(args.repeats)
    bench_grouping(args.repeats)
    if not args.no_accuracy:
        accuracy()


if __name__ == "__main__":
    main()
