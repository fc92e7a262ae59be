"""Image geometry of the object's corners: its centre and the rotation to a grasp direction.

Both the env's goal estimate (the v1 observations) and the scripted controller read the
corners this way, so a learner and the controller see one estimate.
"""

from __future__ import annotations

import cv2
import numpy as np

from ebvs_gym.geometry import polygon_area_centroid

__all__ = ["circumcentre", "polygon_centroid", "rotation_to_far_corner"]


def circumcentre(points: np.ndarray, max_residual_px: float) -> np.ndarray | None:
    """Centre of the circle through the corners seen (least squares), or None if no circle fits.

    The paper's prisms are cyclic (regular polygons, a rectangle): their vertices lie on a
    circle about the centroid, so three corners or more give the centroid even when the others
    were missed, where their mean would be pulled toward the corners seen. A polygon that is
    not cyclic (the kite) may still have its corners within ``max_residual_px`` of a circle:
    the centre is then that circle's, not its centroid (see `polygon_centroid`).

    Args:
        points: (N, 2) corners (px).
        max_residual_px: largest RMS distance of the corners from the fitted circle.

    Returns:
        The centre (2,) (px), or None: fewer than three corners, nearly collinear ones (a
        radius beyond the corners' spread), or a poor fit (a false corner among them).
    """
    points = np.asarray(points, dtype=np.float64)
    if len(points) < 3:
        return None
    # |p|² = 2 c·p + (r² - |c|²) is linear in c and the constant (Kåsa's fit).
    design = np.column_stack([2.0 * points, np.ones(len(points))])
    solution, *_ = np.linalg.lstsq(design, (points**2).sum(axis=1), rcond=None)
    centre = solution[:2]
    radii = np.linalg.norm(points - centre, axis=1)
    radius = radii.mean()
    spread = np.linalg.norm(points[:, None] - points[None], axis=2).max()
    if not np.isfinite(radius) or radius > spread:
        return None
    if np.sqrt(np.mean((radii - radius) ** 2)) > max_residual_px:
        return None
    return centre


def polygon_centroid(points: np.ndarray) -> np.ndarray | None:
    """Area centroid of the convex polygon the corners span (their convex hull), or None.

    For a convex prism seen whole it is the centroid, whatever the polygon (a cyclic one or
    not); a missed corner pulls it (less than it pulls their mean), a false corner outside
    the polygon too, one inside it not at all.

    Args:
        points: (N, 2) corners (px).

    Returns:
        The centroid (2,) (px), or None: fewer than three corners or a hull of no area.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(points) < 3:
        return None
    hull = cv2.convexHull(points.astype(np.float32), returnPoints=False).ravel()
    if len(hull) < 3:
        return None
    centroid, area = polygon_area_centroid(points[hull])  # the corners as given, not float32
    spread = np.ptp(points, axis=0).max()
    return centroid if abs(area) > 1e-6 * spread**2 else None


def rotation_to_far_corner(
    corners_px: np.ndarray, centre_px: np.ndarray, axis_angle_rad: float, far_ratio: float
) -> float:
    """Camera rotation θ about its z that brings an image axis onto a far corner (mod π).

    The paper aligns the line through both cups with the line from the centroid to the corner
    farthest from it (eq. for θ); corners within ``far_ratio`` of the farthest distance count
    as far, and the cup pair is symmetric under a half turn, so the smallest such θ is taken.

    Args:
        corners_px: (N, 2) corners (px); none gives 0.
        centre_px: the object's centre (px).
        axis_angle_rad: direction of the cup axis in the image (rad).
        far_ratio: share of the farthest distance a corner needs to count as far.

    Returns:
        θ (rad) in [-π/2, π/2): turning the camera by +θ about its z turns the image by -θ.
    """
    corners = np.asarray(corners_px, dtype=np.float64).reshape(-1, 2)
    if len(corners) == 0:
        return 0.0
    offsets = corners - np.asarray(centre_px, dtype=np.float64)
    dist = np.linalg.norm(offsets, axis=1)
    far = offsets[dist >= far_ratio * dist.max()]
    theta = np.arctan2(far[:, 1], far[:, 0]) - axis_angle_rad
    theta = (theta + np.pi / 2) % np.pi - np.pi / 2
    return float(theta[np.argmin(np.abs(theta))])
