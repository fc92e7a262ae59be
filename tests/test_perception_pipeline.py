"""EventPipeline end to end: chunk invariance, the clock, the tracking switch, bad input."""

import numpy as np
import pytest

from ebvs_gym.events import EVENT_DTYPE, empty_events
from ebvs_gym.perception import EventPipeline, ImageMotion, PerceptionConfig
from ebvs_gym.perception.config import GroupingConfig
from ebvs_gym.perception.filters import NoiseFilter
from ebvs_gym.perception.grouping import TargetPrior
from ebvs_gym.perception.motion import compose_affine
from ebvs_gym.testing import (
    Trajectory,
    add_noise,
    chunks,
    image_motion,
    polygon_case,
    polygon_events,
    regular_polygon,
)


@pytest.fixture(scope="module")
def square_stream():
    """A square crossing the image at 50 px/s with a little shot noise and a hot pixel."""
    template, traj, _ = polygon_case("square", "translation")
    clean = polygon_events(template, traj, 0.6)
    rng = np.random.default_rng(5)
    return add_noise(
        clean, rng, shot_rate_hz=1.0, hot_pixels=np.array([[30, 30]]), t_range_us=(0, 600_000)
    ), traj


def state(pipe):
    return (
        pipe.corners,
        pipe.centroid,
        pipe.n_switch,
        pipe.tracking,
        pipe.contiguity,
        pipe.n_corner_events,
        pipe.time_us,
        pipe.surfaces(),
        list(pipe.recheck_log),
    )


def assert_same_state(a, b):
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
        else:
            assert x == y


@pytest.mark.parametrize(
    ("detector", "hint", "outline"),
    [
        ("eharris", False, False),
        ("eharris", True, False),
        ("eharris", True, True),  # tracking starts from the outline's corners
        ("luvharris", False, False),
    ],
)
def test_any_chunking_gives_the_same_result(square_stream, detector, hint, outline):
    events, traj = square_stream
    motion = image_motion(traj, 0.0) if hint else None  # constant along the translation
    cfg = PerceptionConfig().merged(
        {"detector": {"name": detector}, "outline": {"enabled": outline}}
    )
    one = EventPipeline(cfg)
    one.process(events, until_us=600_000, motion=motion)
    rng = np.random.default_rng(6)
    many = EventPipeline(cfg)
    cuts = np.sort(rng.integers(0, events.size, 300))
    start = 0
    for cut in [*cuts, events.size]:
        chunk = events[start:cut]
        # Some calls end at the last event, some advance the clock a little past it.
        until = (
            None
            if rng.random() < 0.5 or cut == events.size
            else int(events["t"][min(cut, events.size - 1)]) - 1
        )
        if until is not None and chunk.size and until < chunk["t"][-1]:
            until = None
        many.process(chunk, until_us=until, motion=motion)
        start = cut
    many.process(empty_events(), until_us=600_000, motion=motion)
    assert len(one.corners) == 4 and one.n_corner_events > 500
    assert_same_state(state(one), state(many))


def test_until_us_advances_time_without_events(square_stream):
    events, _ = square_stream
    pipe = EventPipeline()
    pipe.process(events, until_us=600_000)
    heat = pipe.surfaces()[1].astype(int)
    age = pipe.features().corner_age_s
    contiguity = pipe.contiguity
    pipe.process(empty_events(), until_us=1_100_000)
    assert pipe.time_us == 1_100_000
    assert pipe.features().corner_age_s == pytest.approx(age + 0.5)
    later = pipe.surfaces()[1].astype(int)
    assert later.max() < heat.max()  # the heat-map decayed: exp(-0.6 x 0.5) = 0.74
    assert later.max() == pytest.approx(heat.max() * np.exp(-0.3), abs=2)
    assert pipe.contiguity == contiguity + 50  # 50 centroid updates, all still
    assert pipe.surfaces()[0].max() == 0  # no event for 0.5 s: the time surface faded


