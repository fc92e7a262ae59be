"""The inner loop: a camera twist becomes joint velocities, then servo targets (resolved rate).

The paper's second loop "locally controls and stabilizes the joints": here a camera twist
V = (vx, vy, vz, wx, wy, wz), in the camera frame (OpenCV axes: x right, y down, z along the
optical axis) about a reference point (the optical centre, or the cups' centre), is mapped to
joint velocities by damped least squares on the reference site's Jacobian rotated into the
camera frame,

    q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ V,

then scaled by one factor so that no joint exceeds its speed limit or reaches its position
limit within a short horizon (the direction of motion is kept). Locked twist components are
not zeroed but driven by feedback on the held quantity: the optical axis direction (wx, wy),
the yaw about it (wz) and the reference point's coordinates along locked camera axes
(vx, vy, vz), so drift is corrected instead of accumulated. The servo target q* integrates q̇
every physics substep, and the position servos receive ctrl = q* + (kv / kp)·q̇, which folds a
velocity feed-forward into MuJoCo's position actuator: its force kp(q* − q) + kv(q̇ − q̇_joint)
tracks a ramp without lag.

Pure functions here (``dls_joint_velocities``, ``limit_scale``, ``tilt_error``, ``yaw_error``,
``rotation_vector``) are tested on their own; :class:`ArmController` holds the loop's state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np
from numba import njit

from ebvs_gym.sim.checks import finite_vector
from ebvs_gym.sim.config import TWIST_AXES, ArmConfig, InnerLoopConfig

__all__ = [
    "REFERENCES",
    "ArmController",
    "dls_joint_velocities",
    "limit_scale",
    "rotation_vector",
    "site_jacobian_camera",
    "solve_top_down_ik",
    "tilt_error",
    "top_down_rotation",
    "yaw_error",
]

REFERENCES = ("camera", "cups")
"""Twist reference points: the optical centre (site camera_site) or the cups' centre."""


@njit(cache=True)
def dls_joint_velocities(jacobian: np.ndarray, twist: np.ndarray, damping: float) -> np.ndarray:
    """Damped least squares: q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ V (compiled: it runs at the inner rate).

    Args:
        jacobian: (6, n) twist per unit joint velocity.
        twist: (6,) desired twist, in the same frame as the Jacobian.
        damping: λ; 0 gives the pseudo-inverse of a full-rank Jacobian.

    Returns:
        (n,) joint velocities.

    Raises:
        ValueError: J Jᵀ + λ² I is not positive definite (an undamped, rank-deficient J).
    """
    m, n = jacobian.shape
    # J Jᵀ + λ² I is symmetric positive definite: solve it by Cholesky, L Lᵀ y = V.
    chol = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            total = damping * damping if i == j else 0.0
            for k in range(n):
                total += jacobian[i, k] * jacobian[j, k]
            entry = total
            for k in range(j):
                total -= chol[i, k] * chol[j, k]
            if i == j:
                if total <= 1e-12 * entry:  # a pivot lost to round-off: singular
                    raise ValueError("J Jᵀ + λ² I is singular: damp a rank-deficient Jacobian")
                chol[i, i] = math.sqrt(total)
            else:
                chol[i, j] = total / chol[j, j]
    y = np.empty(m)
    for i in range(m):  # L z = V
        total = twist[i]
        for k in range(i):
            total -= chol[i, k] * y[k]
        y[i] = total / chol[i, i]
    for i in range(m - 1, -1, -1):  # Lᵀ y = z
        total = y[i]
        for k in range(i + 1, m):
            total -= chol[k, i] * y[k]
        y[i] = total / chol[i, i]
    qdot = np.zeros(n)
    for i in range(m):
        for k in range(n):
            qdot[k] += jacobian[i, k] * y[i]
    return qdot


@njit(cache=True)
def limit_scale(
    qdot: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    speed_limits: np.ndarray,
    horizon_s: float,
) -> float:
    """The largest s in [0, 1] such that s·q̇ keeps every joint within its speed and range limits.

    Args:
        qdot: (n,) desired joint velocities.
        q: (n,) joint positions.
        lower, upper: (n,) usable joint range (limits less any margin).
        speed_limits: (n,) maximum |q̇| per joint.
        horizon_s: s·q̇ may not carry a joint past its range within this time.

    Returns:
        The common scale factor (0 when a joint at or past its limit is pushed outwards).
    """
    scale = 1.0
    for i in range(qdot.size):
        speed = abs(qdot[i])
        room = upper[i] - q[i] if qdot[i] > 0 else q[i] - lower[i]
        # The largest s with s·|q̇| <= speed limit and s·|q̇|·horizon <= room.
        allowed = min(speed_limits[i], max(room, 0.0) / horizon_s)
        if speed > allowed:
            scale = min(scale, allowed / speed)
    return scale


