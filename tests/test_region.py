"""`ebvs_gym.sim.region.Region`: the workspace's, the sampling region's and the table top's
rectangles, on bounds set apart on every side."""

from __future__ import annotations

import numpy as np
import pytest

from ebvs_gym.sim.region import Region

REGION = Region(0.2, 0.9, -0.45, 0.15)  # 0.7 m along x, 0.6 m along y, off the origin


def test_centre_size_and_corners():
    np.testing.assert_allclose(REGION.center, [0.55, -0.15])
    np.testing.assert_allclose(REGION.size, [0.7, 0.6])
    np.testing.assert_array_equal(
        REGION.corners(), [[0.2, -0.45], [0.9, -0.45], [0.9, 0.15], [0.2, 0.15]]
    )


@pytest.mark.parametrize(
    ("point", "inside"),
    [
        ((0.2, 0.0), True), ((0.9, 0.0), True), ((0.5, -0.45), True), ((0.5, 0.15), True),
        ((0.2, -0.45), True), ((0.9, 0.15), True),  # two corners
        ((0.1999, 0.0), False), ((0.9001, 0.0), False),
        ((0.5, -0.4501), False), ((0.5, 0.1501), False),
    ],
)  # fmt: skip
def test_contains_includes_each_border_alone(point, inside):
    assert REGION.contains(point) is inside  # one point: a Python bool


def test_contains_answers_each_of_many_points():
    points = np.array([[[0.2, 0.15], [0.95, 0.0]], [[0.5, -0.5], [0.55, -0.15]]])
    np.testing.assert_array_equal(REGION.contains(points), [[True, False], [False, True]])
    assert REGION.contains(np.array([[0.5, 0.0]])).shape == (1,)  # an array of one stays one


def test_sample_is_uniform_over_the_region_from_the_generator():
    points = np.array([REGION.sample(np.random.default_rng(3)) for _ in range(2)])
    np.testing.assert_array_equal(points[0], points[1])  # the generator's draw alone
    want = np.random.default_rng(3).uniform([0.2, -0.45], [0.9, 0.15])
    np.testing.assert_array_equal(points[0], want)
    many = np.array([REGION.sample(np.random.default_rng(s)) for s in range(400)])
    assert REGION.contains(many).all()
    np.testing.assert_allclose(many.mean(axis=0), REGION.center, atol=0.03)
