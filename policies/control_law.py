"""The analytic visual-servoing law: pure functions, no state (dm_control's lqr_solver habit).

Coordinates follow OpenCV: pixels (u, v) with the principal point c; normalised image
coordinates x = (u - cx) / f, y = (v - cy) / f; camera twist (vx, vy, vz, wx, wy, wz) in the
camera frame (x right, y down, z along the optical axis), m/s and rad/s.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ibvs_twist",
    "interaction_matrix",
    "rotation_compensation",
    "saturate",
    "wrap_to_period",
]


def interaction_matrix(x: float, y: float, depth_m: float) -> np.ndarray:
    """The point-feature interaction matrix L (2 x 6): d(x, y)/dt = L · V (Chaumette 2006).

    Args:
        x, y: normalised image coordinates of the point.
        depth_m: its depth Z along the optical axis (> 0).
    """
    if not depth_m > 0:
        raise ValueError(f"depth_m={depth_m} must be positive")
    z = depth_m
    return np.array([
        [-1.0 / z, 0.0, x / z, x * y, -(1.0 + x * x), y],
        [0.0, -1.0 / z, y / z, 1.0 + y * y, -x * y, -x],
    ])  # fmt: skip


def ibvs_twist(
    point_px: np.ndarray,
    desired_px: np.ndarray,
    depth_m: float,
    focal_px: float,
    center_px: np.ndarray,
    gain: float,
    axes: tuple[int, ...] = (0, 1),
) -> np.ndarray:
    """The paper's law V = -λ L⁺ e on the twist components ``axes`` (the others are zero).

    The error e = f - f* is taken in normalised coordinates; L is evaluated at the current
    point (the classic IBVS choice). Returns the 6-vector twist.
    """
    c = np.asarray(center_px, dtype=np.float64)
    x, y = (np.asarray(point_px, dtype=np.float64) - c) / focal_px
    error = (
        np.asarray(point_px, dtype=np.float64) - np.asarray(desired_px, dtype=np.float64)
    ) / focal_px
    jac = interaction_matrix(x, y, depth_m)[:, list(axes)]
    twist = np.zeros(6)
    twist[list(axes)] = -gain * np.linalg.pinv(jac) @ error
    return twist


def rotation_compensation(angular_z_rad_s: float, pivot_m: np.ndarray) -> np.ndarray:
    """Linear camera velocity that keeps ``pivot`` (camera frame) still while turning about z.

    A point r of the rigid camera body moves at v + ω × r; holding it still needs v = -ω × r.
    """
    omega = np.array([0.0, 0.0, angular_z_rad_s])
    return -np.cross(omega, np.asarray(pivot_m, dtype=np.float64))


def saturate(vector: np.ndarray, limit: float) -> np.ndarray:
    """Scale ``vector`` down to norm ``limit`` if it is longer (keeps its direction)."""
    norm = float(np.linalg.norm(vector))
    return vector if norm <= limit or norm == 0.0 else vector * (limit / norm)


def wrap_to_period(angle: float | np.ndarray, period: float) -> float | np.ndarray:
    """Wrap an angle into [-period/2, period/2)."""
    return (np.asarray(angle) + period / 2) % period - period / 2
