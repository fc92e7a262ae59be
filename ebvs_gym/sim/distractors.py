"""Distractors beside the object (issue 26's ``clutter``): what they are, where, and their draw.

The model holds ``clutter.slots`` free bodies ``distractor_<i>`` (:mod:`ebvs_gym.sim.model`),
each with one geom per kind: a prism of every registered shape (at the clutter's fixed prism
size: no mesh changes, so no renderer re-uploads), a can and a sheet, whose sizes are set in
place. :meth:`Distractors.place` fills the first slots, as :meth:`PrismObject.set
<ebvs_gym.sim.prism.PrismObject.set>` does the object (one geom shown and colliding, the body's
mass and inertia set), and parks the rest: hidden, colliding with nothing, under the floor and
compensated for gravity, so they stay there. :func:`draw_distractors` draws a layout from a
random stream; the task does so at reset (:mod:`ebvs_gym.envs.task`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from ebvs_gym.sim.config import ClutterConfig
from ebvs_gym.sim.model import (
    DISTRACTOR_PARK_Z_M,
    distractor_geom_keys,
    prism_corners,
    prism_inertia,
    prism_polygon,
)
from ebvs_gym.sim.prism import refresh_constants, set_body_inertia, show_geom
from ebvs_gym.sim.region import Region

__all__ = ["DISTRACTOR_DRAWS", "Distractor", "Distractors", "draw_distractors", "touching_any"]

DISTRACTOR_DRAWS = 1000
"""Positions tried per distractor before the draw gives up (far more than ever needed)."""


@dataclass(frozen=True)
class Distractor:
    """One distractor resting on the table.

    Attributes:
        kind: ``"prism"``, ``"cylinder"`` or ``"sheet"``.
        xy_m: its centre in world xy.
        yaw_rad: its turn about the vertical.
        size_m: the prism's (circumradius, height), the can's (radius, height), the sheet's
            (length along its x, width, thickness).
        shape: the prism's registered shape; "" for the others.
    """

    kind: str
    xy_m: tuple[float, float]
    yaw_rad: float
    size_m: tuple[float, ...]
    shape: str = ""

    @property
    def key(self) -> str:
        """Its geom's key in a slot (``distractor_<i>_<key>``)."""
        return f"prism_{self.shape}" if self.kind == "prism" else self.kind

    @property
    def height_m(self) -> float:
        """Its height above the table."""
        return self.size_m[-1]

    @property
    def footprint_radius_m(self) -> float:
        """The radius of a circle about its centre that holds its footprint."""
        if self.kind == "sheet":
            return math.hypot(self.size_m[0], self.size_m[1]) / 2
        return self.size_m[0]


