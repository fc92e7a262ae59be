"""Perception on synthetic polygon streams with known vertices: accuracy, speed, noise."""

import numpy as np
import pytest

from ebvs_gym.events import empty_events
from ebvs_gym.perception import EventPipeline, ImageMotion, PerceptionConfig
from ebvs_gym.perception.eharris import EHarrisDetector
from ebvs_gym.testing import (
    BALANCED_DIRECTIONS_DEG,
    SHAPES,
    Trajectory,
    add_noise,
    chunks,
    image_motion,
    polygon_case,
    polygon_events,
    regular_polygon,
)

HOT_PIXELS = np.array([[60, 50], [150, 120], [110, 95], [121, 91]])


def run_and_score(pipe, events, template, traj, duration_s, t_eval_s, hint=True):
    """Feed 20 ms chunks; from ``t_eval_s`` on compare the corners with the true vertices.

    Returns the nearest-corner distance of every vertex at every step, the centroid errors,
    and the fraction of reported corners within 2 px of a vertex (precision).
    """
    vertex_err, centroid_err, good, reported = [], [], 0, 0
    for chunk, t in chunks(events, 20_000, int(duration_s * 1e6)):
        motion = image_motion(traj, (t - 20_000) * 1e-6) if hint else None
        pipe.process(chunk, until_us=t, motion=motion)
        if t < t_eval_s * 1e6:
            continue
        truth, corners = traj.vertices(template, t * 1e-6), pipe.corners
        assert len(corners), f"no corners at t={t} us"
        d = np.hypot(*(corners[:, None, :] - truth[None]).transpose(2, 0, 1))
        vertex_err.extend(d.min(axis=0))
        good += int((d.min(axis=1) <= 2.0).sum())
        reported += len(corners)
        centroid_err.append(np.hypot(*(corners.mean(axis=0) - truth.mean(axis=0))))
    return np.array(vertex_err), np.array(centroid_err), good / reported


@pytest.mark.parametrize("motion", ["translation", "rotation"])
@pytest.mark.parametrize("shape", list(SHAPES))
def test_corners_and_centroid_at_50_px_per_s(shape, motion):
    template, traj, duration = polygon_case(shape, motion, speed_px_per_s=50.0)
    events = polygon_events(template, traj, duration)
    pipe = EventPipeline()
    # Rotation is judged after its first 0.75 s: eHarris needs the SAE swept once around.
    t_eval = 0.5 if motion == "translation" else 1.25
    vertex_err, centroid_err, precision = run_and_score(
        pipe, events, template, traj, duration, t_eval
    )
    assert np.percentile(vertex_err, 95) <= 2.0 and vertex_err.max() <= 3.0
    assert centroid_err.max() <= 1.5
    assert precision >= 0.95
    assert pipe.n_switch == 0 and pipe.tracking


def test_without_a_hint_one_peak_per_corner_at_50_px_per_s():
    cfg = PerceptionConfig().merged({"tracking": {"enabled": False}})
    for shape in SHAPES:
        template, traj, duration = polygon_case(shape, "translation", speed_px_per_s=50.0)
        events = polygon_events(template, traj, duration)
        pipe = EventPipeline(cfg)
        for chunk, t in chunks(events, 20_000, int(duration * 1e6)):
            pipe.process(chunk, until_us=t)
            if t < 500_000:
                continue
            truth = traj.vertices(template, t * 1e-6)
            d = np.hypot(*(pipe.corners[:, None, :] - truth[None]).transpose(2, 0, 1))
            assert d.shape == (len(truth), len(truth)), (shape, t)  # as many peaks as corners
            assert (d.min(axis=0) < 4.0).all() and (d.min(axis=1) < 4.0).all(), (shape, t)


