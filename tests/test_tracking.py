"""Corner tracking and its re-check on sequences that tell rules apart: failures in a row
against failures in all, evidence since the previous check, one corner at a time, exact
thresholds, the own-motion speed, the polygon test of velocity-aware tracking, the heading."""

import numpy as np
import pytest

from ebvs_gym.perception import TrackingConfig
from ebvs_gym.perception.tracking import CornerTracker, expected_silent, motion_heading

SQUARE = np.array([[10.0, 10.0], [50.0, 10.0], [50.0, 50.0], [10.0, 50.0]])
TRIANGLE = np.array([[10.0, 10.0], [50.0, 10.0], [30.0, 45.0]])


def tracker(corners=SQUARE, t_us=0, **kwargs):
    """A started tracker; checks need one corner event and one update a corner by default."""
    kwargs = {"min_check_corner_events": 1, "min_corner_updates": 1, **kwargs}
    tr = CornerTracker(TrackingConfig(**kwargs))
    tr.start(corners, t_us)
    return tr


def fire(tr, corners=None, times=1):
    """Corner events exactly at the given (default: the tracked) corners: each is updated and
    stays put."""
    corners = tr.corners if corners is None else np.asarray(corners, float)
    for _ in range(times):
        tr.update(corners[:, 0].copy(), corners[:, 1].copy())


def passing(tr):
    fire(tr)
    return tr.check(tr.corners.copy(), np.ones(len(tr.corners)), 0.0)


def failing(tr):
    fire(tr)
    return tr.check(tr.corners + 30.0, np.ones(len(tr.corners)), 0.0)


# -- state ---------------------------------------------------------------------------------------
def test_a_fresh_or_stopped_tracker_tracks_nothing():
    tr = CornerTracker(TrackingConfig(max_failed_checks=1, min_check_corner_events=1))
    for _ in range(2):
        assert tr.active is False and not tr.lost and tr.failed_checks == 0
        assert tr.corners.shape == (0, 2) and tr.update_counts.shape == (0,)
        assert tr.check(np.empty((0, 2)), np.empty(0), None) == "skip"  # no corner events yet
        assert tr.update(np.array([10.0, 20.0]), np.array([10.0, 20.0])) == 0
        assert tr.corners.shape == (0, 2)
        tr.start(SQUARE, 0)
        assert failing(tr) == "fail" and tr.lost
        tr.stop()


def test_start_sets_the_first_check_one_period_on_and_forgets_failures():
    tr = tracker(max_failed_checks=2, recheck_period_us=250_000)
    assert tr.next_check_us == 250_000
    assert failing(tr) == "fail" and failing(tr) == "fail" and tr.lost
    tr.start(TRIANGLE, 1_000_000)
    assert tr.next_check_us == 1_250_000 and tr.failed_checks == 0 and not tr.lost
    assert failing(tr) == "fail" and not tr.lost  # one failure of the new tracking, not three


def test_integer_corners_are_tracked_in_float():
    tr = tracker([[10, 10], [30, 10]], gate_px=5.0)
    tr.update(np.array([12, 31]), np.array([10, 14]))
    np.testing.assert_allclose(tr.corners, [[10.2, 10.0], [30.1, 10.4]])


def test_update_counts_are_integers_in_every_state():
    cfg = TrackingConfig(velocity_aware=True, min_check_corner_events=1, min_corner_updates=1)
    tr = CornerTracker(cfg)
    assert tr.update_counts.dtype.kind == "i"
    tr.start(SQUARE, 0)
    assert tr.update_counts.dtype.kind == "i"
    fire(tr)
    assert tr.check(np.vstack([SQUARE, [[80.0, 30.0]]]), np.ones(5), 0.0) == "pass"
    assert len(tr.corners) == 5 and tr.update_counts.dtype.kind == "i"  # a vertex joined
    np.testing.assert_array_equal(tr.update_counts, [1, 1, 1, 1, 0])


