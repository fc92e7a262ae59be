"""The pure control law against theory: finite differences, exponential decay, a still pivot."""

import numpy as np
import pytest
from ebvs_gym.policies.control_law import (
    ibvs_twist,
    interaction_matrix,
    rotation_compensation,
    saturate,
    wrap_to_period,
)

from ebvs_gym.envs.estimate import desired_point_px


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def _rotation(w: np.ndarray, dt: float) -> np.ndarray:
    """exp([w] dt) by Rodrigues' formula."""
    theta = np.linalg.norm(w) * dt
    if theta < 1e-12:
        return np.eye(3)
    k = _skew(w / np.linalg.norm(w))
    return np.eye(3) + np.sin(theta) * k + (1 - np.cos(theta)) * k @ k


def _point_in_camera_after(point_c: np.ndarray, twist: np.ndarray, dt: float) -> np.ndarray:
    """Where a static world point appears after the camera moves with ``twist`` for dt."""
    v, w = twist[:3], twist[3:]
    rot = _rotation(w, dt)  # new camera orientation in the old camera frame
    origin = v * dt  # first order is enough for the finite difference
    return rot.T @ (point_c - origin)


@pytest.mark.parametrize("seed", range(5))
def test_interaction_matrix_matches_finite_differences(seed):
    rng = np.random.default_rng(seed)
    point = np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.15, 0.15), rng.uniform(0.3, 0.8)])
    twist = rng.normal(size=6) * np.array([0.1, 0.1, 0.1, 0.5, 0.5, 0.5])
    x, y = point[:2] / point[2]
    dt = 1e-6
    moved = _point_in_camera_after(point, twist, dt)
    numeric = (moved[:2] / moved[2] - np.array([x, y])) / dt
    analytic = interaction_matrix(x, y, point[2]) @ twist
    np.testing.assert_allclose(analytic, numeric, rtol=1e-4, atol=1e-6)


def test_interaction_matrix_rejects_bad_depth():
    with pytest.raises(ValueError, match="depth_m"):
        interaction_matrix(0.0, 0.0, 0.0)


def test_ibvs_twist_decays_point_error_exponentially():
    """Pure kinematics: a table point seen by a camera translating in its plane."""
    f, c = 243.0, np.array([120.0, 90.0])
    gain, dt, depth = 2.0, 0.001, 0.45
    point = np.array([0.08, -0.05, depth])  # camera frame
    desired = np.array([150.0, 95.0])

    def pixel(p):
        return c + f * p[:2] / p[2]

    e0 = np.linalg.norm(pixel(point) - desired)
    for _ in range(500):  # 0.5 s
        twist = ibvs_twist(pixel(point), desired, depth, f, c, gain)
        assert twist[2:].tolist() == [0, 0, 0, 0]
        point = _point_in_camera_after(point, twist, dt)
    e1 = np.linalg.norm(pixel(point) - desired)
    assert e1 / e0 == pytest.approx(np.exp(-gain * 0.5), rel=0.02)


def test_rotation_compensation_keeps_the_pivot_still():
    pivot = np.array([0.06, 0.01, 0.12])  # cups' centre in the camera frame
    wz, dt = 0.6, 1e-3
    rot, origin = np.eye(3), np.zeros(3)  # camera pose in the world (world = initial camera)
    twist = np.concatenate([rotation_compensation(wz, pivot), [0.0, 0.0, wz]])
    v, w = twist[:3], twist[3:]
    phi = w * dt
    angle, k = np.linalg.norm(phi), _skew(phi)
    # SE(3) exponential of a constant body twist over one step: exact, not first order.
    left_jacobian = (
        np.eye(3) + (1 - np.cos(angle)) / angle**2 * k + (angle - np.sin(angle)) / angle**3 * k @ k
    )
    step_rot = _rotation(w, dt)
    for _ in range(1000):  # one second: 34 degrees
        origin = origin + rot @ (left_jacobian @ (v * dt))
        rot = rot @ step_rot
    pivot_world = origin + rot @ pivot
    np.testing.assert_allclose(pivot_world, pivot, atol=1e-9)
    assert np.degrees(np.arccos(rot[0, 0])) == pytest.approx(np.degrees(0.6), rel=1e-6)


def test_without_compensation_the_pivot_swings():
    """The geometry the paper warns of: turning about the axis swings the cups by 2d sin(θ/2)."""
    pivot = np.array([0.06, 0.0, 0.12])
    theta = 0.6
    rot = _rotation(np.array([0.0, 0.0, 1.0]), theta)
    swing = np.linalg.norm(rot @ pivot - pivot)
    assert swing == pytest.approx(2 * 0.06 * np.sin(theta / 2))
    assert np.linalg.norm(rotation_compensation(1.0, pivot)) == pytest.approx(0.06)


def test_desired_point_moves_with_depth():
    c = np.array([120.0, 90.0])
    near = desired_point_px(np.array([0.06, 0.0, 0.1]), 0.1, 243.0, c)
    far = desired_point_px(np.array([0.06, 0.0, 0.1]), 0.5, 243.0, c)
    assert near[0] == pytest.approx(120 + 243 * 0.6)
    assert far[0] == pytest.approx(120 + 243 * 0.12)
    assert near[1] == far[1] == 90.0


