"""Corners grouped into objects and one chosen (ebvs_gym.perception.grouping), alone and in the
pipeline."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from ebvs_gym.config import ConfigError
from ebvs_gym.events import empty_events
from ebvs_gym.perception import EventPipeline, PerceptionConfig
from ebvs_gym.perception.config import GroupingConfig
from ebvs_gym.perception.grouping import (
    CornerGroup,
    TargetPrior,
    _coverage,
    _explained,
    _inside,
    angle_error_deg,
    edge_image,
    edge_polarity,
    group_corners,
    interior_angles_deg,
    judge_contrast,
    open_group_allowed,
    outline_contrast,
    point_in_view,
    select_group,
    tracked_peaks,
    vertex_count,
)
from ebvs_gym.perception.motion import ImageMotion
from ebvs_gym.testing import (
    Trajectory,
    chunks,
    image_motion,
    polygon_case,
    polygon_events,
    regular_polygon,
    scene_events,
    texture_strokes,
)

CONFIG = GroupingConfig()
TRIANGLE = regular_polygon(3, 25.0, 0.3) + np.array([70.0, 90.0])
SQUARE = regular_polygon(4, 32.0, 0.1) + np.array([165.0, 95.0])
VELOCITY = tuple(50.0 * np.array([np.cos(np.deg2rad(66.0)), np.sin(np.deg2rad(66.0))]))
DURATION_S = 1.0


def outlines(*polygons: np.ndarray, shape: tuple[int, int] = (180, 240)) -> np.ndarray:
    """The edge image of polygons' outlines, 2 px wide."""
    edges = np.zeros(shape, dtype=np.uint8)
    for p in polygons:
        cv2.polylines(edges, [np.rint(p).astype(np.int32)], True, 1, thickness=2)
    return edges


def group(centre: tuple[float, float], n: int, size: float, closed: bool = True) -> CornerGroup:
    corners = regular_polygon(n, size) + centre
    return CornerGroup(corners, np.array(centre), size, closed, np.arange(n))


# -- grouping ---------------------------------------------------------------------------------
def test_two_polygons_are_separated_each_corner_into_its_own_group():
    rng = np.random.default_rng(3)
    corners = np.vstack([TRIANGLE, SQUARE]) + rng.uniform(-1.0, 1.0, (7, 2))
    order = rng.permutation(7)  # shuffled: the grouping must not rely on the order
    groups = group_corners(corners[order], outlines(TRIANGLE, SQUARE), CONFIG)
    assert len(groups) == 2
    square, triangle = groups  # the larger first
    assert sorted(order[square.index]) == [3, 4, 5, 6]
    assert sorted(order[triangle.index]) == [0, 1, 2]
    for g in groups:
        np.testing.assert_array_equal(g.corners, corners[order][g.index])
        np.testing.assert_allclose(g.centre, g.corners.mean(axis=0))
        assert g.size_px == pytest.approx(np.hypot(*(g.corners - g.centre).T).max())
        assert g.closed
        angles = np.arctan2(*(g.corners - g.centre).T[::-1])
        assert np.all(np.diff(angles) > 0)  # clockwise as seen, from the left


def test_corners_of_one_outline_farther_apart_than_the_cluster_radius_part():
    corners = SQUARE.copy()
    side = float(np.hypot(*(SQUARE[1] - SQUARE[0])))  # 45.3 px
    edges = outlines(SQUARE)
    assert len(group_corners(corners, edges, GroupingConfig(cluster_radius_px=side + 0.5))) == 1
    # Below the side, each corner is alone (the diagonal is longer still).
    parted = group_corners(corners, edges, GroupingConfig(cluster_radius_px=side - 0.5))
    assert sorted(len(g.index) for g in parted) == [1, 1, 1, 1]


def test_corners_on_no_edge_group_by_distance_alone():
    corners = np.array([[20.0, 20.0], [50.0, 20.0], [200.0, 150.0]])
    groups = group_corners(corners, np.zeros((180, 240), np.uint8), CONFIG)
    assert [sorted(g.index) for g in groups] == [[0, 1], [2]]
    assert not any(g.closed for g in groups)


def test_closed_needs_the_share_of_the_perimeter_covered():
    square = regular_polygon(4, 30.0, np.pi / 4) + np.array([120.0, 90.0])  # sides 42.4 px
    edges = outlines(square)
    edges[108:115, 103:138] = 0  # 35 px of the lower side (y = 111.2, x 98.8 to 141.2)
    # About 35 / 170 of the perimeter missing: 0.79 covered.
    for min_coverage, closed in ((0.75, True), (0.85, False)):
        cfg = GroupingConfig(coverage_radius_px=0, min_coverage=min_coverage, min_explained=0.0)
        (found,) = group_corners(square, edges, cfg)
        assert found.closed is closed


def test_marks_inside_the_hull_open_it():
    square = regular_polygon(4, 30.0, np.pi / 4) + np.array([120.0, 90.0])
    edges = outlines(square)
    edges[85:90, 110:120] = 1  # a mark inside: 50 px of the 26 x 26 px inner square (0.6)
    for max_interior, closed in ((0.05, False), (0.1, True)):
        cfg = GroupingConfig(max_interior=max_interior, min_explained=0.0)
        (found,) = group_corners(square, edges, cfg)
        assert found.closed is closed