def test_one_event_moves_one_corner():
    tr = tracker([[20.0, 20.0]], gate_px=5.0)
    assert tr.update(np.array([22.0]), np.array([18.0])) == 1
    np.testing.assert_allclose(tr.corners, [[20.2, 19.8]])
    assert tr.update(np.array([]), np.array([])) == 0
    np.testing.assert_array_equal(tr.update_counts, [1])


def test_each_event_moves_only_its_nearest_corner():
    """One corner at a time: events near the third corner move it alone."""
    tr = tracker(SQUARE, gate_px=5.0)
    assert tr.update(np.array([52.0, 52.0]), np.array([50.0, 50.0])) == 2
    moved = 50.0 + 2.0 * (1 - 0.9**2)  # two steps of w = 0.1 toward 52
    np.testing.assert_allclose(tr.corners, [[10, 10], [50, 10], [moved, 50], [10, 50]])
    np.testing.assert_array_equal(tr.update_counts, [0, 0, 2, 0])


def test_an_event_moves_the_nearest_corner_in_the_gate_ties_to_the_first():
    """Corners at x = 10 and 14, gate 5: an event at 13 moves the second (nearer, not first),
    one at 12 (equidistant) the first, one exactly 5 px from a corner moves it, 5.01 px none."""
    for x, y, moved in ((13.0, 10.0, 1), (12.0, 10.0, 0), (19.0, 10.0, 1), (10.0, 15.0, 0)):
        tr = tracker([[10.0, 10.0], [14.0, 10.0]], gate_px=5.0)
        assert tr.update(np.array([x]), np.array([y])) == 1, (x, y)
        np.testing.assert_array_equal(tr.update_counts, np.eye(2, dtype=int)[moved])
    for x, y in ((19.01, 10.0), (10.0, 15.01), (14.0, 15.01)):
        tr = tracker([[10.0, 10.0], [14.0, 10.0]], gate_px=5.0)
        assert tr.update(np.array([x]), np.array([y])) == 0, (x, y)
        np.testing.assert_array_equal(tr.corners, [[10.0, 10.0], [14.0, 10.0]])


def test_events_of_one_update_meet_the_corner_as_moved_by_the_previous_ones():
    """Gate 1 px: the second event is 1.05 px from the corner's start but 0.95 px from where
    the first event moved it (10.1), so it is used: events are taken in order, not as a batch."""
    tr = tracker([[10.0, 10.0]], gate_px=1.0)
    assert tr.update(np.array([11.0, 11.05]), np.array([10.0, 10.0])) == 2
    np.testing.assert_allclose(tr.corners, [[10.1 + 0.1 * (11.05 - 10.1), 10.0]])


# -- sequences of checks -------------------------------------------------------------------------
def test_failures_count_in_a_row_not_in_all():
    """fail, pass, fail, fail is two in a row (max 3: still tracking); one more is three."""
    tr = tracker(max_failed_checks=3)
    outcomes = [failing(tr), passing(tr), failing(tr), failing(tr)]
    assert outcomes == ["fail", "pass", "fail", "fail"]
    assert tr.failed_checks == 2 and not tr.lost
    assert failing(tr) == "fail" and tr.failed_checks == 3 and tr.lost


def test_a_skipped_check_neither_passes_nor_fails():
    """fail, skip, fail is two failures in a row: a skip does not reset the count."""
    tr = tracker(max_failed_checks=2, min_check_corner_events=4)
    fire(tr)  # 4 corner events
    assert tr.check(SQUARE + 30.0, np.ones(4), 0.0) == "fail"
    tr.update(SQUARE[:3, 0], SQUARE[:3, 1])  # 3 < 4
    assert tr.check(SQUARE + 30.0, np.ones(4), 0.0) == "skip" and tr.failed_checks == 1
    fire(tr)
    assert tr.check(SQUARE + 30.0, np.ones(4), 0.0) == "fail" and tr.lost


