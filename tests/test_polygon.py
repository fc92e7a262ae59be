"""The corners' image geometry (ebvs_gym.perception.polygon): the circle's centre, the
hull's centroid and the align's turn, on hand-made corners with the answers worked out."""

from __future__ import annotations

import numpy as np
import pytest

from ebvs_gym.perception.polygon import circumcentre, polygon_centroid, rotation_to_far_corner

CENTRE = np.array([200.0, 150.0])


def on_circle(radius: float, degrees) -> np.ndarray:
    angles = np.radians(np.asarray(degrees, dtype=float))
    return CENTRE + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def test_circumcentre_of_corners_on_a_circle_is_its_centre_however_few() -> None:
    np.testing.assert_allclose(circumcentre(on_circle(40.0, [10, 100, 250]), 0.1), CENTRE)
    np.testing.assert_allclose(circumcentre(on_circle(40.0, [0, 72, 144, 216, 288]), 0.1), CENTRE)
    assert circumcentre(on_circle(40.0, [10, 100]), 0.1) is None  # two corners fit any circle


def test_circumcentre_refuses_a_false_corner_by_the_fit_s_residual() -> None:
    corners = np.vstack([on_circle(40.0, [0, 90, 180]), CENTRE + np.array([0.0, -25.0])])
    assert circumcentre(corners, 3.0) is None  # 15 px inside the circle
    assert circumcentre(corners, 50.0) is not None


def test_corners_on_a_short_arc_whose_radius_passes_their_spread_are_refused() -> None:
    """Three corners over 49 degrees of a 120 px circle span 100 px: a circle larger than
    their spread is too uncertain to servo on (nearly collinear corners); over 61 degrees the
    spread (124 px) passes the radius and the centre is taken."""
    assert circumcentre(on_circle(120.0, [0.0, 24.5, 49.0]), 1.0) is None
    np.testing.assert_allclose(circumcentre(on_circle(120.0, [0.0, 30.5, 61.0]), 1.0), CENTRE)


def test_polygon_centroid_is_the_hull_s_area_centroid() -> None:
    """An L of corners: the hull is the square with a corner cut, points inside or on an edge
    left out; its centroid is worked out from its two triangles and a rectangle."""
    corners = np.array(
        [[0, 0], [4, 0], [4, 2], [2, 4], [0, 4], [1, 1], [2, 0], [3, 3]], dtype=float
    ) + np.array([10.0, 20.0])
    # Square 4 x 4 (area 16, centroid (2, 2)) less the triangle (4,2)-(4,4)-(2,4) (area 2,
    # centroid (10/3, 10/3)): area 14, centroid (16 x 2 - 2 x 10/3) / 14 on each axis.
    expected = (32.0 - 20.0 / 3.0) / 14.0
    np.testing.assert_allclose(polygon_centroid(corners), [10 + expected, 20 + expected])


@pytest.mark.parametrize(
    "corners",
    [
        [[0.0, 0.0], [1.0, 1.0]],  # too few
        [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]],  # collinear
        [[0.0, 0.0], [100.0, 0.0], [50.0, 1e-4]],  # area 0.005: under 1e-6 of 100 px squared
    ],
)
def test_polygon_centroid_of_corners_spanning_no_area_is_none(corners) -> None:
    assert polygon_centroid(np.array(corners)) is None


def test_polygon_centroid_of_a_thin_triangle_over_the_threshold_is_its_centroid() -> None:
    """Area 0.5 against 1e-6 of its spread squared: the spread is the larger side of its
    bounding box (100 px), whatever its place on the sensor."""
    thin = np.array([[1000.0, 0.0], [1100.0, 0.0], [1050.0, 0.01]])
    np.testing.assert_allclose(polygon_centroid(thin), [1050.0, 0.01 / 3])


def test_the_align_turns_onto_the_nearest_far_corner_modulo_a_half_turn() -> None:
    """Corners 30, 15 and 10 px from the centre, at 0, -90 and -77.35 degrees; the cup axis at
    -80.21 degrees (-1.4 rad) in the image. Far (>= half the farthest): the first two, whose
    turns are 1.4 and -0.1708 rad (-90 degrees less the axis); the nearer to zero is taken."""
    axis = -1.4
    corners = CENTRE + np.array(
        [[30.0, 0.0], [0.0, -15.0], [10 * np.cos(axis + 0.05), 10 * np.sin(axis + 0.05)]]
    )
    theta = rotation_to_far_corner(corners, CENTRE, axis, 0.5)
    assert theta == pytest.approx(-np.pi / 2 + 1.4, abs=1e-12)
    # With a lower share the third corner counts too, and its 0.05 rad wins.
    assert rotation_to_far_corner(corners, CENTRE, axis, 0.3) == pytest.approx(0.05, abs=1e-12)
    # The axis the other way round: the first corner's turn is -1.4, the second's 1.4 - 1.571.
    flipped = rotation_to_far_corner(corners[:2], CENTRE, -axis, 0.5)
    assert flipped == pytest.approx(-np.pi / 2 - 1.4 + np.pi, abs=1e-12)


def test_the_align_s_turn_is_wrapped_into_a_half_turn_and_zero_without_corners() -> None:
    # A corner at 170 degrees with the axis at 0: -10 degrees, the cups being symmetric.
    corner = CENTRE + 20 * np.array([[np.cos(np.radians(170)), np.sin(np.radians(170))]])
    assert rotation_to_far_corner(corner, CENTRE, 0.0, 0.85) == pytest.approx(np.radians(-10))
    one = CENTRE + np.array([[0.0, 20.0]])  # one corner at +90 degrees: -pi/2 (the range's low end)
    assert rotation_to_far_corner(one, CENTRE, 0.0, 0.85) == pytest.approx(-np.pi / 2)
    assert rotation_to_far_corner(np.zeros((0, 2)), CENTRE, 0.7, 0.85) == 0.0
