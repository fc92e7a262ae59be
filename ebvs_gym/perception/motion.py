"""The image motion hint: the affine flow a known camera twist induces (ours, beyond the paper).

For a fronto-parallel scene at depth Z (exact for the table plane) a camera twist moves every
pixel u with velocity u̇ = t + A (u - c). The heat-map and the tracked corners are moved along
this flow, the contiguity test expects it, and the tracking re-check threshold grows with the
speed it implies; without a hint, perception assumes no motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ImageMotion", "compose_affine"]


def _expm(m: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series (small dense matrices)."""
    norm = float(np.max(np.sum(np.abs(m), axis=1)))
    squarings = max(0, int(np.ceil(np.log2(norm))) + 1) if norm > 0.5 else 0
    a = m / (1 << squarings)
    term = np.eye(m.shape[0])
    result = term.copy()
    for k in range(1, 18):  # |a| <= 0.5: the remainder is below 1e-17
        term = term @ a / k
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def compose_affine(second: np.ndarray, first: np.ndarray) -> np.ndarray:
    """The (2, 3) affine map ``second ∘ first``."""
    out = second[:, :2] @ first
    out[:, 2] += second[:, 2]
    return out


@dataclass(frozen=True)
class ImageMotion:
    """Affine image flow u̇ = t + A (u - c), in pixels per second.

    Attributes:
        translation_px_per_s: t, (2,).
        matrix_per_s: A, (2, 2), per second.
        center_px: c, (2,), the principal point.
    """

    translation_px_per_s: tuple[float, float]
    matrix_per_s: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    center_px: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        # Stored as tuples of floats so that two hints compare equal by value.
        t = np.asarray(self.translation_px_per_s, dtype=np.float64)
        a = np.asarray(self.matrix_per_s, dtype=np.float64)
        c = np.asarray(self.center_px, dtype=np.float64)
        for name, arr, shape in (
            ("translation_px_per_s", t, (2,)),
            ("matrix_per_s", a, (2, 2)),
            ("center_px", c, (2,)),
        ):
            if arr.shape != shape:
                raise ValueError(f"ImageMotion.{name} must have shape {shape}, got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"ImageMotion.{name} must be finite, got {arr.tolist()}")
        object.__setattr__(self, "translation_px_per_s", (float(t[0]), float(t[1])))
        object.__setattr__(self, "matrix_per_s", (tuple(map(float, a[0])), tuple(map(float, a[1]))))
        object.__setattr__(self, "center_px", (float(c[0]), float(c[1])))

    @classmethod
    def from_twist(
        cls,
        twist6: np.ndarray,
        depth_m: float,
        focal_px: float,
        center_px: tuple[float, float] | np.ndarray,
    ) -> ImageMotion:
        """The flow of a camera twist over a fronto-parallel plane at depth Z.

        From the point-feature interaction matrix in pixels, OpenCV camera frame: with
        twist (vx, vy, vz, wx, wy, wz), t = (-f vx / Z - f wy, -f vy / Z + f wx) and
        A = [[vz / Z, wz], [-wz, vz / Z]]. The wx, wy terms keep only the part of the
        interaction matrix that does not depend on u (their quadratic terms are dropped): exact
        for wx = wy = 0, the paper's locked axes.

        Args:
            twist6: (vx, vy, vz, wx, wy, wz), m/s and rad/s, camera frame.
            depth_m: Z of the plane, > 0.
            focal_px: focal length f in pixels, > 0.
            center_px: principal point c.

        Returns:
            The hint.

        Raises:
            ValueError: on a twist that is not six finite numbers or a non-positive depth or
                focal length.
        """
        v = np.asarray(twist6, dtype=np.float64)
        if v.shape != (6,) or not np.all(np.isfinite(v)):
            raise ValueError(f"twist6 must be 6 finite numbers, got {np.asarray(twist6).tolist()}")
        if not depth_m > 0 or not np.isfinite(depth_m):
            raise ValueError(f"depth_m must be positive, got {depth_m}")
        if not focal_px > 0 or not np.isfinite(focal_px):
            raise ValueError(f"focal_px must be positive, got {focal_px}")
        vx, vy, vz, wx, wy, wz = v
        f, z = float(focal_px), float(depth_m)
        t = (-f * vx / z - f * wy, -f * vy / z + f * wx)
        a = ((vz / z, wz), (-wz, vz / z))
        return cls(t, a, tuple(np.asarray(center_px, dtype=np.float64)))

    @property
    def translation(self) -> np.ndarray:
        """t as an array (2,)."""
        return np.array(self.translation_px_per_s)

    @property
    def matrix(self) -> np.ndarray:
        """A as an array (2, 2)."""
        return np.array(self.matrix_per_s)

    @property
    def center(self) -> np.ndarray:
        """c as an array (2,)."""
        return np.array(self.center_px)

    @property
    def is_zero(self) -> bool:
        """True when the flow vanishes everywhere."""
        return not (any(self.translation_px_per_s) or any(map(any, self.matrix_per_s)))

    def velocity(self, points: np.ndarray) -> np.ndarray:
        """Pixel velocities (N, 2) px/s at ``points`` (N, 2)."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return self.translation + (p - self.center) @ self.matrix.T

    def flow(self, dt_s: float) -> np.ndarray:
        """The (2, 3) affine map that moves a pixel along the flow for ``dt_s`` seconds.

        Exact for the linear ODE u' = A u + o: the exponential of the augmented generator. A
        twist's flow has A = s I + w J (a zoom and a turn about the optical axis), whose
        exponential is closed form; any other A goes through the series.
        """
        offset = self.translation - self.matrix @ self.center
        (a, b), (c, d) = self.matrix
        if a != d or b != -c:
            gen = np.zeros((3, 3))
            gen[:2, :2] = self.matrix
            gen[:2, 2] = offset
            return _expm(gen * dt_s)[:2]
        s, w = a * dt_s, b * dt_s
        grow, cos_w, sin_w = math.exp(s), math.cos(w), math.sin(w)
        out = np.empty((2, 3))
        out[:, :2] = grow * np.array([[cos_w, sin_w], [-sin_w, cos_w]])
        r2 = s * s + w * w
        if r2 < 1e-12:  # ∫_0^1 exp(G u) du = I + G/2 + O(G²)
            integral = np.array([[1.0 + s / 2, w / 2], [-w / 2, 1.0 + s / 2]])
        else:  # G⁻¹ (exp(G) - I), with G⁻¹ = (s I - w J) / (s² + w²)
            inverse = np.array([[s, -w], [w, s]]) / r2
            integral = inverse @ (out[:, :2] - np.eye(2))
        out[:, 2] = dt_s * (integral @ offset)
        return out
