"""Axis-aligned rectangles in world xy (the workspace, the sampling region, the table top)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Region"]


@dataclass(frozen=True)
class Region:
    """An axis-aligned rectangle in world xy (metres)."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @property
    def center(self) -> np.ndarray:
        """(2,) centre."""
        return np.array([(self.x_min + self.x_max) / 2, (self.y_min + self.y_max) / 2])

    @property
    def size(self) -> np.ndarray:
        """(2,) extent along x and y."""
        return np.array([self.x_max - self.x_min, self.y_max - self.y_min])

    def corners(self) -> np.ndarray:
        """(4, 2) corners, counter-clockwise from (x_min, y_min)."""
        return np.array(
            [
                [self.x_min, self.y_min],
                [self.x_max, self.y_min],
                [self.x_max, self.y_max],
                [self.x_min, self.y_max],
            ]
        )

    def contains(self, xy: np.ndarray) -> bool | np.ndarray:
        """Whether point(s) (..., 2) lie inside (boundary included)."""
        xy = np.asarray(xy, dtype=float)
        inside = (
            (xy[..., 0] >= self.x_min)
            & (xy[..., 0] <= self.x_max)
            & (xy[..., 1] >= self.y_min)
            & (xy[..., 1] <= self.y_max)
        )
        return bool(inside) if inside.ndim == 0 else inside

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A uniform random point (2,)."""
        return rng.uniform([self.x_min, self.y_min], [self.x_max, self.y_max])