@pytest.mark.parametrize("shape", list(SHAPES))
def test_motion_hint_at_200_px_per_s(shape):
    template = regular_polygon(SHAPES[shape], 25, 0.3)
    a = np.deg2rad(BALANCED_DIRECTIONS_DEG[shape])
    v = (200 * np.cos(a), 200 * np.sin(a))
    traj = Trajectory((120 - 0.2 * v[0], 90 - 0.2 * v[1]), v)
    events = polygon_events(template, traj, 0.4)
    cfg = PerceptionConfig().merged({"tracking": {"enabled": False}})
    errors = {}
    for hint in (True, False):
        pipe = EventPipeline(cfg)
        errs = []
        for chunk, t in chunks(events, 10_000, 400_000):
            pipe.process(chunk, until_us=t, motion=ImageMotion(v) if hint else None)
            if t < 150_000:
                continue
            truth = traj.vertices(template, t * 1e-6)
            d = np.hypot(*(pipe.corners[:, None, :] - truth[None]).transpose(2, 0, 1))
            if hint:  # exactly one peak per corner, close to it
                assert d.shape == (len(truth), len(truth)), t
                assert (d.min(axis=1) < 2.0).all(), t
            errs.append(d.min(axis=0).mean() if d.size else np.inf)
        errors[hint] = np.mean(errs)
    assert errors[True] <= 1.2
    assert errors[False] > errors[True] + 0.8  # without it the peaks trail the corners


def _corner_events_per_vertex(template, angle_deg, speed=50.0, duration=1.0):
    d = np.deg2rad(angle_deg)
    v = (speed * np.cos(d), speed * np.sin(d))
    traj = Trajectory((120 - 0.5 * duration * v[0], 90 - 0.5 * duration * v[1]), v)
    events = polygon_events(template, traj, duration)
    is_corner, pos = EHarrisDetector(PerceptionConfig().detector.eharris, 240, 180).detect(events)
    truth = np.array([traj.vertices(template, t * 1e-6) for t in events["t"][is_corner]])
    d = np.hypot(*(pos[:, None, :] - truth).transpose(2, 0, 1))
    near = d.min(axis=1) < 3.0
    # Events on the middle of the edge from vertex 0 to vertex 1.
    ends = np.array([traj.vertices(template, t * 1e-6)[:2] for t in events["t"]])
    mid, along = ends.mean(axis=1), ends[:, 1] - ends[:, 0]
    rel = np.stack([events["x"], events["y"]], axis=1) - mid
    unit = along / np.linalg.norm(along, axis=1)[:, None]
    across = unit[:, 0] * rel[:, 1] - unit[:, 1] * rel[:, 0]
    on_edge = (np.abs(across) <= 1.5) & (np.abs((unit * rel).sum(axis=1)) <= 10)
    return np.bincount(d.argmin(axis=1)[near], minlength=len(template)), int(on_edge.sum())


def test_an_edge_parallel_to_the_motion_fires_no_events_and_its_corners_fewer():
    template = regular_polygon(5, 30, np.deg2rad(54.0))  # the edge 0-1 is horizontal
    assert template[0, 1] == pytest.approx(template[1, 1])
    parallel, edge_parallel = _corner_events_per_vertex(template, 0.0)
    across, edge_across = _corner_events_per_vertex(template, 90.0)
    assert edge_parallel == 0 and edge_across > 1000
    # Its corners are left as the line ends of their other edges: fewer corner events.
    assert parallel[:2].sum() < 0.92 * across[:2].sum()


def test_noise_and_hot_pixels_are_filtered():
    rng = np.random.default_rng(7)
    for shape, motion in (("square", "translation"), ("pentagon", "rotation")):
        template, traj, duration = polygon_case(shape, motion)
        clean = polygon_events(template, traj, duration)
        events = add_noise(
            clean, rng, shot_rate_hz=5.0, hot_pixels=HOT_PIXELS, t_range_us=(0, int(duration * 1e6))
        )
        pipe = EventPipeline()
        t_eval = 0.5 if motion == "translation" else 1.25
        vertex_err, centroid_err, precision = run_and_score(
            pipe, events, template, traj, duration, t_eval
        )
        assert np.percentile(vertex_err, 95) <= 2.0 and centroid_err.max() <= 1.5, shape
        assert precision >= 0.95 and pipe.n_switch == 0, shape
        assert pipe.n_filtered_events > 0.9 * (events.size - clean.size)


def test_without_the_filter_noise_alone_makes_corners():
    rng = np.random.default_rng(8)
    noise = add_noise(
        empty_events(), rng, shot_rate_hz=5.0, hot_pixels=HOT_PIXELS, t_range_us=(0, 2_500_000)
    )
    peaks = {}
    for enabled in (True, False):
        pipe = EventPipeline(PerceptionConfig().merged({"filter": {"enabled": enabled}}))
        pipe.process(noise, until_us=2_500_000)
        peaks[enabled] = (len(pipe.corners), pipe.n_corner_events)
    assert peaks[True] == (0, 0)
    assert peaks[False][0] >= 20 and peaks[False][1] > 1000


