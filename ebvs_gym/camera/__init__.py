"""The camera stage: frames rendered from MuJoCo, the event camera model, adaptive sampling.

- :class:`FrameRenderer`: grayscale linear-intensity frames from a MuJoCo camera (EGL).
- :class:`EventSimulator` with :class:`DVSConfig`: frames in, DVS events out.
- :mod:`ebvs_gym.camera.sampling` with :class:`SamplingConfig`: when to render the frames.
"""

from __future__ import annotations

from ebvs_gym.camera.config import DVSConfig, SamplingConfig
from ebvs_gym.camera.dvs import EventSimulator, EventSimulatorStats, log_response
from ebvs_gym.camera.frames import FrameRenderer
from ebvs_gym.camera.sampling import (
    flicker_frame_substeps,
    footprint_on_plane,
    frames_for_interval,
    image_motion_bound_px_per_s,
    points_near_image,
)

__all__ = [
    "DVSConfig",
    "EventSimulator",
    "EventSimulatorStats",
    "FrameRenderer",
    "SamplingConfig",
    "flicker_frame_substeps",
    "footprint_on_plane",
    "frames_for_interval",
    "image_motion_bound_px_per_s",
    "log_response",
    "points_near_image",
]
