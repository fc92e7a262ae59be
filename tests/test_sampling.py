"""Adaptive frame sampling: the image-motion bound against projected points, frame counts."""

from __future__ import annotations

import numpy as np
import pytest

from ebvs_gym.camera import SamplingConfig
from ebvs_gym.camera.sampling import (
    footprint_on_plane,
    frames_for_interval,
    image_motion_bound_px_per_s,
    points_near_image,
)

F, W, H = 243.0, 240, 180  # DAVIS240C with a 4.5 mm lens
CX, CY = W / 2, H / 2


def skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def observed_speeds(v, w, points, u=None) -> np.ndarray:
    """Pixel speeds of camera-frame points under camera twist (v, w) and point velocity u.

    The derivative of the pinhole projection along the points' 3-D velocity, independent of
    the interaction matrix that the bound uses.
    """
    # In the camera frame a still point moves by -v - w x P; a moving one adds u.
    velocity = -np.asarray(v) - points @ skew(np.asarray(w)).T
    if u is not None:
        velocity = velocity + u
    x, y, z = points.T
    vx, vy, vz = velocity.T
    return F * np.hypot(vx / z - x * vz / z**2, vy / z - y * vz / z**2)


def points_in_view(n: int, z_min: float, z_max: float, rng: np.random.Generator) -> np.ndarray:
    """Points spread over the sensor at depths in [z_min, z_max], corners at both ends."""
    u = np.concatenate([rng.uniform(0, W, n), [0, W, 0, W] * 2])
    v = np.concatenate([rng.uniform(0, H, n), [0, 0, H, H] * 2])
    z = np.concatenate([rng.uniform(z_min, z_max, n), [z_min] * 4 + [z_max] * 4])
    return np.stack([(u - CX) / F * z, (v - CY) / F * z, z], axis=1)


def test_bound_holds_for_random_twists_and_is_nearly_reached() -> None:
    rng = np.random.default_rng(0)
    points = points_in_view(20_000, 0.3, 0.9, rng)
    worst = 1.0
    for _ in range(100):
        v, w = rng.normal(0, 0.2, 3), rng.normal(0, 0.5, 3)
        bound = image_motion_bound_px_per_s(v, w, 0.3, F, W, H, max_depth_m=0.9)
        speeds = observed_speeds(v, w, points)
        assert speeds.max() <= bound * (1 + 1e-6)
        worst = min(worst, speeds.max() / bound)
    # Never more than sqrt(2) above the true maximum (the components peak apart), so few
    # frames are wasted.
    assert worst >= 0.7
    unbounded = image_motion_bound_px_per_s(v, w, 0.3, F, W, H)
    assert unbounded >= bound


def test_bound_holds_where_the_speed_peaks_inside_the_sensor() -> None:
    # x' = 5 - (1 + x^2) + 0.5 x peaks at x = 0.25, not at the sensor's edge, and y' is
    # small: a bound from the corners alone would be too small.
    v, w = np.array([-1.5, 0.0, 0.15]), np.array([0.0, 1.0, 0.0])
    u, vv = np.meshgrid(np.linspace(0, W, 481), np.linspace(0, H, 361))
    z = np.full(u.size, 0.3)
    plane = np.stack([(u.ravel() - CX) / F * z, (vv.ravel() - CY) / F * z, z], axis=1)
    bound = image_motion_bound_px_per_s(v, w, 0.3, F, W, H, max_depth_m=0.3)
    assert observed_speeds(v, w, plane).max() <= bound * (1 + 1e-9)


def test_bound_is_exact_for_pure_translation_and_pure_roll() -> None:
    assert image_motion_bound_px_per_s([0.1, 0, 0], [0, 0, 0], 0.5, F, W, H) == pytest.approx(
        F * 0.1 / 0.5
    )
    # Rolling about the optical axis moves a corner at its distance from the centre times w.
    roll = image_motion_bound_px_per_s([0, 0, 0], [0, 0, 0.6], 0.5, F, W, H)
    assert roll == pytest.approx(0.6 * np.hypot(CX, CY))