def rotation_vector(rotation: np.ndarray) -> np.ndarray:
    """Axis times angle (3,) of a rotation matrix (the matrix logarithm), angle in [0, π]."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).ravel())
    if quat[0] < 0:  # the short way round
        quat = -quat
    vec = np.zeros(3)
    mujoco.mju_quat2Vel(vec, quat, 1.0)
    return vec


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # np.cross is general and slow for one pair of 3-vectors; this runs in the inner loop.
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def tilt_error(rotation_wc: np.ndarray, axis_ref_w: np.ndarray) -> np.ndarray:
    """Camera-frame rotation (3,) turning the optical axis towards ``axis_ref_w`` (z part 0).

    ω = z_c × a rotates z_c towards a (dz_c/dt = ω × z_c = a − (a·z_c) z_c); its magnitude is
    sin of the angle between them. In the camera frame z_c = e_z, so ω = e_z × a_c.
    """
    a_c = rotation_wc.T @ axis_ref_w
    return np.array([-a_c[1], a_c[0], 0.0])


def yaw_error(rotation_wc: np.ndarray, x_ref_w: np.ndarray) -> float:
    """Angle (rad) about the optical axis from the camera's x axis to ``x_ref_w``'s projection."""
    z_c = rotation_wc[:, 2]
    x_ref = x_ref_w - (x_ref_w @ z_c) * z_c
    x_c = rotation_wc[:, 0]
    return math.atan2(float(_cross(x_c, x_ref) @ z_c), float(x_c @ x_ref))


def top_down_rotation(yaw_rad: float) -> np.ndarray:
    """OpenCV camera axes (columns) looking straight down, image x at ``yaw_rad`` in world xy."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def site_jacobian_camera(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    site_id: int,
    rotation_wc: np.ndarray,
    dof_adr: np.ndarray,
    buffers: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Jacobian (6, n) of a site's twist (linear, angular) in the camera frame over ``dof_adr``.

    Requires positions (mj_kinematics, mj_comPos) of ``data`` to be current.

    Args:
        dof_adr: the n consecutive dof addresses of the columns.
        buffers: optional (3, nv) scratch arrays for MuJoCo's translational and rotational
            Jacobians, to avoid allocating in a loop.

    Raises:
        ValueError: ``dof_adr`` is not a run of consecutive addresses.
    """
    columns = _consecutive(np.asarray(dof_adr), "dof addresses")
    if buffers is None:
        buffers = (np.zeros((3, model.nv)), np.zeros((3, model.nv)))
    jacp, jacr = buffers
    mujoco.mj_jacSite(model, data, jacp, jacr, site_id)
    return _camera_frame_jacobian(jacp, jacr, columns.start, len(dof_adr), rotation_wc)


@njit(cache=True)
def _camera_frame_jacobian(
    jacp: np.ndarray, jacr: np.ndarray, dof0: int, n: int, rotation_wc: np.ndarray
) -> np.ndarray:
    """Rows (Rᵀ jacp, Rᵀ jacr) over the n columns from ``dof0``: (6, n)."""
    jacobian = np.zeros((6, n))
    for row in range(3):
        for k in range(3):
            r = rotation_wc[k, row]  # (Rᵀ)[row, k]
            for col in range(n):
                jacobian[row, col] += r * jacp[k, dof0 + col]
                jacobian[3 + row, col] += r * jacr[k, dof0 + col]
    return jacobian


@njit(cache=True)
def _resolved_rate_step(
    jacp: np.ndarray,
    jacr: np.ndarray,
    dof0: int,
    rotation_wc: np.ndarray,
    twist: np.ndarray,
    damping: float,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    speed_limits: np.ndarray,
    horizon_s: float,
    window: float,
    q_target: np.ndarray,
    qdot: np.ndarray,
) -> None:
    """One re-resolve: limited DLS rates into ``qdot``, the anti-windup into ``q_target``."""
    jacobian = _camera_frame_jacobian(jacp, jacr, dof0, q.size, rotation_wc)
    rates = dls_joint_velocities(jacobian, twist, damping)
    scale = limit_scale(rates, q, lower, upper, speed_limits, horizon_s)
    for i in range(q.size):
        qdot[i] = scale * rates[i]
        # The target stays within ``window`` of the joint and inside the range (limit_scale
        # keeps q̇ from crossing it meanwhile).
        near = min(max(q_target[i], q[i] - window), q[i] + window)
        q_target[i] = min(max(near, lower[i]), upper[i])


def solve_top_down_ik(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    site_id: int,
    target_w: np.ndarray,
    yaw_rad: float,
    q0: np.ndarray,
    qpos_adr: np.ndarray,
    dof_adr: np.ndarray,
    max_iterations: int = 200,
) -> tuple[np.ndarray, float]:
    """Joint angles placing a site at ``target_w`` looking straight down at yaw ``yaw_rad``.

    Gauss-Newton with light damping from ``q0``, inside the joint ranges. Overwrites
    ``data.qpos`` (pass a scratch MjData).

    Returns:
        (q (6,), residual): the residual is the norm of (position error m, rotation error rad).
    """
    rotation_des = top_down_rotation(yaw_rad)
    lower = model.jnt_range[[model.dof_jntid[d] for d in dof_adr], 0]
    upper = model.jnt_range[[model.dof_jntid[d] for d in dof_adr], 1]
    q = np.array(q0, dtype=float)
    residual = math.inf
    for _ in range(max_iterations):
        data.qpos[qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        rotation = data.site_xmat[site_id].reshape(3, 3)
        error = np.concatenate(
            [target_w - data.site_xpos[site_id], rotation_vector(rotation_des @ rotation.T)]
        )
        residual = float(np.linalg.norm(error))
        if residual < 1e-10:
            break
        jacp = np.zeros((3, model.nv))
        jacr = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacp, jacr, site_id)
        jac = np.vstack([jacp[:, dof_adr], jacr[:, dof_adr]])
        q = np.clip(q + dls_joint_velocities(jac, error, 1e-4), lower, upper)
    return q, residual


class ArmController:
    """The arm's resolved-rate inner loop: the commanded twist, q̇, the servo target, the locks.

    Args:
        model: the compiled scene model (sites ``camera_site`` and ``cups_center``).
        data: its data, which the loop reads and drives.
        config: inner-loop settings (locks, gains, limits).
        arm: arm settings (speed limits).
        joint_names, actuator_names: the arm's six joints and their position servos, each
            with consecutive qpos / dof / actuator addresses (as build_model makes them).
        servo_kp, servo_kv: the position servos' gains, for the velocity feed-forward.

    Raises:
        ValueError: the joints or actuators are not consecutive.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        config: InnerLoopConfig,
        arm: ArmConfig,
        joint_names: Sequence[str],
        actuator_names: Sequence[str],
        servo_kp: np.ndarray,
        servo_kv: np.ndarray,
    ) -> None:
        self.model, self.data = model, data
        self.config = config
        joints = [model.joint(name).id for name in joint_names]
        self.qpos_adr = model.jnt_qposadr[joints].copy()
        self.dof_adr = model.jnt_dofadr[joints].copy()
        actuators = np.array([model.actuator(name).id for name in actuator_names])
        # Slices are views: the per-substep update reads and writes without copies.
        self._qpos = _consecutive(self.qpos_adr, "joint qpos addresses")
        self._ctrl = _consecutive(actuators, "actuator ids")
        self._servo_ctrl = data.ctrl[self._ctrl]  # a view: no indexing per substep
        self._dof0 = _consecutive(self.dof_adr, "joint dof addresses").start
        self.site_ids = {
            "camera": model.site("camera_site").id,
            "cups": model.site("cups_center").id,
        }
        self.lower = model.jnt_range[joints, 0] + config.joint_limit_margin_rad
        self.upper = model.jnt_range[joints, 1] - config.joint_limit_margin_rad
        self.speed_limits = np.radians(np.asarray(arm.joint_speed_limits_deg_s))
        self.feedforward_s = np.asarray(servo_kv) / np.asarray(servo_kp)
        locked = set(config.locked_axes)
        self.locked = np.array([axis in locked for axis in TWIST_AXES])
        self._any_locked = bool(self.locked.any())
        self.twist = np.zeros(6)
        self.reference = "camera"
        self.qdot = np.zeros(6)
        self.q_target = np.zeros(6)
        self._axis_ref = np.array([0.0, 0.0, -1.0])
        self._x_ref = np.array([1.0, 0.0, 0.0])
        self._hold_point = np.zeros(3)
        self._jacobian_buffers = (np.zeros((3, model.nv)), np.zeros((3, model.nv)))

    def reset(self) -> None:
        """Zero the command, target the current joints, hold the current pose on locked axes."""
        data = self.data
        self.twist[:] = 0.0
        self.qdot[:] = 0.0
        self.reference = "camera"
        self.q_target[:] = data.qpos[self._qpos]
        rotation = data.site_xmat[self.site_ids["camera"]].reshape(3, 3)
        self._axis_ref = rotation[:, 2].copy()
        self._x_ref = rotation[:, 0].copy()
        self._hold_point = data.site_xpos[self.site_ids["camera"]].copy()
        self._servo_ctrl[:] = self.q_target

    def command_twist(self, twist6: Sequence[float], reference: str = "camera") -> np.ndarray:
        """Command a camera twist until the next command; it is re-resolved at the inner rate.

        Args:
            twist6: (vx, vy, vz, wx, wy, wz) in the camera frame (m/s, rad/s), the linear part
                that of the reference point. Locked components (InnerLoopConfig.locked_axes)
                are ignored: the inner loop holds them.
            reference: "camera" (the optical centre) or "cups" (the cups' centre).

        Returns:
            The joint-velocity target (6,) after limit scaling (rad/s).

        Raises:
            ValueError: wrong shape, NaN or infinite component, unknown reference.
        """
        twist = finite_vector(twist6, 6, "twist6")
        if reference not in REFERENCES:
            raise ValueError(f"reference {reference!r} is not one of {', '.join(REFERENCES)}")
        if reference != self.reference:
            self._hold_point = self.data.site_xpos[self.site_ids[reference]].copy()
            self.reference = reference
        self.twist[:] = twist
        return self.resolve()

    def resolve(self) -> np.ndarray:
        """Joint velocities for the stored twist at the current state (positions current)."""
        data = self.data
        site = self.site_ids[self.reference]
        rotation = data.site_xmat[site].reshape(3, 3)
        twist = self.twist
        if self._any_locked:
            twist = np.where(self.locked, self._lock_feedback(data, rotation, site), twist)
        jacp, jacr = self._jacobian_buffers
        mujoco.mj_jacSite(self.model, data, jacp, jacr, site)
        config = self.config
        _resolved_rate_step(
            jacp, jacr, self._dof0, rotation, twist, config.dls_damping, data.qpos[self._qpos],
            self.lower, self.upper, self.speed_limits, config.limit_horizon_s,
            config.max_tracking_error_rad, self.q_target, self.qdot,
        )  # fmt: skip
        self._servo_ctrl[:] = self.q_target + self.feedforward_s * self.qdot
        return self.qdot.copy()

    def advance(self, dt: float) -> None:
        """Integrate the servo target over one substep and write the servo commands."""
        step = self.qdot * dt
        self.q_target += step
        self._servo_ctrl += step

    def _lock_feedback(self, data: mujoco.MjData, rotation: np.ndarray, site: int) -> np.ndarray:
        """Twist (6,) driving each locked component's error to zero (free components: 0)."""
        gain = self.config.lock_gain_per_s
        feedback = np.zeros(6)
        if self.locked[3] or self.locked[4]:
            feedback[3:5] = gain * tilt_error(rotation, self._axis_ref)[:2]
        if self.locked[5]:
            feedback[5] = gain * yaw_error(rotation, self._x_ref)
        if self.locked[:3].any():
            point = data.site_xpos[site]
            error_c = rotation.T @ (self._hold_point - point)
            error_c[~self.locked[:3]] = 0.0
            feedback[:3] = gain * error_c
            # Free directions follow the motion; only locked coordinates are held.
            self._hold_point = point + rotation @ error_c
        return feedback


def _consecutive(ids: np.ndarray, what: str) -> slice:
    if not np.array_equal(ids, np.arange(ids[0], ids[0] + len(ids))):
        raise ValueError(f"the arm's {what} must be consecutive, got {ids.tolist()}")
    return slice(int(ids[0]), int(ids[0]) + len(ids))
