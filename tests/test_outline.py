"""Corners from the outline of the newest events (`ebvs_gym.perception.outline`), on time
surfaces drawn by hand: which pixels count, where they are moved, which hull points are
corners, and the sensor's border."""

from __future__ import annotations

import numpy as np
import pytest

from ebvs_gym.perception.config import OutlineConfig
from ebvs_gym.perception.motion import ImageMotion
from ebvs_gym.perception.outline import hull_corners, outline_corners
from ebvs_gym.perception.sae import NEVER_US

W, H = 240, 180
NOW_US = 1_000_000
RIGHT = ImageMotion((100.0, 0.0))  # 100 px/s: a window of 2.5 px is 25 ms
CONFIG = OutlineConfig(enabled=True)


def surface() -> np.ndarray:
    return np.full((H, W), NEVER_US, dtype=np.int64)


def ring(latest: np.ndarray, x0: int, y0: int, x1: int, y1: int, age_us: int = 0) -> np.ndarray:
    """The border (3 px wide, inward) of the rectangle [x0, x1] x [y0, y1] fired ``age_us`` ago."""
    box = np.zeros_like(latest, dtype=bool)
    box[y0 : y1 + 1, x0 : x1 + 1] = True
    box[y0 + 3 : y1 - 2, x0 + 3 : x1 - 2] = False
    latest[box] = NOW_US - age_us
    return latest