def test_object_motion_counts_when_the_camera_is_still() -> None:
    still = image_motion_bound_px_per_s(np.zeros(3), np.zeros(3), 0.4, F, W, H)
    assert still == 0.0
    pushed = image_motion_bound_px_per_s(
        np.zeros(3), np.zeros(3), 0.4, F, W, H, object_velocity_m_s=[0.05, 0, 0]
    )
    assert pushed == pytest.approx(F * 0.05 / 0.4)
    points = points_in_view(500, 0.4, 4.0, np.random.default_rng(1))
    speeds = observed_speeds(np.zeros(3), np.zeros(3), points, u=np.array([0.05, 0.02, -0.03]))
    bound = image_motion_bound_px_per_s(
        np.zeros(3), np.zeros(3), 0.4, F, W, H, object_velocity_m_s=[0.05, 0.02, -0.03]
    )
    assert speeds.max() <= bound * (1 + 1e-6)


def test_bound_rejects_bad_arguments() -> None:
    with pytest.raises(ValueError, match="min_depth_m"):
        image_motion_bound_px_per_s(np.zeros(3), np.zeros(3), 0.0, F, W, H)
    with pytest.raises(ValueError, match="max_depth_m"):
        image_motion_bound_px_per_s(np.zeros(3), np.zeros(3), 0.5, F, W, H, max_depth_m=0.4)
    with pytest.raises(ValueError, match=r"^linear_velocity_m_s must be 3 finite"):
        image_motion_bound_px_per_s([0.1, 0.0], np.zeros(3), 0.5, F, W, H)
    with pytest.raises(ValueError, match=r"^angular_velocity_rad_s must be 3 finite"):
        image_motion_bound_px_per_s(np.zeros(3), [np.nan, 0, 0], 0.5, F, W, H)
    with pytest.raises(ValueError, match=r"^object_velocity_m_s must be 3 finite"):
        image_motion_bound_px_per_s(
            np.zeros(3), np.zeros(3), 0.5, F, W, H, object_velocity_m_s=[0.1, np.inf, 0.0]
        )
    with pytest.raises(ValueError, match=r"^focal_px must be positive, got 0.0"):
        image_motion_bound_px_per_s(np.zeros(3), np.zeros(3), 0.5, 0.0, W, H)
    for width, height in ((0, H), (W, 0), (-1, -1)):
        with pytest.raises(ValueError, match=f"^sensor size must be positive, got {width} x"):
            image_motion_bound_px_per_s(np.zeros(3), np.zeros(3), 0.5, F, width, height)
    for region in ((10.0, 5.0, 0.0, H), (0.0, W, 10.0, 5.0)):
        with pytest.raises(ValueError, match=r"^region_px must be \(u_min, u_max, v_min, v_max\)"):
            image_motion_bound_px_per_s(np.zeros(3), np.zeros(3), 0.5, F, W, H, region_px=region)


def test_the_smallest_arguments_that_are_valid_are_taken() -> None:
    """A focal length under a pixel, a one-pixel sensor and a region of one point are valid."""
    v, w = np.array([0.1, 0.0, 0.0]), np.zeros(3)
    assert image_motion_bound_px_per_s(v, w, 0.5, 0.5, W, H) == pytest.approx(0.5 * 0.1 / 0.5)
    assert image_motion_bound_px_per_s(v, w, 0.5, F, 1, 1) == pytest.approx(F * 0.1 / 0.5)
    point = (30.0, 30.0, 40.0, 40.0)
    assert image_motion_bound_px_per_s(v, w, 0.5, F, W, H, region_px=point) > 0.0