def test_evidence_adds_up_over_updates_and_restarts_at_every_check():
    """Corner events since the previous check, used or not, in as many updates as they come;
    a skipped check starts the count again too."""
    tr = tracker(SQUARE, min_check_corner_events=4, min_corner_updates=0)
    tr.update(np.array([10.0, 50.0, 30.0]), np.array([10.0, 10.0, 30.0]))  # one outside the gate
    assert tr.check(SQUARE, np.ones(4), 0.0) == "skip"  # 3 since the start
    tr.update(np.array([10.0, 50.0]), np.array([10.0, 10.0]))
    tr.update(np.array([90.0, 90.0]), np.array([40.0, 40.0]))  # used by no corner
    assert tr.check(SQUARE, np.ones(4), 0.0) == "pass"  # 2 + 2
    tr.update(np.array([10.0, 50.0, 50.0]), np.array([10.0, 10.0, 50.0]))
    assert tr.check(SQUARE, np.ones(4), 0.0) == "skip"  # 3 since the pass
    tr.update(np.array([10.0, 50.0, 50.0]), np.array([10.0, 10.0, 50.0]))
    assert tr.check(SQUARE, np.ones(4), 0.0) == "skip"  # 3 since the skip, not 6


def test_updates_are_counted_per_corner_since_the_previous_check():
    """min_corner_updates = 2: a corner updated once in each of two periods fails the second
    check (its count is per period, not in all)."""
    tr = tracker(SQUARE, min_corner_updates=2)
    fire(tr, times=2)
    assert tr.check(SQUARE, np.ones(4), 0.0) == "pass"
    fire(tr, SQUARE[:3], times=2)
    fire(tr, SQUARE[3:], times=1)
    assert tr.check(SQUARE, np.ones(4), 0.0) == "fail"


# -- the check's distances -----------------------------------------------------------------------
def test_check_threshold_is_inclusive():
    """Sets 15 px apart (the threshold) agree; 15.01 px apart they do not."""
    for offset, outcome in ((15.0, "pass"), (15.01, "fail")):
        tr = tracker(SQUARE)
        fire(tr)
        assert tr.check(SQUARE + np.array([0.0, offset]), np.ones(4), 0.0) == outcome, offset


def test_speed_from_the_corners_own_motion_widens_the_threshold():
    """Without a hint the speed is the largest motion of a corner since the previous check over
    the period: 10 events at 20 px pull a corner from 10 px by 10 (1 - 0.9^10) px in 0.3 s."""
    moved = 10.0 * (1 - 0.9**10)
    limit = 15.0 + 0.3 * moved / 0.3  # gain 0.3 s
    for offset, outcome in ((limit - 0.05, "pass"), (limit + 0.05, "fail")):
        tr = tracker([[10.0, 10.0], [40.0, 40.0]], gate_px=15.0, recheck_speed_gain_s=0.3)
        tr.update(np.full(10, 20.0), np.full(10, 10.0))
        tr.update(np.array([40.0]), np.array([40.0]))
        np.testing.assert_allclose(tr.corners[0], [10.0 + moved, 10.0])
        peaks = tr.corners + np.array([0.0, offset])
        assert tr.check(peaks, np.ones(2), None) == outcome, offset


def test_a_hinted_motion_of_the_corners_is_not_their_own_motion():
    """transform moves the corners and the check's reference alike: the speed estimate stays 0
    (peaks 17 px off fail at 15 px), where a speed of 20 px / 0.3 s would pass them."""
    tr = tracker(SQUARE)
    fire(tr)
    tr.transform(np.array([[1.0, 0.0, 20.0], [0.0, 1.0, 0.0]]))
    assert tr.check(tr.corners + np.array([0.0, 17.0]), np.ones(4), None) == "fail"


@pytest.mark.parametrize("corners", [SQUARE[:1], SQUARE])
def test_transform_maps_every_corner_by_the_affine(corners):
    tr = tracker(corners)
    tr.transform(np.array([[0.0, -1.0, 5.0], [1.0, 0.0, 2.0]]))  # (x, y) -> (5 - y, 2 + x)
    np.testing.assert_allclose(tr.corners, np.stack([5 - corners[:, 1], 2 + corners[:, 0]], 1))


