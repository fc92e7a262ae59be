"""Adaptive frame sampling: how many frames an interval needs (pure functions).

The event model interpolates log intensity linearly between frames, which is faithful while
no edge moves more than about a pixel between them (ESIM's motion criterion):
:func:`image_motion_bound_px_per_s` bounds the image speed anywhere on the sensor from the
commanded camera twist, the depth range in view and the object's velocity (pushed, lifted),
before anything is rendered; :func:`frames_for_interval` turns it into a count (the env's
sensor cuts its control steps by the same bound, :meth:`ebvs_gym.envs.sensor.EventSensor.plan`).
The scene's lights and materials do not change, so no intensity change goes unpredicted by
motion: ESIM's intensity criterion has nothing to measure here.

Conventions: OpenCV camera frame (x right, y down, z along the optical axis), SI units.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from ebvs_gym.camera.config import SamplingConfig

__all__ = [
    "flicker_frame_substeps",
    "footprint_on_plane",
    "frames_for_interval",
    "image_motion_bound_px_per_s",
    "points_near_image",
]


def image_motion_bound_px_per_s(
    linear_velocity_m_s: np.ndarray,
    angular_velocity_rad_s: np.ndarray,
    min_depth_m: float,
    focal_px: float,
    width: int,
    height: int,
    principal_point_px: tuple[float, float] | None = None,
    object_velocity_m_s: np.ndarray | None = None,
    max_depth_m: float = math.inf,
    region_px: tuple[float, float, float, float] | None = None,
) -> float:
    """An upper bound of the image speed of any scene point on the sensor.

    A point at normalised image coordinates (x, y) and inverse depth r = 1/Z moves, for a
    camera twist (v, w), by the point-feature interaction matrix::

        x' = r (-vx + x vz) + x y wx - (1 + x^2) wy + y wz
        y' = r (-vy + y vz) + (1 + y^2) wx - x y wy - x wz

    Each component is linear in r and in one coordinate and quadratic in the other, so its
    largest magnitude over the sensor and the depth range is found exactly among a dozen
    candidates (the range ends and the parabola's vertex); the bound is the norm of the two
    maxima (at most sqrt(2) above the true maximum speed). A point of a moving object sees the
    camera move at v - u (u the object's velocity), so the bound is the larger of the scene's
    and the object's.

    Args:
        linear_velocity_m_s: camera velocity (vx, vy, vz), camera frame, m/s.
        angular_velocity_rad_s: camera angular velocity (wx, wy, wz), camera frame, rad/s.
        min_depth_m: the nearest depth of anything in view, metres (> 0).
        focal_px: focal length in pixels.
        width: sensor width in pixels.
        height: sensor height in pixels.
        principal_point_px: (cx, cy); the sensor centre when None.
        object_velocity_m_s: the velocity of the fastest point of a moving object (u), in the
            camera frame, m/s; None for a still scene.
        max_depth_m: the farthest depth in view (the table's, say); infinite by default.
        region_px: (u_min, u_max, v_min, v_max), the part of the sensor the points lie in
            (clipped to it); the whole sensor when None.

    Returns:
        The bound, in pixels per second.

    Raises:
        ValueError: a vector is not 3 finite numbers, a bad depth range, a focal length or
            size that is not positive.
    """
    v = _vector3("linear_velocity_m_s", linear_velocity_m_s)
    w = _vector3("angular_velocity_rad_s", angular_velocity_rad_s)
    if not 0.0 < min_depth_m <= max_depth_m:
        raise ValueError(
            f"need 0 < min_depth_m <= max_depth_m, got {min_depth_m!r} and {max_depth_m!r}"
        )
    if not focal_px > 0.0:
        raise ValueError(f"focal_px must be positive, got {focal_px!r}")
    if width <= 0 or height <= 0:
        raise ValueError(f"sensor size must be positive, got {width} x {height}")
    cx, cy = principal_point_px if principal_point_px is not None else (width / 2, height / 2)
    u_min, u_max, v_min, v_max = (0.0, width, 0.0, height) if region_px is None else region_px
    if not (u_min <= u_max and v_min <= v_max):
        raise ValueError(f"region_px must be (u_min, u_max, v_min, v_max), got {region_px!r}")
    u_min, u_max = min(max(u_min, 0.0), width), min(max(u_max, 0.0), width)
    v_min, v_max = min(max(v_min, 0.0), height), min(max(v_max, 0.0), height)
    x_range = ((u_min - cx) / focal_px, (u_max - cx) / focal_px)
    y_range = ((v_min - cy) / focal_px, (v_max - cy) / focal_px)
    r_range = (1.0 / max_depth_m, 1.0 / min_depth_m)

    speed = _speed_bound(x_range, y_range, r_range, v, w, focal_px)
    if object_velocity_m_s is not None:
        u = _vector3("object_velocity_m_s", object_velocity_m_s)
        speed = max(speed, _speed_bound(x_range, y_range, r_range, v - u, w, focal_px))
    return speed


@njit(cache=True)
def _speed_bound(
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    r_range: tuple[float, float],
    v: np.ndarray,
    w: np.ndarray,
    focal_px: float,
) -> float:
    """focal * |(max |x'|, max |y'|)| over the sensor and the inverse-depth range."""
    # y' is x' with the axes swapped: a = y, b = x, and (wa, wb, wc) = (-wy, -wx, -wz).
    speed_x = _max_abs_component(x_range, y_range, r_range, v[0], v[2], w[0], w[1], w[2])
    speed_y = _max_abs_component(y_range, x_range, r_range, v[1], v[2], -w[1], -w[0], -w[2])
    return focal_px * math.hypot(speed_x, speed_y)


@njit(cache=True)
def _max_abs_component(
    a_range: tuple[float, float],
    b_range: tuple[float, float],
    r_range: tuple[float, float],
    va: float,
    vz: float,
    wa: float,
    wb: float,
    wc: float,
) -> float:
    """max |r (-va + a vz) + a b wa - (1 + a^2) wb + b wc| over the box of (a, b, r).

    Linear in b and r, so their extremes are at the range ends; quadratic in a, so a's are
    at its ends or the vertex.
    """
    best = 0.0
    for b in b_range:
        for r in r_range:
            # d/da = r vz + b wa - 2 a wb = 0 at the vertex of the parabola
            vertex = a_range[0]
            if wb != 0.0:
                vertex = min(max((r * vz + b * wa) / (2.0 * wb), a_range[0]), a_range[1])
            for a in (a_range[0], a_range[1], vertex):
                value = r * (-va + a * vz) + a * b * wa - (1.0 + a * a) * wb + b * wc
                best = max(best, abs(value))
    return best


def points_near_image(points_px: np.ndarray, width: int, height: int, margin_px: float) -> bool:
    """Whether a body whose corners project to ``points_px`` may show within ``margin_px`` of
    the sensor: its corners' bounding box meets the sensor widened by the margin.

    Args:
        points_px: (N, 2) projected corners; NaN for a corner behind the camera, which counts
            as near (the body may straddle the image plane).
        width, height: sensor size in pixels.
        margin_px: how far outside the sensor still counts (>= 0).
    """
    points = np.asarray(points_px, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0:
        raise ValueError(f"points_px must have shape (N, 2) with N > 0, got {points.shape}")
    if np.isnan(points).any():
        return True
    low, high = points.min(axis=0), points.max(axis=0)
    return bool(
        low[0] <= width - 1 + margin_px
        and high[0] >= -margin_px
        and low[1] <= height - 1 + margin_px
        and high[1] >= -margin_px
    )


def footprint_on_plane(
    rotation_wc: np.ndarray,
    centre_w: np.ndarray,
    focal_px: float,
    principal_point_px: tuple[float, float],
    width: int,
    height: int,
    margin_px: float,
    plane_z: float = 0.0,
) -> np.ndarray | None:
    """Where the rays through the sensor's corners, widened by ``margin_px``, meet a
    horizontal plane: the part of it in view, as a quadrilateral (4, 2) in world xy.

    Args:
        rotation_wc: camera axes (OpenCV: x right, y down, z forward) as columns, world.
        centre_w: optical centre (3,), world.
        focal_px, principal_point_px, width, height: the pinhole camera.
        margin_px: how far outside the sensor to widen it (>= 0).
        plane_z: the plane's height, world.

    Returns:
        The corners, or None when a ray does not meet the plane in front of the camera (the
        view reaches the horizon).
    """
    rays = _corner_rays(focal_px, *principal_point_px, width, height, margin_px) @ rotation_wc.T
    drop = plane_z - centre_w[2]
    if drop >= 0.0 or np.any(rays[:, 2] >= 0.0):  # above the plane, every ray going down
        return None
    return centre_w[:2] + rays[:, :2] * (drop / rays[:, 2:3])


@functools.lru_cache(maxsize=16)
def _corner_rays(
    focal_px: float, cx: float, cy: float, width: int, height: int, margin_px: float
) -> np.ndarray:
    """The rays (4, 3) through the sensor's corners widened by ``margin_px``, camera frame
    (z = 1): a sensor's few widenings, asked for at every frame, made once."""
    u = np.array([-margin_px, width - 1 + margin_px, width - 1 + margin_px, -margin_px])
    v = np.array([-margin_px, -margin_px, height - 1 + margin_px, height - 1 + margin_px])
    rays = np.column_stack([(u - cx) / focal_px, (v - cy) / focal_px, np.ones(4)])
    rays.flags.writeable = False
    return rays


def frames_for_interval(
    speed_px_per_s: float,
    interval_s: float,
    config: SamplingConfig,
) -> int:
    """How many frames to render over an interval (evenly spaced, the last at its end).

    Enough that no point moves more than ``config.max_pixel_motion_per_frame`` between
    consecutive frames, but frames no closer than ``config.min_frame_interval_us``.

    Args:
        speed_px_per_s: a bound of the image speed (:func:`image_motion_bound_px_per_s`).
        interval_s: the interval's length, seconds.
        config: the sampling criteria.

    Returns:
        0 when the image is static (no render needed: the last frame still holds), else the
        number of frames, at least 1.

    Raises:
        ValueError: a negative or non-finite speed or interval.
    """
    for name, value in (("speed_px_per_s", speed_px_per_s), ("interval_s", interval_s)):
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    needed = math.ceil(speed_px_per_s * interval_s / config.max_pixel_motion_per_frame)
    if needed == 0:
        return 0
    most = max(1, math.floor(interval_s * 1e6 / config.min_frame_interval_us))
    return min(needed, most)


def flicker_frame_substeps(flicker_hz: float, frames_per_period: int, timestep_s: float) -> int:
    """The most whole physics substeps between frames that keeps ``frames_per_period``
    frames in every period of a light flickering at ``flicker_hz`` (0: a substep is longer
    than that). A flickering light changes every pixel with no motion: the intensity
    criterion the motion bound leaves out (:mod:`ebvs_gym.envs.sensor`)."""
    return math.floor(round(1.0 / (flicker_hz * frames_per_period * timestep_s), 9))


def _vector3(name: str, value: np.ndarray) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return array