def test_empty_and_single_event_input():
    pipe = EventPipeline()
    assert pipe.corner_events.dtype == EVENT_DTYPE and pipe.corner_events.size == 0
    pipe.process(empty_events())
    assert pipe.time_us is None and len(pipe.corners) == 0 and pipe.centroid is None
    feats = pipe.features()
    assert feats.corner_age_s == float("inf") and not feats.centroid_valid
    assert pipe.surfaces().shape == (3, 180, 240) and not pipe.surfaces().any()
    one = np.zeros(1, dtype=EVENT_DTYPE)
    one[0] = (1234, 100, 50, 1)
    pipe.process(one)
    assert pipe.time_us == 1234 and pipe.n_events == 1 and pipe.n_corner_events == 0
    assert pipe.corner_events.size == 0


def test_bad_input_is_rejected_with_a_clear_error():
    pipe = EventPipeline(width=64, height=48)
    ev = np.zeros(3, dtype=EVENT_DTYPE)
    ev["t"] = [10, 30, 20]
    with pytest.raises(ValueError, match=r"event 2 at t=20 us comes after t=30 us"):
        pipe.process(ev)
    ev["t"] = [10, 20, 30]
    ev["x"][1] = 64
    with pytest.raises(ValueError, match="x=64 outside the 64 x 48"):
        pipe.process(ev)
    ev["x"][1] = 0
    ev["p"][2] = 2
    with pytest.raises(ValueError, match="polarity 2"):
        pipe.process(ev)
    ev["p"][2] = 1
    with pytest.raises(ValueError, match="until_us"):
        pipe.process(ev, until_us=25)
    pipe.process(ev, until_us=40)
    with pytest.raises(ValueError, match="before the pipeline time"):
        pipe.process(ev)
    with pytest.raises(TypeError, match="lack the field"):
        pipe.process(np.zeros(2, dtype=[("t", "i8"), ("x", "u2"), ("y", "u2")]))
    with pytest.raises(TypeError, match=r"lack the field\(s\) x, p; need"):
        pipe.process(np.zeros(2, dtype=[("t", "i8"), ("y", "u2")]))
    with pytest.raises(
        TypeError, match=r"^events must be a structured numpy array of EVENT_DTYPE .* got list"
    ):
        pipe.process([(70, 1, 2, 1)])
    with pytest.raises(TypeError, match="got ndarray"):
        pipe.process(np.zeros((2, 4)))
    two_d = np.zeros((2, 2), dtype=EVENT_DTYPE)
    two_d["t"] = [[70, 71], [72, 73]]
    with pytest.raises(ValueError, match=r"events must be 1-D, got shape \(2, 2\)"):
        pipe.process(two_d)
    with pytest.raises(TypeError, match="must be integers"):
        pipe.process(np.zeros(2, dtype=[("t", "f8"), ("x", "u2"), ("y", "u2"), ("p", "i1")]))
    with pytest.raises(TypeError, match=r"field\(s\) t, y must be integers .*got float64, float32"):
        pipe.process(np.zeros(2, dtype=[("t", "f8"), ("x", "u2"), ("y", "f4"), ("p", "i1")]))
    with pytest.raises(TypeError, match="must be an ImageMotion or None, got tuple"):
        pipe.process(empty_events(), until_us=50, motion=(1.0, 2.0))
    with pytest.raises(ValueError, match="y=-1"):
        pipe.process(
            np.array([(60, 1, -1, 1)], dtype=[("t", "i8"), ("x", "i4"), ("y", "i4"), ("p", "i4")])
        )
    # Castable structured arrays of other integer types are accepted, as EVENT_DTYPE, and
    # events at one instant are in order; two out of it are not.
    castable = [("t", "i8"), ("x", "i4"), ("y", "i4"), ("p", "i4")]
    pipe.process(np.array([(60, 1, 2, 1), (60, 3, 2, 0)], dtype=castable))
    assert pipe.time_us == 60 and pipe.corner_events.dtype == EVENT_DTYPE
    with pytest.raises(ValueError, match="event 1 at t=61 us comes after t=62 us"):
        pipe.process(np.array([(62, 1, 2, 1), (61, 3, 2, 0)], dtype=castable))
    with pytest.raises(ValueError, match="desired point"):
        pipe.set_desired_point((1.0, np.nan))