def test_the_corners_a_motion_silences_are_those_across_it_and_straight_behind():
    from ebvs_gym.perception.tracking import expected_silent, motion_heading

    triangle = regular_polygon(3, 30.0)  # a vertex pointing along +x
    order = np.random.default_rng(0).permutation(3)
    heading = motion_heading(triangle[order], np.tile([50.0, 0.0], (3, 1)))
    np.testing.assert_allclose(heading[np.argsort(order)], [1.0, -0.5, -0.5], atol=1e-9)
    assert not expected_silent(triangle, np.tile([50.0, 0.0], (3, 1)), 0.35, -0.85).any()
    # The pentagon of the measurements: moving along +x its corner at 89 deg heads across;
    # moving up (-y) that corner trails straight behind. Both fired under a fifth of the
    # median corner's events (bench/bench_corner_recall.py's streams).
    pentagon = regular_polygon(5, 30.0, 0.3)
    for velocity in ([60.0, 0.0], [0.0, -60.0]):
        silent = expected_silent(pentagon, np.tile(velocity, (5, 1)), 0.35, -0.85)
        assert silent[1], velocity
    assert (motion_heading(triangle, np.zeros((3, 2))) == 1.0).all()  # no motion
    assert (motion_heading(triangle[:2], np.ones((2, 2))) == 1.0).all()  # no polygon


def test_velocity_aware_tracking_keeps_the_corner_a_turn_of_motion_silences():
    """Tracking a pentagon, the motion turns so that one corner has a leading and a trailing
    edge: it stops firing. The paper's check reverts to detection and loses it; the
    velocity-aware check expects the silence and carries the corner along."""
    template = regular_polygon(5, 30.0, 0.3)
    a = np.deg2rad(BALANCED_DIRECTIONS_DEG["pentagon"])
    traj = Trajectory(
        (70.0, 60.0), (50 * np.cos(a), 50 * np.sin(a)), phases=((0.8, (60.0, 0.0), 0.0),)
    )
    events = polygon_events(template, traj, 2.0)
    outcome = {}
    for aware in (False, True):
        pipe = EventPipeline(PerceptionConfig().merged({"tracking": {"velocity_aware": aware}}))
        for chunk, t in chunks(events, 20_000, 2_000_000):
            pipe.process(chunk, until_us=t, motion=image_motion(traj, (t - 20_000) * 1e-6))
        d = np.hypot(
            *(pipe.corners[:, None] - traj.vertices(template, 2.0)[None]).transpose(2, 0, 1)
        )
        outcome[aware] = (pipe.n_switch, int((d.min(axis=0) <= 2.0).sum()))
    assert outcome[False][0] >= 1 and outcome[False][1] < 5
    assert outcome[True] == (0, 5)


def test_hull_corners_are_the_vertices_of_a_convex_outline():
    from ebvs_gym.perception.outline import hull_corners

    hexagon = regular_polygon(6, 30.0, 0.2) + np.array([120.0, 90.0])
    # The outline as a band of pixels along each edge, no point at a vertex itself.
    s = np.linspace(0.05, 0.95, 40)[:, None]
    band = np.concatenate(
        [a + s * (b - a) for a, b in zip(hexagon, np.roll(hexagon, -1, axis=0), strict=True)]
    )
    inner = 120.0 + 0.9 * (band - 120.0)  # an inner row does not change the hull
    corners = hull_corners(np.vstack([band, inner]), 35.0, 5.0, 5.0)
    assert len(corners) == 6
    d = np.hypot(*(corners[:, None] - hexagon[None]).transpose(2, 0, 1))
    assert d.min(axis=0).max() < 1.6  # each vertex: the band's ends stop 5 % short of it
    assert len(hull_corners(band[:2], 35.0, 5.0, 5.0)) == 0  # no hull


def test_the_outline_makes_no_corner_where_the_view_cuts_the_object():
    from ebvs_gym.perception.outline import outline_corners

    template = regular_polygon(5, 30.0, 0.3)
    traj = Trajectory((250.0, 90.0), (-150.0, 0.0))  # a vertex off the right edge
    pipe = EventPipeline(PerceptionConfig())
    for chunk, t in chunks(polygon_events(template, traj, 0.2), 20_000, 200_000):
        pipe.process(chunk, until_us=t)
    truth = traj.vertices(template, 0.2)
    found = {}
    for border_px in (0.0, 2.0):
        config = PerceptionConfig().outline.merged({"border_px": border_px})
        corners = outline_corners(
            pipe.sae.latest, 200_000, image_motion(traj, 0.19), truth[truth[:, 0] < 239], config
        )
        d = np.hypot(*(corners[:, None] - truth[None]).transpose(2, 0, 1)).min(axis=1)
        found[border_px] = (int((corners[:, 0] > 237).sum()), float(d.max()))
    assert found[0.0][0] == 1 and found[0.0][1] > 5.0  # the cut, far from every vertex
    assert found[2.0][0] == 0 and found[2.0][1] <= 2.0


