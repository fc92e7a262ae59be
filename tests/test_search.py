"""The sweep the controller and v1's search block follow (ebvs_gym.envs.search): its lanes,
where it enters, its order, and how a progress drops the waypoints reached.

The regions and views are binary fractions, so every lane end below is exact.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ebvs_gym.envs.search import SweepPlan, SweepProgress

LOW, HIGH = np.array([0.0, 0.0]), np.array([1.0, 0.5])
VIEW = np.array([0.125, 0.0625])  # half extents along the view's x and y
# Lanes across x (4 lanes of 0.25, 0.375 long: 2.25 m of path; across y: 3.375 m), each
# running in y from 0.0625 to 0.4375 (the view's half height in from the border).
LANE_X = [0.125, 0.375, 0.625, 0.875]


def lanes(xs, first_up: bool) -> list[list[float]]:
    """The boustrophedon through lanes at ``xs``, the first one run upwards in y or not."""
    points, up = [], first_up
    for x in xs:
        ys = (0.0625, 0.4375) if up else (0.4375, 0.0625)
        points += [[x, ys[0]], [x, ys[1]]]
        up = not up
    return points


@pytest.mark.parametrize(
    ("start", "expected"),
    [
        ((0.0, 0.0), lanes(LANE_X, True)),  # nearest end (0.125, 0.0625)
        ((0.1, 0.5), lanes(LANE_X, False)),  # (0.125, 0.4375)
        ((1.0, 0.0), lanes(LANE_X[::-1], True)),  # (0.875, 0.0625)
        ((0.9, 0.45), lanes(LANE_X[::-1], False)),  # (0.875, 0.4375)
    ],
)
def test_the_sweep_enters_at_the_nearest_lane_end_and_runs_the_lanes_away_from_it(
    start, expected
) -> None:
    points = SweepPlan(LOW, HIGH).waypoints(np.array(start), 0.0, VIEW)
    np.testing.assert_array_equal(np.array(points), expected)


def test_the_sweep_takes_the_lanes_of_the_shorter_path() -> None:
    """The view turned a quarter (its long side along y): lanes across y are shorter now."""
    points = np.array(SweepPlan(LOW, HIGH).waypoints(np.zeros(2), np.pi / 2, VIEW))
    # Across y: lane width 2 x 0.125 covers 0.5 in 2 lanes at y = 0.125, 0.375, each from
    # x = 0.0625 to 0.9375 (1.75 + 0.25 m; across x would be 8 lanes, 2 + 0.875 m).
    expected = [[0.0625, 0.125], [0.9375, 0.125], [0.9375, 0.375], [0.0625, 0.375]]
    np.testing.assert_allclose(points, expected, rtol=0, atol=1e-12)


def in_view(
    points: np.ndarray, yaw: float, half: np.ndarray, targets: np.ndarray, samples: int
) -> np.ndarray:
    """Which targets the view (half extents ``half``, turned by ``yaw``) holds at some point
    of the path through ``points`` (``samples`` points along each segment)."""
    path = np.concatenate([np.linspace(p, q, samples) for p, q in itertools.pairwise(points)])
    axes = np.array([[np.cos(yaw), np.sin(yaw)], [-np.sin(yaw), np.cos(yaw)]])
    local = np.abs((targets[:, None] - path[None]) @ axes.T)  # (targets, path, 2)
    return np.all(local <= half + 1e-9, axis=2).any(axis=1)


@pytest.mark.parametrize(
    ("half", "yaw_deg", "across", "n"),
    [(VIEW, 30.0, 0, 4), (VIEW, 20.0, 0, 4), (VIEW[::-1], 20.0, 1, 2), (VIEW[::-1], 30.0, 1, 2)],
)
def test_a_turned_view_sweeps_lanes_as_wide_as_it_is_through_its_centre(
    half, yaw_deg, across, n
) -> None:
    """A view (half extents a, b) turned by yaw makes |cos| and |sin| (ca, sa) with the axis
    its lanes go across: through its centre it is min(a / ca, b / sa) wide each side, which
    sets n lanes of half width u, and over the whole lane width it keeps v = min((a - u ca) /
    sa, (b - u sa) / ca) along them, the lanes' inset from the border. Every point of the
    region comes into view."""
    yaw = np.radians(yaw_deg)
    points = np.array(SweepPlan(LOW, HIGH).waypoints(np.zeros(2), yaw, half))
    (a, b), c, s = half, abs(np.cos(yaw)), abs(np.sin(yaw))
    ca, sa = (c, s) if across == 0 else (s, c)
    extent, length = (HIGH - LOW)[across], (HIGH - LOW)[1 - across]
    assert n == int(np.ceil(extent / (2 * min(a / ca, b / sa))))
    u = extent / (2 * n)
    inset = min((a - u * ca) / sa, (b - u * sa) / ca)
    expected = np.zeros((2 * n, 2))
    expected[:, across] = np.repeat((2 * np.arange(n) + 1) * u, 2)
    expected[:, 1 - across] = np.tile([inset, length - inset, length - inset, inset], n)[: 2 * n]
    np.testing.assert_allclose(points, expected, rtol=0, atol=1e-12)
    grid = np.stack(np.meshgrid(np.linspace(0, 1, 21), np.linspace(0, 0.5, 11)), -1).reshape(-1, 2)
    assert in_view(points, yaw, half, grid, samples=1000).all()


def test_a_region_smaller_than_the_view_is_one_point_at_its_centre() -> None:
    plan = SweepPlan(np.array([0.4, -0.3]), np.array([0.5, -0.2]))
    points = plan.waypoints(np.array([0.0, 0.0]), 0.0, np.array([0.1, 0.075]))
    np.testing.assert_allclose(np.array(points), [[0.45, -0.25]] * 2, rtol=0, atol=1e-12)


def test_a_square_region_and_view_tie_and_take_lanes_across_x() -> None:
    plan = SweepPlan(np.zeros(2), np.ones(2))
    points = np.array(plan.waypoints(np.zeros(2), 0.0, np.array([0.25, 0.25])))
    np.testing.assert_array_equal(points, [[0.25, 0.25], [0.25, 0.75], [0.75, 0.75], [0.75, 0.25]])


@pytest.mark.parametrize(
    ("low", "high"),
    [((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)), ((0.0, 0.0), (1.0, 0.0)), ((0.0, 0.0), (-1.0, 1.0))],
)
def test_a_region_that_is_not_two_dimensional_with_low_below_high_is_refused(low, high) -> None:
    with pytest.raises(ValueError, match=r"^need 2-D corners with low < high, got"):
        SweepPlan(np.array(low), np.array(high))


@pytest.mark.parametrize("half", [(0.0, 0.1), (0.1, 0.0), (-0.1, -0.1)])
def test_a_view_of_no_size_is_refused(half) -> None:
    with pytest.raises(ValueError, match=r"^half_extent_m must be positive, got"):
        SweepPlan(LOW, HIGH).waypoints(np.zeros(2), 0.0, np.array(half))


def test_progress_drops_a_waypoint_only_once_the_view_is_nearer_than_reached_m() -> None:
    progress = SweepProgress(SweepPlan(LOW, HIGH), reached_m=0.25)
    first, second, third = lanes(LANE_X, True)[:3]
    np.testing.assert_array_equal(progress.next_waypoint(np.zeros(2), 0.0, VIEW), first)
    # Exactly reached_m away (0.25 in y): not reached yet.
    at_distance = np.array(first) + np.array([0.0, 0.25])
    np.testing.assert_array_equal(progress.next_waypoint(at_distance, 0.0, VIEW), first)
    # Within it: the next waypoint, then the one after.
    np.testing.assert_array_equal(progress.next_waypoint(np.array(first), 0.0, VIEW), second)
    np.testing.assert_array_equal(progress.next_waypoint(np.array(second), 0.0, VIEW), third)
    # Far from the next (the view elsewhere, by the region's mirror image): kept.
    np.testing.assert_array_equal(progress.next_waypoint(-np.array(third), 0.0, VIEW), third)
    progress.reset()  # a new sweep from where the view is
    np.testing.assert_array_equal(
        progress.next_waypoint(np.array([1.0, 0.5]), 0.0, VIEW), [0.875, 0.4375]
    )


@pytest.mark.parametrize(("yaw_deg", "across"), [(0.0, 0), (0.0, 1), (20.0, 0), (20.0, 1)])
def test_the_path_each_lane_set_is_judged_by_is_its_boustrophedon_s_length(yaw_deg, across):
    """What picks the lanes' direction (`_lanes`' first value) is the length of the path
    through them: every lane end to end, and from each lane's end to the next one's."""
    yaw = np.radians(yaw_deg)
    c, s = abs(np.cos(yaw)), abs(np.sin(yaw))
    length, ends = SweepPlan(LOW, HIGH)._lanes(across, *VIEW, c, s)
    path = np.concatenate([pair if i % 2 == 0 else pair[::-1] for i, pair in enumerate(ends)])
    assert length == pytest.approx(np.linalg.norm(np.diff(path, axis=0), axis=1).sum(), abs=1e-12)
    assert len(ends) > 1  # transitions between lanes count


@pytest.mark.parametrize("yaw", [0.0, 0.4, np.pi / 2, 2.5])
def test_the_sweep_brings_every_point_of_the_region_into_view(yaw):
    low, high = np.array([0.33, -0.52]), np.array([1.12, 0.52])
    half = np.array([0.222, 0.167])  # the view of the table at the working height
    start = np.array([0.7, 0.0])
    points = SweepPlan(low, high).waypoints(start, yaw, half)
    targets = np.random.default_rng(0).uniform(low, high, (2000, 2))
    seen = in_view(np.array([start, *points]), yaw, half, targets, samples=200)
    assert seen.all(), f"{(~seen).sum()} points never in view"
    if yaw == 0.0:  # the view is 0.44 m wide: two lanes along y cover the 0.79 m
        assert len(points) == 4 and np.allclose(np.abs(points[0]), [0.5275, 0.353])
        assert np.linalg.norm(np.diff(np.array(points), axis=0), axis=1).sum() < 1.85


def test_the_sweep_past_the_border_shows_an_object_there_whole():
    """Discs centred on the lanes' end borders: cut at every point of the published sweep,
    whole in view once the lane ends pass the border by the disc's radius; the lanes stay."""
    low, high = np.array([0.33, -0.52]), np.array([1.12, 0.52])
    half, radius = np.array([0.222, 0.167]), 0.05
    start = np.array([0.7, 0.0])
    plain = np.array(SweepPlan(low, high).waypoints(start, 0.0, half))
    past = np.array(SweepPlan(low, high, past_border_m=radius).waypoints(start, 0.0, half))
    assert np.allclose(past[:, 0], plain[:, 0])  # the same lanes, across x
    assert np.allclose(np.abs(past[:, 1]), np.abs(plain[:, 1]) + radius)  # ends 5 cm out
    lanes = np.unique(plain[:, 0])  # discs on each lane's line, at both borders
    discs = np.array([(x, y) for x in lanes for y in (low[1], high[1])])

    def whole_somewhere(points: np.ndarray) -> np.ndarray:
        return in_view(points, 0.0, half - radius, discs, samples=400)

    assert not whole_somewhere(plain).any() and whole_somewhere(past).all()
    for bad in (-0.01, np.nan):
        with pytest.raises(ValueError, match="past_border_m"):
            SweepPlan(low, high, past_border_m=bad)