def _occluded_square():
    """A square at 30 px/s whose trailing vertex is hidden from 0.9 s on (a 25 px disc)."""
    template = regular_polygon(4, 25, 0.3)
    a = np.deg2rad(66.0)
    traj = Trajectory((100.0, 45.0), (30 * np.cos(a), 30 * np.sin(a)))
    events = polygon_events(template, traj, 3.0)
    vertices = traj.vertices(template, 0.9)
    trailing = int(np.argmin((vertices - vertices.mean(axis=0)) @ traj.velocity_px_per_s))
    where = np.array([traj.vertices(template, t * 1e-6)[trailing] for t in events["t"]])
    hidden = (events["t"] >= 900_000) & (
        np.hypot(events["x"] - where[:, 0], events["y"] - where[:, 1]) < 25
    )
    return events[~hidden], traj


def test_tracking_reverts_after_three_failed_checks_when_a_corner_is_occluded():
    events, traj = _occluded_square()
    pipe = EventPipeline()
    switched_at = None
    for chunk, t in chunks(events, 20_000, 3_000_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, (t - 20_000) * 1e-6))
        if t == 900_000:
            assert pipe.tracking and pipe.n_switch == 0 and len(pipe.corners) == 4
        if pipe.n_switch and switched_at is None:
            switched_at = t
    assert pipe.n_switch == 1 and switched_at is not None
    # n_switch counts on from where it stands: the same stream after two earlier losses.
    again = EventPipeline()
    again.n_switch = 2
    for chunk, t in chunks(events, 20_000, 3_000_000):
        again.process(chunk, until_us=t, motion=image_motion(traj, (t - 20_000) * 1e-6))
    assert again.n_switch == 3
    log = pipe.recheck_log
    before = [o for t, o in log if t <= switched_at]
    assert before[-3:] == ["fail", "fail", "fail"] and "fail" not in before[:-3]
    assert all(t >= 900_000 for t, o in log if o == "fail")
    assert pipe.tracking  # re-detected and tracking again


def test_rechecks_are_skipped_while_the_camera_is_still():
    template = regular_polygon(4, 25, 0.3)
    a = np.deg2rad(66.0)
    v = (40 * np.cos(a), 40 * np.sin(a))
    traj = Trajectory((100.0, 60.0), v, phases=((0.8, (0.0, 0.0), 0.0), (2.6, v, 0.0)))
    events = polygon_events(template, traj, 3.4)
    pipe = EventPipeline()
    for chunk, t in chunks(events, 20_000, 3_400_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, (t - 20_000) * 1e-6))
        if t == 2_600_000:
            assert pipe.tracking and pipe.features().corner_age_s > 1.7
            # Still since 0.8 s: no rescaling, only the decay from the cap, 2.8 exp(-0.6 x 1.8).
            assert pipe.heatmap.max_value(t) < 2.8 * np.exp(-0.6 * 1.7)
    still = [o for t, o in pipe.recheck_log if 1_150_000 < t <= 2_600_000]
    assert still and set(still) == {"skip"}
    moving = [o for t, o in pipe.recheck_log if t > 2_900_000]
    assert "pass" in moving and pipe.n_switch == 0 and pipe.tracking


def test_contiguity_counts_every_update_of_a_steady_centroid(square_stream):
    events, traj = square_stream
    pipe = EventPipeline()
    counts = []
    for chunk, t in chunks(events, 10_000, 600_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, 0.0))
        counts.append(pipe.contiguity)
    steady = np.diff(counts[30:])  # tracking from about 0.3 s on
    assert (steady == 1).all()
    assert pipe.features().centroid_valid


