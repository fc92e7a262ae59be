"""Corners from the outline of the newest events (ours, beyond the paper; an option).

eHarris sees a corner only where both of its edges fire: a corner whose edge runs along the
image motion, or whose two edges fire opposite polarities (one leading, one trailing), fires
few corner events or none (`ebvs_gym.perception.tracking.expected_silent`), so a corner that
was silent since the motion began is never detected, let alone tracked. The object's
outline still shows it: the edges that cross the motion fire a band of events, and a silent
edge's two ends are the ends of its firing neighbours. The pixels that fired within the last
few pixels of image motion, moved along the motion hint to the present, span the convex
object; the corners of their convex hull, where it turns sharply, are its vertices, silent
ones included. The paper's prisms are convex, and so is every hull.

Measured on the exact synthetic streams of ``bench/bench_corner_recall.py`` (docs/design.md).
"""

from __future__ import annotations

import cv2
import numpy as np

from ebvs_gym.perception.config import OutlineConfig
from ebvs_gym.perception.motion import ImageMotion

__all__ = ["hull_corners", "outline_corners"]


def outline_corners(
    latest_us: np.ndarray,
    t_us: int,
    motion: ImageMotion,
    corners: np.ndarray,
    config: OutlineConfig,
) -> np.ndarray:
    """The vertices of the outline of the events around ``corners``, as of ``t_us``.

    Args:
        latest_us: the SAE's latest event time per pixel (H, W).
        t_us: the pipeline time.
        motion: the image flow now (the hint of the latest input).
        corners: (K, 2) the corners perception reports (px): the object is around them.
        config: the outline settings.

    Returns:
        (M, 2) corners (x, y) px, sharpest first, none within ``config.border_px`` of the
        sensor's edge; none without corners or an outline, or below the config's image speed.
    """
    corners = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    if len(corners) == 0:
        return np.empty((0, 2))
    centre = corners.mean(axis=0)
    radius = float(np.hypot(*(corners - centre).T).max()) + config.margin_px
    speed = float(np.hypot(*motion.velocity(corners).T).max())
    if speed < config.min_speed_px_per_s:
        return np.empty((0, 2))
    height, width = latest_us.shape
    x0, y0 = (max(0, int(np.floor(c - radius))) for c in centre)
    x1 = min(width, int(np.ceil(centre[0] + radius)) + 1)
    y1 = min(height, int(np.ceil(centre[1] + radius)) + 1)
    if x1 <= x0 or y1 <= y0:
        return np.empty((0, 2))
    window_us = min(config.max_window_us, 1e6 * config.window_px / max(speed, 1e-9))
    age_us = t_us - latest_us[y0:y1, x0:x1]
    recent = (age_us <= window_us).view(np.uint8)
    # An edge fires a band of touching pixels; the noise the filter lets through, specks.
    _, labels, stats, _ = cv2.connectedComponentsWithStats(recent, connectivity=8)
    large = stats[:, cv2.CC_STAT_AREA] >= config.min_component_px
    large[0] = False  # the background
    ys, xs = np.nonzero(large[labels])
    points = np.column_stack([xs + x0, ys + y0]).astype(np.float64)
    inside = np.hypot(*(points - centre).T) <= radius
    points, age_s = points[inside], age_us[ys[inside], xs[inside]] * 1e-6
    if len(points) < 3:
        return np.empty((0, 2))
    points += age_s[:, None] * motion.velocity(points)  # where each pixel's edge is now
    found = hull_corners(points, config.turn_deg, config.arc_px, config.nms_px)
    # Where the view cuts the object its outline turns too: at the sensor's edge.
    b = config.border_px
    inside = (
        (found >= b).all(axis=1) & (found[:, 0] <= width - 1 - b) & (found[:, 1] <= height - 1 - b)
    )
    return found[inside]


def hull_corners(points: np.ndarray, turn_deg: float, arc_px: float, nms_px: float) -> np.ndarray:
    """The points of the convex hull of ``points`` (N, 2) where it turns by more than
    ``turn_deg`` between ``arc_px`` before and after along it, sharpest first, none closer
    than ``nms_px`` to a sharper one."""
    hull = cv2.convexHull(np.asarray(points, dtype=np.float32)).reshape(-1, 2).astype(np.float64)
    n = len(hull)
    if n < 3:
        return np.empty((0, 2))
    edges = np.roll(hull, -1, axis=0) - hull
    lengths = np.hypot(*edges.T)
    start = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])  # arc length at each hull point
    perimeter = float(lengths.sum())

    def along(arc: np.ndarray) -> np.ndarray:
        arc = arc % perimeter
        i = np.searchsorted(start, arc, side="right") - 1
        return hull[i] + ((arc - start[i]) / np.maximum(lengths[i], 1e-12))[:, None] * edges[i]

    before, after = hull - along(start - arc_px), along(start + arc_px) - hull
    cross = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0]
    turn = np.degrees(np.abs(np.arctan2(cross, (before * after).sum(axis=1))))
    kept: list[np.ndarray] = []
    for i in np.argsort(-turn):
        if turn[i] <= turn_deg:
            break
        if all(np.hypot(*(hull[i] - q)) > nms_px for q in kept):
            kept.append(hull[i])
    return np.array(kept).reshape(-1, 2)