def test_the_principal_point_and_the_region_set_where_the_bound_is_taken() -> None:
    """Under a turn about the optical axis the speed grows with the distance from the principal
    point: the bound follows it and the region, each clipped to the sensor."""
    v, w = np.zeros(3), np.array([0.0, 0.0, 0.5])

    def bound(**kw) -> float:
        return image_motion_bound_px_per_s(v, w, 0.5, F, W, H, **kw)

    # The farthest sensor point from (cx, cy) at a rate of 0.5 rad/s.
    assert bound() == pytest.approx(0.5 * np.hypot(W / 2, H / 2), rel=1e-9)
    assert bound(principal_point_px=(0.0, 0.0)) == pytest.approx(0.5 * np.hypot(W, H), rel=1e-9)
    region = (100.0, 130.0, 80.0, 95.0)
    assert bound(region_px=region) == pytest.approx(0.5 * np.hypot(20.0, 10.0), rel=1e-9)
    # Clipped to the sensor: a region left of or above it is its border column or row.
    assert bound(region_px=(-50.0, -10.0, 10.0, 20.0)) == bound(region_px=(0.0, 0.0, 10.0, 20.0))
    assert bound(region_px=(10.0, 20.0, -50.0, -10.0)) == bound(region_px=(10.0, 20.0, 0.0, 0.0))
    assert bound(region_px=(W + 5.0, W + 9.0, 0.0, 1.0)) == bound(region_px=(W, W, 0.0, 1.0))
    # With the principal point off to that side, the border column (or row) is 50 px from
    # it: under the turn the bound is 0.5 rad/s times the farthest corner's distance.
    left, above = {"principal_point_px": (-50.0, 90.0)}, {"principal_point_px": (120.0, -50.0)}
    assert bound(region_px=(-50.0, -10.0, 10.0, 20.0), **left) == pytest.approx(
        0.5 * np.hypot(50.0, 80.0), rel=1e-12
    )
    assert bound(region_px=(10.0, 20.0, -50.0, -10.0), **above) == pytest.approx(
        0.5 * np.hypot(110.0, 50.0), rel=1e-12
    )


def test_an_object_moving_with_the_camera_does_not_move_in_the_image() -> None:
    """The object's points see the camera move at v - u: moving as the camera does, they stand
    still in the image, and the scene's bound is the whole bound."""
    v = np.array([0.1, -0.04, 0.0])
    scene = image_motion_bound_px_per_s(v, np.zeros(3), 0.4, F, W, H)
    along = image_motion_bound_px_per_s(v, np.zeros(3), 0.4, F, W, H, object_velocity_m_s=v)
    against = image_motion_bound_px_per_s(v, np.zeros(3), 0.4, F, W, H, object_velocity_m_s=-v)
    assert along == scene
    assert against == pytest.approx(2 * scene, rel=1e-12)


def test_frames_for_interval_keeps_motion_per_frame_under_the_limit() -> None:
    config = SamplingConfig()
    assert frames_for_interval(0.0, 0.01, config) == 0  # static: no render
    assert frames_for_interval(1.0, 0.01, config) == 1  # 0.01 px: one frame
    assert frames_for_interval(1_000.0, 0.01, config) == 10  # 10 px
    assert frames_for_interval(1_001.0, 0.01, config) == 11
    half = SamplingConfig(max_pixel_motion_per_frame=0.5)
    assert frames_for_interval(1_000.0, 0.01, half) == 20
    # Never closer than min_frame_interval_us (100 µs): at most 100 frames in 10 ms.
    assert frames_for_interval(1e7, 0.01, config) == 100
    # An interval shorter than min_frame_interval_us still gets its one frame.
    assert frames_for_interval(1e7, 50e-6, config) == 1
    # The cap is the whole number of intervals that fit: 9.999995 of them are 9.
    tight = SamplingConfig(min_frame_interval_us=1)
    assert frames_for_interval(1e9, 9.999995e-6, tight) == 9
    assert frames_for_interval(1e9, 10e-6, tight) == 10
    with pytest.raises(ValueError, match=r"^speed_px_per_s must be finite"):
        frames_for_interval(np.inf, 0.01, config)
    with pytest.raises(ValueError, match=r"^interval_s must be finite"):
        frames_for_interval(1.0, -0.01, config)


def test_points_near_image_uses_the_bounding_box_and_the_margin() -> None:
    inside = np.array([[10.0, 10.0], [20.0, 30.0]])
    right = inside + np.array([W + 50.0, 0.0])  # 50 px right of the last column, rows in view
    assert points_near_image(inside, W, H, 0.0)
    assert not points_near_image(right, W, H, 40.0)
    assert points_near_image(right, W, H, 70.0)
    # Every corner outside, but the body straddles the sensor: near.
    around = np.array([[-100.0, -100.0], [W + 100.0, -100.0], [W + 100.0, H + 100.0]])
    assert points_near_image(around, W, H, 0.0)
    assert points_near_image(np.array([[np.nan, np.nan], [1e4, 1e4]]), W, H, 0.0)
    with pytest.raises(ValueError, match="points_px"):
        points_near_image(np.zeros((0, 2)), W, H, 0.0)


