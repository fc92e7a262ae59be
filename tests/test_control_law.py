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
