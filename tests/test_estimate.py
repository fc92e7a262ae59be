"""The v1 goal estimate (`ebvs_gym.envs.estimate`): back-projection at the nominal depth, the
world-frame memory, and the observation blocks, against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ebvs_gym.envs.estimate import (
    GoalEstimate,
    GoalEstimator,
    goal_block,
    goal_offset_m,
    target_block,
    target_offset_m,
)
from ebvs_gym.envs.features import GOAL, TARGET
from ebvs_gym.perception import PerceptionFeatures

FOCAL_PX, DEPTH_M = 250.0, 0.4  # 1 px at the object: 1.6 mm
P_CC = np.array([131.0, 62.0])  # off the image centre, x and y apart
YAW = 0.3  # the camera's heading


def camera_rotation(yaw: float) -> np.ndarray:
    """R_wc of a camera looking straight down, its x axis at ``yaw`` in the world plane."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def seen(corners: list[tuple[float, float]] | None, dtype=np.float64) -> PerceptionFeatures:
    corners_px = np.zeros((0, 2)) if corners is None else np.array(corners, dtype=dtype)
    centroid = corners_px.mean(axis=0) if len(corners_px) else None
    return PerceptionFeatures(
        time_us=0, centroid=centroid, centroid_valid=centroid is not None, corner_age_s=0.0,
        corners=corners_px, tracking=False, contiguity=3, n_switch=0, n_corner_events=0,
        n_events=0, n_filtered_events=0, desired_point=P_CC,
    )  # fmt: skip


def on_circle(centre: tuple[float, float], radius: float, degrees: list[float]) -> list:
    return [
        (
            centre[0] + radius * math.cos(math.radians(a)),
            centre[1] + radius * math.sin(math.radians(a)),
        )
        for a in degrees
    ]


# Three corners of a circle about (151, 52), bunched on one side: their mean is 12 px off the
# centre, which the circle's fit finds.
CENTRE = (151.0, 52.0)
CORNERS = on_circle(CENTRE, 20.0, [0.0, 40.0, 100.0])
CUPS_XY = np.array([0.42, -0.17])


def estimator() -> GoalEstimator:
    return GoalEstimator(FOCAL_PX, cup_axis_image_angle_rad=0.2)


def update(est, corners, cups_xy=CUPS_XY, yaw=YAW, time_s=1.5, dtype=np.float64) -> GoalEstimate:
    feats = seen(corners, dtype)
    return est.update(feats, P_CC, DEPTH_M, camera_rotation(yaw), cups_xy, yaw, time_s)


def test_nothing_seen_yet_is_unknown():
    goal = update(estimator(), None, time_s=2.5)
    assert (goal.known, goal.visible, goal.age_s) == (False, False, 2.5)
    np.testing.assert_array_equal(goal.offset_m, [0.0, 0.0])
    assert goal.rotation_rad == 0.0


def test_a_sighting_back_projects_the_circles_centre_from_p_cc_at_the_depth():
    goal = update(estimator(), CORNERS)
    # (151 - 131, 52 - 62) px x 0.4 m / 250 px, in the camera's axes at the cups
    want = np.array([20.0, -10.0]) * DEPTH_M / FOCAL_PX
    assert (goal.known, goal.visible, goal.age_s) == (True, True, 0.0)
    np.testing.assert_allclose(goal.offset_m, want, atol=1e-9)


def test_corners_no_circle_fits_give_their_mean():
    kite = [(140.0, 60.0), (150.0, 55.0), (180.0, 60.0), (150.0, 65.0)]  # mean (155, 60)
    goal = update(estimator(), kite)
    np.testing.assert_allclose(goal.offset_m, np.array([24.0, -2.0]) * DEPTH_M / FOCAL_PX)
    # A detector's float32 corners are averaged in float64: as the same values in float64.
    kite = [(140.1, 60.3), (150.2, 55.7), (180.3, 60.1), (150.7, 65.9)]
    single = update(estimator(), kite, dtype=np.float32).offset_m
    double = update(estimator(), np.float32(kite).astype(np.float64).tolist()).offset_m
    assert single.tobytes() == double.tobytes()


@pytest.mark.parametrize("corners", [CORNERS[:2], []])
def test_fewer_than_three_corners_are_not_a_sighting(corners):
    est = estimator()
    update(est, CORNERS, time_s=1.0)
    goal = update(est, corners or None, time_s=1.75)
    assert (goal.known, goal.visible, goal.age_s) == (True, False, 0.75)
    np.testing.assert_allclose(goal.offset_m, np.array([20.0, -10.0]) * DEPTH_M / FOCAL_PX)


def test_the_estimate_stays_put_in_the_world_as_the_camera_moves_and_turns():
    est = estimator()
    first = update(est, CORNERS, time_s=1.0)
    # The object's centre in the world: the cups plus the offset along the camera's x and y.
    x_axis, y_axis = camera_rotation(YAW)[:2, 0], camera_rotation(YAW)[:2, 1]
    world = CUPS_XY + first.offset_m[0] * x_axis + first.offset_m[1] * y_axis
    cups, yaw = CUPS_XY + np.array([0.05, 0.02]), YAW + 0.7
    later = update(est, None, cups_xy=cups, yaw=yaw, time_s=3.0)
    x_axis, y_axis = camera_rotation(yaw)[:2, 0], camera_rotation(yaw)[:2, 1]
    np.testing.assert_allclose(later.offset_m, [(world - cups) @ x_axis, (world - cups) @ y_axis])
    assert (later.known, later.visible, later.age_s) == (True, False, 2.0)
    # The grasp's turn is relative to the world: the camera turned 0.7 rad on since.
    assert later.rotation_rad == pytest.approx(first.rotation_rad + 0.7)