def test_no_peaks_fail_a_tracking_and_no_corners_fail_on_a_peak():
    tr = tracker(SQUARE)
    fire(tr)
    assert tr.check(np.empty((0, 2)), np.empty(0), None) == "fail"
    empty = tracker(np.empty((0, 2)))
    empty.update(np.array([10.0]), np.array([10.0]))
    assert empty.check(np.empty((0, 2)), np.empty(0), None) == "pass"
    empty.update(np.array([10.0]), np.array([10.0]))
    assert empty.check(np.array([[10.0, 10.0]]), np.ones(1), None) == "fail"


def test_a_strong_peak_is_a_fraction_of_the_strongest_inclusive():
    """Heat-map values reach 2.8: an extra peak at half the strongest (1.0 of 2.0) is strong
    and fails the check, one at 0.9 of 2.0 is not."""
    for value, outcome in ((1.0, "fail"), (0.9, "pass")):
        tr = tracker(SQUARE)
        fire(tr)
        peaks = np.vstack([SQUARE, [[80.0, 30.0]]])
        assert tr.check(peaks, np.array([2.0, 2.0, 1.5, 2.0, value]), 0.0) == outcome, value


@pytest.mark.parametrize(
    ("unreliable", "outcome"),
    [
        (None, "fail"),
        ([False, True, False], "pass"),  # the silent corner is excused
        ([True, False, False], "fail"),  # another one is: the silent corner still fails
        ([True, True, True], "pass"),
    ],
)
def test_only_the_unreliable_corner_is_excused(unreliable, outcome):
    """Corner 1 fires nothing and has no peak: only marking it unreliable excuses it."""
    tr = tracker(TRIANGLE)
    fire(tr, TRIANGLE[[0, 2]])
    peaks = TRIANGLE[[0, 2]]
    mask = None if unreliable is None else np.array(unreliable)
    assert tr.check(peaks, np.ones(2), 0.0, mask) == outcome


# -- velocity-aware tracking: vertices come into view --------------------------------------------
def aware_check(corners, extra, values=None):
    """A velocity-aware check of peaks at the tracked corners plus ``extra``; the outcome and
    how many corners are tracked after it."""
    tr = tracker(corners, velocity_aware=True)
    fire(tr)
    extra = np.asarray(extra, float).reshape(-1, 2)
    peaks = np.vstack([corners, extra])
    values = np.ones(len(peaks)) if values is None else np.asarray(values, float)
    outcome = tr.check(peaks, values, 0.0)
    return outcome, len(tr.corners)


def test_a_vertex_outside_a_triangle_joins_it():
    assert aware_check(TRIANGLE, [80.0, 30.0]) == ("pass", 4)


def test_two_corners_have_no_polygon_to_join():
    assert aware_check(SQUARE[:2], [30.0, 45.0]) == ("fail", 2)


def test_two_vertices_can_join_at_once():
    assert aware_check(SQUARE, [[80.0, 30.0], [30.0, 80.0]]) == ("pass", 6)


def test_a_lone_strong_peak_outside_joins():
    """The tracked corners' peaks weak (0.4 of the strongest), the one strong peak outside."""
    assert aware_check(SQUARE, [80.0, 30.0], [0.4, 0.4, 0.4, 0.4, 1.0]) == ("pass", 5)


def test_a_peak_at_the_threshold_from_a_corner_is_that_corner_not_a_new_one():
    assert aware_check(SQUARE, [65.0, 10.0]) == ("pass", 4)  # 15 px right of (50, 10)


@pytest.mark.parametrize(
    ("outside_px", "joined"), [(2.0, False), (7.0, False), (7.5, True), (12.0, True)]
)
def test_a_new_vertex_must_lie_farther_than_the_gate_outside_the_polygon(outside_px, joined):
    """gate_px = 7: a strong peak below the square's bottom edge, > 15 px from every corner."""
    expected = ("pass", 5) if joined else ("fail", 4)
    assert aware_check(SQUARE, [30.0, 50.0 + outside_px]) == expected