def test_saturate_and_wrap():
    np.testing.assert_allclose(saturate(np.array([3.0, 4.0]), 1.0), [0.6, 0.8])
    np.testing.assert_allclose(saturate(np.array([0.3, 0.4]), 1.0), [0.3, 0.4])
    assert wrap_to_period(3.0, np.pi) == pytest.approx(3.0 - np.pi)
    assert wrap_to_period(-0.5, np.pi) == pytest.approx(-0.5)


def _chaumette(x: float, y: float, z: float) -> np.ndarray:
    """The point's interaction matrix written out from Chaumette & Hutchinson (2006), eq. 11."""
    return np.array([
        [-1 / z, 0, x / z, x * y, -(1 + x**2), y],
        [0, -1 / z, y / z, 1 + y**2, -x * y, -x],
    ])  # fmt: skip


def test_interaction_matrix_entries_by_hand():
    """x = 0.3, y = -0.2, Z = 0.5, every entry apart (x != y, so a swapped one shows)."""
    expected = [
        [-2.0, 0.0, 0.6, -0.06, -1.09, -0.2],
        [0.0, -2.0, -0.4, 1.04, 0.06, -0.3],
    ]
    np.testing.assert_allclose(interaction_matrix(0.3, -0.2, 0.5), expected, atol=1e-15)


@pytest.mark.parametrize("column", range(6))
def test_interaction_matrix_column_is_the_motion_of_that_axis_alone(column):
    """One twist axis at a time: the feature velocity it causes (finite differences of the
    moved point) is that column of L, and only that column."""
    point = np.array([0.09, -0.04, 0.6])
    twist = np.zeros(6)
    twist[column] = 0.3
    dt = 1e-7
    moved = _point_in_camera_after(point, twist, dt)
    x, y = point[:2] / point[2]
    numeric = (moved[:2] / moved[2] - np.array([x, y])) / dt
    np.testing.assert_allclose(
        interaction_matrix(x, y, point[2])[:, column] * 0.3, numeric, rtol=1e-5, atol=1e-7
    )


@pytest.mark.parametrize("axes", [(0, 1), (0, 1, 5), (0, 1, 2, 5), (2, 5), tuple(range(6))])
def test_ibvs_twist_is_the_least_norm_solution_on_its_axes(axes):
    """V = -λ L⁺ e on the chosen axes: the feature velocity it causes is exactly -λ e, it is the
    least-norm such twist (lstsq's answer), and the other axes are zero. The point is off an
    asymmetric principal point so that x, y and every column of L count."""
    f, c = 250.0, np.array([119.5, 89.5])
    point, desired = np.array([170.0, 60.0]), np.array([140.0, 75.0])
    depth, gain = 0.4, 1.5
    x, y = (point - c) / f  # 0.202, -0.118
    error = (point - desired) / f
    jac = _chaumette(x, y, depth)[:, list(axes)]
    twist = ibvs_twist(point, desired, depth, f, c, gain, axes=axes)
    expected = np.zeros(6)
    expected[list(axes)] = np.linalg.lstsq(jac, -gain * error, rcond=None)[0]
    np.testing.assert_allclose(twist, expected, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(_chaumette(x, y, depth) @ twist, -gain * error, atol=1e-12)


def test_ibvs_twist_reads_the_point_about_the_principal_point():
    """Moving the principal point moves x, y: with vz and wz free the twist changes even though
    the error (a pixel difference) does not."""
    point, desired = np.array([170.0, 60.0]), np.array([140.0, 75.0])
    a = ibvs_twist(point, desired, 0.4, 250.0, np.array([119.5, 89.5]), 1.0, axes=(0, 1, 2, 5))
    b = ibvs_twist(point, desired, 0.4, 250.0, np.array([160.0, 50.0]), 1.0, axes=(0, 1, 2, 5))
    assert np.abs(a - b).max() > 1e-3


def test_saturate_keeps_vectors_at_or_under_the_limit_as_they_are():
    at_limit = np.array([3.0, 4.0])
    assert saturate(at_limit, 5.0) is at_limit  # not scaled, not copied
    unit = np.array([0.6, 0.8])
    np.testing.assert_allclose(saturate(unit, 0.5), [0.3, 0.4])  # a unit vector is still cut
    np.testing.assert_allclose(saturate(np.array([0.0, -2.0]), 0.5), [0.0, -0.5])
    zero = np.zeros(3)
    assert saturate(zero, 0.0) is zero


def test_wrap_to_period_is_half_open():
    assert wrap_to_period(np.pi / 2, np.pi) == pytest.approx(-np.pi / 2)
    assert wrap_to_period(-np.pi / 2, np.pi) == pytest.approx(-np.pi / 2)
    assert wrap_to_period(7.0, 2 * np.pi) == pytest.approx(7.0 - 2 * np.pi)
    np.testing.assert_allclose(wrap_to_period(np.array([4.0, -4.0]), np.pi), [4 - np.pi, np.pi - 4])
