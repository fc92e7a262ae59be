"""The MuJoCo scene: a UR10 with a flange event camera and twin suction cups over a table.

:class:`Scene` owns the model and data, drives the arm through the inner loop
(:class:`~ebvs_gym.sim.robot.ArmController`), gates the suction cups and answers geometric
queries (dm_control style: names that read like geometry, world frame unless said).

Frames and conventions:

- World: z up, table top z = 0, the robot's base axis at x = y = 0, the workspace in front of
  it along +x (:attr:`Scene.workspace`).
- Camera: OpenCV axes (x right, y down, z along the optical axis); :meth:`Scene.camera_pose`
  returns them as the columns of R_wc. Pixels: (0, 0) is the centre of the top-left pixel, so
  the principal point of MuJoCo's symmetric frustum is ((W - 1) / 2, (H - 1) / 2).
- Yaw: the heading in world xy of the camera's x axis (:meth:`Scene.camera_yaw`), which is also
  the direction from ``cup_left`` to ``cup_right``; at ``home`` it is 0 (image x along +x).
- Object: the body frame sits at the prism's centroid (half its height above the base face,
  over the top face's area centroid), z along the prism axis, x and y those of the shape's
  registered polygon (:mod:`ebvs_gym.sim.shapes`; the paper's: a vertex of the top face
  towards +x, the rectangle's long side along x). :meth:`Scene.object_pose` is that frame.

Suction (design: "suction acts only while both cups touch the object"): each cup carries a
MuJoCo adhesion actuator; before every physics substep, both adhesion controls are set to 1 if
suction is on and both cup geoms are in contact with the object (the contacts of the current
state), and to 0 otherwise. One cup alone never pulls.

Object changes without recompiling: the model holds one convex prism mesh per shape registered
when it was built (:attr:`Scene.shapes`), compiled at unit circumradius, centred on its
centroid. :meth:`Scene.set_object` shows and enables the chosen shape's geom (the
others are hidden in geom group 5, transparent, and collide with nothing), scales its mesh
vertices in place (an axis-aligned scaling, radial and along the prism axis, keeps the convex
hull's topology, so MuJoCo's hull graph stays valid), updates the geom's bounding volumes and
the body's mass and inertia, and recomputes the model's derived constants (mj_setConst). A
renderer must re-upload a changed mesh: compare :attr:`Scene.mesh_versions` with the copy it
saw last and call ``mujoco.mjr_uploadMesh(model, context, mesh_id)`` for each id that differs
(:class:`ebvs_gym.camera.FrameRenderer` does so given ``mesh_versions``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from ebvs_gym.sim.config import (
    CIRCUMRADIUS_BOUNDS_M,
    HEIGHT_BOUNDS_M,
    MASS_BOUNDS_KG,
    SceneConfig,
)
from ebvs_gym.sim.model import (
    ACTUATOR_NAMES,
    CUP_NAMES,
    HIDDEN_GEOM_GROUP,
    JOINT_NAMES,
    LINK_NAMES,
    REFERENCE_PRISM_HEIGHT,
    WORLD_CONTACT_BITS,
    build_model,
    prism_inertia,
    prism_polygon,
)
from ebvs_gym.sim.robot import REFERENCES, ArmController, site_jacobian_camera

__all__ = ["Region", "Scene"]


@dataclass(frozen=True)
class Region:
    """An axis-aligned rectangle in world xy (metres)."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    @property
    def center(self) -> np.ndarray:
        """(2,) centre."""
        return np.array([(self.x_min + self.x_max) / 2, (self.y_min + self.y_max) / 2])

    @property
    def size(self) -> np.ndarray:
        """(2,) extent along x and y."""
        return np.array([self.x_max - self.x_min, self.y_max - self.y_min])

    def corners(self) -> np.ndarray:
        """(4, 2) corners, counter-clockwise from (x_min, y_min)."""
        return np.array(
            [
                [self.x_min, self.y_min],
                [self.x_max, self.y_min],
                [self.x_max, self.y_max],
                [self.x_min, self.y_max],
            ]
        )

    def contains(self, xy: np.ndarray) -> bool | np.ndarray:
        """Whether point(s) (..., 2) lie inside (boundary included)."""
        xy = np.asarray(xy, dtype=float)
        inside = (
            (xy[..., 0] >= self.x_min)
            & (xy[..., 0] <= self.x_max)
            & (xy[..., 1] >= self.y_min)
            & (xy[..., 1] <= self.y_max)
        )
        return bool(inside) if inside.ndim == 0 else inside

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """A uniform random point (2,)."""
        return rng.uniform([self.x_min, self.y_min], [self.x_max, self.y_max])