def test_surfaces_and_features_at_another_resolution():
    template = regular_polygon(3, 20, 0.2)
    traj = Trajectory((40.0, 40.0), (40.0, 15.0))
    events = polygon_events(template, traj, 0.8, width=128, height=96)
    pipe = EventPipeline(PerceptionConfig(), width=128, height=96)
    pipe.set_desired_point((64.0, 48.0))
    pipe.process(events, until_us=800_000)
    surf = pipe.surfaces()
    assert surf.shape == (3, 96, 128) and surf.dtype == np.uint8
    np.testing.assert_array_equal(surf[0], pipe.sae.time_surface_u8(800_000, 30_000))
    assert surf[2][48, 64] == 96 and surf[1].max() > 200
    feats = pipe.features()
    assert feats.tracking and len(feats.corners) == 3 and feats.centroid_valid
    np.testing.assert_allclose(feats.centroid, feats.corners.mean(axis=0))
    truth = traj.vertices(template, 0.8)
    assert np.hypot(*(feats.centroid - truth.mean(axis=0))) < 2.5  # no hint: some lag
    assert feats.n_events == events.size and feats.n_corner_events == pipe.n_corner_events
    assert feats.desired_point.tolist() == [64.0, 48.0]


def test_motion_hint_moves_heatmap_peaks_between_updates():
    pipe = EventPipeline(PerceptionConfig().merged({"tracking": {"enabled": False}}))
    template, traj, _ = polygon_case("triangle", "translation")
    events = polygon_events(template, traj, 0.4)
    hint = image_motion(traj, 0.0)
    pipe.process(events, until_us=400_000, motion=hint)
    before = pipe.corners
    pipe.process(empty_events(), until_us=405_000, motion=hint)  # half an update period
    np.testing.assert_allclose(
        pipe.corners - before,
        np.tile(np.array(hint.translation_px_per_s) * 0.005, (3, 1)),
        atol=0.05,
    )
    pipe.process(empty_events(), until_us=420_000, motion=ImageMotion((0.0, 0.0)))
    assert len(pipe.corners) == 3


def test_hint_flow_is_memoised_read_only_and_exact():
    pipe = EventPipeline()
    hint = ImageMotion((30.0, -12.0), ((0.5, 0.2), (-0.2, 0.5)), (120.0, 90.0))
    first = pipe._flow(hint, 10_000)
    assert pipe._flow(hint, 10_000) is first and not first.flags.writeable
    assert first.tobytes() == hint.flow(0.01).tobytes()
    assert pipe._flow(ImageMotion((0.0, 0.0)), 10_000) is None and pipe._flow(hint, 0) is None
    assert pipe._flow(hint, 1).tobytes() == hint.flow(1e-6).tobytes()  # one microsecond flows


def test_features_report_the_clock_counts_and_a_valid_centroid_from_the_threshold_on(
    square_stream,
):
    """Read after every 10 ms chunk: the clock, the age of the latest corner event (the last
    of the chunks' corner events), the filter's count, and a centroid that is valid exactly
    from C_th contiguous updates on (with the count below it, invalid though it exists)."""
    events, traj = square_stream
    pipe = EventPipeline()
    threshold = pipe.config.save.contiguity_threshold
    alone = NoiseFilter(pipe.config.filter, 240, 180)  # the filter stage run by itself
    last_corner_us, seen, removed = None, set(), 0
    for chunk, t in chunks(events, 10_000, 300_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, 0.0))
        removed += int((~alone.apply(chunk)).sum())
        if pipe.corner_events.size:
            last_corner_us = int(pipe.corner_events["t"][-1])
        feats = pipe.features()
        assert feats.time_us == t
        if last_corner_us is not None:
            assert feats.corner_age_s == pytest.approx((t - last_corner_us) * 1e-6, abs=1e-12)
        assert feats.n_filtered_events == removed
        exists = feats.centroid is not None
        assert feats.centroid_valid == (exists and feats.contiguity >= threshold)
        seen.add((exists, min(feats.contiguity, threshold + 1) - threshold))
    assert removed > 0  # the hot pixel's
    # Seen: a centroid one count below the threshold (invalid), at it and above it (valid).
    assert {(True, -1), (True, 0), (True, 1)} <= seen


