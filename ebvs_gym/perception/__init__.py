"""Perception: the paper's three layers of active events, on any event stream.

    noise filter   hot-pixel mask + background-activity filter       (filters.py)
    SAE            latest timestamp per pixel, time surface          (sae.py)
    detector       eHarris (paper), luvHarris (faster) or one's own  (eharris.py, luvharris.py,
                                                                      detectors.py)
    SACE           corner heat-map, peaks, corner tracking           (heatmap.py, tracking.py)
    outline        corners of the newest events' outline (an option) (outline.py)
    grouping       corners grouped into objects, one chosen (an option) (grouping.py)
    SAVE           centroid virtual events, contiguity count         (save.py)
    pipeline       all of it, incremental and chunk-invariant        (pipeline.py)

Only numpy, numba and OpenCV: no simulator is imported here.

    from ebvs_gym.perception import EventPipeline, PerceptionConfig
    pipe = EventPipeline(PerceptionConfig(), width=240, height=180)
    pipe.process(events, until_us=t_end)
    pipe.corners, pipe.centroid, pipe.surfaces()
"""

from __future__ import annotations

from ebvs_gym.perception.config import (
    DetectorConfig,
    EHarrisConfig,
    FilterConfig,
    GroupingConfig,
    HeatMapConfig,
    LuvHarrisConfig,
    OutlineConfig,
    PerceptionConfig,
    SaeConfig,
    SaveConfig,
    TrackingConfig,
)
from ebvs_gym.perception.detectors import CornerDetector, register_detector
from ebvs_gym.perception.motion import ImageMotion
from ebvs_gym.perception.pipeline import EventPipeline, PerceptionFeatures

__all__ = [
    "CornerDetector",
    "DetectorConfig",
    "EHarrisConfig",
    "EventPipeline",
    "FilterConfig",
    "GroupingConfig",
    "HeatMapConfig",
    "ImageMotion",
    "LuvHarrisConfig",
    "OutlineConfig",
    "PerceptionConfig",
    "PerceptionFeatures",
    "SaeConfig",
    "SaveConfig",
    "TrackingConfig",
    "register_detector",
]
