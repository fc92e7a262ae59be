"""The object on the table: a prism of any registered shape, its pose and its geometry.

Frame: the body sits at the prism's centroid (half its height above the base face, over the
top face's area centroid), z along the prism axis, x and y those of the shape's registered
polygon (:mod:`ebvs_gym.sim.shapes`; the paper's: a vertex of the top face towards +x, the
rectangle's long side along x). :meth:`PrismObject.pose` is that frame; queries are in the
world frame (z up, the table top at z = 0).

Changing the object needs no recompile: :meth:`PrismObject.set` shows and enables the chosen
shape's geom (the others are hidden in geom group 5, transparent, and collide with nothing),
scales its mesh in place (:class:`~ebvs_gym.sim.meshes.PrismMeshes`), sets the body's mass and
inertia and recomputes the model's derived constants (mj_setConst).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np

from ebvs_gym.sim.checks import finite_scalar, finite_vector
from ebvs_gym.sim.config import (
    CIRCUMRADIUS_BOUNDS_M,
    HEIGHT_BOUNDS_M,
    MASS_BOUNDS_KG,
    ObjectConfig,
)
from ebvs_gym.sim.meshes import PrismMeshes
from ebvs_gym.sim.model import (
    HIDDEN_GEOM_GROUP,
    WORLD_CONTACT_BITS,
    prism_corners,
    prism_inertia,
    prism_polygon,
)
from ebvs_gym.sim.region import Region

__all__ = ["PrismObject", "refresh_constants", "set_body_inertia", "show_geom"]


class PrismObject:
    """The prism: its shape, size, mass and colour, and where it is.

    Args:
        model, data: the scene's MuJoCo model and data (body ``object``, its free joint and a
            geom ``object_<shape>`` per shape).
        config: the objects' configuration (each shape's defaults, the toppled tilt).
        workspace: the region :meth:`in_workspace` tests against.
        shapes: the shapes the model holds.

    Attributes:
        shapes: the shapes the model holds (the registry's when it was built).
        meshes: their meshes (:attr:`PrismMeshes.versions` tells a renderer what to upload).
        shape, circumradius_m, height_m, mass_kg: as last given to :meth:`set`.
        qpos_adr: the free joint's first qpos address (position xyz, then quaternion wxyz).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        config: ObjectConfig,
        workspace: Region,
        shapes: tuple[str, ...],
    ) -> None:
        self.model, self.data, self.config = model, data, config
        self.workspace = workspace
        self.shapes = shapes
        self._body = model.body("object").id
        joint = model.joint("object_freejoint").id
        self.qpos_adr = model.jnt_qposadr[joint]
        self._dof_adr = model.jnt_dofadr[joint]
        self._geoms = {s: model.geom(f"object_{s}").id for s in shapes}
        # Each shape's top face at unit circumradius, as its mesh was built.
        self._unit_polygons = {s: prism_polygon(s, 1.0, config.prism(s).aspect) for s in shapes}
        self.meshes = PrismMeshes(model, self._geoms)
        for shape in shapes:  # every mesh at its shape's default size, hidden ones included
            prism = config.prism(shape)
            self.meshes.scale(shape, prism.circumradius_m, prism.height_m)
        self.shape = ""
        self.circumradius_m = 0.0
        self.height_m = 0.0
        self.mass_kg = 0.0
        self._corners = np.zeros((0, 3))  # in the body's frame (prism_corners)
        self._rest_qpos = np.zeros(7)

    @property
    def geom_id(self) -> int:
        """The active shape's geom."""
        return self._geoms[self.shape]

    def set(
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
        radius = finite_scalar(circumradius_m, "circumradius_m", *CIRCUMRADIUS_BOUNDS_M)
        height = finite_scalar(height_m, "height_m", *HEIGHT_BOUNDS_M)
        xy = finite_vector(xy_m, 2, "xy_m")
        yaw = finite_scalar(yaw_rad, "yaw_rad")
        defaults = self.config.prism(shape)
        colour = finite_vector(defaults.rgba if rgba is None else rgba, 4, "rgba")
        if np.any((colour < 0) | (colour > 1)):
            raise ValueError(f"rgba values must lie in [0, 1], got {colour.tolist()}")
        mass = finite_scalar(
            defaults.mass_kg if mass_kg is None else mass_kg, "mass_kg", *MASS_BOUNDS_KG
        )
        show_geom(self.model, self._geoms, shape, colour)
        self.meshes.scale(shape, radius, height)
        polygon = radius * self._unit_polygons[shape]
        set_body_inertia(self.model, self._body, prism_inertia(polygon, height, mass), mass)
        self.shape = shape
        self.circumradius_m = radius
        self.height_m = height
        self.mass_kg = mass
        self._corners = prism_corners(polygon, height)
        self._rest_qpos = np.array(
            [xy[0], xy[1], height / 2, math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
        )
        refresh_constants(self.model, self.data)
        self.reset()
        self.data.qvel[self._dof_adr : self._dof_adr + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def reset(self) -> None:
        """Put the object back at the pose last given to :meth:`set` (positions only)."""
        self.data.qpos[self.qpos_adr : self.qpos_adr + 7] = self._rest_qpos

    # ------------------------------------------------------------------ queries
    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(centroid (3,), quaternion (4,) w x y z), world."""
        return self.data.xpos[self._body].copy(), self.data.xquat[self._body].copy()

    def velocity(self) -> np.ndarray:
        """(6,): linear velocity of the centroid and angular velocity, both world frame."""
        qvel = self.data.qvel[self._dof_adr : self._dof_adr + 6]
        rotation = self.data.xmat[self._body].reshape(3, 3)
        return np.concatenate([qvel[:3], rotation @ qvel[3:]])  # free joint: ω is body-frame

    def top_center(self) -> np.ndarray:
        """Centre of the top face (3,), world: its area centroid (the paper's e_grasp
        reference, the object's centroid seen from above; for the paper's prisms also the
        centre of the circle through its vertices, for a kite no circle's)."""
        rotation = self.data.xmat[self._body].reshape(3, 3)
        return self.data.xpos[self._body] + rotation[:, 2] * self.height_m / 2

    def yaw(self) -> float:
        """Heading of the object's x axis in world xy (rad; a regular shape repeats every 2π/n)."""
        rotation = self.data.xmat[self._body].reshape(3, 3)
        return math.atan2(rotation[1, 0], rotation[0, 0])

    def vertices_xy(self) -> np.ndarray:
        """Top-face polygon (n, 2) in world xy, counter-clockwise seen from above."""
        corners = self.corners()
        return corners[: len(corners) // 2, :2]

    def corners(self) -> np.ndarray:
        """The prism's corners (2n, 3), world: the top face's n, then the bottom face's."""
        rotation = self.data.xmat[self._body].reshape(3, 3)
        return self._corners @ rotation.T + self.data.xpos[self._body]

    def toppled(self) -> bool:
        """The prism's axis tilts more than ObjectConfig.toppled_tilt_deg from vertical."""
        axis_z = self.data.xmat[self._body].reshape(3, 3)[2, 2]
        return bool(axis_z < math.cos(math.radians(self.config.toppled_tilt_deg)))

    def in_workspace(self) -> bool:
        """The centroid lies over the workspace and above the table top."""
        pos = self.data.xpos[self._body]
        return bool(self.workspace.contains(pos[:2]) and pos[2] > 0.0)


def show_geom(
    model: mujoco.MjModel,
    geoms: Mapping[str, int],
    active: str | None,
    colour: np.ndarray | None,
) -> None:
    """Enable and colour the geom ``geoms[active]``; hide and disable every other (all of them
    where ``active`` is None)."""
    for other, geom in geoms.items():
        shown = other == active
        model.geom_contype[geom] = WORLD_CONTACT_BITS[0] if shown else 0
        model.geom_conaffinity[geom] = WORLD_CONTACT_BITS[1] if shown else 0
        model.geom_group[geom] = 0 if shown else HIDDEN_GEOM_GROUP
        if not shown:
            model.geom_rgba[geom, 3] = 0.0
    if active is None:
        return
    # The geom's rgba wins over its material's unless it equals MuJoCo's default grey;
    # setting both keeps any colour, that grey included.
    model.geom_rgba[geoms[active]] = colour
    model.mat_rgba[model.geom_matid[geoms[active]]] = colour


def set_body_inertia(model: mujoco.MjModel, body: int, inertia: np.ndarray, mass: float) -> None:
    """The body's mass and inertia (3, 3) about its origin (its centroid)."""
    model.body_mass[body] = mass
    model.body_ipos[body] = 0.0  # the geometry is centred on its centroid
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


def refresh_constants(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """mj_setConst (invweight0, subtree masses, ...) without disturbing the state."""
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    mujoco.mj_setConst(model, data)
    mujoco.mj_setState(model, data, state, spec)