def test_the_desired_point_is_kept_as_floats_and_cleared():
    pipe = EventPipeline()
    pipe.set_desired_point((64, 48))
    point = pipe.features().desired_point
    assert point.dtype == np.float64 and point.tolist() == [64.0, 48.0]
    pipe.set_desired_point(None)
    assert pipe.features().desired_point is None


def test_the_sace_surface_is_the_heat_map_read_through_the_pending_motion_scaled_to_255():
    """Between two updates the SACE channel is the heat-map moved by the hint's flow since the
    last update, 0..rescale_max mapped to 0..255 (rounded, saturated)."""
    pipe = EventPipeline(PerceptionConfig().merged({"tracking": {"enabled": False}}))
    template, traj, _ = polygon_case("triangle", "translation")
    hint = image_motion(traj, 0.0)
    pipe.process(polygon_events(template, traj, 0.4), until_us=400_000, motion=hint)
    pipe.process(empty_events(), until_us=407_000, motion=hint)  # 7 ms after the update
    heat = pipe.heatmap.image_buffer(407_000, hint.flow(0.007))
    scaled = np.clip(np.rint(heat * (255.0 / pipe.config.heatmap.rescale_max)), 0, 255)
    surfaces = pipe.surfaces()
    assert surfaces[1].max() > 100
    np.testing.assert_array_equal(surfaces[1], scaled.astype(np.uint8))
    unmoved = pipe.heatmap.image_buffer(407_000, None) * (255.0 / pipe.config.heatmap.rescale_max)
    assert not np.array_equal(surfaces[1], np.clip(np.rint(unmoved), 0, 255).astype(np.uint8))


def test_the_pipelines_small_rules_read_the_config_the_target_and_the_hint():
    """The grouping's vertex radius (vertex_share of the target's least size, 0 without a
    target), the edges' window (edge_window_px at the hint's speed, capped) and the hint's
    speed at given points (None without a hint or points)."""
    grouping = GroupingConfig(enabled=True, vertex_share=0.5, max_edge_window_us=10_000_000)
    pipe = EventPipeline(PerceptionConfig(grouping=grouping))
    assert pipe._vertex_radius_px() == 0.0
    pipe.set_target(TargetPrior(4, (20.0, 30.0)))
    assert pipe._vertex_radius_px() == 10.0
    points = np.array([(10.0, 10.0), (50.0, 20.0)])
    assert pipe._edge_window_us(points) == grouping.edge_window_us  # no hint yet
    assert pipe._hint_speed(points) is None
    pipe.process(empty_events(), until_us=1_000, motion=ImageMotion((100.0, 0.0)))
    assert pipe._edge_window_us(points) == 30_000.0  # 3 px at 100 px/s
    assert pipe._hint_speed(points) == 100.0
    assert pipe._hint_speed(np.empty((0, 2))) is None
    pipe.process(empty_events(), until_us=2_000, motion=ImageMotion((0.5, 0.0)))
    assert pipe._edge_window_us(points) == 6_000_000.0  # 3 px at 0.5 px/s
    turning = ImageMotion((0.0, 0.0), ((0.0, -2.0), (2.0, 0.0)), (0.0, 0.0))
    pipe.process(empty_events(), until_us=3_000, motion=turning)
    assert pipe._hint_speed(points) == pytest.approx(2.0 * np.hypot(50.0, 20.0))