class Distractors:
    """The model's distractor slots: which are placed, as what, and where they are.

    Args:
        model, data: the scene's MuJoCo model and data (no slots: nothing to do).
        config: the clutter's configuration (``slots`` must match the model's).
        aspects: each shape's aspect as the model was built (``ObjectConfig.prism(s).aspect``).

    Attributes:
        placed: the distractors of the last :meth:`place`, slot by slot.
        geom_ids: their active geoms (int array, in slot order; empty when none).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        config: ClutterConfig,
        aspects: dict[str, float | None],
    ) -> None:
        self.model, self.data, self.config = model, data, config
        self._aspects = aspects
        self._bodies = [model.body(f"distractor_{i}").id for i in range(config.slots)]
        joints = [model.joint(f"distractor_{i}_freejoint").id for i in range(config.slots)]
        self._qpos_adr = [int(model.jnt_qposadr[j]) for j in joints]
        self._dof_adr = [int(model.jnt_dofadr[j]) for j in joints]
        keys = distractor_geom_keys()
        self._geoms = [
            {k: model.geom(f"distractor_{i}_{k}").id for k in keys} for i in range(config.slots)
        ]
        self.placed: tuple[Distractor, ...] = ()
        self._corners: list[np.ndarray] = []  # each placed one's, in its body's frame
        self.geom_ids = np.zeros(0, dtype=np.int64)
        self._rest_qpos = np.zeros((config.slots, 7))
        for geoms in self._geoms:  # parked (compiled colliding, for the meshes' hull graphs)
            show_geom(model, geoms, None, None)

    @property
    def slots(self) -> int:
        """How many distractors the model can hold."""
        return len(self._bodies)

    def place(self, distractors: Sequence[Distractor]) -> None:
        """Put these distractors in the first slots, at rest on the table; park the others.

        Raises:
            ValueError: more distractors than slots, or a prism of a shape the model lacks.
        """
        if len(distractors) > self.slots:
            raise ValueError(
                f"{len(distractors)} distractors for {self.slots} slots (scene.clutter.slots)"
            )
        model = self.model
        for i, body in enumerate(self._bodies):
            d = distractors[i] if i < len(distractors) else None
            if d is not None and d.key not in self._geoms[i]:
                raise ValueError(f"distractor {d.kind!r} of shape {d.shape!r}: no such geom")
            colour = None
            if d is not None:
                sheet = d.kind == "sheet"
                colour = np.asarray(self.config.sheet_rgba if sheet else self.config.rgba)
                self._resize(i, d)
            show_geom(model, self._geoms[i], None if d is None else d.key, colour)
            model.body_gravcomp[body] = 0.0 if d is not None else 1.0
            if d is None:
                self._rest_qpos[i] = (0.0, 0.0, DISTRACTOR_PARK_Z_M, 1.0, 0.0, 0.0, 0.0)
            else:
                half_yaw = d.yaw_rad / 2
                self._rest_qpos[i] = (
                    *d.xy_m,
                    d.height_m / 2,
                    math.cos(half_yaw),
                    0.0,
                    0.0,
                    math.sin(half_yaw),
                )
        self.placed = tuple(distractors)
        self._corners = [self._local_corners(d) for d in self.placed]
        self.geom_ids = np.array(
            [self._geoms[i][d.key] for i, d in enumerate(self.placed)], dtype=np.int64
        )
        refresh_constants(model, self.data)
        self.reset()
        for adr in self._dof_adr:
            self.data.qvel[adr : adr + 6] = 0.0
        mujoco.mj_forward(model, self.data)

    def reset(self) -> None:
        """Put every slot back where :meth:`place` put it (positions only)."""
        for adr, qpos in zip(self._qpos_adr, self._rest_qpos, strict=True):
            self.data.qpos[adr : adr + 7] = qpos

    # ------------------------------------------------------------------ queries
    def __len__(self) -> int:
        return len(self.placed)

    def corners(self, i: int) -> np.ndarray:
        """Points (m, 3), world, whose convex hull holds placed distractor ``i`` where it is:
        a prism's corners, a can's or a sheet's bounding box's."""
        body = self._bodies[i]
        rotation = self.data.xmat[body].reshape(3, 3)
        return self._corners[i] @ rotation.T + self.data.xpos[body]

    def velocity(self, i: int) -> np.ndarray:
        """(3,): the linear velocity of placed distractor ``i``'s centre, world."""
        adr = self._dof_adr[i]
        return self.data.qvel[adr : adr + 3].copy()

    def position(self, i: int) -> np.ndarray:
        """(3,): placed distractor ``i``'s centre, world."""
        return self.data.xpos[self._bodies[i]].copy()

    # ------------------------------------------------------------------ internals
    def _local_corners(self, d: Distractor) -> np.ndarray:
        """`corners` of ``d`` in its body's frame."""
        if d.kind == "prism":
            polygon = prism_polygon(d.shape, d.size_m[0], self._aspects[d.shape])
        else:
            a, b = (
                (d.size_m[0], d.size_m[0]) if d.kind == "cylinder" else np.divide(d.size_m[:2], 2)
            )
            polygon = np.array([[a, b], [-a, b], [-a, -b], [a, -b]])
        return prism_corners(polygon, d.height_m)

    def _resize(self, i: int, d: Distractor) -> None:
        """The slot's mass and inertia for ``d``; the can's or the sheet's size in place."""
        model, mass = self.model, self.config.mass_kg
        if d.kind == "prism":
            if not np.isclose(d.size_m, self._prism_size()).all():
                raise ValueError(
                    f"a distractor prism is {self._prism_size()} m (circumradius, height), "
                    f"not {d.size_m}: its mesh is compiled at that size"
                )
            polygon = prism_polygon(d.shape, d.size_m[0], self._aspects[d.shape])
            set_body_inertia(model, self._bodies[i], prism_inertia(polygon, d.height_m, mass), mass)
            return
        geom = self._geoms[i][d.key]
        if d.kind == "cylinder":
            r, h = d.size_m
            size = np.array([r, h / 2, 0.0])
            half = np.array([r, r, h / 2])
            moments = mass * np.array([(3 * r * r + h * h) / 12] * 2 + [r * r / 2])
        else:
            half = np.divide(d.size_m, 2)
            size = half
            sq = np.square(d.size_m)
            moments = mass / 12 * np.array([sq[1] + sq[2], sq[0] + sq[2], sq[0] + sq[1]])
        model.geom_size[geom] = size
        model.geom_aabb[geom] = np.concatenate([np.zeros(3), half])
        model.geom_rbound[geom] = np.linalg.norm(half)
        set_body_inertia(model, self._bodies[i], np.diag(moments), mass)

    def _prism_size(self) -> tuple[float, float]:
        return (self.config.prism_circumradius_m, self.config.prism_height_m)


