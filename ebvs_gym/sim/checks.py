"""Argument checks shared by the scene's components (a bad value fails with its name)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["finite_scalar", "finite_vector"]


def finite_vector(value, size: int, name: str) -> np.ndarray:
    """``value`` as a float array of shape (size,), or TypeError / ValueError naming it."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be {size} numbers, got {value!r}") from None
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


def finite_scalar(value, name: str, low: float | None = None, high: float | None = None) -> float:
    """``value`` as a float in [low, high], or TypeError / ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise ValueError(f"{name}={value} is outside [{low}, {high}]")
    return value