# -- heading -------------------------------------------------------------------------------------
def test_motion_heading_per_corner():
    """A diamond about (100, 50), each corner moving its own way: away from the centre (1),
    toward it (-1), across (0)."""
    diamond = np.array([[110.0, 50.0], [100.0, 60.0], [90.0, 50.0], [100.0, 40.0]])
    velocities = np.array([[-3.0, 0.0], [5.0, 0.0], [-0.5, 0.0], [0.0, 2.0]])
    np.testing.assert_allclose(motion_heading(diamond, velocities), [-1, 0, 1, -1], atol=1e-12)
    one_moves = np.zeros((4, 2))
    one_moves[1] = [0.0, 7.0]
    np.testing.assert_allclose(motion_heading(diamond, one_moves), [1, 1, 1, 1], atol=1e-12)
    one_moves[1] = [0.0, -7.0]
    np.testing.assert_allclose(motion_heading(diamond, one_moves), [1, -1, 1, 1], atol=1e-12)
    tilted = motion_heading(diamond.ravel(), np.tile([3.0, 4.0], 4))  # flat input
    np.testing.assert_allclose(tilted, [0.6, 0.8, -0.6, -0.8], atol=1e-12)


def test_motion_heading_of_a_triangle():
    """Three corners are a polygon: an equilateral triangle about (10, 10) moving along +x."""
    s = np.sqrt(3.0)
    triangle = np.array([[12.0, 10.0], [9.0, 10.0 + s], [9.0, 10.0 - s]])
    heading = motion_heading(triangle, np.tile([4.0, 0.0], (3, 1)))
    np.testing.assert_allclose(heading, [1.0, -0.5, -0.5], atol=1e-12)
    # |p| |v| = 2 x 5e-10 = 1e-9 exactly: not moving (the bound is strict); just above it is.
    np.testing.assert_array_equal(motion_heading(triangle, np.tile([-5e-10, 0.0], (3, 1))), 1.0)
    crawl = motion_heading(triangle, np.tile([-6e-10, 0.0], (3, 1)))
    np.testing.assert_allclose(crawl, [-1.0, 0.5, 0.5], atol=1e-12)


def test_motion_heading_without_a_polygon_or_motion_is_one():
    assert motion_heading(SQUARE[:2], np.ones((2, 2))).tolist() == [1.0, 1.0]
    assert motion_heading(np.empty((0, 2)), np.empty((0, 2))).shape == (0,)
    slow = motion_heading(SQUARE, np.full((4, 2), 1e-12))  # |p| |v| ~ 3e-11 < 1e-9
    np.testing.assert_array_equal(slow, np.ones(4))
    crawl = motion_heading(SQUARE, np.tile([1e-9, 0.0], (4, 1)))  # |p| |v| ~ 3e-8
    np.testing.assert_allclose(crawl, [-1, 1, 1, -1] / np.sqrt(2), atol=1e-12)


def test_expected_silent_across_and_behind_with_exact_bounds():
    """Offsets from the centre give cosines 0.6, -0.6, 0.8, -0.8 (exact: 3-4-5), +-0.14 and
    +-0.99 with the motion along x; across_cos 0.6 and behind_cos -0.8 are strict bounds."""
    offsets = np.array(
        [[3, 4], [-3, -4], [4, 3], [-4, -3], [1, 7], [-1, -7], [7, -1], [-7, 1]], dtype=float
    )
    corners = offsets + np.array([100.0, 50.0])
    velocities = np.tile([2.0, 0.0], (8, 1))
    silent = expected_silent(corners, velocities, across_cos=0.6, behind_cos=-0.8)
    expected = [False, False, False, False, True, True, False, True]
    np.testing.assert_array_equal(silent, expected)
    # Swapped roles: |cos| < 0.8 (the 3-4-5 corners at 0.6 now silent) or cos < -0.99.
    swapped = expected_silent(corners, velocities, across_cos=0.8, behind_cos=-0.99)
    np.testing.assert_array_equal(swapped, [True, True, False, False, True, True, False, False])
