"""Where to explore next: random virtual targets p_vr, drawn where the camera has not looked.

The paper drives toward random virtual targets over the workspace until the object shows
up. Uniform draws can leave half the workspace unseen for the whole episode, so targets are
drawn among the nearest cells of a coarse grid that the camera's view has not yet covered
(ours): still random, but every part of the workspace is visited within one sweep.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CoverageGrid"]


class CoverageGrid:
    """Cells of the explore region, marked once the camera's view has covered them.

    Args:
        low, high: corners of the region (m, world xy).
        cell_m: cell size (m).
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, cell_m: float):
        low, high = np.asarray(low, dtype=np.float64), np.asarray(high, dtype=np.float64)
        if cell_m <= 0 or np.any(high <= low):
            raise ValueError(f"need low < high and cell_m > 0, got {low}, {high}, {cell_m}")
        counts = np.maximum(np.ceil((high - low) / cell_m).astype(int), 1)
        axes = [
            low[i] + (np.arange(counts[i]) + 0.5) * (high[i] - low[i]) / counts[i] for i in (0, 1)
        ]
        self.centres = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 2)
        self.half_cell = (high - low) / counts / 2
        self.visited = np.zeros(len(self.centres), dtype=bool)

    def visit(self, xy: np.ndarray, radius_m: float) -> None:
        """Mark the cells whose centres lie within ``radius_m`` of ``xy``."""
        self.visited |= np.linalg.norm(self.centres - np.asarray(xy), axis=1) <= radius_m

    def next_target(self, xy: np.ndarray, rng: np.random.Generator, choices: int = 3) -> np.ndarray:
        """A random point in one of the ``choices`` nearest unvisited cells (all, once done)."""
        if self.visited.all():
            self.visited[:] = False
        free = np.flatnonzero(~self.visited)
        distance = np.linalg.norm(self.centres[free] - np.asarray(xy), axis=1)
        nearest = free[np.argsort(distance)[:choices]]
        cell = self.centres[rng.choice(nearest)]
        return cell + rng.uniform(-self.half_cell, self.half_cell)