def test_footprint_of_a_camera_looking_straight_down() -> None:
    # OpenCV axes of a camera looking down: x along world x, y along -world y, z down.
    down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    centre, margin = np.array([0.3, -0.2, 0.5]), 10.0
    footprint = footprint_on_plane(down, centre, F, (CX, CY), W, H, margin)
    half_x = (CX + margin) / F * 0.5  # the principal point is the sensor's centre
    half_y = (CY + margin) / F * 0.5
    xs, ys = np.unique(footprint[:, 0].round(9)), np.unique(footprint[:, 1].round(9))
    np.testing.assert_allclose(xs, [0.3 - half_x, 0.3 + half_x - 1 / F * 0.5])
    np.testing.assert_allclose(ys, [-0.2 - half_y + 1 / F * 0.5, -0.2 + half_y])
    assert footprint_on_plane(-down, centre, F, (CX, CY), W, H, margin) is None  # looking up
    below = np.array([0.3, -0.2, -0.1])
    assert footprint_on_plane(down, below, F, (CX, CY), W, H, margin) is None


@pytest.mark.parametrize("margin", [0.0, 3.0])
def test_points_near_image_at_each_border_of_the_widened_sensor(margin: float) -> None:
    """A body whose box ends exactly at the widened sensor's edge is near; half a pixel past
    it, not; one side's bound never stands in for another's."""

    def near(x: float, y: float, width: float = 1.0) -> bool:  # a box x..x+width, y..y+1
        box = np.array([[x, y], [x + width, y + 1.0]])
        return points_near_image(box, W, H, margin)

    last_x, last_y = W - 1 + margin, H - 1 + margin
    assert near(last_x, 50.0) and not near(last_x + 0.5, 50.0)  # right
    assert near(last_x - 0.5, 50.0)
    assert near(-margin - 1.0, 50.0) and not near(-margin - 1.5, 50.0)  # left: its right end
    assert near(50.0, last_y) and not near(50.0, last_y + 0.5)  # bottom
    assert near(50.0, last_y - 0.5)
    assert near(50.0, -margin - 1.0) and not near(50.0, -margin - 1.5)  # top: its bottom end
    # Left of the sensor but in its rows (high x out, high y in): not near.
    assert not points_near_image(
        np.array([[-20.0 - margin, 10.0], [-10.0 - margin, 12.0]]), W, H, margin
    )
    with pytest.raises(ValueError, match="points_px must have shape"):
        points_near_image(np.zeros(2), W, H, margin)
    with pytest.raises(ValueError, match="points_px must have shape"):
        points_near_image(np.zeros((2, 3)), W, H, margin)


def test_footprint_of_a_tilted_camera_is_where_its_corner_rays_meet_the_plane() -> None:
    """Each corner's ray from the optical centre, tilted 20 degrees about the camera's x,
    followed to the plane (an independent ray-plane intersection)."""
    tilt = np.radians(20.0)
    down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    about_x = np.array(
        [[1.0, 0.0, 0.0], [0.0, np.cos(tilt), -np.sin(tilt)], [0.0, np.sin(tilt), np.cos(tilt)]]
    )
    rotation, centre, margin, plane = down @ about_x, np.array([0.3, -0.2, 0.5]), 4.0, 0.1
    footprint = footprint_on_plane(rotation, centre, F, (CX, CY), W, H, margin, plane_z=plane)
    for (u, v), corner in zip(
        [(-margin, -margin), (W - 1 + margin, -margin), (W - 1 + margin, H - 1 + margin),
         (-margin, H - 1 + margin)], footprint, strict=True
    ):  # fmt: skip
        ray = rotation @ np.array([(u - CX) / F, (v - CY) / F, 1.0])
        t = (plane - centre[2]) / ray[2]
        np.testing.assert_allclose(corner, (centre + t * ray)[:2], rtol=0, atol=1e-12)
    # Tilted 80 degrees, the top corners' rays rise (z in (0, 1)): no footprint.
    steep = np.radians(80.0)
    about_x[1:, 1:] = [[np.cos(steep), -np.sin(steep)], [np.sin(steep), np.cos(steep)]]
    assert footprint_on_plane(down @ about_x, centre, F, (CX, CY), W, H, margin) is None
    # The optical centre in the plane: no footprint.
    assert footprint_on_plane(down, centre, F, (CX, CY), W, H, margin, plane_z=0.5) is None
