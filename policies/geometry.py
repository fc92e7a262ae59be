"""What the controller knows of its own hardware: intrinsics, the cups' mount, the workspace.

This is calibration, not ground truth about the object: the values come from the nominal
scene (the robot's datasheet), so a misaligned camera in the env is not corrected for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ebvs_gym.policies.control_law import wrap_to_period

from ebvs_gym.envs.config import AXES, MIN_DEPTH_M, EnvConfig
from ebvs_gym.envs.features import entries_to_pixels

__all__ = ["PIXEL_ORIGINS", "ServoGeometry"]

# How the features' pixel entries are read (ServoGeometry.pixels).
PIXEL_ORIGINS = ("principal_point", "sensor_centre")


@dataclass(frozen=True)
class ServoGeometry:
    """What the controller knows of one env configuration: camera intrinsics, cup mount,
    workspace, action scaling and the decision period."""

    focal_px: float
    center_px: np.ndarray
    sensor_size: tuple[int, int]
    cups_offset_m: np.ndarray  # cups' centre in the camera frame (OpenCV axes)
    cup_axis_image_angle: float  # direction of the line through both cups in the image (rad)
    workspace_low: np.ndarray
    workspace_high: np.ndarray
    explore_region: tuple[np.ndarray, np.ndarray]
    working_height_m: float
    nominal_object_height_m: float
    free_axes: tuple[str, ...]
    action_scales: np.ndarray
    reference: str = "camera"  # the point the twist is about: "camera" or "cups"
    control_period_s: float = 0.02  # the env's decision period: how long an action is held

    @classmethod
    def from_env_config(cls, config: EnvConfig | None = None) -> ServoGeometry:
        """The geometry of the nominal scene of ``config`` (the defaults when None)."""
        from ebvs_gym.sim import Scene

        config = config or EnvConfig()
        scene = Scene(config.scene)
        f, cx, cy = scene.intrinsics
        rotation, centre = scene.camera_pose()
        # The cup axis in the image: a world heading α appears at the image angle yaw - α.
        axis_angle = wrap_to_period(scene.camera_yaw() - scene.gripper.axis_yaw(), np.pi)
        work, region = scene.workspace, scene.sampling_region
        return cls(
            focal_px=float(f),
            center_px=np.array([cx, cy], dtype=np.float64),
            sensor_size=(config.scene.camera.width, config.scene.camera.height),
            cups_offset_m=rotation.T @ (scene.gripper.center() - centre),
            cup_axis_image_angle=float(axis_angle),
            workspace_low=np.array([work.x_min, work.y_min]),
            workspace_high=np.array([work.x_max, work.y_max]),
            explore_region=(
                np.array([region.x_min, region.y_min]),
                np.array([region.x_max, region.y_max]),
            ),
            working_height_m=config.scene.working_height_m,
            nominal_object_height_m=config.task.nominal_height_m,
            free_axes=config.action.free_axes,
            action_scales=np.array(config.action.scales),
            reference=config.action.reference,
            control_period_s=config.control_period_s,
        )

    @classmethod
    def nominal(cls, config: EnvConfig | None = None) -> ServoGeometry:
        """The nominal scene's geometry (the datasheet's mount, whatever the env's scene)
        with the action and task settings of ``config`` (the defaults when None)."""
        config = config or EnvConfig()
        nominal = EnvConfig(
            action=config.action, task=config.task, control_period_s=config.control_period_s
        )
        return cls.from_env_config(nominal)

    # -- reading the features' scaled entries back into physical units -------------------
    def pixels(self, normalised: np.ndarray, origin: str = "sensor_centre") -> np.ndarray:
        """Pixels from feature coordinates (`ebvs_gym.envs.features.entries_to_pixels`).

        ``origin="principal_point"`` reads them about the principal point instead of the
        sensor's centre the env writes them about, half a pixel off: the controller's reading
        until 2026-12-17, kept as its default so that its published tables hold.
        """
        if origin not in PIXEL_ORIGINS:
            raise ValueError(f"origin must be one of {PIXEL_ORIGINS}, not {origin!r}")
        if origin == "principal_point":
            w, h = self.sensor_size
            return np.asarray(normalised) * np.array([w / 2.0, h / 2.0]) + self.center_px
        return entries_to_pixels(normalised, self.sensor_size)

    def gripper_xy(self, obs: dict) -> np.ndarray:
        """The cups' centre in the world plane (m)."""
        half = (self.workspace_high - self.workspace_low) / 2.0
        centre = (self.workspace_high + self.workspace_low) / 2.0
        return centre + np.array([obs["gripper_x"], obs["gripper_y"]]) * half

    def camera_xy(self, obs: dict) -> np.ndarray:
        """Where the optical axis meets the world plane (m): the centre of the view."""
        x_axis, y_axis = self.camera_axes_xy(obs)
        return self.gripper_xy(obs) - (
            self.cups_offset_m[0] * x_axis + self.cups_offset_m[1] * y_axis
        )

    def camera_yaw(self, obs: dict) -> float:
        """Yaw of the camera's x axis in the world plane (rad)."""
        return float(np.arctan2(obs["camera_yaw_sin"], obs["camera_yaw_cos"]))

    def cups_height_m(self, obs: dict) -> float:
        """Height of the cups' centre over the table top (m), from the arm's entry."""
        return (obs["gripper_z"] + 1.0) * self.working_height_m

    def object_depth_m(self, obs: dict) -> float:
        """Depth of a nominal object's top face from the gripper height (paper: from the arm)."""
        camera_height = self.cups_height_m(obs) + self.cups_offset_m[2]
        return max(camera_height - self.nominal_object_height_m, MIN_DEPTH_M)

    def view_half_extent_m(self, depth_m: float) -> np.ndarray:
        """Half the size (m) of the view along the camera's x and y at ``depth_m``."""
        return depth_m * np.asarray(self.sensor_size, dtype=np.float64) / (2.0 * self.focal_px)

    # -- frames: the camera looks straight down, its z along the world's -z -----------------
    def camera_axes_xy(self, obs: dict) -> np.ndarray:
        """(2, 2): the camera's x and y axes in the world plane, as rows (x = (c, s), and
        y = z × x = (s, -c) for z = (0, 0, -1)): a world vector v is ``axes @ v`` along the
        camera's x and y, and one u along them is ``axes.T @ u`` in the world."""
        yaw = self.camera_yaw(obs)
        c, s = np.cos(yaw), np.sin(yaw)
        return np.array([[c, s], [s, -c]])

    def camera_twist_from_world(self, world_velocity_xy: np.ndarray, obs: dict) -> np.ndarray:
        """A camera-frame twist moving the camera at a world-plane velocity."""
        (xx, xy), (yx, yy) = self.camera_axes_xy(obs)
        vx, vy = world_velocity_xy
        return np.array([xx * vx + xy * vy, yx * vx + yy * vy, 0.0, 0.0, 0.0, 0.0])

    @staticmethod
    def yaw_change_for(camera_rotation_rad: float) -> float:
        """World yaw change of a rotation about the camera's z (which points down)."""
        return -camera_rotation_rad

    @staticmethod
    def camera_wz_for_yaw_rate(yaw_rate_rad_s: float) -> float:
        return -yaw_rate_rad_s

    def action_from(self, twist: np.ndarray, suction: bool) -> np.ndarray:
        """The normalised action of a camera twist and a suction command."""
        idx = [AXES.index(a) for a in self.free_axes]
        locked = [a for a in AXES if a not in self.free_axes and abs(twist[AXES.index(a)]) > 1e-9]
        if locked:
            raise ValueError(f"the twist uses locked axes {locked}")
        action = np.clip(np.asarray(twist)[idx] / self.action_scales, -1.0, 1.0)
        return np.append(action, 1.0 if suction else -1.0)