def test_edges_the_sides_do_not_explain_open_it():
    square = regular_polygon(4, 30.0, np.pi / 4) + np.array([120.0, 90.0])
    edges = outlines(square)  # 2 px wide: all within the 3 px of the sides
    n = int(edges.sum())
    # A mark inside, a fifth as many pixels as the outline: explained 5 / 6.
    edges[85 : 85 + n // 50, 110:120] = 1
    share = n / (n + 10 * (n // 50))
    for min_explained, closed in ((share - 0.01, True), (share + 0.01, False)):
        cfg = GroupingConfig(min_explained=min_explained, max_interior=1.0)
        (found,) = group_corners(square, edges, cfg)
        assert found.closed is closed
    # A circle through the square's corners: its arcs bulge 9 px out of the sides.
    circle = np.zeros((180, 240), np.uint8)
    cv2.circle(circle, (120, 90), 30, 1, 2)
    assert not group_corners(square, circle, CONFIG)[0].closed
    assert group_corners(square, outlines(square), CONFIG)[0].closed


def test_no_one_or_two_corners():
    edges = outlines(SQUARE)
    assert group_corners(np.empty((0, 2)), edges, CONFIG) == []
    (one,) = group_corners(SQUARE[:1], edges, CONFIG)
    np.testing.assert_array_equal(one.corners, SQUARE[:1])
    assert (one.size_px, one.closed) == (0.0, False)
    (two,) = group_corners(SQUARE[:2], edges, CONFIG)  # on one outline, a side between them
    assert two.size_px == pytest.approx(0.5 * np.hypot(*(SQUARE[1] - SQUARE[0])))
    assert not two.closed


def test_each_group_keeps_the_corners_that_reach_a_share_of_its_strongest():
    corners = np.vstack([TRIANGLE, SQUARE, (SQUARE[0] + SQUARE[1]) / 2])  # a false mid-side
    # The triangle weak as a whole; the square strong, its false corner weak beside it.
    strengths = np.array([0.3, 0.4, 0.1, 2.8, 2.8, 2.0, 2.6, 0.69])
    groups = group_corners(corners, outlines(TRIANGLE, SQUARE), CONFIG, strengths)
    assert [sorted(g.index) for g in groups] == [[3, 4, 5, 6], [0, 1, 2]]  # 0.1 = 0.25 x 0.4
    strengths[[2, 7]] = [0.099, 0.7]  # below a quarter of 0.4; a quarter of 2.8
    groups = group_corners(corners, outlines(TRIANGLE, SQUARE), CONFIG, strengths)
    assert [sorted(g.index) for g in groups] == [[3, 4, 5, 6, 7], [0, 1]]
    with pytest.raises(ValueError, match=r"strengths must be one per corner \(8,\), got \(7,\)"):
        group_corners(corners, outlines(TRIANGLE), CONFIG, strengths[:7])
    with pytest.raises(ValueError, match=r"together must be one bool per corner \(8,\), got"):
        group_corners(corners, outlines(TRIANGLE), CONFIG, together=np.ones(7, bool))
    with pytest.raises(ValueError, match="together must be one bool per corner"):
        group_corners(corners, outlines(TRIANGLE), CONFIG, together=np.ones(8))


@pytest.mark.parametrize(
    ("corners", "edges", "message"),
    [
        (
            np.zeros(3),
            np.zeros((9, 9)),
            r"corners must be \(K, 2\) finite \(x, y\) px, got shape \(3,\)",
        ),
        (np.array([[1.0, np.nan]]), np.zeros((9, 9)), "corners must be"),
        (np.zeros((1, 2)), np.zeros(9), r"edges must be an \(H, W\) image, got shape \(9,\)"),
    ],
)
def test_bad_input_is_named(corners, edges, message):
    with pytest.raises(ValueError, match=message):
        group_corners(corners, edges, CONFIG)


def test_bad_prior_and_config_are_named():
    with pytest.raises(ValueError, match="n_corners must be a positive integer, got 0"):
        TargetPrior(0, (10.0, 20.0))
    with pytest.raises(
        ValueError, match=r"size_px_range must be 0 < low <= high, got \(30.0, 20.0\)"
    ):
        TargetPrior(3, (30.0, 20.0))
    with pytest.raises(ValueError, match=r"angles_deg must be one per corner \(4\), got 3"):
        TargetPrior(4, (10.0, 20.0), (90.0, 90.0, 90.0))
    with pytest.raises(ValueError, match=r"contrast must be -1, 0 or \+1, got 0.5"):
        TargetPrior(4, (10.0, 20.0), contrast=0.5)
    with pytest.raises(ConfigError, match="max_contrast_disagreement"):
        GroupingConfig(max_contrast_disagreement=1.5)
    with pytest.raises(ConfigError, match="max_angle_error_deg"):
        GroupingConfig(max_angle_error_deg=-1.0)
    with pytest.raises(ConfigError, match="min_coverage"):
        GroupingConfig(min_coverage=1.5)
    with pytest.raises(TypeError, match="target must be a TargetPrior or None, got str"):
        EventPipeline().set_target("triangle")


# -- the choice ---------------------------------------------------------------------------------
CENTRE = (120.0, 90.0)


def test_the_named_shape_is_chosen_by_its_corner_count():
    near_square, far_triangle = group((110.0, 90.0), 4, 30.0), group((30.0, 30.0), 3, 30.0)
    groups = [near_square, far_triangle]
    assert select_group(groups, CENTRE, TargetPrior(3, (25.0, 35.0))) is far_triangle
    assert select_group(groups, CENTRE, TargetPrior(4, (25.0, 35.0))) is near_square
    # A count that none has: the nearest count (5 is one from 4).
    assert select_group(groups, CENTRE, TargetPrior(5, (25.0, 35.0))) is near_square


def test_the_named_shape_is_chosen_by_its_size_among_equal_counts():
    small_near, large_far = group((125.0, 95.0), 3, 20.0), group((200.0, 40.0), 3, 36.0)
    groups = [small_near, large_far]
    assert select_group(groups, CENTRE, TargetPrior(3, (30.0, 40.0))) is large_far
    assert select_group(groups, CENTRE, TargetPrior(3, (15.0, 25.0))) is small_near
    assert select_group(groups, CENTRE) is small_near


def test_the_size_tolerance_widens_the_range():
    near, far = group((120.0, 80.0), 3, 34.0), group((30.0, 150.0), 3, 29.0)
    prior = TargetPrior(3, (20.0, 30.0))
    assert select_group([near, far], CENTRE, prior, size_tolerance=0.0) is far  # 34 > 30
    assert select_group([near, far], CENTRE, prior, size_tolerance=0.1) is far  # 34 > 33
    assert select_group([near, far], CENTRE, prior, size_tolerance=0.2) is near  # both in


def test_a_named_target_never_takes_a_group_of_two_corners_more():
    pentagon, square = group((120.0, 90.0), 5, 30.0), group((30.0, 30.0), 4, 30.0)
    triangle = TargetPrior(3, (25.0, 35.0))
    assert select_group([pentagon], CENTRE, triangle) is pentagon  # no limit: the best there is
    assert select_group([pentagon], CENTRE, triangle, max_extra_corners=1) is None
    assert select_group([pentagon], CENTRE, triangle, max_extra_corners=2) is pentagon
    assert select_group([pentagon, square], CENTRE, triangle, max_extra_corners=1) is square
    assert select_group([pentagon], CENTRE, max_extra_corners=0) is pentagon  # no target, no limit
    # Fewer corners are a part of the target in view: kept.
    assert (
        select_group([square], CENTRE, TargetPrior(6, (25.0, 35.0)), max_extra_corners=0) is square
    )


def test_without_a_name_the_nearest_the_centre():
    groups = [
        group((30.0, 30.0), 3, 20.0),
        group((150.0, 100.0), 4, 20.0),
        group((90.0, 60.0), 5, 20.0),
    ]
    assert select_group(groups, CENTRE) is groups[1]  # 31.6 px from it, the others 42.4, 108
    assert select_group(groups, (40.0, 40.0)) is groups[0]


def test_closed_groups_come_first_and_open_ones_are_rejected_when_asked():
    texture, polygon = group((120.0, 90.0), 3, 20.0, closed=False), group((60.0, 40.0), 3, 20.0)
    assert select_group([texture, polygon], CENTRE) is polygon  # though farther
    assert select_group([texture, polygon], CENTRE, TargetPrior(3, (15.0, 25.0))) is polygon
    assert select_group([texture], CENTRE) is texture  # none closed: the best open one
    assert select_group([texture], CENTRE, reject_open=True) is None
    assert select_group([], CENTRE) is None


def test_corners_nearer_than_the_vertex_radius_count_once():
    """A triangle off the view's centre: its top's three vertices and its base's, each 10 px
    radially outward (the parallax of its height)."""
    top = regular_polygon(3, 30.0, 0.3) + np.array([60.0, 40.0])
    base = top + 10.0 * (top - top.mean(axis=0)) / 30.0
    both = np.vstack([top, base])
    assert vertex_count(both, 0.0) == 6
    assert vertex_count(both, 9.99) == 6
    assert vertex_count(both, 10.01) == 3
    assert vertex_count(top, 51.0) == 3 and vertex_count(top, 52.0) == 1  # sides 52.0 px
    assert vertex_count(np.empty((0, 2)), 5.0) == 0 and vertex_count(top[:1], 5.0) == 1
    # The chain links: three corners 8 px apart in a row are one vertex at 9 px.
    assert vertex_count(np.array([[0.0, 0.0], [8.0, 0.0], [16.0, 0.0]]), 9.0) == 1


def test_a_named_target_seen_with_its_base_is_chosen_by_its_vertices():
    triangle = TargetPrior(3, (25.0, 35.0))
    top = regular_polygon(3, 30.0, 0.3) + np.array([60.0, 40.0])
    base = top + 10.0 * (top - top.mean(axis=0)) / 30.0
    corners = np.vstack([top, base])
    prism = CornerGroup(corners, corners.mean(axis=0), 40.0 - 5.0, True, np.arange(6))
    pentagon = group((60.0, 40.0), 5, 30.0)  # sides 35.3 px: each corner its own vertex
    strict = {"strict_target": True, "size_tolerance": 0.15, "max_extra_corners": 1}
    assert select_group([prism], CENTRE, triangle, **strict) is None  # six corners
    assert select_group([prism], CENTRE, triangle, **strict, vertex_radius_px=12.5) is prism
    assert select_group([pentagon], CENTRE, triangle, **strict, vertex_radius_px=12.5) is None


def test_the_tracked_objects_peaks_lie_in_the_circle_about_its_corners():
    tracked = np.array([[100.0, 80.0], [140.0, 80.0], [120.0, 120.0]])  # mean (120, 93.33)
    radius = 120.0 - 280.0 / 3.0  # to (120, 120), the farthest: 26.67 px
    beside = 120.0 + radius  # level with the mean, to its right
    peaks = np.array(
        [[120.0, 93.0], [120.0, 103.0], [beside + 4.99, 280 / 3], [beside + 5.01, 280 / 3]]
    )
    np.testing.assert_array_equal(tracked_peaks(peaks, tracked, 5.0), [True, True, True, False])
    np.testing.assert_array_equal(tracked_peaks(peaks, tracked, 0.0), [True, True, False, False])
    np.testing.assert_array_equal(tracked_peaks(peaks, np.empty((0, 2)), 5.0), [False] * 4)


def test_corners_held_together_are_one_group_with_those_their_edges_link():
    """A square turning in place fires about its corners only (the sides' middles move along
    themselves): four pieces of outline, one corner each."""
    square = regular_polygon(4, 30.0, np.pi / 4) + np.array([120.0, 90.0])
    pieces = np.zeros((180, 240), np.uint8)
    for corner in square:
        cv2.circle(pieces, tuple(int(v) for v in np.rint(corner)), 6, 1, 2)
    assert sorted(len(g.index) for g in group_corners(square, pieces, CONFIG)) == [1, 1, 1, 1]
    (whole,) = group_corners(square, pieces, CONFIG, together=np.ones(4, bool))
    assert sorted(whole.index) == [0, 1, 2, 3]
    held = np.array([True, True, False, False])
    parts = group_corners(square, pieces, CONFIG, together=held)
    assert sorted(len(g.index) for g in parts) == [1, 1, 2]
    # Held with two of its corners, a whole outline brings its others in.
    pentagon = regular_polygon(5, 30.0, 0.2) + np.array([120.0, 90.0])
    held = np.array([True, True, False, False, False])
    (whole,) = group_corners(pentagon, outlines(pentagon), CONFIG, together=held)
    assert sorted(whole.index) == [0, 1, 2, 3, 4] and whole.closed


@pytest.mark.parametrize("shape", ["triangle", "pentagon"])
def test_a_named_target_turning_in_place_stays_tracked(shape):
    """Reach, then align: grouping by outline alone loses the turning polygon at the first
    re-check of the turn (its sides' middles are silent); the tracked corners keep it. (The
    square's reach along its balanced direction leaves two sides too faint for the window:
    two open pairs too small for the target, never tracked.)"""
    template, traj, duration = polygon_case(shape, "rotation", speed_px_per_s=50.0)
    events = polygon_events(template, traj, duration)
    cfg = GroupingConfig(enabled=True, strict_target=True)
    pipe = EventPipeline(PerceptionConfig(grouping=cfg))
    pipe.set_target(TargetPrior(len(template), (27.0, 33.0)))
    for chunk, t in chunks(events, 20_000, round(duration * 1e6)):
        pipe.process(chunk, until_us=t, motion=image_motion(traj, (t - 20_000) * 1e-6))
    assert pipe.n_switch == 0 and pipe.tracking
    assert_corners_of(pipe.corners, traj.vertices(template, duration), 3.0)


def test_a_strict_target_takes_no_group_its_sides_do_not_explain():
    """A can: its false corners' hull explains little of its round outline, seen whole or in
    part (open); a prism's sides explain all of theirs, open or closed."""
    square = regular_polygon(4, 30.0, np.pi / 4) + np.array([120.0, 90.0])
    can = np.zeros((180, 240), np.uint8)
    cv2.circle(can, (120, 90), 30, 1, 2)
    (round_one,) = group_corners(square, can, CONFIG)
    (prism,) = group_corners(square, outlines(square), CONFIG)
    assert prism.explained == 1.0 and 0.2 < round_one.explained < 0.8
    part = can.copy()
    part[:, :100] = 0  # a third of the arc out of view: open
    (round_part,) = group_corners(square, part, CONFIG)
    assert not round_part.closed and round_part.explained < 0.8
    rectangle = TargetPrior(4, (27.0, 33.0))
    strict = {"strict_target": True, "min_explained": round_one.explained + 0.01}
    assert select_group([round_one], CENTRE, rectangle, **strict) is None
    assert select_group([round_part], CENTRE, rectangle, **{**strict, "min_explained": 0.8}) is None
    assert select_group([prism], CENTRE, rectangle, **{**strict, "min_explained": 1.0}) is prism
    loose = {**strict, "min_explained": round_one.explained - 0.01}
    assert select_group([round_one], CENTRE, rectangle, **loose) is round_one  # open
    assert select_group([round_one], CENTRE, rectangle, min_explained=1.0) is round_one  # lax
    assert group_corners(square[:2], can, CONFIG)[0].explained == 1.0  # two: no hull


# The kite's angles from its half-diagonals (tip 1, tail 0.8, sides 0.55): 2 atan(0.55 / 1) at
# the tip, 2 atan(0.55 / 0.8) at the tail, the rest of 360 deg shared by its two sides.
KITE = np.array([(1.0, 0.0), (0.0, 0.55), (-0.8, 0.0), (0.0, -0.55)])
TIP, TAIL = 2 * np.degrees(np.arctan(0.55)), 2 * np.degrees(np.arctan(0.55 / 0.8))
KITE_ANGLES = (TIP, (360.0 - TIP - TAIL) / 2, TAIL, (360.0 - TIP - TAIL) / 2)


def test_interior_angles_of_known_polygons():
    np.testing.assert_allclose(interior_angles_deg(KITE), KITE_ANGLES)
    np.testing.assert_allclose(interior_angles_deg(regular_polygon(3, 20.0, 0.7)), [60.0] * 3)
    np.testing.assert_allclose(interior_angles_deg(regular_polygon(5, 9.0)), [108.0] * 5)
    rectangle = np.array([(0.0, 0.0), (50.0, 0.0), (50.0, 30.0), (0.0, 30.0)])
    np.testing.assert_allclose(interior_angles_deg(rectangle[::-1]), [90.0] * 4)  # clockwise


def test_the_angle_error_is_the_largest_of_the_sorted_angles_differences():
    kite = 30.0 * KITE + np.array([120.0, 90.0])
    order = [2, 0, 3, 1]  # any order of corners: the hull orders them
    assert angle_error_deg(kite[order], (90.0,) * 4) == pytest.approx(90.0 - TIP)
    assert angle_error_deg(kite, KITE_ANGLES[::-1]) == pytest.approx(0.0, abs=1e-9)
    assert angle_error_deg(kite, (60.0,) * 3) == 0.0  # another count: cannot tell
    assert angle_error_deg(kite, ()) == 0.0  # no angles
    inside = np.vstack([kite[:3], [[120.0, 90.0]]])  # a corner inside the others' hull
    assert angle_error_deg(inside, (90.0,) * 4) == 0.0
    # With a spare corner: the least error of the subsets that leave one out.
    triangle = regular_polygon(3, 30.0, 0.4) + np.array([120.0, 90.0])
    false = np.vstack([triangle, [[175.0, 95.0]]])  # a false corner beside it, on the hull
    assert angle_error_deg(false, (60.0,) * 3) == 0.0  # no spare: another count
    assert angle_error_deg(false, (60.0,) * 3, extra=1) == pytest.approx(0.0, abs=1e-4)
    part = (regular_polygon(5, 30.0, 0.2) + np.array([120.0, 90.0]))[:4]  # 4 of a pentagon's
    # Its best three: two 72 deg angles and a 36 (or 36, 36 and 108): 24 deg from 60 at best.
    assert angle_error_deg(part, (60.0,) * 3, extra=1) == pytest.approx(24.0)
    assert angle_error_deg(part, (60.0,) * 3, extra=0) == 0.0
    assert angle_error_deg(np.vstack([part, [[0.0, 0.0]]]), (60.0,) * 3, extra=1) == 0.0


def test_a_strict_target_takes_no_group_of_its_count_but_not_its_angles():
    """A kite for a rectangle: four corners, 58-117 deg against 90."""
    rectangle = np.array([(95.0, 75.0), (145.0, 75.0), (145.0, 105.0), (95.0, 105.0)])
    kite = 30.0 * KITE + np.array([120.0, 90.0])
    make = lambda c: CornerGroup(c, c.mean(axis=0), 29.0, True, np.arange(4))  # noqa: E731
    square_ones, kites = make(rectangle), make(kite)
    prior = TargetPrior(4, (25.0, 35.0), (90.0,) * 4)
    strict = {"strict_target": True, "max_angle_error_deg": 20.0}
    assert select_group([kites], CENTRE, prior, **strict) is None
    assert select_group([kites, square_ones], CENTRE, prior, **strict) is square_ones
    wide = {**strict, "max_angle_error_deg": 90.0 - TIP + 0.1}
    assert select_group([kites], CENTRE, prior, **wide) is kites
    assert select_group([kites], CENTRE, prior, max_angle_error_deg=20.0) is kites  # lax
    unknown = TargetPrior(4, (25.0, 35.0))  # no angles named: any
    assert select_group([kites], CENTRE, unknown, **strict) is kites


def test_a_strict_target_takes_no_open_group_with_a_spare_corner_that_does_not_fit():
    """A pentagon's four corners in view for a triangle (one corner more, open); the triangle
    with a false corner beside it is still taken, and a group whose spare corner is a vertex
    counted twice (its base's beside its top's) is not judged by its angles."""
    pentagon = regular_polygon(5, 30.0, 0.2) + np.array([120.0, 90.0])
    triangle = regular_polygon(3, 30.0, 0.4) + np.array([120.0, 90.0])

    def make(corners: np.ndarray) -> CornerGroup:
        return CornerGroup(corners, corners.mean(axis=0), 30.0, False, np.arange(len(corners)))

    part, false = make(pentagon[:4]), make(np.vstack([triangle, [[175.0, 95.0]]]))
    prior = TargetPrior(3, (25.0, 35.0), (60.0,) * 3)
    strict = {"strict_target": True, "max_angle_error_deg": 20.0, "max_extra_corners": 1}
    assert select_group([part], CENTRE, prior, **strict) is None
    assert select_group([part], CENTRE, prior, **{**strict, "max_angle_error_deg": 24.1}) is part
    assert select_group([part, false], CENTRE, prior, **strict) is false
    doubled = make(np.vstack([pentagon[:3], pentagon[2] + 4.0]))  # 3 of it, one seen twice
    assert angle_error_deg(doubled.corners, prior.angles_deg, 1) > 20.0
    assert select_group([doubled], CENTRE, prior, **strict, vertex_radius_px=8.0) is doubled


def test_a_spare_corner_beyond_the_subsets_outline_is_another_polygons_vertex():
    """A hexagon's five corners in view hold a rectangle (its vertices 0, 1, 3, 4; 1 : sqrt 3)
    whose angles fit a rectangle's; its fifth corner lies half its size outside it. A false
    corner on a rectangle's side lies on its outline."""
    hexagon = regular_polygon(6, 30.0) + np.array([120.0, 90.0])
    five = hexagon[:5]
    rectangle = (90.0,) * 4
    assert angle_error_deg(five, rectangle, extra=1) == pytest.approx(0.0, abs=1e-4)
    assert angle_error_deg(five, rectangle, 1, max_spare_offset=0.55) == pytest.approx(0, abs=1e-4)
    # Leaving vertex 1 out: it lies 0.5 of the radius outside, 0.4 of that subset's size
    # (1.25 radii), whose angles are 60-120 deg; the rectangle's spare lies 0.5 of its size out.
    assert angle_error_deg(five, rectangle, 1, max_spare_offset=0.45) == pytest.approx(30.0)
    assert angle_error_deg(five, rectangle, 1, max_spare_offset=0.35) == 180.0
    corners = np.array([(95.0, 75.0), (145.0, 75.0), (145.0, 105.0), (95.0, 105.0)])
    false = np.vstack([corners, [[120.0, 74.0]]])  # 1 px out of the top side's middle
    size = np.hypot(25.0, 15.0)  # the rectangle's corners from their mean
    assert angle_error_deg(false, rectangle, 1, max_spare_offset=1.1 / size) < 1e-4
    assert angle_error_deg(false, rectangle, 1, max_spare_offset=0.9 / size) == 180.0
    group = CornerGroup(five, five.mean(axis=0), 30.0, False, np.arange(5))
    prior = TargetPrior(4, (25.0, 35.0), rectangle)
    strict = {"strict_target": True, "max_angle_error_deg": 20.0, "max_extra_corners": 1}
    assert select_group([group], CENTRE, prior, **strict) is group
    assert select_group([group], CENTRE, prior, **strict, max_spare_offset=0.25) is None


def test_a_closed_group_is_held_to_the_closer_bound():
    """A hexagon missing a corner, seen whole (closed): angles 90, 90 and three of 120 deg,
    18 from a pentagon's 108; seen in part (open) the looser bound takes it."""
    five = (regular_polygon(6, 30.0) + np.array([120.0, 90.0]))[:5]
    pentagon = (108.0,) * 5
    assert angle_error_deg(five, pentagon) == pytest.approx(18.0)
    make = lambda closed: CornerGroup(five, five.mean(axis=0), 30.0, closed, np.arange(5))  # noqa: E731
    closed, open_ = make(True), make(False)
    prior = TargetPrior(5, (25.0, 35.0), pentagon)
    strict = {"strict_target": True, "max_angle_error_deg": 20.0}
    assert select_group([closed], CENTRE, prior, **strict) is closed
    assert select_group([closed], CENTRE, prior, **strict, max_closed_angle_error_deg=14.0) is None
    assert select_group([open_], CENTRE, prior, **strict, max_closed_angle_error_deg=14.0) is open_
    assert (
        select_group([closed], CENTRE, prior, **strict, max_closed_angle_error_deg=18.1) is closed
    )
    looser = {**strict, "max_closed_angle_error_deg": 30.0, "max_angle_error_deg": 17.0}
    assert select_group([closed], CENTRE, prior, **looser) is None  # never looser than open


def square_outline_polarity(leading: int, shape: tuple[int, int] = (180, 240)) -> np.ndarray:
    """The polarity image of a 41 px square (x 100-140, y 70-110) moving along +x: its right
    side fires ``leading``, its left side the other, its top and bottom nothing."""
    polarity = np.zeros(shape, np.int8)
    polarity[70:111, 139:142] = leading
    polarity[70:111, 99:102] = -leading
    return polarity


SQUARE_CORNERS = np.array([(100.0, 70.0), (140.0, 70.0), (140.0, 110.0), (100.0, 110.0)])


def test_the_outlines_polarity_against_the_motion_says_darker_or_brighter():
    right = ImageMotion((50.0, 0.0))
    # A dark square moving right: its leading (right) side turns the table dark, OFF.
    votes = 2 * int(0.6 * 40.0)  # the two sides across the motion, 24 points each
    assert outline_contrast(SQUARE_CORNERS, square_outline_polarity(-1), right) == (-1.0, votes)
    assert outline_contrast(SQUARE_CORNERS, square_outline_polarity(+1), right) == (1.0, votes)
    # Moving left, the same events say the other shade; its sides along the motion never vote.
    left = ImageMotion((-50.0, 0.0))
    assert outline_contrast(SQUARE_CORNERS, square_outline_polarity(-1), left) == (1.0, votes)
    assert (
        outline_contrast(SQUARE_CORNERS, square_outline_polarity(-1), ImageMotion((0.0, 50.0)))[1]
        == 0
    )
    # Slower than the floor across its sides: no vote; one side's events lost: half the votes.
    slow = outline_contrast(SQUARE_CORNERS, square_outline_polarity(-1), ImageMotion((4.0, 0.0)))
    assert slow == (0.0, 0)
    one_side = square_outline_polarity(-1)
    one_side[:, 99:102] = 0
    assert outline_contrast(SQUARE_CORNERS, one_side, right) == (-1.0, votes // 2)
    # The events farther than reach_px from a side are not its.
    assert outline_contrast(SQUARE_CORNERS, np.roll(one_side, 5, axis=1), right) == (0.0, 0)
    assert outline_contrast(SQUARE_CORNERS[:2], square_outline_polarity(-1), right) == (0.0, 0)


def test_the_outline_contrast_votes_on_every_side_of_the_hull_across_the_motion():
    """Every pixel ON, so each voting point says the sign of its side's speed along its
    outward normal: the count and the mean are the sides' points by hand (int(0.6 x length)
    each, one for a side under 2 px, none under 1 px)."""
    on = np.ones((180, 240), np.int8)
    # At 5.5 px/s the square's two sides across the motion vote (0.5 above the floor of 5).
    slow = ImageMotion((5.5, 0.0))
    assert outline_contrast(SQUARE_CORNERS, on, slow) == (0.0, 48)
    assert outline_contrast(SQUARE_CORNERS, on, slow, min_speed_px_per_s=6.0) == (0.0, 0)
    # A right triangle moving down: the top (normal -y) 24 points of -1, the hypotenuse (normal
    # (1, 1)/sqrt 2, 7.1 px/s) int(0.6 x 56.6) = 33 of +1, the left side along the motion none.
    triangle = np.array([(40.0, 30.0), (80.0, 30.0), (40.0, 70.0)])
    assert outline_contrast(triangle, on, ImageMotion((0.0, 10.0))) == (9 / 57, 57)
    # The square's corner cut by a 1.4 px side: one point of it votes, beside the right side's
    # 23 (39 px) and the left's 24; cut by a 0.7 px side, none of it, and the left side,
    # after it in the hull's order, still votes.
    right = ImageMotion((50.0, 0.0))
    cut = np.array([(100.0, 70.0), (140.0, 70.0), (140.0, 109.0), (139.0, 110.0), (100.0, 110.0)])
    assert outline_contrast(cut, on, right) == (0.0, 48)
    nicked = cut.copy()
    nicked[2:4] = (140.0, 109.5), (139.5, 110.0)
    assert outline_contrast(nicked, on, right) == (-1 / 47, 47)
    # A side of exactly 1 px counts: a thin triangle's base, the one side across the motion.
    thin = np.array([(100.0, 70.0), (101.0, 70.0), (100.5, 110.0)])
    assert outline_contrast(thin, on, ImageMotion((0.0, 10.0))) == (-1.0, 1)


def test_the_outline_contrast_reads_the_events_within_reach_of_each_side():
    """A side reads the events from reach_px inside it to reach_px outside it, both ends
    included: the square's right side (x = 140, moving right) with ON events in one column."""
    right = ImageMotion((50.0, 0.0))
    for column, votes in ((137, 24), (143, 24), (136, 0), (144, 0)):
        polarity = np.zeros((180, 240), np.int8)
        polarity[:, column] = 1
        expected = (1.0, votes) if votes else (0.0, 0)
        assert outline_contrast(SQUARE_CORNERS, polarity, right) == expected, column
    # Exactly the floor's speed across the sides votes; a hull whose sides are all under a
    # pixel has no point to vote.
    on = np.ones((180, 240), np.int8)
    assert outline_contrast(SQUARE_CORNERS, on, ImageMotion((5.0, 0.0))) == (0.0, 48)
    speck = np.array([(100.0, 100.0), (100.5, 100.0), (100.0, 100.5)])
    assert outline_contrast(speck, on, right) == (0.0, 0)


@pytest.mark.parametrize("border", ["left", "right", "top", "bottom"])
def test_the_outline_contrast_reads_the_border_pixel_for_a_side_beyond_it(border):
    """A side 1 px inside the border reads its samples past the border at the border's pixel
    (clipped, never wrapped to the other side): OFF there, ON in the two rows or columns beside
    the other border, which a wrapped read would reach."""
    width, height = 240, 180
    polarity = np.zeros((height, width), np.int8)
    x0, x1, y0, y1 = 1.0, 41.0, 70.0, 110.0  # the left side at x = 1
    if border == "left":
        polarity[:, 0], polarity[:, -2:] = -1, 1
        motion = ImageMotion((-50.0, 0.0))
    elif border == "right":
        x0, x1 = width - 42.0, width - 2.0
        polarity[:, -1], polarity[:, :2] = -1, 1
        motion = ImageMotion((50.0, 0.0))
    elif border == "top":
        x0, x1, y0, y1 = 100.0, 140.0, 1.0, 41.0
        polarity[0], polarity[-2:] = -1, 1
        motion = ImageMotion((0.0, -50.0))
    else:
        x0, x1, y0, y1 = 100.0, 140.0, height - 42.0, height - 2.0
        polarity[-1], polarity[:2] = -1, 1
        motion = ImageMotion((0.0, 50.0))
    corners = np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
    # The side at the border moves outward and fired OFF: darker than about it.
    assert outline_contrast(corners, polarity, motion) == (-1.0, 24)


def test_the_edges_polarity_is_the_latest_events_on_the_edges():
    latest_on = np.array([[5, 0, 7], [3, -1, 9]])
    latest_off = np.array([[4, 0, 8], [6, -1, 2]])
    edges = np.array([[1, 1, 1], [1, 0, 1]], np.uint8)
    polarity = edge_polarity(latest_on, latest_off, edges)
    assert polarity.dtype == np.int8
    np.testing.assert_array_equal(polarity, [[1, 1, -1], [-1, 0, 1]])  # a tie is ON


def test_contrast_is_judged_only_on_enough_votes():
    """The square's outline (48 votes, OFF ahead: darker) gets its contrast at 48 votes asked
    and keeps the unknown 0 at 49; a group with none keeps its own."""
    square = CornerGroup(SQUARE_CORNERS, SQUARE_CORNERS.mean(axis=0), 28.3, True, np.arange(4))
    known = replace(square, contrast=0.5)
    polarity, right = square_outline_polarity(-1), ImageMotion((50.0, 0.0))
    judged = judge_contrast([square, known], polarity, right, min_votes=48)
    assert [g.contrast for g in judged] == [-1.0, -1.0]
    assert judged[0].corners is square.corners  # the group as it was, its contrast set
    unjudged = judge_contrast([square, known], polarity, right, min_votes=49)
    assert unjudged[0] is square and unjudged[1] is known


def test_a_point_is_in_view_on_its_border_pixels_and_inside_an_inset():
    view = (240, 180)
    for point in ((0.0, 0.0), (239.0, 179.0), (0.0, 179.0), (239.0, 0.0)):
        assert point_in_view(point, view), point
    for point in ((-0.1, 5.0), (239.1, 5.0), (5.0, -0.1), (5.0, 179.1)):
        assert not point_in_view(point, view), point
    assert point_in_view((1.0, 178.0), view, inset=1.0)
    assert not point_in_view((0.9, 5.0), view, inset=1.0)
    assert not point_in_view((5.0, 178.1), view, inset=1.0)


def test_an_open_group_beside_the_confirmed_circle_needs_a_margin():
    """By default only a centre within the confirmed circle itself passes."""
    view, reach = (240, 180), 40.0
    inside = group((120.0, 90.0), 2, 30.0, closed=False)
    assert open_group_allowed(inside, view, reach, (np.array([120.0, 120.0]), 30.0))
    assert not open_group_allowed(inside, view, reach, (np.array([120.0, 120.5]), 30.0))


def test_a_strict_target_takes_no_group_of_the_other_shade():
    def make(contrast: float) -> CornerGroup:
        return CornerGroup(
            SQUARE_CORNERS, SQUARE_CORNERS.mean(axis=0), 28.3, True, np.arange(4), contrast=contrast
        )

    dark = TargetPrior(4, (25.0, 35.0), contrast=-1)
    strict = {"strict_target": True, "max_contrast_disagreement": 0.5}
    sheet, prism, unknown = make(0.9), make(-0.3), make(0.0)
    assert select_group([sheet], CENTRE, dark, **strict) is None
    assert select_group([make(0.5)], CENTRE, dark, **strict) is not None  # at the bound
    assert select_group([sheet, prism], CENTRE, dark, **strict) is prism
    assert select_group([unknown], CENTRE, dark, **strict) is unknown
    assert select_group([sheet], CENTRE, TargetPrior(4, (25.0, 35.0)), **strict) is sheet
    assert select_group([sheet], CENTRE, TargetPrior(4, (25.0, 35.0), contrast=1), **strict)
    assert select_group([sheet], CENTRE, dark, max_contrast_disagreement=0.5) is sheet  # lax


@pytest.mark.parametrize(("contrast", "hint"), [(-1, True), (1, True), (0, True), (-1, False)])
def test_the_pipeline_keeps_the_square_of_the_named_shade(contrast, hint):
    """A dark and a bright square of one size on a grey table, translating together: a named
    shade is chosen by its outline's polarity, an unnamed one, or one named without a motion
    hint to judge the polarity by, by the distance to the centre (the bright one's)."""
    square = regular_polygon(4, 25.0, np.pi / 4)
    velocity = (30.0, 12.0)
    trajectories = {-1: Trajectory((40.0, 80.0), velocity), 1: Trajectory((125.0, 80.0), velocity)}
    shades = {-1: 0.1, 1: 1.0}
    events = np.concatenate(
        [
            polygon_events(
                square, trajectories[k], DURATION_S, foreground=shades[k], background=0.4
            )
            for k in (-1, 1)
        ]
    )
    events = events[np.argsort(events["t"], kind="stable")]
    cfg = GroupingConfig(enabled=True, strict_target=True)
    pipe = EventPipeline(PerceptionConfig(grouping=cfg))
    pipe.set_target(TargetPrior(4, (22.0, 28.0), (90.0,) * 4, contrast))
    end = round(DURATION_S * 1e6)
    for chunk, t in chunks(events, 20_000, end):
        motion = image_motion(trajectories[-1], (t - 20_000) * 1e-6) if hint else None
        pipe.process(chunk, until_us=t, motion=motion)
    chosen = trajectories[contrast if contrast and hint else 1]
    assert_corners_of(pipe.corners, chosen.vertices(square, DURATION_S), 3.0)


def test_an_open_group_is_allowed_where_the_border_may_cut_it_or_on_the_confirmed_object():
    view, reach = (240, 180), 40.0  # the centre is "inside" on [40, 199] x [40, 139]
    inside = group((120.0, 90.0), 2, 30.0, closed=False)
    assert not open_group_allowed(inside, view, reach)
    for centre in ((39.9, 90.0), (200.1, 90.0), (120.0, 39.9), (120.0, 139.1)):  # each border
        assert open_group_allowed(group(centre, 2, 30.0, closed=False), view, reach), centre
    for centre in ((40.0, 90.0), (199.0, 90.0), (120.0, 40.0), (120.0, 139.0)):  # just inside
        assert not open_group_allowed(group(centre, 2, 30.0, closed=False), view, reach), centre
    seen = (np.array([120.0, 120.0]), 25.0)  # the object last chosen closed, 30 px away
    assert open_group_allowed(inside, view, reach, seen, near_px=5.0)  # 30 <= 25 + 5
    assert not open_group_allowed(inside, view, reach, seen, near_px=4.9)


def square_pipeline(margin: float, tracking: bool = True) -> EventPipeline:
    cfg = GroupingConfig(enabled=True, strict_target=True, confirm_margin_px=margin)
    pipe = EventPipeline(PerceptionConfig(grouping=cfg).merged({"tracking": {"enabled": tracking}}))
    pipe.set_target(TargetPrior(4, (25.0, 35.0), (90.0,) * 4))
    return pipe


def feed(
    pipe: EventPipeline, events: np.ndarray, trajectory: Trajectory, end_us: int, start_us: int = 0
) -> None:
    for chunk, t in chunks(events, 20_000, end_us):
        if t > start_us:
            pipe.process(chunk, until_us=t, motion=image_motion(trajectory, (t - 20_000) * 1e-6))


@pytest.mark.parametrize(("y", "kept"), [(90.0, False), (38.0, True)])
def test_a_part_in_full_view_is_not_the_target_unless_the_border_may_cut_it(y, kept):
    """A square sliding along its horizontal sides fires only its vertical ones: an open
    outline, two corners of one side. In mid-view it cannot be a part the border cuts (the
    target's circle about it fits), and with the confirmation it is not taken; by the top
    border it is, as without the confirmation."""
    square = regular_polygon(4, 30.0, np.pi / 4)  # sides along x and y
    trajectory = Trajectory((80.0, y), (40.0, 0.0))
    events = polygon_events(square, trajectory, 1.0, foreground=0.1, background=0.4)
    off, on = square_pipeline(0.0), square_pipeline(5.0)
    for pipe in (off, on):
        feed(pipe, events, trajectory, 1_000_000)
    assert len(off.corners) == 2  # one vertical side's ends
    assert len(on.corners) == (2 if kept else 0)


def test_an_object_seen_closed_stays_the_target_when_its_outline_opens(monkeypatch):
    """A square seen closed, then (the grouping made to judge every outline open) still
    taken where it moves with the image (40 px in the open half: farther than its own circle
    and the margin, 36 px), at an update or read between two; one never seen closed is not,
    whatever the margin."""
    import ebvs_gym.perception.pipeline as pipeline

    square = regular_polygon(4, 30.0, np.pi / 4)
    trajectory = Trajectory((60.0, 60.0), (64.0, 48.0))
    events = polygon_events(square, trajectory, 1.0, foreground=0.1, background=0.4)
    grouped, opened = pipeline.group_corners, {"from_us": 500_000}

    def opening(*args, **kwargs):
        groups = grouped(*args, **kwargs)
        late = pipe.time_us is not None and pipe.time_us >= opened["from_us"]
        return [replace(g, closed=False) for g in groups] if late else groups

    monkeypatch.setattr(pipeline, "group_corners", opening)
    for margin in (0.5, 5.0):  # the last pipeline is read below
        pipe = square_pipeline(margin, tracking=False)  # each update chooses afresh
        feed(pipe, events[events["t"] < 500_000], trajectory, 500_000)
        assert len(pipe.corners) == 4
        feed(pipe, events[events["t"] >= 500_000], trajectory, 1_000_000, start_us=500_000)
        assert_corners_of(pipe.corners, trajectory.vertices(square, 1.0), 3.0)
    # Read 9 ms after an update under a hint of 200 px/s: the peaks and the confirmed object
    # both move 1.8 px, and it is still taken.
    before = pipe.corners
    pipe.process(empty_events(), until_us=1_009_000, motion=ImageMotion((200.0, 0.0)))
    np.testing.assert_allclose(pipe.corners - before, np.tile([1.8, 0.0], (4, 1)), atol=0.05)
    for margin in (5.0, 0.5):
        opened["from_us"] = 0  # open from the start: never confirmed
        pipe = square_pipeline(margin, tracking=False)
        feed(pipe, events, trajectory, 1_000_000)
        assert len(pipe.corners) == 0, margin


@pytest.mark.parametrize("forget", [True, False])
def test_the_confirmation_is_forgotten_once_the_object_leaves_the_view(monkeypatch, forget):
    """A square seen closed slides out of the right border and back, its outline judged open
    from the time it is out: back in full view it is no longer the confirmed object, so it is
    not taken; with the forgetting disabled the memory, moved with the image, would take it."""
    import ebvs_gym.perception.pipeline as pipeline

    square = regular_polygon(4, 30.0, np.pi / 4)
    out_s, back_s = 1.0, 1.6  # out of view from about 0.95 s; back in full view by 1.6 s
    trajectory = Trajectory(
        (50.0, 50.0),
        (200.0, 75.0),
        phases=((out_s, (-200.0, -75.0), 0.0), (back_s, (60.0, 45.0), 0.0)),
    )
    events = polygon_events(square, trajectory, 2.2, foreground=0.1, background=0.4)
    grouped = pipeline.group_corners

    def opening(*args, **kwargs):
        groups = grouped(*args, **kwargs)
        late = pipe.time_us is not None and pipe.time_us >= out_s * 1e6
        return [replace(g, closed=False) for g in groups] if late else groups

    monkeypatch.setattr(pipeline, "group_corners", opening)
    if not forget:
        monkeypatch.setattr(pipeline, "point_in_view", lambda *args, **kwargs: True)
    pipe = square_pipeline(5.0, tracking=False)
    feed(pipe, events[events["t"] < 500_000], trajectory, 500_000)
    assert len(pipe.corners) == 4  # seen closed in mid-view
    feed(pipe, events[events["t"] >= 500_000], trajectory, 2_200_000, start_us=500_000)
    if forget:
        assert len(pipe.corners) == 0
    else:
        assert_corners_of(pipe.corners, trajectory.vertices(square, 2.2), 3.0)


# -- on events -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def scene() -> np.ndarray:
    """A triangle, a square and six zigzag strokes of texture under a translating camera."""
    strokes = texture_strokes(np.random.default_rng(0), 6, avoid=[TRIANGLE, SQUARE])
    return scene_events([TRIANGLE, SQUARE, *strokes], VELOCITY, DURATION_S)


def at_end(polygon: np.ndarray) -> np.ndarray:
    return polygon + 0.5 * DURATION_S * np.asarray(VELOCITY)


def assert_corners_of(corners: np.ndarray, polygon: np.ndarray, bound_px: float) -> None:
    """One corner near each vertex of the polygon, none elsewhere."""
    distance = np.hypot(*(corners[:, None] - polygon[None]).transpose(2, 0, 1))
    assert len(corners) == len(polygon)
    assert sorted(distance.argmin(axis=1)) == list(range(len(polygon)))
    assert distance.min(axis=1).max() <= bound_px


def test_the_peaks_of_a_scene_group_into_its_objects_and_open_texture(scene):
    pipe = EventPipeline()
    pipe.process(scene, until_us=round(DURATION_S * 1e6))
    peaks = pipe.heatmap.peaks(pipe.time_us)[0]
    edges = edge_image(pipe.sae.latest, pipe.time_us, CONFIG.edge_window_us)
    groups = group_corners(peaks, edges, CONFIG)
    closed = [g for g in groups if g.closed]
    assert len(closed) == 2 and len(groups) > 2  # the texture's are open
    square, triangle = sorted(closed, key=lambda g: -len(g.index))
    assert_corners_of(square.corners, at_end(SQUARE), 3.0)
    assert_corners_of(triangle.corners, at_end(TRIANGLE), 3.0)


@pytest.mark.parametrize(
    ("prior", "polygon"),
    [(TargetPrior(4, (28.0, 36.0)), SQUARE), (TargetPrior(3, (21.0, 29.0)), TRIANGLE)],
)
def test_the_pipeline_reports_the_named_objects_corners_only(scene, prior, polygon):
    pipe = EventPipeline(PerceptionConfig(grouping=GroupingConfig(enabled=True)))
    pipe.set_target(prior)
    pipe.reset()  # the target is kept
    pipe.process(scene, until_us=round(DURATION_S * 1e6))
    assert pipe.tracking
    assert_corners_of(pipe.corners, at_end(polygon), 3.0)
    np.testing.assert_allclose(pipe.centroid, at_end(polygon).mean(axis=0), atol=1.5)


def test_a_failed_recheck_reverts_on_the_peaks_it_read_about_the_tracked_corners(scene):
    """Tracked corners that drifted off the square (moved 100 px up, out of view by hand) fail
    their re-check: no group lies about them, and the update that reverts to detection detects
    on what the re-check read, nothing (no centroid, no virtual event at that instant), not
    on a fresh choice among the view's groups; the next update finds the square again."""
    cfg = PerceptionConfig(grouping=GroupingConfig(enabled=True))
    pipe = EventPipeline(cfg.merged({"tracking": {"max_failed_checks": 1}}))
    pipe.set_target(TargetPrior(4, (28.0, 36.0)))
    updates = iter(chunks(scene, 10_000, round(DURATION_S * 1e6)))  # one update a chunk
    for chunk, t in updates:
        pipe.process(chunk, until_us=t)
        if pipe.tracking:
            break
    pipe.tracker.transform(np.array([[1.0, 0.0, 0.0], [0.0, 1.0, -100.0]]))
    for chunk, t in updates:
        pipe.process(chunk, until_us=t)
        if pipe.n_switch:
            break
    assert pipe.recheck_log[-1] == (t, "fail") and not pipe.tracking
    assert pipe.save_surface.events(t)[-1, 0] < t
    chunk, t = next(updates)
    pipe.process(chunk, until_us=t)
    last = pipe.save_surface.events(t)[-1]
    square_now = SQUARE + (t * 1e-6 - 0.5 * DURATION_S) * np.asarray(VELOCITY)  # as at_end
    assert last[0] == t
    assert np.hypot(*(last[1:] - square_now.mean(axis=0))) < 2.0


def test_the_pipeline_hands_its_grouping_bounds_to_the_choice(scene, monkeypatch):
    """Each bound of the config reaches `select_group`, not a default of its own."""
    import ebvs_gym.perception.pipeline as pipeline

    seen = []

    def spy(groups, centre, target=None, **bounds):
        seen.append((centre, bounds))
        return select_group(groups, centre, target, **bounds)

    monkeypatch.setattr(pipeline, "select_group", spy)
    cfg = GroupingConfig(
        enabled=True,
        strict_target=True,
        max_angle_error_deg=23.0,
        max_closed_angle_error_deg=11.5,
        max_spare_offset_share=0.3,
        max_contrast_disagreement=0.7,
        strict_min_explained=0.45,
        reject_open=True,
        max_extra_corners=3,
        size_tolerance=0.2,
        vertex_share=0.4,
    )
    pipe = EventPipeline(PerceptionConfig(grouping=cfg))
    pipe.set_target(TargetPrior(4, (28.0, 36.0), (90.0,) * 4))
    pipe.process(scene, until_us=round(DURATION_S * 1e6))
    assert seen
    for centre, bounds in seen:
        assert centre == (119.5, 89.5)  # the view's centre pixel, (W - 1) / 2, (H - 1) / 2
        assert bounds["reject_open"] is True
        assert bounds["max_extra_corners"] == 3
        assert bounds["size_tolerance"] == 0.2
        assert bounds["vertex_radius_px"] == pytest.approx(0.4 * 28.0)
        assert bounds["max_angle_error_deg"] == 23.0
        assert bounds["max_closed_angle_error_deg"] == 11.5
        assert bounds["max_spare_offset"] == 0.3
        assert bounds["max_contrast_disagreement"] == 0.7
        assert bounds["min_explained"] == 0.45
        assert bounds["strict_target"] is True


def test_a_recheck_confirms_the_closed_object_it_reads():
    """While tracking, the re-checks are the only reads of the grouping: each one that finds
    the object closed confirms it (the memory that lets its outline open later)."""
    square = regular_polygon(4, 30.0, np.pi / 4)
    trajectory = Trajectory((60.0, 60.0), (64.0, 48.0))
    events = polygon_events(square, trajectory, 1.5, foreground=0.1, background=0.4)
    pipe = square_pipeline(5.0)
    forgotten_at = None
    for chunk, t in chunks(events, 20_000, 1_500_000):
        pipe.process(chunk, until_us=t, motion=image_motion(trajectory, (t - 20_000) * 1e-6))
        if pipe.tracking and forgotten_at is None:
            pipe._confirmed, forgotten_at = None, t
    assert forgotten_at is not None
    assert any(t > forgotten_at and outcome == "pass" for t, outcome in pipe.recheck_log)
    assert pipe.tracking and pipe._confirmed is not None
    np.testing.assert_allclose(
        pipe._confirmed[0], trajectory.vertices(square, 1.5).mean(axis=0), atol=3.0
    )


def test_the_pipeline_hands_its_margins_to_the_open_group_rule(monkeypatch):
    """An open group is judged with the config's re-check margin beside the confirmed circle
    and a reach of the target's largest size, its tolerance and the confirmation margin."""
    import ebvs_gym.perception.pipeline as pipeline

    square = regular_polygon(4, 30.0, np.pi / 4)
    trajectory = Trajectory((60.0, 60.0), (64.0, 48.0))
    events = polygon_events(square, trajectory, 1.0, foreground=0.1, background=0.4)
    grouped, seen = pipeline.group_corners, []

    def every_outline_open(*args, **kwargs):
        return [replace(g, closed=False) for g in grouped(*args, **kwargs)]

    def spy(group, view_size, reach_px, confirmed=None, near_px=0.0):
        seen.append((view_size, reach_px, near_px))
        return open_group_allowed(group, view_size, reach_px, confirmed, near_px)

    monkeypatch.setattr(pipeline, "group_corners", every_outline_open)
    monkeypatch.setattr(pipeline, "open_group_allowed", spy)
    cfg = GroupingConfig(
        enabled=True, strict_target=True, confirm_margin_px=5.0, tracked_margin_px=9.0,
        size_tolerance=0.2,
    )  # fmt: skip
    pipe = EventPipeline(PerceptionConfig(grouping=cfg).merged({"tracking": {"enabled": False}}))
    pipe.set_target(TargetPrior(4, (25.0, 35.0), (90.0,) * 4))
    feed(pipe, events, trajectory, 1_000_000)
    assert seen
    for view_size, reach_px, near_px in seen:
        assert view_size == (240, 180)
        assert reach_px == pytest.approx(35.0 * 1.2 + 5.0)
        assert near_px == 9.0


def test_the_heat_maps_peaks_can_be_read_at_another_threshold(scene):
    end = round(DURATION_S * 1e6)
    paper, low = (
        EventPipeline(),
        EventPipeline(PerceptionConfig().merged({"heatmap": {"peak_threshold": 0.2}})),
    )
    for pipe in (paper, low):
        pipe.process(scene, until_us=end)
    for threshold, reference in ((None, paper), (0.2, low)):
        for got, want in zip(
            paper.heatmap.peaks(end, None, threshold), reference.heatmap.peaks(end), strict=True
        ):
            np.testing.assert_array_equal(got, want)
    assert len(low.heatmap.peaks(end)[0]) > len(paper.heatmap.peaks(end)[0])


@pytest.mark.parametrize("heatmap_threshold", [0.7, 1.4])
def test_grouping_reads_the_map_at_its_share_of_the_maps_threshold(scene, heatmap_threshold):
    """0.3 of the heat-map's threshold: 0.21 at the paper's 0.7, 0.42 under textured's 1.4."""
    cfg = PerceptionConfig(grouping=GroupingConfig(enabled=True))
    pipe = EventPipeline(cfg.merged({"heatmap": {"peak_threshold": heatmap_threshold}}))
    read, thresholds = pipe.heatmap.peaks, []

    def recording(t_us, affine=None, threshold=None):
        thresholds.append(threshold)
        return read(t_us, affine, threshold)

    pipe.heatmap.peaks = recording
    pipe.process(scene, until_us=round(DURATION_S * 1e6))
    assert thresholds and set(thresholds) == {0.3 * heatmap_threshold}


def test_without_grouping_the_scene_mixes_every_corner(scene):
    pipe = EventPipeline()
    pipe.process(scene, until_us=round(DURATION_S * 1e6))
    assert len(pipe.corners) > 7  # both objects and the texture


def test_grouping_keeps_a_lone_polygons_corners_and_off_changes_nothing():
    template, trajectory, duration = polygon_case("pentagon", "translation")
    events = polygon_events(template, trajectory, duration)
    end = round(duration * 1e6)
    off = EventPipeline()
    # Off, the grouping's settings are not read.
    other = EventPipeline(
        PerceptionConfig(grouping=GroupingConfig(min_coverage=1.0, min_explained=1.0))
    )
    on = EventPipeline(PerceptionConfig(grouping=GroupingConfig(enabled=True)))
    for pipe in (off, other, on):
        pipe.process(events, until_us=end)
    for name, value in vars(off.features()).items():
        np.testing.assert_array_equal(getattr(other.features(), name), value, err_msg=name)
    assert off.n_switch == other.n_switch and off.recheck_log == other.recheck_log
    # On, a lone pentagon keeps all its corners, in the hull's order.
    np.testing.assert_array_equal(np.sort(on.corners, axis=0), np.sort(off.corners, axis=0))
    np.testing.assert_allclose(on.centroid, off.centroid)


# -- the env names its target ---------------------------------------------------------------------
@pytest.mark.parametrize("shape", ["triangle", "rectangle", "pentagon"])
def test_the_env_names_the_tasks_shape_at_its_nominal_size(make_env, shape):
    config = {
        "perception": {"grouping": {"enabled": True}},
        "task": {"circumradius_range_m": [0.05, 0.06]},
    }
    env = make_env(
        "ebvs_gym/EBVSReach-v0", shape=shape, obs_mode="features", config=config
    ).unwrapped
    env.reset(seed=1)
    f = env.scene.intrinsics[0]
    depth = env.scene.camera_height_m() - env.config.task.nominal_height_m
    prior = env.perception.target
    n, angle = {"triangle": (3, 60.0), "rectangle": (4, 90.0), "pentagon": (5, 108.0)}[shape]
    assert prior.n_corners == n
    np.testing.assert_allclose(prior.angles_deg, [angle] * n)
    assert prior.contrast == -1  # the dark prisms on the light table
    np.testing.assert_allclose(prior.size_px_range, (f * 0.05 / depth, f * 0.06 / depth))
    assert depth == pytest.approx(0.45, abs=0.02)  # the working height less the nominal top


@pytest.mark.parametrize(("grey", "contrast"), [(0.95, 1), (0.8, 0), (0.5, -1)])
def test_the_env_names_the_objects_shade_against_the_table(make_env, grey, contrast):
    config = {
        "perception": {"grouping": {"enabled": True}},
        "scene": {"object": {"triangle": {"rgba": [grey, grey, grey, 1.0]}}},
    }
    env = make_env("ebvs_gym/EBVSReach-v0", shape="triangle", obs_mode="features", config=config)
    env.unwrapped.reset(seed=1)
    assert env.unwrapped.config.scene.table.rgba[:3] == (0.8, 0.8, 0.8)
    assert env.unwrapped.perception.target.contrast == contrast


def test_the_env_names_no_target_without_grouping(make_env):
    env = make_env("ebvs_gym/EBVSReach-v0", shape="triangle", obs_mode="features").unwrapped
    env.reset(seed=1)
    assert env.perception.target is None


def test_a_strict_target_takes_no_group_that_cannot_be_it():
    triangle = TargetPrior(3, (25.0, 35.0))
    closed_square = group((120.0, 90.0), 4, 30.0)  # a whole object of another shape
    open_square = group((120.0, 90.0), 4, 30.0, closed=False)  # the target and a false corner
    open_pair = group((30.0, 30.0), 2, 30.0, closed=False)  # a part of the target in view
    closed_pair = group((30.0, 30.0), 2, 30.0)  # a whole (flat) object of another count
    big, small = group((60.0, 60.0), 3, 41.0), group((60.0, 60.0), 3, 21.0)  # outside 25-35
    whole = group((200.0, 150.0), 3, 34.0)  # the farthest from the centre, and the target
    strict = {"strict_target": True, "size_tolerance": 0.15}  # 21.25-40.25 px
    for other in (closed_square, closed_pair, big, small):
        assert select_group([other], CENTRE, triangle, **{**strict, "strict_target": False})
        assert select_group([other], CENTRE, triangle, **strict) is None
        assert select_group([other, whole], CENTRE, triangle, **strict) is whole
    assert select_group([group((60.0, 60.0), 3, 40.0)], CENTRE, triangle, **strict) is not None
    assert select_group([group((60.0, 60.0), 3, 21.5)], CENTRE, triangle, **strict) is not None
    assert select_group([open_square], CENTRE, triangle, **strict) is open_square
    assert select_group([open_pair], CENTRE, triangle, **strict) is open_pair
    assert select_group([closed_square], CENTRE, None, **strict) is closed_square  # no name


# -- the closure's measures, exactly ----------------------------------------------------------
def test_the_coverage_samples_every_pixel_of_each_side_and_counts_those_outside_the_view():
    """A 21 x 17 px rectangle a quarter pixel over the top-left corner of a 20 x 16 view: its
    side samples (half a pixel from each corner, a pixel apart) round to whole pixels; the top
    side's 21 reach x = 0-20 at y = 0, the left side's 17 y = 16-0 at x = 0, the right and
    bottom ones lie outside. 20 + 16 of the 76 fall inside the view, all covered."""
    covered = np.ones((16, 20), np.uint8)
    rect = np.array([(-0.25, -0.25), (20.75, -0.25), (20.75, 16.75), (-0.25, 16.75)])
    assert _coverage(rect, covered) == 36 / 76
    # A 10 x 5 rectangle over the left border: its top and bottom sides' samples at x = -4 to
    # 5 hold 6 in view each, the right side's 5 all, the left side's none: 17 of 30.
    left = np.array([(-4.75, 2.25), (5.25, 2.25), (5.25, 7.25), (-4.75, 7.25)])
    assert _coverage(left, covered) == 17 / 30
    # A point-like polygon has no perimeter: none covered. Under a pixel of perimeter it still
    # has its three samples, one a side, at the sides' middles.
    assert _coverage(np.array([(5.0, 5.0)] * 3), covered) == 0.0
    tiny = np.array([(5.1, 5.1), (5.35, 5.1), (5.1, 5.35)])  # 0.85 px around
    assert _coverage(tiny, covered) == 1.0
    one = np.zeros((16, 20), np.uint8)
    one[5, 5] = 1  # the middles of a 1.4 px triangle's sides all round to (5, 5)
    assert _coverage(np.array([(5.2, 5.2), (5.6, 5.2), (5.2, 5.6)]), one) == 1.0


def test_the_inside_share_is_over_the_shrunk_polygons_pixels_within_the_view():
    mask = np.zeros((30, 40), np.uint8)
    mask[:, 25] = 1
    # Shrunk by half about its centre, the 20 x 16 rectangle is x 15-25, y 14-22: 99 pixels.
    rect = np.array([(10.0, 10.0), (30.0, 10.0), (30.0, 26.0), (10.0, 26.0)])
    assert _inside(rect, np.array([20.0, 18.0]), mask, 0.5) == 9 / 99
    # Over the top-left corner: x 0-30, y 0-20 (651 pixels) in view; its first row and column.
    border = np.zeros((30, 40), np.uint8)
    border[0, :], border[:, 0] = 1, 1
    over = np.array([(-10.0, -8.0), (30.0, -8.0), (30.0, 20.0), (-10.0, 20.0)])
    assert _inside(over, np.array([10.0, 6.0]), border, 1.0) == 51 / 651
    # Over the bottom-right corner: x 10-39, y 10-29 (600) in view; its last column.
    last = np.zeros((30, 40), np.uint8)
    last[:, -1] = 1
    under = np.array([(10.0, 10.0), (50.0, 10.0), (50.0, 40.0), (10.0, 40.0)])
    assert _inside(under, np.array([30.0, 25.0]), last, 1.0) == 20 / 600
    # Wholly left of the view (and ending on its first column's edge): nothing inside.
    for x1 in (-10.0, -1.0):
        out = np.array([(-20.0, 5.0), (x1, 5.0), (x1, 15.0), (-20.0, 15.0)])
        assert _inside(out, out.mean(axis=0), np.ones((30, 40), np.uint8), 1.0) == 0.0


def test_the_explained_share_counts_the_edges_within_reach_on_the_sides():
    """A 20 px square's outline, with size 15 and radius 1 (reach 18 px): the marks inside it,
    3 px off a side on either hand (a side holds what lies within radius + 1, OpenCV's line
    of thickness 2 radius + 1) and at exactly 18 px from its centre count against it, one at
    19 px does not count; with radius 2, 3 px off is on the side and 4 px off is not."""
    square = np.array([(20.0, 20.0), (40.0, 20.0), (40.0, 40.0), (20.0, 40.0)])
    mask = np.zeros((60, 70), np.uint8)
    cv2.polylines(mask, [square.astype(np.int32)], True, 1)
    clean, outline = mask.copy(), int(mask.sum())
    for x, y in ((30, 30), (48, 30), (30, 48), (17, 30), (23, 30), (49, 30)):
        mask[y, x] = 1
    centre = np.array([30.0, 30.0])
    assert _explained(square, centre, 15.0, mask, 1) == outline / (outline + 5)
    wide = clean.copy()
    wide[30, [16, 17, 23, 24]] = 1
    assert _explained(square, centre, 15.0, wide, 2) == (outline + 2) / (outline + 4)
    # Near the top-left corner the reach is clipped at the view's first row and column.
    near = np.zeros((60, 70), np.uint8)
    corner = square - 17.0  # x and y 3-23
    cv2.polylines(near, [corner.astype(np.int32)], True, 1)
    outline = int(near.sum())
    near[13, 0] = near[0, 13] = 1  # 3 px off the sides, 13 px from the centre
    assert _explained(corner, centre - 17.0, 15.0, near, 1) == outline / (outline + 2)
    # No edge within reach, or the reach wholly outside the view: nothing to explain.
    assert _explained(square, centre, 15.0, np.zeros((60, 70), np.uint8), 1) == 1.0
    assert _explained(square + 200.0, centre + 200.0, 15.0, mask, 1) == 1.0
    lone = np.zeros((60, 70), np.uint8)
    lone[30, 30] = 1  # one edge pixel, off the sides
    assert _explained(square, centre, 15.0, lone, 1) == 0.0


def test_a_group_is_closed_at_each_bound_exactly():
    """A clean square outline is explained and covered wholly, with nothing inside: closed at
    min_explained = min_coverage = 1 and max_interior = 0 (the bounds are inclusive)."""
    edges = outlines(SQUARE)
    exact = GroupingConfig(min_explained=1.0, min_coverage=1.0, max_interior=0.0)
    (square,) = group_corners(SQUARE, edges, exact)
    assert square.closed and square.explained == 1.0
    marked = edges.copy()
    marked[95, 165] = 1  # a mark at its centre: inside and unexplained
    assert not group_corners(SQUARE, marked, exact)[0].closed


# -- which outline a corner is on -----------------------------------------------------------
EXACT_LABELS = GroupingConfig(link_radius_px=0, coverage_radius_px=0, cluster_radius_px=10_000.0)


@pytest.mark.parametrize("axis", [0, 1])
def test_a_corner_past_the_border_reads_the_border_pixels_outline(axis):
    """Edges along both borders of one axis (two outlines); a corner rounding past a border is
    on that border's outline, one a pixel in from it on none, one on the far border on the
    other: three groups, each corner alone (never wrapped round, nor read a pixel in)."""
    size = (240, 180)[axis]
    edges = np.zeros((180, 240), np.uint8)
    first, last = [slice(None)] * 2, [slice(None)] * 2
    first[1 - axis], last[1 - axis] = 0, size - 1
    edges[tuple(first)] = edges[tuple(last)] = 1
    for along in ((-0.6, 1.2, size - 1.0), (size - 0.4, size - 2.2, 0.0)):
        corners = np.array([[a, 50.0 + 2.0 * i] for i, a in enumerate(along)])
        if axis == 1:
            corners = corners[:, ::-1]
        groups = group_corners(corners, edges, EXACT_LABELS)
        assert sorted(g.index.tolist() for g in groups) == [[0], [1], [2]], along


def test_a_corner_on_an_outline_is_on_it_though_another_is_within_reach():
    """Two outlines 3 px apart (labels 1 and 2): a corner on the first, within the coverage
    radius of the second, is the first's, as is one on it beyond the second's reach: one group."""
    edges = np.zeros((180, 240), np.uint8)
    edges[20:101, 50] = 1  # label 1, the first in raster order
    edges[25:61, 53] = 1  # label 2
    config = replace(EXACT_LABELS, coverage_radius_px=3)
    groups = group_corners(np.array([(50.0, 40.0), (50.0, 95.0)]), edges, config)
    assert [g.index.tolist() for g in groups] == [[0, 1]]


def test_corners_exactly_the_cluster_radius_apart_link():
    edges = np.zeros((180, 240), np.uint8)
    edges[50, 5:46] = 1
    config = replace(EXACT_LABELS, cluster_radius_px=30.0)
    assert len(group_corners(np.array([(10.0, 50.0), (40.0, 50.0)]), edges, config)) == 1
    assert len(group_corners(np.array([(10.0, 50.0), (40.1, 50.0)]), edges, config)) == 2


@pytest.mark.parametrize(
    ("segments", "linked"),
    [
        (((50, slice(10, 31)), (50, slice(34, 55))), True),  # a 3 px gap: each grows 2 px
        (((50, slice(10, 31)), (50, slice(36, 55))), False),  # 5 px along x
        (((slice(10, 31), 50), (slice(36, 55), 50)), False),  # 5 px along y
        (((50, slice(10, 31)), (55, slice(35, 55))), False),  # (5, 5) px: the disk's corner
    ],
)
def test_the_link_radius_dilates_the_edges_by_a_disk(segments, linked):
    """link_radius_px 2: a disk of radius 2 (5 x 5 without its corners) joins edges 3 px
    apart, not 5 px apart along either axis, nor (5, 5) apart diagonally."""
    edges = np.zeros((180, 240), np.uint8)
    for segment in segments:
        edges[segment] = 1
    # The corners: the first and the last edge pixel in raster order, (x, y).
    corners = np.argwhere(edges)[[0, -1], ::-1].astype(np.float64)
    config = replace(EXACT_LABELS, link_radius_px=2)
    assert (len(group_corners(corners, edges, config)) == 1) == linked


def test_the_coverage_dilates_the_edges_by_a_disk_of_its_radius():
    """An outline 3 px outside the corners' square (scaled by 1.13 about its centre) covers
    its perimeter through a disk of the coverage radius 3: closed; the bare edges, or a disk
    of radius 1, cover too little of it."""
    centre = SQUARE.mean(axis=0)
    edges = outlines((SQUARE - centre) * 1.13 + centre)
    (square,) = group_corners(SQUARE, edges, CONFIG)
    assert square.closed
    covered = cv2.dilate(edges, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7)))
    assert _coverage(square.corners, covered) >= CONFIG.min_coverage
    for near in (edges, cv2.dilate(edges, np.ones((3, 3), np.uint8))):
        assert _coverage(square.corners, near) < CONFIG.min_coverage


def test_integer_corners_group_as_floats():
    (square,) = group_corners(np.rint(SQUARE).astype(np.int64), outlines(SQUARE), CONFIG)
    assert square.corners.dtype == np.float64 and square.centre.dtype == np.float64


# -- the choice's rules at their bounds ------------------------------------------------------
def test_a_target_prior_of_one_corner_is_allowed_and_a_zero_size_is_not():
    assert TargetPrior(1, (5.0, 10.0)).n_corners == 1
    with pytest.raises(ValueError, match="0 < low <= high"):
        TargetPrior(3, (0.0, 10.0))


def test_the_edge_image_holds_the_events_exactly_the_window_old():
    latest = np.array([[100, 99, 101]])
    np.testing.assert_array_equal(edge_image(latest, 150, 50.0), [[1, 0, 1]])


def test_interior_angles_of_collinear_vertices_are_0_and_180_not_nan():
    """Three points on one slanted line: their cosines round to 1 + 2e-16 and -1 - 2e-16,
    clipped back into arccos's domain."""
    line = np.array([(31.2, 42.3), (57.0, 41.6), (82.8, 40.9)])
    np.testing.assert_array_equal(interior_angles_deg(line), [0.0, 180.0, 0.0])


def test_the_angle_test_skips_a_subset_whose_hull_has_fewer_corners():
    """A skewed rectangle's four corners and a fifth inside it: the first subset of four
    (three corners and the inner one) spans a triangle and is passed over, not the end of the
    search; the rectangle's subset gives its angles' error (5 deg)."""
    skewed = np.array([(0.0, 0.0), (40.0, 0.0), (40.0 + 30 * np.tan(np.radians(5.0)), 30.0)])
    skewed = np.vstack([skewed, skewed[0] + skewed[2] - skewed[1]])  # a parallelogram
    corners = np.vstack([skewed[:3], [(20.0, 10.0)], skewed[3:]])
    assert angle_error_deg(corners, (90.0,) * 4, extra=1) == pytest.approx(5.0)


def test_a_spare_corner_on_the_subsets_outline_is_not_too_far_at_a_zero_share():
    """A square's corners and a fifth at the middle of a side: at max_spare_offset 0 the spare
    lies 0 outside the square's subset (kept); every other subset leaves a corner out."""
    square = np.array([(0.0, 0.0), (40.0, 0.0), (40.0, 40.0), (0.0, 40.0)])
    corners = np.vstack([square, [(40.0, 20.0)]])
    assert angle_error_deg(corners, (90.0,) * 4, extra=1, max_spare_offset=0.0) == 0.0


def test_vertices_within_the_radius_count_once_and_at_it_twice():
    pair = np.array([(10.0, 10.0), (10.3, 10.0)])
    assert vertex_count(pair, 0.5) == 1  # a radius under a pixel still merges
    assert vertex_count(np.vstack([pair, [(30.0, 10.0)]]), 0.5) == 2
    assert vertex_count(np.array([(10.0, 10.0), (12.0, 10.0)]), 2.0) == 2  # exactly 2 apart


def test_a_peak_exactly_on_the_tracked_circle_counts_and_none_are_bool():
    tracked = np.array([(10.0, 10.0), (20.0, 10.0)])  # centre (15, 10), radius 5
    peaks = np.array([(15.0, 17.0), (15.0, 17.01)])  # at 5 + 2 and just past it
    np.testing.assert_array_equal(tracked_peaks(peaks, tracked, 2.0), [True, False])
    assert tracked_peaks(peaks, np.empty((0, 2)), 2.0).dtype == bool


def test_select_groups_defaults_and_bounds():
    """No vertex merging by default (two corners 0.5 px apart are two); no explained share
    asked by default; an angle error exactly at its bound passes; a group outside the size
    range ranks after one inside it, though closed and nearer (0.5 px outside)."""
    square = np.array([(100.0, 70.0), (140.0, 70.0), (140.0, 110.0), (100.0, 110.0)])
    doubled = np.vstack([square, [(100.5, 110.0)]])
    five = CornerGroup(doubled, doubled.mean(axis=0), 28.3, True, np.arange(5))
    prior = TargetPrior(4, (25.0, 35.0), (90.0,) * 4)
    assert select_group([five], CENTRE, prior, max_extra_corners=0) is None
    vague = CornerGroup(square, square.mean(axis=0), 28.3, False, np.arange(4), explained=0.9)
    assert select_group([vague], CENTRE, prior, strict_target=True) is vague
    assert select_group([vague], CENTRE, prior, strict_target=True, max_angle_error_deg=0.0)
    inside = CornerGroup(square + 60.0, square.mean(axis=0) + 60.0, 28.3, False, np.arange(4))
    big = CornerGroup(square, np.array(CENTRE), 35.0 * 1.15 + 0.5, True, np.arange(4))
    assert select_group([big, inside], CENTRE, prior, size_tolerance=0.15) is inside


def test_reading_the_corners_between_updates_changes_nothing():
    """A read looks at the state as of the pipeline time without changing it: two pipelines
    fed alike, one read after every chunk (every other one ending between two updates), keep
    the same confirmed object, and report the same corners."""
    square = regular_polygon(4, 30.0, np.pi / 4)
    trajectory = Trajectory((60.0, 60.0), (64.0, 48.0))
    events = polygon_events(square, trajectory, 0.6, foreground=0.1, background=0.4)
    reader, quiet = square_pipeline(5.0, tracking=False), square_pipeline(5.0, tracking=False)
    for chunk, t in chunks(events, 15_000, 585_000):  # the last ends 5 ms after an update
        motion = image_motion(trajectory, (t - 15_000) * 1e-6)
        for pipe in (reader, quiet):
            pipe.process(chunk, until_us=t, motion=motion)
        reader.corners  # noqa: B018 (the read under test)
    assert reader._confirmed is not None
    np.testing.assert_array_equal(reader._confirmed[0], quiet._confirmed[0])
    assert reader._confirmed[1] == quiet._confirmed[1]
    np.testing.assert_array_equal(reader.corners, quiet.corners)