@pytest.mark.parametrize("found", [0, 1, 2, 3, 4])
def test_an_outline_replaces_the_corners_only_with_three_corners_or_more(
    square_stream, monkeypatch, found
):
    """With ``outline.enabled`` and a hint, an outline of fewer than three corners is no
    polygon: the pipeline keeps its own corners (as with the outline off); one of three or
    more replaces them."""
    import ebvs_gym.perception.pipeline as pipeline

    events, traj = square_stream
    motion = image_motion(traj, 0.0)
    plain = EventPipeline()
    plain.process(events, until_us=600_000, motion=motion)
    outline = np.array([(40.0, 50.0), (80.0, 52.0), (79.0, 90.0), (41.0, 88.0)])[:found]
    monkeypatch.setattr(pipeline, "outline_corners", lambda *args: outline.copy())
    pipe = EventPipeline(PerceptionConfig().merged({"outline": {"enabled": True}}))
    pipe.process(events, until_us=600_000, motion=motion)
    if found >= 3:
        np.testing.assert_array_equal(pipe.corners, outline)
    else:
        assert len(plain.corners) == 4
        np.testing.assert_array_equal(pipe.corners, plain.corners)


@pytest.mark.parametrize("chunk_us", [10_000, 7_000])
def test_a_recheck_on_a_chunks_end_reads_no_hint_as_documented(square_stream, chunk_us):
    """The re-check's speed hint is read after the update prunes the segments that end at its
    instant (a known defect, kept for the published records: docs/design.md, "The re-check's
    speed hint"): with chunks ending on the 10 ms update grid every check falls back on the
    corners' own motion (None), with chunks off the grid every check has the hint's 50 px/s."""
    events, traj = square_stream
    motion = image_motion(traj, 0.0)
    pipe = EventPipeline()
    check, speeds = pipe.tracker.check, []

    def spy(peaks, values, hint_speed_px_per_s, unreliable=None):
        speeds.append(hint_speed_px_per_s)
        return check(peaks, values, hint_speed_px_per_s, unreliable)

    pipe.tracker.check = spy
    for chunk, t in chunks(events, chunk_us, 600_000):
        pipe.process(chunk, until_us=t, motion=motion)
    on_grid = [t for t, _ in pipe.recheck_log if t % chunk_us == 0]
    assert len(speeds) == len(pipe.recheck_log) >= 1
    if chunk_us == 10_000:
        assert speeds == [None] * len(speeds)
    else:
        assert not on_grid and speeds == pytest.approx([50.0] * len(speeds))


@pytest.mark.parametrize(("start_us", "updates"), [(12_345, 9), (20_000, 8)])
def test_updates_fall_on_each_multiple_of_the_period_after_the_start(start_us, updates):
    """The first centroid update is the first multiple of update_period_us (10 ms) after the
    pipeline's start, not at it, then one each period: counted where every update asks the
    contiguity counter once. Up to 100 ms: 20, 30, ... 100 ms from 12.3 ms; from 30 ms on
    from a start at 20 ms."""
    pipe = EventPipeline()
    counter, asked = pipe.contiguity_counter, []

    def spy(centroid, affine=None):
        asked.append(pipe.time_us)
        return type(counter).update(counter, centroid, affine)

    counter.update = spy
    one = np.zeros(1, dtype=EVENT_DTYPE)
    one[0] = (start_us, 100, 50, 1)
    pipe.process(one)
    pipe.process(empty_events(), until_us=100_000)
    assert len(asked) == updates
    asked.clear()
    pipe.reset(start_us=start_us)  # a clock started by hand, before any event
    assert pipe.time_us == start_us
    pipe.process(empty_events(), until_us=100_000)
    assert len(asked) == updates


def test_a_recheck_falls_on_the_instant_it_is_due():
    """Tracking started at an update is re-checked exactly recheck_period_us (0.3 s) later,
    then every period, not at the update after."""
    events, traj = _occluded_square()
    pipe = EventPipeline()
    started = None
    for chunk, t in chunks(events, 10_000, 1_500_000):  # one update a chunk, at its end
        pipe.process(chunk, until_us=t, motion=image_motion(traj, (t - 10_000) * 1e-6))
        if pipe.tracking and started is None:
            started = t
    assert started is not None and len(pipe.recheck_log) >= 2
    period = pipe.config.tracking.recheck_period_us
    instants = [t for t, _ in pipe.recheck_log]
    assert instants[0] == started + period
    assert set(np.diff(instants)) == {period}


