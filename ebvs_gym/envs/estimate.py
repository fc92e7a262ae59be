"""The goal of the v1 observations: where the object is relative to the cups, from events.

The estimate is perception's (corners, their circle's centre, the far-corner rotation)
back-projected at the nominal object depth, and kept in the world frame by the arm's own
forward kinematics while the object is out of view: the memory a search needs, computed from
nothing a real robot would not know.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ebvs_gym.perception import PerceptionFeatures
from ebvs_gym.perception.polygon import circumcentre, rotation_to_far_corner

__all__ = [
    "GoalEstimate",
    "GoalEstimator",
    "desired_point_px",
    "goal_block",
    "goal_offset_m",
    "target_block",
    "target_offset_m",
]

CIRCLE_RESIDUAL_PX = 3.0  # as the scripted controller's circle_residual_px
FAR_CORNER_RATIO = 0.85  # as its farthest_corner_ratio
MIN_CORNERS = 3  # a polygon has at least three
OFFSET_SCALE_M = 0.5  # goal_dx/_dy: offset over this
FINE_SCALE_M = 0.01  # goal_dx/_dy_fine: tanh(offset over this)
TARGET_SCALE_M = 1.5  # target_dx/_dy: offset over this (the workspace's diagonal fits)


@dataclass(frozen=True)
class GoalEstimate:
    """The goal relative to the cups, in the action's frame (camera axes at the cups)."""

    known: bool
    visible: bool
    age_s: float
    offset_m: np.ndarray  # object centre minus cups' centre, camera x and y (m)
    rotation_rad: float  # camera rotation about its z onto the nearest grasp direction


def desired_point_px(
    offset_m: np.ndarray, depth_m: float, focal_px: float, center_px: np.ndarray
) -> np.ndarray:
    """p_cc = c + f·d/Z: where a point at lateral offset d (camera frame) projects at depth Z."""
    return np.asarray(center_px, dtype=np.float64) + focal_px * np.asarray(offset_m[:2]) / depth_m


def goal_block(goal: GoalEstimate) -> np.ndarray:
    """The observation entries of ``features.GOAL``, in order, each in about [-1, 1]."""
    dx, dy = goal.offset_m
    return np.array([
        float(goal.known), float(goal.visible), 2.0 * np.tanh(goal.age_s / 1.0) - 1.0,
        dx / OFFSET_SCALE_M, dy / OFFSET_SCALE_M,
        np.tanh(dx / FINE_SCALE_M), np.tanh(dy / FINE_SCALE_M),
        goal.rotation_rad / (np.pi / 2),
    ])  # fmt: skip


def _block_offset_m(entries: Mapping[str, float], prefix: str, coarse_scale_m: float) -> np.ndarray:
    """An offset (2,) in metres back from a block's ``PREFIX_dx``, ``PREFIX_dy`` entries and
    their ``_fine`` twins: the fine within a few centimetres (a tenth of a millimetre's
    resolution), else the coarse."""
    fine = np.array([entries[f"{prefix}_dx_fine"], entries[f"{prefix}_dy_fine"]], np.float64)
    coarse = np.array([entries[f"{prefix}_dx"], entries[f"{prefix}_dy"]], dtype=np.float64)
    near = np.abs(fine) < 0.99  # within 2.6 cm
    return np.where(
        near, FINE_SCALE_M * np.arctanh(np.clip(fine, -0.99, 0.99)), coarse * coarse_scale_m
    )


def goal_offset_m(entries: Mapping[str, float]) -> np.ndarray:
    """The offset (2,) in metres back from a goal block (names as ``features.GOAL``)."""
    return _block_offset_m(entries, "goal", OFFSET_SCALE_M)


def target_block(offset_m: np.ndarray) -> np.ndarray:
    """The observation entries of ``features.TARGET``, in order: the place target minus the
    cups' centre (m, action's frame) coarse and fine."""
    dx, dy = np.asarray(offset_m, dtype=np.float64)[:2]
    return np.array([
        dx / TARGET_SCALE_M, dy / TARGET_SCALE_M,
        np.tanh(dx / FINE_SCALE_M), np.tanh(dy / FINE_SCALE_M),
    ])  # fmt: skip


def target_offset_m(entries: Mapping[str, float]) -> np.ndarray:
    """The target's offset (2,) in metres back from a target block (names as
    ``features.TARGET``)."""
    return _block_offset_m(entries, "target", TARGET_SCALE_M)


class GoalEstimator:
    """Turns each step's perception into a goal estimate, remembered in the world frame.

    Args:
        focal_px: the camera's focal length (px).
        cup_axis_image_angle_rad: direction of the line through both cups in the image.
    """

    def __init__(self, focal_px: float, cup_axis_image_angle_rad: float):
        self.focal_px = focal_px
        self.axis_angle = cup_axis_image_angle_rad
        self.reset()

    def reset(self) -> None:
        self._world_xy: np.ndarray | None = None  # the object centre (m, world)
        self._world_yaw = 0.0  # the camera yaw that aligns the cups (rad, world, mod π)
        self._seen_s = 0.0

    def hold(self, cups_xy: np.ndarray) -> None:
        """The object is held at the cups (pick and place's carry): the remembered centre
        moves with them, so that after release the estimate is where it was set down."""
        if self._world_xy is not None:
            self._world_xy = np.array(cups_xy, dtype=np.float64)

    def update(
        self,
        feats: PerceptionFeatures,
        desired_px: np.ndarray,
        depth_m: float,
        camera_rotation: np.ndarray,
        cups_xy: np.ndarray,
        camera_yaw: float,
        time_s: float,
    ) -> GoalEstimate:
        """The estimate after this step's perception.

        Args:
            feats: perception's output.
            desired_px: p_cc, where the cups' centre projects at ``depth_m``.
            depth_m: the nominal object top's depth along the optical axis.
            camera_rotation: R_wc (3, 3), the camera's axes as columns (forward kinematics).
            cups_xy: the cups' centre in the world plane (m).
            camera_yaw: heading of the camera's x axis in the world plane (rad).
            time_s: simulation time now.
        """
        corners = np.asarray(feats.corners, dtype=np.float64).reshape(-1, 2)
        visible = feats.centroid is not None and len(corners) >= MIN_CORNERS
        if visible:
            fitted = circumcentre(corners, CIRCLE_RESIDUAL_PX)
            centre = corners.mean(axis=0) if fitted is None else fitted
            offset_cam = (centre - desired_px) * depth_m / self.focal_px
            self._world_xy = cups_xy + camera_rotation[:2, :2] @ offset_cam
            theta = rotation_to_far_corner(corners, centre, self.axis_angle, FAR_CORNER_RATIO)
            self._world_yaw = camera_yaw - theta  # the camera's z points down
            self._seen_s = time_s
        if self._world_xy is None:
            return GoalEstimate(False, False, time_s, np.zeros(2), 0.0)
        offset = camera_rotation[:2, :2].T @ (self._world_xy - cups_xy)
        rotation = (camera_yaw - self._world_yaw + np.pi / 2) % np.pi - np.pi / 2
        return GoalEstimate(True, visible, time_s - self._seen_s, offset, float(rotation))
