"""Plane polygon geometry shared by the scene (its prisms' top faces), perception (the
corners' polygon) and the synthetic streams: plain numpy, no MuJoCo."""

from __future__ import annotations

import numpy as np

__all__ = ["polygon_area_centroid", "regular_polygon"]


def regular_polygon(n_sides: int, radius: float = 1.0, angle_rad: float = 0.0) -> np.ndarray:
    """Vertices (n, 2) of a regular polygon about the origin, counter-clockwise (x right, y
    up; clockwise on an image, y down), the first at ``angle_rad``."""
    a = angle_rad + 2.0 * np.pi * np.arange(n_sides) / n_sides
    return radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def polygon_area_centroid(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """(area centroid (2,), signed area) of a simple polygon (n, 2); counter-clockwise > 0.
    A polygon of no area gives its vertices' mean and 0."""
    x, y = vertices[:, 0], vertices[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2
    if abs(area) < 1e-300:
        return vertices.mean(axis=0), 0.0
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6 * area), area