def test_tracking_starts_at_the_update_whose_count_reaches_start_contiguity(square_stream):
    events, traj = square_stream
    pipe = EventPipeline()
    for chunk, t in chunks(events, 10_000, 600_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, 0.0))
        if pipe.tracking:
            break
    assert pipe.tracking and pipe.contiguity == pipe.config.tracking.start_contiguity


@pytest.mark.parametrize("hint", [True, False])
def test_contiguity_follows_a_fast_object_along_the_hints_flow(hint):
    """At 300 px/s the centroid moves 3 px an update, past the 2 px of contiguity: with the
    hint the previous centroid is moved along its flow first and the count grows; without,
    it keeps resetting."""
    template, traj = regular_polygon(4, 25, 0.3), Trajectory((60.0, 90.0), (300.0, 0.0))
    events = polygon_events(template, traj, 0.45)  # in full view throughout
    pipe = EventPipeline(PerceptionConfig().merged({"tracking": {"enabled": False}}))
    counts = []
    for chunk, t in chunks(events, 10_000, 450_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, 0.0) if hint else None)
        counts.append(pipe.contiguity)
    if hint:
        assert max(counts) >= 20
    else:
        assert max(counts) < 5


def test_the_save_surfaces_virtual_events_are_the_updates_centroids(square_stream):
    """Every update with a centroid adds a virtual event at its instant (a multiple of the
    update period, up to and with the call's end) and the centroid's place."""
    events, traj = square_stream
    pipe = EventPipeline()
    pipe.process(events, until_us=600_000, motion=image_motion(traj, 0.0))
    virtual = pipe.save_surface.events(600_000)
    assert len(virtual) > 10
    assert (virtual[:, 0] % pipe.config.save.update_period_us == 0).all()
    np.testing.assert_allclose(virtual[-1, 1:], pipe.centroid, atol=1e-9)
    np.testing.assert_allclose(virtual[-1, 1:], traj.pose(0.6)[0], atol=1.5)  # the square's
    assert virtual[-1, 0] == 600_000  # the update at the call's end is the call's


def test_the_event_count_adds_up_over_calls(square_stream):
    events, _ = square_stream
    pipe = EventPipeline()
    pipe.process(events[:1000])
    pipe.process(events[1000:])
    assert pipe.n_events == events.size


def test_a_read_composes_every_motion_since_the_last_update():
    """Two hints within one update period: the SACE channel read after both is the heat-map
    moved by the second's flow after the first's."""
    pipe = EventPipeline(PerceptionConfig().merged({"tracking": {"enabled": False}}))
    template, traj, _ = polygon_case("triangle", "translation")
    first, second = image_motion(traj, 0.0), ImageMotion((-80.0, 60.0))
    pipe.process(polygon_events(template, traj, 0.4), until_us=400_000, motion=first)
    pipe.process(empty_events(), until_us=403_000, motion=first)
    pipe.process(empty_events(), until_us=407_000, motion=second)
    flow = compose_affine(second.flow(0.004), first.flow(0.003))
    heat = pipe.heatmap.image_buffer(407_000, flow)
    scaled = np.clip(np.rint(heat * (255.0 / pipe.config.heatmap.rescale_max)), 0, 255)
    np.testing.assert_array_equal(pipe.surfaces()[1], scaled.astype(np.uint8))
    last_only = pipe.heatmap.image_buffer(407_000, second.flow(0.004))
    assert not np.allclose(heat, last_only)


def test_a_bad_config_is_named_by_its_type():
    with pytest.raises(TypeError, match="config must be a PerceptionConfig, got dict"):
        EventPipeline({"tracking": {}})