def _finite_vector(value, size: int, name: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be {size} numbers, got {value!r}") from None
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


def _finite_scalar(value, name: str, low: float | None = None, high: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise ValueError(f"{name}={value} is outside [{low}, {high}]")
    return value


class Scene:
    """The UR10 pick scene: physics, inner loop, suction gating and geometric queries.

    Args:
        config: the scene's configuration; defaults to ``SceneConfig()``.

    Attributes:
        config: the configuration it was built from.
        model, data: MuJoCo's model and data.
        robot: the inner loop (:class:`~ebvs_gym.sim.robot.ArmController`).
        home_qpos: arm joint angles (6,) of the ``home`` keyframe.
        workspace: the paper's 1.2 m x 1.0 m rectangle (world xy).
        sampling_region: the part of it that objects' centres are drawn from (reachable).
        table_top: the table's top face (z = 0), the workspace and its margin.
        shapes: the shapes its model holds (the registry's when it was built).
    """

    def __init__(self, config: SceneConfig | None = None) -> None:
        if config is None:
            config = SceneConfig()
        if not isinstance(config, SceneConfig):
            raise TypeError(f"config must be a SceneConfig, got {type(config).__name__}")
        self.config = config
        built = build_model(config)
        self.spec = built.spec
        self.model = built.model
        self.data = mujoco.MjData(self.model)
        self.home_qpos = built.home_qpos
        self.robot = ArmController(
            self.model,
            config.inner_loop,
            config.arm,
            JOINT_NAMES,
            ACTUATOR_NAMES,
            built.servo_kp,
            built.servo_kv,
        )
        model = self.model
        self._home_key = model.key("home").id
        self._camera_site = model.site("camera_site").id
        self._cups_site = model.site("cups_center").id
        self._cup_sites = [model.site(f"{name}_site").id for name in CUP_NAMES]
        self._cup_geoms = np.array([model.geom(f"{name}_geom").id for name in CUP_NAMES])
        self._suction_ids = np.array(
            [model.actuator(n.replace("cup", "suction")).id for n in CUP_NAMES]
        )
        self._table_geom = model.geom("table").id
        robot_bodies = [model.body(name).id for name in (*LINK_NAMES, "flange", *CUP_NAMES)]
        self._robot_geom = np.isin(model.geom_bodyid, robot_bodies)
        self._object_body = model.body("object").id
        joint = model.joint("object_freejoint").id
        self._object_qadr = model.jnt_qposadr[joint]
        self._object_dadr = model.jnt_dofadr[joint]
        self.shapes = built.shapes
        self._shape_geoms = {s: model.geom(f"object_{s}").id for s in self.shapes}
        # Each shape's top face at unit circumradius, as its mesh was built.
        self._unit_polygons = {
            s: prism_polygon(s, 1.0, config.object.prism(s).aspect) for s in self.shapes
        }
        self._shape_meshes = {s: model.geom_dataid[g] for s, g in self._shape_geoms.items()}
        self._reference_mesh = {}
        for shape, geom in self._shape_geoms.items():
            mesh = self._shape_meshes[shape]
            quat = model.geom_quat[geom]
            rotation = np.zeros(9)
            mujoco.mju_quat2Mat(rotation, quat)
            # The prism axis in the mesh frame (MuJoCo re-orients meshes to principal axes).
            axis = rotation.reshape(3, 3).T @ np.array([0.0, 0.0, 1.0])
            self._reference_mesh[shape] = (self._mesh_arrays(mesh, copy=True), axis)
        self._mesh_versions = np.zeros(model.nmesh, dtype=np.int64)
        self._mesh_scale = {s: (1.0, REFERENCE_PRISM_HEIGHT) for s in self.shapes}
        self.workspace = Region(
            config.table.workspace_near_edge_m,
            config.table.workspace_near_edge_m + config.table.workspace_depth_m,
            -config.table.workspace_width_m / 2,
            config.table.workspace_width_m / 2,
        )
        self.sampling_region = Region(*config.table.sampling_region_m)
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
        cam = config.camera
        self.intrinsics = (cam.focal_length_px, (cam.width - 1) / 2, (cam.height - 1) / 2)
        substeps = round(1.0 / (config.inner_loop.rate_hz * config.physics_timestep_s))
        self._resolve_every = max(1, substeps)
        self._substep = 0
        self._suction = False
        self.object_shape = ""
        self.object_circumradius_m = 0.0
        self.object_height_m = 0.0
        self.object_mass_kg = 0.0
        self._object_polygon = np.zeros((0, 2))
        self._object_qpos = np.zeros(7)
        for shape in self.shapes:  # every mesh at its shape's default size, hidden ones included
            prism = config.object.prism(shape)
            self._scale_mesh(shape, prism.circumradius_m, prism.height_m)
        default = config.object.prism(config.object.default_shape)
        self.set_object(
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

        The object keeps its shape, size and the pose last given to :meth:`set_object`.
        """
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._home_key)
        self.data.qpos[self._object_qadr : self._object_qadr + 7] = self._object_qpos
        self._suction = False
        self._substep = 0
        mujoco.mj_forward(self.model, self.data)
        self.robot.reset(self.data)
        self.data.ctrl[self._suction_ids] = 0.0

    def set_object(
        self,
        shape: str,
        circumradius_m: float,
        height_m: float,
        xy_m: Sequence[float],
        yaw_rad: float,
        rgba: Sequence[float] | None = None,
        mass_kg: float | None = None,
    ) -> None:
        """Make the object a prism of this shape and size, resting on the table, at rest.

        Args:
            shape: one of :attr:`shapes`.
            circumradius_m: the top face's centroid to its farthest vertex (the rectangle:
                half its diagonal; its aspect is the config's ``object.rectangle.aspect``).
            height_m: prism height.
            xy_m: centroid position in world xy.
            yaw_rad: rotation about the vertical (0: a vertex towards +x).
            rgba: colour; None keeps the shape's configured colour.
            mass_kg: mass; None uses the shape's configured mass.

        Raises:
            ValueError: unknown shape, out-of-range or non-finite value.
            TypeError: a value of the wrong type.
        """
        if not isinstance(shape, str) or shape not in self.shapes:
            raise ValueError(
                f"shape {shape!r} is not one of this scene's {', '.join(self.shapes)} (a shape "
                "registered after a Scene was built needs a new Scene)"
            )
        radius = _finite_scalar(circumradius_m, "circumradius_m", *CIRCUMRADIUS_BOUNDS_M)
        height = _finite_scalar(height_m, "height_m", *HEIGHT_BOUNDS_M)
        xy = _finite_vector(xy_m, 2, "xy_m")
        yaw = _finite_scalar(yaw_rad, "yaw_rad")
        defaults = self.config.object.prism(shape)
        colour = _finite_vector(defaults.rgba if rgba is None else rgba, 4, "rgba")
        if np.any((colour < 0) | (colour > 1)):
            raise ValueError(f"rgba values must lie in [0, 1], got {colour.tolist()}")
        mass = _finite_scalar(
            defaults.mass_kg if mass_kg is None else mass_kg, "mass_kg", *MASS_BOUNDS_KG
        )
        model = self.model
        for other, geom in self._shape_geoms.items():
            active = other == shape
            model.geom_contype[geom] = WORLD_CONTACT_BITS[0] if active else 0
            model.geom_conaffinity[geom] = WORLD_CONTACT_BITS[1] if active else 0
            model.geom_group[geom] = 0 if active else HIDDEN_GEOM_GROUP
            if not active:
                model.geom_rgba[geom, 3] = 0.0
        # The geom's rgba wins over its material's unless it equals MuJoCo's default grey;
        # setting both keeps any colour, that grey included.
        model.geom_rgba[self._shape_geoms[shape]] = colour
        model.mat_rgba[model.geom_matid[self._shape_geoms[shape]]] = colour
        if self._mesh_scale[shape] != (radius, height):
            self._scale_mesh(shape, radius, height)
        polygon = radius * self._unit_polygons[shape]
        inertia = prism_inertia(polygon, height, mass)
        body = self._object_body
        model.body_mass[body] = mass
        model.body_ipos[body] = 0.0  # the polygon is centred on its centroid
        if abs(inertia[0, 1]) <= 1e-9 * inertia[2, 2]:  # symmetric polygons: diagonal
            model.body_inertia[body] = np.diag(inertia)
            model.body_iquat[body] = (1.0, 0.0, 0.0, 0.0)
        else:  # principal axes (the prism axis is one of them)
            moments, axes = np.linalg.eigh(inertia)
            if np.linalg.det(axes) < 0:
                axes[:, 0] = -axes[:, 0]
            model.body_inertia[body] = moments
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, np.ascontiguousarray(axes).ravel())
            model.body_iquat[body] = quat
        self.object_shape = shape
        self.object_circumradius_m = radius
        self.object_height_m = height
        self.object_mass_kg = mass
        self._object_polygon = polygon
        self._object_qpos = np.array(
            [xy[0], xy[1], height / 2, math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        )
        self._refresh_constants()
        self.data.qpos[self._object_qadr : self._object_qadr + 7] = self._object_qpos
        self.data.qvel[self._object_dadr : self._object_dadr + 6] = 0.0
        mujoco.mj_forward(model, self.data)

    def command_twist(self, twist6: Sequence[float], reference: str = "camera") -> np.ndarray:
        """Command a camera twist until the next command; it is re-resolved at the inner rate.

        Args:
            twist6: (vx, vy, vz, wx, wy, wz) in the camera frame (m/s, rad/s), the linear part
                that of the reference point. Locked components (InnerLoopConfig.locked_axes)
                are ignored: the inner loop holds them.
            reference: "camera" (the optical centre) or "cups" (the cups' centre).

        Returns:
            The joint-velocity target (6,) after limit scaling (rad/s).

        Raises:
            ValueError: wrong shape, NaN or infinite component, unknown reference.
        """
        twist = _finite_vector(twist6, 6, "twist6")
        if reference not in REFERENCES:
            raise ValueError(f"reference {reference!r} is not one of {', '.join(REFERENCES)}")
        return self.robot.command(self.data, twist, reference)

    def set_suction(self, on: bool) -> None:
        """Switch the suction command (it acts only while both cups touch the object)."""
        if not isinstance(on, (bool, np.bool_)):
            raise TypeError(f"suction must be a bool, got {on!r}")
        self._suction = bool(on)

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
        model, data, robot = self.model, self.data, self.robot
        dt = model.opt.timestep
        for _ in range(int(n_substeps)):
            if self._substep % self._resolve_every == 0:
                robot.resolve(data)
            self._substep += 1
            robot.advance(data, dt)
            data.ctrl[self._suction_ids] = (
                1.0 if self._suction and all(self.cup_contacts()) else 0.0
            )
            mujoco.mj_step2(model, data)
            mujoco.mj_step1(model, data)

    @property
    def time_s(self) -> float:
        """Simulation time (s) since reset."""
        return float(self.data.time)

    @property
    def suction(self) -> bool:
        """The suction command."""
        return self._suction

    @property
    def mesh_versions(self) -> np.ndarray:
        """Per mesh id, how many times its vertices changed (a copy; see the module doc)."""
        return self._mesh_versions.copy()

    @property
    def object_geom_id(self) -> int:
        """The active object geom."""
        return self._shape_geoms[self.object_shape]

    # ------------------------------------------------------------------ queries
    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(R_wc (3, 3) with the OpenCV camera axes as columns, optical centre (3,)), world."""
        return (
            self.data.site_xmat[self._camera_site].reshape(3, 3).copy(),
            self.data.site_xpos[self._camera_site].copy(),
        )

    def camera_twist(self, reference: str = "camera") -> np.ndarray:
        """Current twist (6,) in the camera frame from the joint velocities (m/s, rad/s)."""
        if reference not in REFERENCES:
            raise ValueError(f"reference {reference!r} is not one of {', '.join(REFERENCES)}")
        site = self._camera_site if reference == "camera" else self._cups_site
        rotation = self.data.site_xmat[self._camera_site].reshape(3, 3)
        jac = site_jacobian_camera(self.model, self.data, site, rotation, self.robot.dof_adr)
        return jac @ self.data.qvel[self.robot.dof_adr]

    def camera_height_m(self) -> float:
        """Optical centre above the table top (m)."""
        return float(self.data.site_xpos[self._camera_site, 2])

    def camera_yaw(self) -> float:
        """Heading of the camera's x axis in world xy (rad, in (-π, π])."""
        x_axis = self.data.site_xmat[self._camera_site].reshape(3, 3)[:, 0]
        return math.atan2(x_axis[1], x_axis[0])

    def cups_center(self) -> np.ndarray:
        """Midpoint of the two cup lips (3,), world."""
        return self.data.site_xpos[self._cups_site].copy()

    def cup_axis_yaw(self) -> float:
        """Yaw of the line through both cups (rad, wrapped to [-π/2, π/2): a line has no sign)."""
        delta = self.data.site_xpos[self._cup_sites[1]] - self.data.site_xpos[self._cup_sites[0]]
        yaw = math.atan2(delta[1], delta[0])
        return (yaw + math.pi / 2) % math.pi - math.pi / 2

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(centroid (3,), quaternion (4,) w x y z) of the object, world."""
        return (
            self.data.xpos[self._object_body].copy(),
            self.data.xquat[self._object_body].copy(),
        )

    def object_velocity(self) -> np.ndarray:
        """(6,): linear velocity of the centroid and angular velocity, both world frame."""
        qvel = self.data.qvel[self._object_dadr : self._object_dadr + 6]
        rotation = self.data.xmat[self._object_body].reshape(3, 3)
        return np.concatenate([qvel[:3], rotation @ qvel[3:]])  # free joint: ω is body-frame

    def object_top_center(self) -> np.ndarray:
        """Centre of the object's top face (3,), world: its area centroid (the paper's e_grasp
        reference, the object's centroid seen from above; for the paper's prisms also the
        centre of the circle through its vertices, for a kite no circle's)."""
        rotation = self.data.xmat[self._object_body].reshape(3, 3)
        return self.data.xpos[self._object_body] + rotation[:, 2] * self.object_height_m / 2

    def object_yaw(self) -> float:
        """Heading of the object's x axis in world xy (rad; a regular shape repeats every 2π/n)."""
        rotation = self.data.xmat[self._object_body].reshape(3, 3)
        return math.atan2(rotation[1, 0], rotation[0, 0])

    def object_vertices_xy(self) -> np.ndarray:
        """Top-face polygon (n, 2) in world xy, counter-clockwise seen from above."""
        corners = self.object_corners()
        return corners[: len(corners) // 2, :2]

    def object_corners(self) -> np.ndarray:
        """The prism's corners (2n, 3), world: the top face's n, then the bottom face's."""
        polygon = self._object_polygon
        half = self.object_height_m / 2
        local = np.concatenate(
            [np.column_stack([polygon, np.full(len(polygon), z)]) for z in (half, -half)]
        )
        rotation = self.data.xmat[self._object_body].reshape(3, 3)
        return local @ rotation.T + self.data.xpos[self._object_body]

    def cup_contacts(self) -> tuple[bool, bool]:
        """Whether each cup (left, right) touches the object."""
        geoms = self._contact_geoms()
        obj = self._shape_geoms[self.object_shape]
        # The other geom of every contact that involves the object (-1 otherwise).
        other = np.where(
            geoms[:, 0] == obj, geoms[:, 1], np.where(geoms[:, 1] == obj, geoms[:, 0], -1)
        )
        return bool((other == self._cup_geoms[0]).any()), bool((other == self._cup_geoms[1]).any())

    def attached(self) -> bool:
        """Suction on and both cups touching the object (the adhesion is acting)."""
        return self._suction and all(self.cup_contacts())

    def arm_touches_table(self, cups_included: bool = True) -> bool:
        """Whether any robot geom (links, gripper, camera, and the cups unless excluded)
        touches the table."""
        geoms = self._contact_geoms()
        robot = self._robot_geom[geoms]
        if not cups_included:
            robot &= ~np.isin(geoms, self._cup_geoms)
        table = geoms == self._table_geom
        return bool(np.any((robot[:, 0] & table[:, 1]) | (robot[:, 1] & table[:, 0])))

    def object_toppled(self) -> bool:
        """The prism's axis tilts more than ObjectConfig.toppled_tilt_deg from vertical."""
        axis_z = self.data.xmat[self._object_body].reshape(3, 3)[2, 2]
        return bool(axis_z < math.cos(math.radians(self.config.object.toppled_tilt_deg)))

    def object_in_workspace(self) -> bool:
        """The object's centroid lies over the workspace and above the table top."""
        pos = self.data.xpos[self._object_body]
        return bool(self.workspace.contains(pos[:2]) and pos[2] > 0.0)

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
        rotation, centre = self.camera_pose()
        cam = (points - centre) @ rotation
        f, cx, cy = self.intrinsics
        with np.errstate(divide="ignore", invalid="ignore"):
            pixels = f * cam[:, :2] / cam[:, 2:3] + (cx, cy)
        pixels[cam[:, 2] <= 0] = np.nan
        return pixels[0] if single else pixels

    def warning_counts(self) -> dict[str, int]:
        """MuJoCo's warning counters that are non-zero, by name (empty when all is well)."""
        return {
            mujoco.mjtWarning(i).name: int(w.number)
            for i, w in enumerate(self.data.warning)
            if w.number
        }

    # ------------------------------------------------------------------ internals
    def _contact_geoms(self) -> np.ndarray:
        return self.data.contact.geom[: self.data.ncon].reshape(-1, 2)

    def _mesh_arrays(self, mesh: int, copy: bool = False) -> dict[str, np.ndarray]:
        """Views (or copies) of one mesh's geometric arrays in the model."""
        m = self.model
        v0, nv = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
        n0, nn = m.mesh_normaladr[mesh], m.mesh_normalnum[mesh]
        p0, pn = m.mesh_polyadr[mesh], m.mesh_polynum[mesh]
        b0, bn = m.mesh_bvhadr[mesh], m.mesh_bvhnum[mesh]
        arrays = {
            "vert": m.mesh_vert[v0 : v0 + nv],
            "normal": m.mesh_normal[n0 : n0 + nn],
            "polynormal": m.mesh_polynormal[p0 : p0 + pn],
            "bvh": m.bvh_aabb[b0 : b0 + bn],
        }
        return {k: v.copy() for k, v in arrays.items()} if copy else arrays

    def _scale_mesh(self, shape: str, radius: float, height: float) -> None:
        """Scale the shape's reference mesh to (radius, height) in place (no recompile)."""
        reference, axis = self._reference_mesh[shape]
        s_r, s_h = radius, height / REFERENCE_PRISM_HEIGHT  # the reference radius is 1
        scale = s_r * np.eye(3) + (s_h - s_r) * np.outer(axis, axis)  # symmetric
        inverse = np.linalg.inv(scale)
        live = self._mesh_arrays(self._shape_meshes[shape])
        verts = reference["vert"] @ scale
        live["vert"][:] = verts
        for key in ("normal", "polynormal"):  # normals transform by S^-T (= S^-1)
            normals = reference[key] @ inverse
            live[key][:] = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        bvh = reference["bvh"]  # rows: box centre (3), half sizes (3), mesh frame
        live["bvh"][:, :3] = bvh[:, :3] @ scale
        live["bvh"][:, 3:] = bvh[:, 3:] @ np.abs(scale)
        geom = self._shape_geoms[shape]
        lo, hi = verts.min(axis=0), verts.max(axis=0)
        self.model.geom_aabb[geom] = np.concatenate([(lo + hi) / 2, (hi - lo) / 2])
        # As MuJoCo's compiler sets them for meshes: size = max |coordinate| per axis,
        # rbound = |size| (a sphere about the geom origin enclosing that box).
        self.model.geom_size[geom] = np.abs(verts).max(axis=0)
        self.model.geom_rbound[geom] = np.linalg.norm(self.model.geom_size[geom])
        self._mesh_scale[shape] = (radius, height)
        self._mesh_versions[self._shape_meshes[shape]] += 1

    def _refresh_constants(self) -> None:
        """mj_setConst (invweight0, subtree masses, ...) without disturbing the state."""
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        state = np.zeros(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, self.data, state, spec)
        mujoco.mj_setConst(self.model, self.data)
        mujoco.mj_setState(self.model, self.data, state, spec)
