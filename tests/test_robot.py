"""The inner loop: its pure functions against theory, and the held (locked) axes in the scene."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from ebvs_gym.sim import InnerLoopConfig, Scene, SceneConfig
from ebvs_gym.sim.robot import (
    dls_joint_velocities,
    limit_scale,
    rotation_vector,
    site_jacobian_camera,
    solve_top_down_ik,
    tilt_error,
    top_down_rotation,
    yaw_error,
)


def _rot(axis, angle: float) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, dtype=float), angle)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


def _tilt_deg(rotation_wc: np.ndarray) -> float:
    return math.degrees(math.acos(np.clip(-rotation_wc[2, 2], -1.0, 1.0)))


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


# ---------------------------------------------------------------- pure functions
def test_dls_is_the_inverse_without_damping_and_shrinks_with_it() -> None:
    rng = np.random.default_rng(0)
    jac = rng.normal(size=(6, 6))
    twist = rng.normal(size=6)
    np.testing.assert_allclose(dls_joint_velocities(jac, twist, 0.0), np.linalg.solve(jac, twist))
    damped = dls_joint_velocities(jac, twist, 0.5)
    assert np.linalg.norm(damped) < np.linalg.norm(np.linalg.solve(jac, twist))
    # Redundant case: the minimum-norm solution reproduces the twist exactly.
    wide = rng.normal(size=(6, 7))
    np.testing.assert_allclose(wide @ dls_joint_velocities(wide, twist, 0.0), twist, atol=1e-9)
    # A singular Jacobian needs damping: undamped it is an error, damped a finite answer.
    singular = jac.copy()
    singular[5] = singular[4]
    with pytest.raises(ValueError, match="singular"):
        dls_joint_velocities(singular, twist, 0.0)
    assert np.isfinite(dls_joint_velocities(singular, twist, 0.01)).all()


def test_limit_scale_keeps_speed_and_range_limits_with_one_factor() -> None:
    lower, upper = np.full(3, -1.0), np.full(3, 1.0)
    limits = np.array([1.0, 2.0, 3.0])
    qdot = np.array([4.0, -1.0, 0.0])
    assert limit_scale(qdot, np.zeros(3), lower, upper, limits, 0.1) == pytest.approx(0.25)
    assert limit_scale(qdot / 8, np.zeros(3), lower, upper, limits, 0.1) == 1.0
    # Joint 0 is 0.01 rad from its upper limit: 0.5 rad/s would pass it within 0.1 s.
    q = np.array([0.99, 0.0, 0.0])
    assert limit_scale(np.array([0.5, 0, 0]), q, lower, upper, limits, 0.1) == pytest.approx(0.2)
    # At the limit and pushing outwards: no motion; moving back inwards: free.
    assert (
        limit_scale(np.array([0.5, 0.1, 0]), np.array([1.0, 0, 0]), lower, upper, limits, 0.1)
        == 0.0
    )
    assert (
        limit_scale(np.array([-0.5, 0, 0]), np.array([1.0, 0, 0]), lower, upper, limits, 0.1) == 1.0
    )


def test_rotation_vector_is_axis_times_angle() -> None:
    rng = np.random.default_rng(1)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0.0, math.pi - 1e-3)
        np.testing.assert_allclose(rotation_vector(_rot(axis, angle)), axis * angle, atol=1e-9)


def test_top_down_rotation_is_a_right_handed_downward_frame() -> None:
    rotation = top_down_rotation(0.7)
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    np.testing.assert_allclose(rotation[:, 2], [0.0, 0.0, -1.0])
    assert math.atan2(rotation[1, 0], rotation[0, 0]) == pytest.approx(0.7)


def test_tilt_and_yaw_errors_point_back_to_the_reference() -> None:
    reference = top_down_rotation(0.3)
    tilted = reference @ _rot((1.0, 0.0, 0.0), 0.02)  # about the camera's own x axis
    error = tilt_error(tilted, reference[:, 2])
    np.testing.assert_allclose(error, [-math.sin(0.02), 0.0, 0.0], atol=1e-12)
    turned = reference @ _rot((0.0, 0.0, 1.0), 0.1)  # about the optical axis
    assert yaw_error(turned, reference[:, 0]) == pytest.approx(-0.1)
    np.testing.assert_allclose(tilt_error(turned, reference[:, 2]), 0.0, atol=1e-12)


def test_camera_jacobian_matches_finite_differences(scene: Scene) -> None:
    model, data = scene.model, mujoco.MjData(scene.model)
    rng = np.random.default_rng(2)
    qadr, dadr = scene.arm.qpos_adr, scene.arm.dof_adr
    q0 = scene.home_qpos + rng.uniform(-0.2, 0.2, 6)
    site = model.site("cups_center").id

    def pose(q):
        data.qpos[qadr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()

    p0, r0 = pose(q0)
    jac = site_jacobian_camera(model, data, site, r0, dadr)
    eps = 1e-6
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = eps
        p1, r1 = pose(q0 + dq)
        numeric = np.concatenate([r0.T @ (p1 - p0), r0.T @ rotation_vector(r1 @ r0.T)]) / eps
        np.testing.assert_allclose(jac[:, j], numeric, atol=1e-5)
    with pytest.raises(ValueError, match="consecutive"):
        site_jacobian_camera(model, data, site, r0, dadr[[0, 2, 3]])


def test_ik_reaches_top_down_poses(scene: Scene) -> None:
    data = mujoco.MjData(scene.model)
    site = scene.model.site("camera_site").id
    for xy in scene.sampling_region.corners():
        target = np.array([*xy, scene.config.working_height_m])
        _, residual = solve_top_down_ik(
            scene.model,
            data,
            site,
            target,
            0.5,
            scene.home_qpos,
            scene.arm.qpos_adr,
            scene.arm.dof_adr,
        )
        assert residual < 1e-8
        np.testing.assert_allclose(data.site_xpos[site], target, atol=1e-8)
        np.testing.assert_allclose(
            data.site_xmat[site].reshape(3, 3), top_down_rotation(0.5), atol=1e-8
        )


# ---------------------------------------------------------------- the loop in the scene
def test_locked_components_of_the_command_are_ignored(scene: Scene) -> None:
    scene.reset()
    free = scene.arm.command_twist([0.05, 0.0, 0.0, 0.0, 0.0, 0.0])
    scene.reset()
    with_locked = scene.arm.command_twist([0.05, 0.0, 0.0, 0.7, -0.4, 0.0])
    np.testing.assert_allclose(with_locked, free, atol=1e-12)


def test_tilt_drift_is_corrected_not_just_held(scene: Scene) -> None:
    scene.reset()
    # Disturb the wrist by 2 degrees: zeroing wx, wy would keep the tilt; feedback removes it.
    scene.data.qpos[scene.arm.qpos_adr[4]] += math.radians(2.0)
    mujoco.mj_forward(scene.model, scene.data)
    scene.arm.q_target[:] = scene.data.qpos[scene.arm.qpos_adr]
    assert _tilt_deg(scene.camera_pose()[0]) == pytest.approx(2.0, abs=1e-6)
    for _ in range(50):
        scene.arm.command_twist(np.zeros(6))
        scene.step(10)
    assert _tilt_deg(scene.camera_pose()[0]) < 0.05


def test_height_lock_holds_the_optical_centre_height() -> None:
    scene = Scene(SceneConfig(inner_loop=InnerLoopConfig(locked_axes=("vz", "wx", "wy"))))
    height = scene.camera_height_m()
    for _ in range(50):
        scene.arm.command_twist([0.1, 0.0, 0.1, 0.0, 0.0, 0.5])  # vz is locked: ignored
        scene.step(10)
    assert abs(scene.camera_height_m() - height) < 1e-3
    assert np.linalg.norm(scene.camera_pose()[1][:2] - scene.config.arm.home_xy_m) > 0.05


def test_speed_limits_scale_the_whole_motion(scene: Scene) -> None:
    scene.reset()
    slow = scene.arm.command_twist([0.0, 0.0, 0.0, 0.0, 0.0, 0.1])
    fast = scene.arm.command_twist([0.0, 0.0, 0.0, 0.0, 0.0, 100.0])
    limits = scene.arm.speed_limits
    assert np.max(np.abs(fast) / limits) == pytest.approx(1.0)
    # Same direction as the unsaturated command.
    cosine = fast @ slow / (np.linalg.norm(fast) * np.linalg.norm(slow))
    assert cosine == pytest.approx(1.0, abs=1e-6)
