"""The fixed layout of the "features" observation.

Every entry is scaled to about [-1, 1]. Pixels are expressed relative to the principal
point and divided by half the sensor width (x) or height (y), so (0, 0) is the image centre.
Nothing here is ground truth about the object: the perception entries come from events, the
proprioceptive ones from the arm and the gripper.

=================  =======================================================================
name               meaning (scaling)
=================  =======================================================================
centroid_x/_y      object centroid p_voc from the heat-map peaks (px, normalised)
centroid_valid     1 when a centroid exists, else 0 (centroid entries are then 0); unlike
                   PerceptionFeatures.centroid_valid, no contiguity test: that is the reader's
corner_age         age of the latest corner evidence, tanh(age / 0.5 s) mapped to [-1, 1]
desired_x/_y       p_cc: where the cups' centre projects at the current depth (normalised)
corner{i}_x/_y     up to K object corners ordered by angle about the centroid (normalised)
corner{i}_valid    mask of the corners (1 present, 0 padding)
tracking           1 while tracking corners, 0 while detecting on the heat-map
contiguity         contiguity count / C_th, clipped to [0, 2] and shifted to [-1, 1] (C_th
                   the env's perception.save.contiguity_threshold: `FeatureLayout.
                   contiguity_count` decodes it, and a policy compares its own C_th)
n_switch           tracking losses so far, tanh(n / 3)
gripper_x/_y/_z    cups' centre in the workspace frame: x, y over half the workspace size,
                   z (height above the table) over the working height, minus 1
camera_yaw_sin/    yaw of the camera's x axis in the world plane, as sin and cos
camera_yaw_cos
suction            suction command (1 on, 0 off)
cup1/2_contact     each cup touches something
attached           the object is held by both cups
=================  =======================================================================

With ``goal=True`` (the v1 envs) three blocks follow, in the action's frame (the camera's axes
at the cups' centre: x right, y down in the image), so that an action along +x reduces a
positive ``goal_dx``:

=================  =======================================================================
goal_known         1 once the object's centre has been estimated this episode
goal_visible       1 when it was estimated from this step's corners
goal_age           time since the last estimate, tanh(age / 1 s) mapped to [-1, 1]
goal_dx/_dy        object centre minus cups' centre (m) over 0.5 m; when not visible, the
                   last estimate carried along by the arm's own motion (forward kinematics)
goal_dx/_dy_fine   the same, tanh(offset / 1 cm): millimetres near the goal
goal_angle         rotation about the cups' axis onto the nearest grasp direction / 90 deg
last_vx/_vy/_vz/   the previous action's twist (each over its maximum speed)
last_wz
elapsed            time since reset, tanh(t / 10 s) mapped to [-1, 1]
search_dx/_dy      the direction (unit vector) from the view's centre to the search's next
                   waypoint: the lanes of `ebvs_gym.envs.search.SweepPlan` the scripted
                   controller sweeps (a memory of where the camera has looked, kept from the
                   arm's own motion)
search_distance    the distance to that waypoint (m) over 1.5 m
=================  =======================================================================

With ``place_target=True`` (EBVSPickAndPlace-v1) the target block follows, in the same frame.
The robot knows the target (the paper's "desired location"): these entries are no estimate.

=================  =======================================================================
target_dx/_dy      place target minus cups' centre (m) over 1.5 m, in the action's frame
target_dx_fine/    the same, tanh(offset / 1 cm): millimetres near the target
target_dy_fine
=================  =======================================================================

The goal block is perception's estimate: the centre of the circle through the corners (or
their mean when none fits) back-projected at the nominal object depth, and the far-corner
rotation of the paper's alignment (`ebvs_gym.perception.polygon`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ebvs_gym.envs.config import EnvConfig

__all__ = [
    "GOAL",
    "MOTION",
    "PROPRIOCEPTION",
    "SEARCH",
    "TARGET",
    "FeatureLayout",
    "entries_to_pixels",
    "pixels_to_entries",
]

PERCEPTION_HEAD = (
    "centroid_x",
    "centroid_y",
    "centroid_valid",
    "corner_age",
    "desired_x",
    "desired_y",
)
PERCEPTION_TAIL = ("tracking", "contiguity", "n_switch")
GOAL = (
    "goal_known", "goal_visible", "goal_age", "goal_dx", "goal_dy",
    "goal_dx_fine", "goal_dy_fine", "goal_angle",
)  # fmt: skip
MOTION = ("last_vx", "last_vy", "last_vz", "last_wz", "elapsed")
SEARCH = ("search_dx", "search_dy", "search_distance")
TARGET = ("target_dx", "target_dy", "target_dx_fine", "target_dy_fine")
PROPRIOCEPTION = (
    "gripper_x", "gripper_y", "gripper_z", "camera_yaw_sin", "camera_yaw_cos",
    "suction", "cup1_contact", "cup2_contact", "attached",
)  # fmt: skip


def pixels_to_entries(points_px: np.ndarray, sensor_size: tuple[int, int]) -> np.ndarray:
    """Image points (px) as feature entries: relative to the sensor's centre (W/2, H/2), over
    half its size, so the image spans [-1, 1]."""
    half = np.asarray(sensor_size, dtype=np.float64) / 2.0
    return (np.asarray(points_px, dtype=np.float64) - half) / half


def entries_to_pixels(entries: np.ndarray, sensor_size: tuple[int, int]) -> np.ndarray:
    """The image points (px) that feature entries encode: `pixels_to_entries` undone."""
    half = np.asarray(sensor_size, dtype=np.float64) / 2.0
    return np.asarray(entries, dtype=np.float64) * half + half


@dataclass(frozen=True)
class FeatureLayout:
    """Names and slices of the features vector for K corners, with or without the goal."""

    max_corners: int = 8
    goal: bool = False  # the v1 blocks: goal estimate and motion
    contiguity_scale: int = 3  # C_th of the env's perception: ``contiguity`` is count / it
    place_target: bool = False  # the target block (EBVSPickAndPlace-v1)

    @classmethod
    def of(cls, config: EnvConfig) -> FeatureLayout:
        """The layout of an env of ``config``."""
        return cls(
            config.observation.max_corners,
            config.observation.goal,
            config.perception.save.contiguity_threshold,
            config.observation.place_target,
        )

    @cached_property
    def names(self) -> tuple[str, ...]:
        corners = tuple(f"corner{i}_{c}" for i in range(self.max_corners) for c in ("x", "y"))
        mask = tuple(f"corner{i}_valid" for i in range(self.max_corners))
        extra = GOAL + MOTION + SEARCH if self.goal else ()
        extra += TARGET if self.place_target else ()
        return PERCEPTION_HEAD + corners + mask + PERCEPTION_TAIL + PROPRIOCEPTION + extra

    @property
    def size(self) -> int:
        return len(self.names)

    @cached_property
    def _positions(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.names)}

    def index(self, name: str) -> int:
        """Position of a named entry; ValueError names the unknown entry."""
        try:
            return self._positions[name]
        except KeyError:
            raise ValueError(f"{name!r} is not a feature; see FeatureLayout.names") from None

    def pack(self, entries: Mapping[str, float], corners: np.ndarray) -> np.ndarray:
        """The features vector (float64, unclipped) of named entries, 0 where none is given,
        and of up to K corners' entries (n, 2) in order, their mask set.

        Raises:
            ValueError: an entry that is not a feature, a corner entry among ``entries``, or
                more than K corners.
        """
        corners = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
        if len(corners) > self.max_corners:
            raise ValueError(f"{len(corners)} corners, more than K = {self.max_corners}")
        vector = np.zeros(self.size, dtype=np.float64)
        for name, value in entries.items():
            if name.startswith("corner") and name != "corner_age":
                raise ValueError(f"{name!r}: the corners are packed from the corners argument")
            vector[self.index(name)] = value
        start = self.corners_slice().start
        vector[start : start + corners.size] = corners.ravel()
        mask = self.mask_slice().start
        vector[mask : mask + len(corners)] = 1.0
        return vector

    @property
    def proprioception_names(self) -> tuple[str, ...]:
        """The entries that come from the arm, not from events: the dict observation's
        ``proprioception`` (with ``observation.proprioception``), for a learner that sees
        the events only as surfaces."""
        return (
            PROPRIOCEPTION
            + (MOTION + SEARCH if self.goal else ())
            + (TARGET if self.place_target else ())
        )

    def proprioception_indices(self) -> np.ndarray:
        """Where `proprioception_names` sit in the features vector."""
        return np.array([self.index(name) for name in self.proprioception_names])

    def corners_slice(self) -> slice:
        start = len(PERCEPTION_HEAD)
        return slice(start, start + 2 * self.max_corners)

    def mask_slice(self) -> slice:
        start = len(PERCEPTION_HEAD) + 2 * self.max_corners
        return slice(start, start + self.max_corners)

    def unpack(self, vector: np.ndarray) -> dict[str, np.ndarray | float]:
        """The named entries of one features vector, corners as a (K, 2) array and a mask."""
        vector = np.asarray(vector, dtype=np.float64)
        if vector.shape != (self.size,):
            raise ValueError(f"features vector has shape {vector.shape}, expected ({self.size},)")
        named = {
            n: float(vector[i]) for i, n in enumerate(self.names) if not n.startswith("corner")
        }
        named["corner_age"] = float(vector[self.index("corner_age")])
        named["corners"] = vector[self.corners_slice()].reshape(self.max_corners, 2)
        named["corner_mask"] = vector[self.mask_slice()] > 0.5
        named["contiguity_count"] = self.contiguity_count(named["contiguity"])
        return named

    def encode_contiguity(self, count: int) -> float:
        """The ``contiguity`` entry of a contiguity count: count / C_th in [0, 2], to [-1, 1]."""
        return float(np.clip(count / self.contiguity_scale, 0.0, 2.0)) - 1.0

    def contiguity_count(self, entry: float) -> float:
        """The count a ``contiguity`` entry encodes (exact up to twice C_th, where it clips)."""
        return (entry + 1.0) * self.contiguity_scale