def rectangle(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


def assert_same_corners(found: np.ndarray, want: np.ndarray) -> None:
    """The same points, in any order, to the bit."""
    assert found.shape == want.shape
    assert sorted(map(tuple, found)) == sorted(map(tuple, want))


def test_a_rectangles_outline_gives_its_four_vertices():
    latest = ring(surface(), 80, 60, 130, 100)
    found = outline_corners(latest, NOW_US, RIGHT, rectangle(80, 60, 130, 100), CONFIG)
    assert found.dtype == np.float64
    assert_same_corners(found, rectangle(80, 60, 130, 100))


def test_each_pixel_is_moved_along_the_hint_by_its_age_up_to_the_window():
    """Fired 25 ms ago at 100 px/s, the outline is found 2.5 px on; a pixel 1 us older than
    the 2.5 px window is not counted."""
    outline = rectangle(80, 60, 130, 100)
    latest = ring(surface(), 80, 60, 130, 100, age_us=25_000)
    found = outline_corners(latest, NOW_US, RIGHT, outline, CONFIG)
    assert_same_corners(found, outline + np.array([2.5, 0.0]))
    latest = ring(surface(), 80, 60, 130, 100, age_us=25_001)
    assert outline_corners(latest, NOW_US, RIGHT, outline, CONFIG).shape == (0, 2)
    # At 100.0001 px/s the window is 24,999.975 us: the pixels of 25 ms are past it.
    latest = ring(surface(), 80, 60, 130, 100, age_us=25_000)
    faster = ImageMotion((100.0001, 0.0))
    assert outline_corners(latest, NOW_US, faster, outline, CONFIG).shape == (0, 2)


def test_a_slow_hints_window_is_its_length_in_time_up_to_the_cap():
    """At 0.5 px/s (min_speed_px_per_s 0) 2.5 px take 5 s: pixels 4 s old count, moved 2 px."""
    config = OutlineConfig(enabled=True, min_speed_px_per_s=0.0, max_window_us=10_000_000)
    latest = ring(surface(), 80, 60, 130, 100, age_us=4_000_000)
    outline = rectangle(80, 60, 130, 100)
    found = outline_corners(latest, NOW_US, ImageMotion((0.5, 0.0)), outline, config)
    assert_same_corners(found, outline + np.array([2.0, 0.0]))


def test_the_speed_threshold_is_inclusive():
    config = OutlineConfig(enabled=True, min_speed_px_per_s=100.0)
    latest = ring(surface(), 80, 60, 130, 100)
    outline = rectangle(80, 60, 130, 100)
    assert len(outline_corners(latest, NOW_US, RIGHT, outline, config)) == 4
    slower = ImageMotion((99.9, 0.0))
    assert outline_corners(latest, NOW_US, slower, outline, config).shape == (0, 2)


def test_one_corner_is_enough_the_window_reaching_margin_px_around_it():
    latest = ring(surface(), 90, 70, 120, 100)  # corners 21.2 px from its centre
    found = outline_corners(latest, NOW_US, RIGHT, np.array([(105.0, 85.0)]), CONFIG)
    assert_same_corners(found, rectangle(90, 70, 120, 100))


def test_what_lies_past_the_window_is_not_the_objects():
    """Another rectangle 20 px past the margin around the corners, and specks of noise
    smaller than min_component_px inside it, change nothing."""
    latest = ring(surface(), 80, 60, 130, 100)
    ring(latest, 185, 60, 230, 100)  # 55 px right of the first: past its 30 px margin
    latest[[62, 98, 80], [140, 140, 150]] = NOW_US  # 1 px specks within the margin
    latest[50:53, 100:103] = NOW_US  # and one of 9 px, under the 12 px of a component
    found = outline_corners(latest, NOW_US, RIGHT, rectangle(80, 60, 130, 100), CONFIG)
    assert_same_corners(found, rectangle(80, 60, 130, 100))


def test_the_window_ends_at_the_circle_margin_px_about_the_corners():
    """One corner at (100, 90), margin 30: a square whose right side lies on column 129, or
    whose bottom lies on row 119 (its corners 29.8 px away), is found whole; a bar's tip
    exactly 30 px away is inside, the pixels beside it (30.02 px) are not."""
    centre = np.array([(100.0, 90.0)])
    for box in [(115, 83, 129, 97), (93, 105, 107, 119)]:
        latest = ring(surface(), *box)
        assert_same_corners(outline_corners(latest, NOW_US, RIGHT, centre, CONFIG), rectangle(*box))
    latest = surface()
    latest[89:92, 110:131] = NOW_US  # rows 89-91, columns 110-130
    found = outline_corners(latest, NOW_US, RIGHT, centre, CONFIG)
    assert (130.0, 90.0) in map(tuple, found) and found[:, 0].max() == 130.0
    config = OutlineConfig(enabled=True, border_px=0.0)
    latest = ring(surface(), 0, 60, 30, 100)  # the left side on the sensor's first column
    found = outline_corners(latest, NOW_US, RIGHT, rectangle(0, 60, 30, 100), config)
    assert_same_corners(found, rectangle(0, 60, 30, 100))


def test_three_pixels_are_a_triangle():
    config = OutlineConfig(enabled=True, min_component_px=1)
    latest = surface()
    latest[[70, 70, 100], [90, 130, 110]] = NOW_US
    found = outline_corners(latest, NOW_US, RIGHT, np.array([(110.0, 80.0)]), config)
    assert_same_corners(found, np.array([(90.0, 70.0), (130.0, 70.0), (110.0, 100.0)]))
    latest[100, 110] = NEVER_US  # two pixels: no polygon
    found = outline_corners(latest, NOW_US, RIGHT, np.array([(110.0, 80.0)]), config)
    assert found.shape == (0, 2)


@pytest.mark.parametrize(
    "corners",
    [
        np.empty((0, 2)),  # no corners
        np.array([(-100.0, 90.0)]),  # the window left of the sensor
        np.array([(120.0, -100.0)]),  # above it
        np.array([(270.0, 90.0)]),  # starting on the column past the last
        np.array([(120.0, 210.0)]),  # on the row past the last
        np.array([(30.0, 30.0)]),  # over a part of the sensor that fired nothing
    ],
)
def test_no_corners_or_no_outline_in_the_window_give_none(corners):
    latest = ring(surface(), 80, 60, 130, 100)
    found = outline_corners(latest, NOW_US, RIGHT, corners, CONFIG)
    assert found.shape == (0, 2) and found.dtype == np.float64


def test_corners_within_border_px_of_the_sensors_edge_are_dropped_inclusive():
    """border_px 2: a corner on column 2, row 2, column 237 or row 177 (W - 1 - 2, H - 1 - 2)
    is kept; one on column 1 or row 178 is dropped, and only that one."""
    kept = [rectangle(2, 2, 40, 40), rectangle(200, 140, 237, 177)]
    for outline in kept:
        latest = ring(surface(), *outline[0].astype(int), *outline[2].astype(int))
        assert_same_corners(outline_corners(latest, NOW_US, RIGHT, outline, CONFIG), outline)
    for outline in (rectangle(1, 60, 40, 100), rectangle(100, 141, 140, 178)):
        latest = ring(surface(), *outline[0].astype(int), *outline[2].astype(int))
        found = outline_corners(latest, NOW_US, RIGHT, outline, CONFIG)
        inside = outline[(outline[:, 0] >= 2) & (outline[:, 1] <= 177)]
        assert len(inside) == 2
        assert_same_corners(found, inside)


def test_the_hulls_corners_turn_by_more_than_turn_deg_sharpest_first():
    # A square's corners turn by 90 degrees exactly: counted above 89.9, not at 90.
    square = rectangle(0, 0, 20, 20)
    assert len(hull_corners(square, 89.9, 2.0, 0.0)) == 4
    assert hull_corners(square, 90.0, 2.0, 0.0).shape == (0, 2)
    # A triangle of three points: its three vertices, the sharpest (60 degrees inside, 120
    # turned) first for an isosceles one whose apex is the sharpest.
    triangle = np.array([(0.0, 0.0), (40.0, 0.0), (20.0, 60.0)])
    found = hull_corners(triangle, 35.0, 2.0, 0.0)
    assert_same_corners(found, triangle)
    np.testing.assert_array_equal(found[0], (20.0, 60.0))  # 37 degrees inside: turned 143
    assert hull_corners(triangle[:2], 35.0, 2.0, 0.0).shape == (0, 2)


def test_a_corner_nms_px_from_a_sharper_one_is_dropped():
    """A 5 px square with nms_px 5: each corner's neighbours lie exactly 5 px away, so of
    two neighbours one is kept; the diagonal ones (7.1 px) both."""
    found = hull_corners(rectangle(0, 0, 5, 5), 35.0, 1.0, 5.0)
    assert len(found) == 2 and np.hypot(*(found[0] - found[1])) == pytest.approx(np.sqrt(50))
    assert len(hull_corners(rectangle(0, 0, 5, 5), 35.0, 1.0, 4.99)) == 4