def _hexagon_from_the_start(
    config: PerceptionConfig, hint: bool = True, shot_rate_hz: float = 0.0
) -> tuple[np.ndarray, ...]:
    """A hexagon crossing the image at 150 px/s, 10 degrees below x, from the start of the
    stream (with shot noise at ``shot_rate_hz`` per pixel): the corners heading across the
    motion fire few corner events. Returns the corners reported at the end and the true
    vertices."""
    template = regular_polygon(6, 30.0, 0.3)
    v = 150.0 * np.array([np.cos(np.deg2rad(10.0)), np.sin(np.deg2rad(10.0))])
    traj = Trajectory(tuple(np.array([120.0, 90.0]) - 0.33 * v), tuple(v))
    events = polygon_events(template, traj, 0.66)
    if shot_rate_hz:
        rng = np.random.default_rng(3)
        events = add_noise(events, rng, shot_rate_hz=shot_rate_hz, t_range_us=(0, 660_000))
    pipe = EventPipeline(config)
    for chunk, t in chunks(events, 20_000, 660_000):
        motion = image_motion(traj, (t - 20_000) * 1e-6) if hint else None
        pipe.process(chunk, until_us=t, motion=motion)
    return pipe.corners, traj.vertices(template, 0.66)


@pytest.mark.parametrize(("shot_rate_hz", "match_px"), [(0.0, 2.0), (5.0, 3.0)])  # v2e's noisy
def test_the_outline_recovers_the_corners_a_motion_silences(shot_rate_hz, match_px):
    aware = PerceptionConfig().merged({"tracking": {"velocity_aware": True}})
    with_outline = aware.merged({"outline": {"enabled": True}})
    found, worst = {}, {}
    for name, config in (("aware", aware), ("outline", with_outline)):
        corners, truth = _hexagon_from_the_start(config, shot_rate_hz=shot_rate_hz)
        d = np.hypot(*(corners[:, None] - truth[None]).transpose(2, 0, 1))
        found[name] = int((d.min(axis=0) <= match_px).sum())
        worst[name] = d.min(axis=1).max()
    assert found["aware"] < 6  # corner events alone miss a silent corner
    assert found["outline"] == 6 and worst["outline"] <= 3.0  # none false, noise or not
    # Without a motion hint nothing is completed: the outline's window is in image motion.
    np.testing.assert_array_equal(
        _hexagon_from_the_start(with_outline, hint=False)[0],
        _hexagon_from_the_start(aware, hint=False)[0],
    )


def test_a_vertex_that_comes_into_view_joins_velocity_aware_tracking():
    """A pentagon slides in from the right edge; tracking starts while a vertex is still
    outside the sensor. When it comes in, its strong peak has no tracked corner near it: the
    paper's check fails and reverts; velocity-aware tracking takes the vertex in."""
    template = regular_polygon(5, 30.0, 0.3)
    a = np.deg2rad(140.0)
    traj = Trajectory((240.0, 90.0), (50.0 * np.cos(a), 50.0 * np.sin(a)))
    events = polygon_events(template, traj, 1.6)
    paper = PerceptionConfig()
    pipe = EventPipeline(paper)
    for chunk, t in chunks(events, 20_000, 1_600_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, (t - 20_000) * 1e-6))
    assert pipe.n_switch == 1
    pipe = EventPipeline(paper.merged({"tracking": {"velocity_aware": True}}))
    started = 0
    for chunk, t in chunks(events, 20_000, 1_600_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, (t - 20_000) * 1e-6))
        started = started or len(pipe.tracker.corners)
    assert pipe.n_switch == 0 and len(pipe.tracker.corners) == started + 1
    d = np.hypot(
        *(pipe.tracker.corners[:, None] - traj.vertices(template, 1.6)[None]).transpose(2, 0, 1)
    )
    assert d.min(axis=1).max() <= 2.0  # each tracked corner a vertex
