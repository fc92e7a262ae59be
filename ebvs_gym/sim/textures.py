"""Seeded grey texture images for the table and the floor (:class:`TextureConfig`).

Each pattern ``p`` is a smooth periodic field scaled to span exactly [-1, 1]; the image is
``255 (1 + c p) / (1 + c)``, so its brightest texel is white and its Michelson contrast
``(max - min) / (max + min)`` is the configured ``c`` (up to the 8-bit rounding). Periodic
fields (white noise low-passed in the Fourier domain) tile without a seam, so the repeated
texture has no edge of its own. MuJoCo multiplies the texture by the material's colour and
the light linearly, so the rendered table keeps the contrast.

- ``noise``: white noise smoothed by a Gaussian of standard deviation ``scale_m``, its values
  then equalised (ranked, evenly over [-1, 1]): a smoothed Gaussian field keeps most texels
  near its mean, so its extremes alone would set the contrast, and the table would look
  (and fire) almost plain.
- ``wood``: parallel rings ``scale_m`` apart across the grain (along y), bent by a smooth
  field stretched along the grain (x), as in a plank's flat-sawn face.
"""

from __future__ import annotations

import numpy as np

from ebvs_gym.sim.config import TextureConfig

__all__ = ["michelson_contrast", "texture_image"]

# The wood's rings: the bending field's scale along and across the grain (in ring spacings)
# and how far it bends them (in ring spacings); ours, by eye.
_GRAIN_ALONG, _GRAIN_ACROSS, _GRAIN_BEND = 8.0, 1.0, 1.5


def texture_image(config: TextureConfig) -> np.ndarray:
    """The texture of ``config`` as an RGB uint8 image (texels, texels, 3), grey.

    Raises:
        ValueError: ``config.kind`` is "none" (no texture).
    """
    rng = np.random.default_rng(config.seed)
    n = config.texels
    scale_px = config.scale_m / config.tile_m * n
    if config.kind == "noise":
        pattern = _equalised(_smooth_noise(rng, n, scale_px, scale_px))
    elif config.kind == "wood":
        rings = max(1, round(n / scale_px))  # a whole number of rings per tile: no seam
        bend = _smooth_noise(rng, n, _GRAIN_ALONG * scale_px, _GRAIN_ACROSS * scale_px)
        across = np.arange(n)[:, None] / n
        pattern = np.sin(2 * np.pi * (rings * across + _GRAIN_BEND * bend))
    else:
        raise ValueError(f"no texture image for kind {config.kind!r}")
    pattern = _span(pattern)
    c = config.contrast
    grey = np.rint(255.0 * (1.0 + c * pattern) / (1.0 + c)).astype(np.uint8)
    return np.repeat(grey[:, :, None], 3, axis=2)


def michelson_contrast(image: np.ndarray) -> float:
    """``(max - min) / (max + min)`` of an image's values (0 for a black image)."""
    high, low = float(image.max()), float(image.min())
    return 0.0 if high == 0.0 else (high - low) / (high + low)


def _smooth_noise(rng: np.random.Generator, n: int, sigma_x: float, sigma_y: float) -> np.ndarray:
    """Periodic white noise (n, n) low-passed by a Gaussian of these standard deviations
    (texels; x along the columns), scaled to span [-1, 1]."""
    white = rng.standard_normal((n, n))
    fy = np.fft.fftfreq(n)[:, None]
    fx = np.fft.rfftfreq(n)[None, :]
    gain = np.exp(-2 * np.pi**2 * ((sigma_x * fx) ** 2 + (sigma_y * fy) ** 2))
    return _span(np.fft.irfft2(np.fft.rfft2(white) * gain, s=(n, n)))


def _equalised(field: np.ndarray) -> np.ndarray:
    """``field``'s ranks spread evenly over [-1, 1] (the same order, a flat histogram)."""
    ranks = np.empty(field.size)
    ranks[np.argsort(field, axis=None, kind="stable")] = np.arange(field.size)
    return (2.0 * ranks / (field.size - 1) - 1.0).reshape(field.shape)


def _span(field: np.ndarray) -> np.ndarray:
    """``field`` scaled and shifted to span exactly [-1, 1]."""
    low, high = field.min(), field.max()
    return 2.0 * (field - low) / (high - low) - 1.0
