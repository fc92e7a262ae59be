"""The MuJoCo scene: a UR10 with a flange event camera and twin suction cups over a table.

:class:`Scene` owns the model and data and composes its parts (dm_control style: names that
read like geometry, world frame unless said):

- ``scene.arm``: the inner loop (:class:`~ebvs_gym.sim.robot.ArmController`): a camera twist
  becomes joint velocities, then servo targets (``scene.arm.command_twist``);
- ``scene.gripper``: the suction cups (:class:`~ebvs_gym.sim.gripper.SuctionGripper`): their
  centre, contacts, suction command and adhesion;
- ``scene.object``: the prism (:class:`~ebvs_gym.sim.prism.PrismObject`): its shape and size
  (``scene.object.set``), pose and geometry;
- ``scene.distractors``: the clutter beside it (:class:`~ebvs_gym.sim.distractors.Distractors`;
  no slots unless ``clutter.slots``): ``scene.distractors.place``;

and keeps what is the scene's own: stepping the physics, the flange camera (its pose, twist and
projection), the table and the workspace.

Frames and conventions:

- World: z up, table top z = 0, the robot's base axis at x = y = 0, the workspace in front of
  it along +x (:attr:`Scene.workspace`).
- Camera: OpenCV axes (x right, y down, z along the optical axis); :meth:`Scene.camera_pose`
  returns them as the columns of R_wc (the calibrated frame, which the robot moves), and
  :meth:`Scene.sensor_pose` the sensor's true frame (the same unless a hand-eye error is
  configured), which :meth:`Scene.project` projects with. Pixels: (0, 0) is the centre of
  the top-left pixel, so the principal point of MuJoCo's symmetric frustum is
  ((W - 1) / 2, (H - 1) / 2).
- Yaw: the heading in world xy of the camera's x axis (:meth:`Scene.camera_yaw`), which is also
  the direction from ``cup_left`` to ``cup_right``; at ``home`` it is 0 (image x along +x).
- Object: see :mod:`ebvs_gym.sim.prism`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ebvs_gym.sim.config import SceneConfig
from ebvs_gym.sim.distractors import Distractors
from ebvs_gym.sim.gripper import SuctionGripper, contact_geoms
from ebvs_gym.sim.model import ACTUATOR_NAMES, CUP_NAMES, JOINT_NAMES, LINK_NAMES, build_model
from ebvs_gym.sim.prism import PrismObject
from ebvs_gym.sim.region import Region
from ebvs_gym.sim.robot import REFERENCES, ArmController, site_jacobian_camera

__all__ = ["Scene"]


class Scene:
    """The UR10 pick scene: physics, the camera, and the arm, gripper and object it composes.

    Args:
        config: the scene's configuration; defaults to ``SceneConfig()``.

    Attributes:
        config: the configuration it was built from.
        model, data: MuJoCo's model and data.
        arm: the inner loop (:class:`~ebvs_gym.sim.robot.ArmController`).
        gripper: the suction cups (:class:`~ebvs_gym.sim.gripper.SuctionGripper`).
        object: the prism (:class:`~ebvs_gym.sim.prism.PrismObject`).
        distractors: the other things on the table (:class:`~ebvs_gym.sim.distractors.Distractors`).
        home_qpos: arm joint angles (6,) of the ``home`` keyframe.
        workspace: the paper's 1.2 m x 1.0 m rectangle (world xy).
        sampling_region: the part of it that objects' centres are drawn from (reachable).
        table_top: the table's top face (z = 0), the workspace and its margin.
        intrinsics: the event camera's (focal length, cx, cy) in pixels.
    """

    def __init__(self, config: SceneConfig | None = None) -> None:
        if config is None:
            config = SceneConfig()
        if not isinstance(config, SceneConfig):
            raise TypeError(f"config must be a SceneConfig, got {type(config).__name__}")
        self.config = config
        built = build_model(config)
        self.spec = built.spec
        self.model = model = built.model
        self.data = mujoco.MjData(model)
        self.home_qpos = built.home_qpos
        self.arm = ArmController(
            model,
            self.data,
            config.inner_loop,
            config.arm,
            JOINT_NAMES,
            ACTUATOR_NAMES,
            built.servo_kp,
            built.servo_kv,
        )
        table = config.table
        self.workspace = Region(
            table.workspace_near_edge_m,
            table.workspace_near_edge_m + table.workspace_depth_m,
            -table.workspace_width_m / 2,
            table.workspace_width_m / 2,
        )
        self.sampling_region = Region(*table.sampling_region_m)
        self._table_geom = model.geom("table").id
        table_xy, table_half = (
            model.geom_pos[self._table_geom][:2],
            model.geom_size[self._table_geom],
        )
        self.table_top = Region(
            table_xy[0] - table_half[0],
            table_xy[0] + table_half[0],
            table_xy[1] - table_half[1],
            table_xy[1] + table_half[1],
        )
        self.object = PrismObject(model, self.data, config.object, self.workspace, built.shapes)
        aspects = {s: config.object.prism(s).aspect for s in built.shapes}
        self.distractors = Distractors(model, self.data, config.clutter, aspects)
        self.gripper = SuctionGripper(model, self.data, self.object, self.distractors)
        self._home_key = model.key("home").id
        self._camera_site = model.site("camera_site").id
        self._sensor_site = model.site("sensor_site").id
        robot_bodies = [model.body(name).id for name in (*LINK_NAMES, "flange", *CUP_NAMES)]
        self._robot_geom = np.isin(model.geom_bodyid, robot_bodies)
        cam = config.camera
        self.intrinsics = (cam.focal_length_px, (cam.width - 1) / 2, (cam.height - 1) / 2)
        substeps = round(1.0 / (config.inner_loop.rate_hz * config.physics_timestep_s))
        self._resolve_every = max(1, substeps)
        self._substep = 0
        default = config.object.prism(config.object.default_shape)
        self.object.set(
            config.object.default_shape,
            default.circumradius_m,
            default.height_m,
            config.arm.home_xy_m,
            0.0,
        )
        self.reset()

    # ------------------------------------------------------------------ control
    def reset(self) -> None:
        """Arm at the ``home`` keyframe, suction off, all velocities 0, time 0.

        The object and the distractors keep what ``object.set`` and ``distractors.place``
        last made them.
        """
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._home_key)
        self.object.reset()
        self.distractors.reset()
        self._substep = 0
        mujoco.mj_forward(self.model, self.data)
        self.arm.reset()
        self.gripper.reset()

    def step(self, n_substeps: int = 1) -> None:
        """Advance the physics ``n_substeps`` timesteps under the stored command.

        Each substep: re-resolve the twist when the inner-loop period has passed, integrate the
        servo targets, gate the adhesion actuators on the current contacts, then integrate
        (mj_step2) and compute the new state's positions, velocities and contacts (mj_step1,
        dm_control's order), so every query after a step describes the current state.
        """
        if isinstance(n_substeps, bool) or not isinstance(n_substeps, (int, np.integer)):
            raise TypeError(f"n_substeps must be an int, got {n_substeps!r}")
        if n_substeps < 1:
            raise ValueError(f"n_substeps must be >= 1, got {n_substeps}")
        model, data, every = self.model, self.data, self._resolve_every
        resolve, advance, adhere = self.arm.resolve, self.arm.advance, self.gripper.adhere
        step1, step2 = mujoco.mj_step1, mujoco.mj_step2
        dt = model.opt.timestep
        substep = self._substep
        for _ in range(int(n_substeps)):
            if substep % every == 0:
                resolve()
            substep += 1
            advance(dt)
            adhere()
            step2(model, data)
            step1(model, data)
        self._substep = substep

    @property
    def time_s(self) -> float:
        """Simulation time (s) since reset."""
        return float(self.data.time)

    # ------------------------------------------------------------------ queries
    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(R_wc (3, 3) with the OpenCV camera axes as columns, optical centre (3,)), world:
        the calibrated camera frame, which the robot moves and computes p_cc with."""
        return self._site_pose(self._camera_site)

    def sensor_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """As `camera_pose`, of the sensor where it really is (``sensor_offset_m``,
        ``sensor_tilt_deg``): the frame the events are seen in."""
        return self._site_pose(self._sensor_site)

    def _site_pose(self, site: int) -> tuple[np.ndarray, np.ndarray]:
        return self.data.site_xmat[site].reshape(3, 3).copy(), self.data.site_xpos[site].copy()

    def camera_twist(self, reference: str = "camera") -> np.ndarray:
        """Current twist (6,) in the camera frame from the joint velocities (m/s, rad/s)."""
        if reference not in REFERENCES:
            raise ValueError(f"reference {reference!r} is not one of {', '.join(REFERENCES)}")
        site = self.arm.site_ids[reference]
        rotation = self.data.site_xmat[self._camera_site].reshape(3, 3)
        jac = site_jacobian_camera(self.model, self.data, site, rotation, self.arm.dof_adr)
        return jac @ self.data.qvel[self.arm.dof_adr]

    def camera_height_m(self) -> float:
        """Optical centre above the table top (m)."""
        return float(self.data.site_xpos[self._camera_site, 2])

    def camera_yaw(self) -> float:
        """Heading of the camera's x axis in world xy (rad, in (-π, π])."""
        x_axis = self.data.site_xmat[self._camera_site].reshape(3, 3)[:, 0]
        return math.atan2(x_axis[1], x_axis[0])

    def project(self, points_w: np.ndarray) -> np.ndarray:
        """Pinhole projection of world points into event-camera pixels.

        Args:
            points_w: (N, 3) or (3,) world points.

        Returns:
            (N, 2) or (2,) pixel coordinates (x right, y down); NaN for points not in front
            of the camera.

        Raises:
            ValueError: wrong shape or non-finite values.
        """
        points = np.asarray(points_w, dtype=float)
        single = points.shape == (3,)
        points = points.reshape(1, 3) if single else points
        if points.ndim != 2 or points.shape[1] != 3:
            raise ValueError(f"points_w must have shape (N, 3) or (3,), got {points.shape}")
        if not np.all(np.isfinite(points)):
            raise ValueError("points_w must be finite")
        rotation, centre = self.sensor_pose()
        cam = (points - centre) @ rotation
        f, cx, cy = self.intrinsics
        in_front = cam[:, 2:3] > 0
        pixels = np.divide(
            f * cam[:, :2], cam[:, 2:3], out=np.full((len(cam), 2), np.nan), where=in_front
        )
        pixels += (cx, cy)
        return pixels[0] if single else pixels

    def arm_touches_table(self, cups_included: bool = True) -> bool:
        """Whether any robot geom (links, gripper, camera, and the cups unless excluded)
        touches the table."""
        geoms = contact_geoms(self.data)
        robot = self._robot_geom[geoms]
        if not cups_included:
            robot &= ~np.isin(geoms, self.gripper.geoms)
        table = geoms == self._table_geom
        return bool(np.any((robot[:, 0] & table[:, 1]) | (robot[:, 1] & table[:, 0])))

    def warning_counts(self) -> dict[str, int]:
        """MuJoCo's warning counters that are non-zero, by name (empty when all is well)."""
        return {
            mujoco.mjtWarning(i).name: int(w.number)
            for i, w in enumerate(self.data.warning)
            if w.number
        }