def draw_distractors(
    rng: np.random.Generator,
    config: ClutterConfig,
    region: Region,
    keep_out: Sequence[tuple[np.ndarray, float]],
    shapes: Sequence[str],
) -> list[Distractor]:
    """Draw a layout: the count, then each distractor's kind, size, yaw and position.

    Positions are drawn uniformly over ``region`` until the distractor's footprint circle
    keeps ``config.min_gap_m`` from every circle of ``keep_out`` ((centre xy, radius): the
    object's, a place target's) and from the distractors drawn before it.

    Args:
        shapes: the shapes a prism may take (the registered ones but the target's).

    Raises:
        RuntimeError: no room for a distractor in DISTRACTOR_DRAWS tries.
    """
    low, high = config.count_range
    count = int(rng.integers(low, high + 1))
    circles = [(np.asarray(xy, dtype=float), float(r)) for xy, r in keep_out]
    placed = []
    for _ in range(count):
        kind = str(rng.choice(config.kinds))
        shape = ""
        if kind == "prism":
            shape = str(rng.choice(shapes))
            size: tuple[float, ...] = (config.prism_circumradius_m, config.prism_height_m)
        elif kind == "cylinder":
            size = (
                float(rng.uniform(*config.cylinder_radius_range_m)),
                float(rng.uniform(*config.cylinder_height_range_m)),
            )
        else:
            sides = rng.uniform(*config.sheet_size_range_m, size=2)
            size = (float(sides[0]), float(sides[1]), config.sheet_thickness_m)
        yaw = float(rng.uniform(-np.pi, np.pi))
        d = Distractor(kind, (0.0, 0.0), yaw, size, shape)
        radius = d.footprint_radius_m
        for _ in range(DISTRACTOR_DRAWS):
            xy = region.sample(rng)
            if all(np.linalg.norm(xy - c) >= r + radius + config.min_gap_m for c, r in circles):
                break
        else:
            raise RuntimeError(
                f"no room for distractor {len(placed) + 1} of {count} in {DISTRACTOR_DRAWS} "
                "draws: lower scene.clutter.count_range, min_gap_m or the sizes"
            )
        circles.append((xy, radius))
        placed.append(Distractor(kind, (float(xy[0]), float(xy[1])), yaw, size, shape))
    return placed


@njit(cache=True, nogil=True)
def touching_any(pairs: np.ndarray, ours: np.ndarray, others: np.ndarray) -> bool:
    """Whether a contact of ``pairs`` (n, 2) joins a geom of ``ours`` with one of ``others``
    (compiled: the adhesion asks before every physics substep)."""
    for k in range(pairs.shape[0]):
        a, b = pairs[k, 0], pairs[k, 1]
        a_ours = b_ours = a_other = b_other = False
        for g in ours:
            a_ours |= a == g
            b_ours |= b == g
        for g in others:
            a_other |= a == g
            b_other |= b == g
        if (a_ours and b_other) or (b_ours and a_other):
            return True
    return False