def test_the_clocks_bounds_are_inclusive_and_named():
    """Events at the pipeline time, and an until_us at the last event, are in order; the
    errors name the first and the last event and the pipeline time."""
    castable = [("t", "i8"), ("x", "i4"), ("y", "i4"), ("p", "i4")]  # checked event by event
    pipe = EventPipeline()
    pipe.process(np.array([(50, 1, 2, 1), (60, 3, 2, 0), (70, 5, 2, 1)], dtype=castable), 70)
    pipe.process(np.array([(70, 1, 2, 1), (80, 3, 2, 0)], dtype=castable), until_us=80)
    assert pipe.time_us == 80
    with pytest.raises(ValueError, match="the first is at t=79 us, before the pipeline time 80"):
        pipe.process(np.array([(79, 1, 2, 1), (90, 3, 2, 0)], dtype=castable))
    late = np.array([(81, 1, 2, 1), (90, 3, 2, 0), (95, 5, 2, 1)], dtype=castable)
    with pytest.raises(ValueError, match="until_us=94 is before the last event at t=95"):
        pipe.process(late, until_us=94)
    with pytest.raises(ValueError, match="until_us=79 is before the pipeline time 80 us"):
        pipe.process(empty_events(), until_us=79)


@pytest.mark.parametrize("idle_calls", [False, True])
def test_chunks_under_one_turning_hint_make_one_flow(square_stream, idle_calls):
    """A hint that turns and scales, the same over many calls: the tracked corners read
    between two updates are the same to the bit as with one call, the calls' spans one flow
    (the composed flows of its parts differ in the last bits). A call between them that
    covers no time, under another hint, changes nothing: it has no flow to add."""
    events, _ = square_stream
    events = events[events["t"] <= 400_000]
    hint = ImageMotion((20.0, -10.0), ((0.05, -0.6), (0.6, 0.05)), (120.0, 90.0))
    other = ImageMotion((-5.0, 3.0))
    one, many = EventPipeline(), EventPipeline()
    one.process(events, until_us=405_000, motion=hint)  # half a period past an update
    for chunk, t in chunks(events, 2_500, 405_000):
        many.process(chunk, until_us=t, motion=hint)
        if idle_calls:
            many.process(empty_events(), until_us=t, motion=other)
    assert one.tracking and len(one.corners) == 4
    np.testing.assert_array_equal(one.corners, many.corners)  # moved by one 5 ms flow


def test_corner_events_are_moved_back_to_the_last_update_along_the_hint():
    """A square at 300 px/s (3 px an update period): each corner event enters the heat-map
    where the hint puts it at the last update, so the peaks read at an update lie on the
    vertices there (0.7 px), not along the period's path (1.9 px without the hint)."""
    template, traj = regular_polygon(4, 25, 0.3), Trajectory((60.0, 90.0), (300.0, 0.0))
    events = polygon_events(template, traj, 0.45)
    pipe = EventPipeline(PerceptionConfig().merged({"tracking": {"enabled": False}}))
    errors = []
    for chunk, t in chunks(events, 10_000, 450_000):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, 0.0))
        if t >= 100_000 and len(pipe.corners) >= 3:  # each corner off its nearest vertex
            vertices = traj.vertices(template, t * 1e-6)
            off = np.linalg.norm(pipe.corners[:, None] - vertices[None], axis=2).min(axis=1)
            errors.append(off.max())
    assert len(errors) > 20 and np.median(errors) < 1.0


@pytest.mark.parametrize("size", [(8, 100), (100, 8), (8, 8), (10.5, 20), (20, 10.5)])
def test_a_sensor_smaller_than_9_px_or_of_fractional_size_is_refused(size):
    with pytest.raises(ValueError, match=rf"integers of at least 9, got {size[0]} x {size[1]}"):
        EventPipeline(width=size[0], height=size[1])


def test_a_sensor_of_9_px_is_the_smallest_taken():
    pipe = EventPipeline(width=9, height=9)
    assert pipe.surfaces().shape == (3, 9, 9)
