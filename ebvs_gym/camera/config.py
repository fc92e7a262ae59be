"""Configuration of the event camera model and of adaptive frame sampling.

Defaults are the reference values of v2e's DVS emulator
for the pixel (contrast threshold, mismatch, refractory period, leak, shot noise, photoreceptor
bandwidth, lin-log response) and ESIM for ``log_eps`` and the sampling criterion. Every noise
rate is configurable and zero turns it off. Three presets (:meth:`DVSConfig.preset`):

``clean``
    every noise source, the threshold mismatch, the refractory period and the photoreceptor
    low-pass off: the model is exact (k threshold crossings give k events, at the interpolated
    crossing times).
``default``
    v2e's reference defaults.
``noisy``
    v2e's "noisy" preset, plus a few hot pixels.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from ebvs_gym.config import Config, ConfigError, bounds

__all__ = ["DVSConfig", "SamplingConfig"]


@dataclass(frozen=True)
class DVSConfig(Config):
    """The DVS pixel model (see :class:`ebvs_gym.camera.EventSimulator`).

    Attributes:
        contrast_threshold_on: change of log intensity that fires one ON event (v2e: 0.2).
        contrast_threshold_off: change of log intensity that fires one OFF event (v2e: 0.2).
        threshold_mismatch_sigma: standard deviation of the per-pixel thresholds about their
            nominal values, in log units, drawn once per reset (v2e ``sigma_thres``: 0.03);
            thresholds are clipped below at ``min_contrast_threshold``.
        min_contrast_threshold: floor of a pixel's threshold after mismatch (v2e: 0.01).
        refractory_us: after an event a pixel fires no other for this long (v2e: 0.5 ms).
        leak_rate_hz: ON events per second of a still pixel from junction leakage, made by a
            drift of the pixel's reference level (v2e: 0.01 Hz).
        leak_rate_jitter_fraction: relative spread of the per-pixel leak rate (v2e: 0.1).
        shot_noise_rate_hz: Poisson rate of shot-noise events per pixel, half ON, half OFF
            (v2e: 0.001 Hz).
        hot_pixel_fraction: fraction of the pixels that are hot, drawn at reset (ours: 0).
        hot_pixel_rate_hz: ON events per second of each hot pixel, at a constant rate (ours).
        photoreceptor_cutoff_hz: cut-off of the first-order photoreceptor low-pass at full
            scale; it scales with intensity as in v2e (about 7 % of it in the dark), so it
            only bites in dim pixels. 0 turns the filter off (v2e: 300 Hz).
        log_eps: offset inside the logarithm, L = log(I + eps) (ESIM: 0.001).
        linlog_intensity: intensity (fraction of full scale) below which the response is
            linear instead of logarithmic, continuous with a continuous slope, so that
            quantised dark pixels do not chatter; 0 gives a pure log (v2e: 20 of 255).
    """

    contrast_threshold_on: float = field(default=0.2, metadata=bounds(0.01, 2.0))
    contrast_threshold_off: float = field(default=0.2, metadata=bounds(0.01, 2.0))
    threshold_mismatch_sigma: float = field(default=0.03, metadata=bounds(0.0, 0.5))
    min_contrast_threshold: float = field(default=0.01, metadata=bounds(0.001, 2.0))
    refractory_us: int = field(default=500, metadata=bounds(0, 1_000_000))
    leak_rate_hz: float = field(default=0.01, metadata=bounds(0.0, 1000.0))
    leak_rate_jitter_fraction: float = field(default=0.1, metadata=bounds(0.0, 1.0))
    shot_noise_rate_hz: float = field(default=0.001, metadata=bounds(0.0, 10_000.0))
    hot_pixel_fraction: float = field(default=0.0, metadata=bounds(0.0, 1.0))
    hot_pixel_rate_hz: float = field(default=100.0, metadata=bounds(0.0, 100_000.0))
    photoreceptor_cutoff_hz: float = field(default=300.0, metadata=bounds(0.0, 1e6))
    log_eps: float = field(default=0.001, metadata=bounds(1e-9, 1.0))
    linlog_intensity: float = field(default=20.0 / 255.0, metadata=bounds(0.0, 1.0))

    PRESETS: ClassVar[tuple[str, ...]] = ("clean", "default", "noisy")

    def __post_init__(self) -> None:
        super().__post_init__()
        low = min(self.contrast_threshold_on, self.contrast_threshold_off)
        if self.min_contrast_threshold > low:
            raise ConfigError(
                f"DVSConfig.min_contrast_threshold={self.min_contrast_threshold!r} exceeds the "
                f"smaller contrast threshold {low!r}"
            )

    @classmethod
    def preset(cls, name: str) -> DVSConfig:
        """One of the shipped presets: ``clean``, ``default`` or ``noisy``.

        Args:
            name: the preset's name.

        Returns:
            The preset's configuration.

        Raises:
            ValueError: ``name`` is not a preset.
        """
        if name == "clean":
            return cls(
                threshold_mismatch_sigma=0.0,
                refractory_us=0,
                leak_rate_hz=0.0,
                shot_noise_rate_hz=0.0,
                hot_pixel_fraction=0.0,
                photoreceptor_cutoff_hz=0.0,
            )
        if name == "default":
            return cls()
        if name == "noisy":
            # v2e's --dvs_params noisy; the hot pixels are ours (about 4 on a DAVIS240C).
            return cls(
                threshold_mismatch_sigma=0.05,
                photoreceptor_cutoff_hz=30.0,
                leak_rate_hz=0.1,
                shot_noise_rate_hz=5.0,
                hot_pixel_fraction=1e-4,
                hot_pixel_rate_hz=100.0,
            )
        raise ValueError(f"unknown DVS preset {name!r}; presets: {', '.join(cls.PRESETS)}")


@dataclass(frozen=True)
class SamplingConfig(Config):
    """When to render frames for the event model (adaptive sampling, as in ESIM).

    Attributes:
        max_pixel_motion_per_frame: largest image motion of any scene point between two
            consecutive frames, in pixels (about one).
        min_frame_interval_us: frames are never closer than this, bounding the render cost of
            very fast motion: where it binds, a frame spans more than the pixel above (ours:
            100 µs, 10 kHz; a physics substep lasts 100 µs to 2 ms, and the env renders
            frames between substeps, so the default never binds there).
        skip_empty_views: render no frame while no edge can be in view: neither the object
            nor the table top's border within the step's image motion of the sensor. The
            table is matte and evenly lit, so such frames are identical and fire no events
            (noise still fires); elsewhere the frame rate follows the edges that can show
            (the object's own image box, depth range and motion relative to the camera; the
            sensor at the table's depth where a border shows). Off by default, so v0 keeps
            its published results; on in v1.
        render_object_region: while the table top fills the view, render only the pixels
            that can change: the object's image box now and at the last frame (under the same
            assumption, the rest is plain table in both). Pixel for pixel the full frame's,
            so the events are the same; about 3x cheaper a frame. Off by default (v0 as
            published), on in v1.
        flicker_frames_per_period: under a flickering light (``scene.render.flicker_depth``),
            at least this many frames in every flicker period, moving or still (ours: 4, the
            cosine's quarter periods; whole physics substeps, so at most one a substep).
        flicker_settle_s: under a flickering light, the pixels see it this long before the
            stream starts (its events dropped), as a sensor switched on long before the
            episode (ours: 1 s; from a standing start every pixel fires in the first period
            and the rate takes about a second to settle).
    """

    max_pixel_motion_per_frame: float = field(default=1.0, metadata=bounds(0.01, 100.0))
    min_frame_interval_us: int = field(default=100, metadata=bounds(1, 1_000_000))
    skip_empty_views: bool = False
    render_object_region: bool = False
    flicker_frames_per_period: int = field(default=4, metadata=bounds(2, 1000))
    flicker_settle_s: float = field(default=1.0, metadata=bounds(0.0, 60.0))