def test_the_turn_is_the_far_corners_and_wraps_to_a_half_turn():
    """The corners lie on one circle, so all are far: the cup axis (at 0.2 rad in the image)
    reaches the nearest corner direction (0, 40 or 100 degrees, each mod a half turn) by a
    camera turn of -0.2 rad (worked by hand). A quarter turn of the camera on, the same world
    direction is a turn of -0.2 + pi/2."""
    est = estimator()
    goal = update(est, CORNERS)
    assert goal.rotation_rad == pytest.approx(-0.2, abs=1e-9)
    turned = update(est, None, yaw=YAW + math.pi / 2)
    assert turned.rotation_rad == pytest.approx(-0.2 + math.pi / 2, abs=1e-9)
    turned = update(est, None, yaw=YAW + math.pi)  # a half turn on: the same, mod a half turn
    assert turned.rotation_rad == pytest.approx(-0.2, abs=1e-9)
    assert -math.pi / 2 <= turned.rotation_rad < math.pi / 2


def test_holding_moves_the_estimate_with_the_cups_and_reset_forgets_it():
    est = estimator()
    est.hold(CUPS_XY)  # nothing known yet: nothing to carry
    assert not update(est, None).known
    update(est, CORNERS)
    carried = np.array([0.1, 0.3])
    est.hold(carried)
    np.testing.assert_allclose(update(est, None, cups_xy=carried).offset_m, [0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(
        update(est, None, cups_xy=carried + np.array([0.0, 0.01])).offset_m,
        camera_rotation(YAW)[:2, :2].T @ [0.0, -0.01],
    )
    est.reset()
    assert not update(est, None).known


def test_the_goal_block_in_the_features_order():
    goal = GoalEstimate(True, False, 0.5, np.array([0.004, -0.2]), -0.3)
    block = goal_block(goal)
    assert len(block) == len(GOAL)
    entries = dict(zip(GOAL, block, strict=True))
    assert (entries["goal_known"], entries["goal_visible"]) == (1.0, 0.0)
    assert entries["goal_age"] == pytest.approx(2 * math.tanh(0.5) - 1)
    assert (entries["goal_dx"], entries["goal_dy"]) == pytest.approx((0.008, -0.4))
    assert entries["goal_dx_fine"] == pytest.approx(math.tanh(0.4))
    assert entries["goal_dy_fine"] == pytest.approx(math.tanh(-20.0))
    assert entries["goal_angle"] == pytest.approx(-0.3 / (math.pi / 2))


# Both sides of the fine entries' range, 0.01 x atanh(0.99) = 26.47 mm, on each axis apart.
OFFSETS = [(0.0, 0.0), (0.0123, -0.0261), (-0.0268, 0.0005), (0.31, -0.74), (-0.02647, 0.02648)]


@pytest.mark.parametrize("offset", OFFSETS)
def test_the_goal_blocks_offset_reads_back_from_float32_entries(offset):
    """As the policy reads an observation: float32 entries, each axis from its fine entry
    within 26.5 mm (|fine| < 0.99) and its coarse one beyond, computed in float64."""
    block = goal_block(GoalEstimate(True, True, 0.0, np.array(offset), 0.0)).astype(np.float32)
    entries = dict(zip(GOAL, block, strict=True))
    back = goal_offset_m(entries)
    assert back.dtype == np.float64
    for axis, name in enumerate(("goal_dx", "goal_dy")):
        fine = float(entries[f"{name}_fine"])
        want = 0.01 * math.atanh(fine) if abs(fine) < 0.99 else 0.5 * float(entries[name])
        assert back[axis] == want
    # float32 rounding: well under a micrometre on either side (the fine one's atanh
    # multiplies it by at most 50, near the edge of its range)
    np.testing.assert_allclose(back, offset, rtol=0, atol=1e-6)


@pytest.mark.parametrize("fine", [0.99, -0.99, 0.9899999])
def test_a_fine_entry_of_099_reads_the_coarse_one(fine):
    """The fine entries saturate: from |fine| = 0.99 on (26.5 mm) the coarse entry is read."""
    entries = dict.fromkeys(GOAL, 0.0) | {"goal_dx_fine": fine, "goal_dx": 0.2, "goal_dy": 0.3}
    back = goal_offset_m(entries)
    want_x = 0.1 if abs(fine) >= 0.99 else 0.01 * math.atanh(fine)
    assert back.tolist() == [want_x, 0.0]  # y's fine entry, 0, is read: not its coarse 0.15


@pytest.mark.parametrize("offset", [*OFFSETS, (1.05, -1.4)])
def test_the_target_block_reads_back(offset):
    block = target_block(np.array([*offset, 0.25], dtype=np.float32))  # a third is ignored
    offset = np.float32(offset).astype(np.float64)  # what it was given, in float64
    assert block.dtype == np.float64
    assert block[2] == math.tanh(offset[0] / 0.01) and block[3] == math.tanh(offset[1] / 0.01)
    assert len(block) == len(TARGET)
    assert block[0] == pytest.approx(offset[0] / 1.5) and block[1] == pytest.approx(offset[1] / 1.5)
    np.testing.assert_allclose(
        target_offset_m(dict(zip(TARGET, block, strict=True))), offset, atol=1e-12
    )
