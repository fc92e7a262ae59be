"""The shape registry: every prism the scene can hold, one entry each.

A shape is its top-face polygon and its defaults; everything else is derived from the
registry: the MJCF mesh and geom of every shape (``prism_<name>``, ``object_<name>``,
:mod:`ebvs_gym.sim.model`), the keys of ``scene.object`` in a config (``object.<name>.mass_kg``,
:class:`~ebvs_gym.sim.config.ObjectConfig`), the envs' ``shape=`` choices and the programs'
``--shape`` choices. Adding a shape is one call::

    from ebvs_gym.sim.shapes import PrismConfig, Shape, register_shape
    register_shape(Shape("trapezoid", ((1, 0.4), (-1, 0.6), (-1, -0.6), (1, -0.4)),
                         PrismConfig(mass_kg=0.2)))

(before the env or Scene is built: a model holds the shapes registered when it was built).

The polygon is given either as fixed vertices (any scale and position: they are centred on
their area centroid and scaled so that the farthest vertex is 1 away) or as a function of the
shape's ``aspect`` (the rectangle's short side over its long side) returning such vertices.
It must be convex (MuJoCo collides with a mesh's convex hull). ``circumradius_m`` everywhere
means the distance from the polygon's centroid to its farthest vertex: the circumradius of the
paper's prisms, which are regular polygons and a rectangle, cyclic about their centroid.

The paper's three shapes (:data:`PAPER_SHAPES`) are fixed, in their order: ``shape="random"``
draws among them alone with the same random stream as published, and v0's "state"
observation has a one-hot of them; every other shape is chosen by name.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from ebvs_gym.config import Config, bounds
from ebvs_gym.geometry import polygon_area_centroid, regular_polygon

__all__ = [
    "CIRCUMRADIUS_BOUNDS_M",
    "HEIGHT_BOUNDS_M",
    "MASS_BOUNDS_KG",
    "PAPER_SHAPES",
    "PrismConfig",
    "Shape",
    "get_shape",
    "register_shape",
    "shape_names",
    "unit_polygon",
    "unregister_shape",
]

# Ranges shared by the config and by PrismObject.set (ours: objects a pair of 1 cm cups
# spaced 4 cm can grip, that the camera sees whole from the working height).
CIRCUMRADIUS_BOUNDS_M = (0.02, 0.15)
HEIGHT_BOUNDS_M = (0.01, 0.15)
MASS_BOUNDS_KG = (0.005, 2.0)

_RGBA = bounds(0.0, 1.0)
_NAME = re.compile(r"[a-z][a-z0-9_]*")
_RESERVED = ("random", "all")  # the envs' and the programs' words for several shapes
_TOLERANCE = 1e-12  # a polygon this close to centred and unit-sized is taken as it is


@dataclass(frozen=True)
class PrismConfig(Config):
    """Defaults of one prism shape (ours: the paper gives no sizes or masses).

    A shape's registry entry holds its defaults (:attr:`Shape.prism`); a YAML overlay of one
    shape (``scene.object.kite.mass_kg: 0.2``) keeps the others. A circumradius of 8 cm leaves
    every shape's top face room for both cups (the triangle's inradius, r/2 = 4 cm, exceeds
    the 3 cm from the cups' centre to a lip's edge).
    """

    circumradius_m: float = field(default=0.08, metadata=bounds(*CIRCUMRADIUS_BOUNDS_M))
    """The polygon's centroid to its farthest vertex."""
    height_m: float = field(default=0.04, metadata=bounds(*HEIGHT_BOUNDS_M))
    rgba: tuple[float, float, float, float] = field(default=(0.12, 0.12, 0.12, 1.0), metadata=_RGBA)
    """Dark, against the light table (design)."""
    mass_kg: float = field(default=0.15, metadata=bounds(*MASS_BOUNDS_KG))
    aspect: float | None = field(default=None, metadata=bounds(0.01, 100.0))
    """The proportions of a shape whose polygon is a function of them (the rectangle: short
    side / long side); None for a shape of fixed vertices. Fixed at build time: scaling keeps
    it."""


PolygonSpec = Sequence[Sequence[float]] | Callable[[float], Any]


@dataclass(frozen=True)
class Shape:
    """One registry entry: a prism's top face and its defaults.

    Attributes:
        name: the shape's name (lower case, digits, underscores), used as ``shape=NAME``.
        polygon: the top face's vertices (n, 2), or a function of the aspect returning them;
            convex; any scale and position (centred on the centroid, farthest vertex at 1).
            Yaw 0 puts the polygon as given in the object's frame (x, y).
        prism: the defaults: circumradius, height, colour, mass, and the aspect of a polygon
            that is a function of one.
        aspect_bounds: the aspects the function accepts (a config's value is checked).
        circumradius_range_m: the sizes a task draws for this shape; None: the task's
            ``circumradius_range_m``.
        description: one line for the docs.
    """

    name: str
    polygon: PolygonSpec
    prism: PrismConfig = PrismConfig()
    aspect_bounds: tuple[float, float] | None = None
    circumradius_range_m: tuple[float, float] | None = None
    description: str = ""

    @property
    def parametric(self) -> bool:
        """Whether the polygon is a function of the aspect."""
        return callable(self.polygon)

    def check_aspect(self, aspect: float | None, where: str) -> None:
        """Raise ValueError (naming ``where``) for an aspect this shape does not take."""
        if not self.parametric:
            if aspect is not None:
                raise ValueError(
                    f"{where}={aspect!r}: the {self.name}'s polygon has fixed vertices, no aspect"
                )
            return
        if aspect is None:
            raise ValueError(f"{where} must be a number: the {self.name}'s polygon needs one")
        low, high = self.aspect_bounds or (0.01, 100.0)
        if not low <= aspect <= high:
            raise ValueError(f"{where}={aspect!r} is outside [{low}, {high}]")


def _rectangle(aspect: float) -> np.ndarray:
    """Unit-circumradius rectangle, its long side along x (aspect: short / long side)."""
    phi = math.atan(aspect)
    angles = np.array([phi, math.pi - phi, math.pi + phi, 2 * math.pi - phi])
    return np.column_stack([np.cos(angles), np.sin(angles)])


def _normalised(vertices: Any, name: str) -> np.ndarray:
    """The polygon counter-clockwise, centred on its centroid, its farthest vertex at 1.

    Raises:
        ValueError: fewer than 3 vertices, not finite, not strictly convex.
    """
    try:
        poly = np.array(vertices, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"shape {name!r}: the polygon must be (n, 2) numbers") from None
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise ValueError(
            f"shape {name!r}: the polygon must be (n, 2) with n >= 3, got {poly.shape}"
        )
    if not np.all(np.isfinite(poly)):
        raise ValueError(f"shape {name!r}: the polygon's vertices must be finite")
    centre, area = polygon_area_centroid(poly)
    if area < 0:  # clockwise: the same vertices, the other way round from the first
        poly = np.concatenate([poly[:1], poly[:0:-1]])
        centre, area = polygon_area_centroid(poly)
    edges = np.roll(poly, -1, axis=0) - poly
    turns = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    scale = np.abs(poly - centre).max()
    if area <= 0 or np.any(turns <= 1e-9 * scale**2):
        raise ValueError(
            f"shape {name!r}: the polygon must be strictly convex (MuJoCo collides with a "
            "mesh's convex hull)"
        )
    radius = float(np.linalg.norm(poly - centre, axis=1).max())
    if np.all(np.abs(centre) <= _TOLERANCE) and abs(radius - 1.0) <= _TOLERANCE:
        return poly  # already unit: kept to the bit (the paper's shapes)
    return (poly - centre) / radius


PAPER_SHAPES: tuple[str, ...] = ("triangle", "rectangle", "pentagon")
"""The paper's objects, in the order ``shape="random"`` draws them and v0's state one-hot
lists them (fixed: v0's spaces and every seeded episode depend on it)."""

_REGISTRY: dict[str, Shape] = {}


def register_shape(shape: Shape, *, replace: bool = False) -> Shape:
    """Add ``shape`` to the registry (``replace=True``: over one of the same name).

    Raises:
        ValueError: a bad name, polygon or default, a name taken (without ``replace``), or
            one of the paper's shapes.
    """
    if not isinstance(shape, Shape):
        raise TypeError(f"register_shape takes a Shape, got {type(shape).__name__}")
    name = shape.name
    if not isinstance(name, str) or not _NAME.fullmatch(name) or name in _RESERVED:
        raise ValueError(
            f"shape name {name!r} must be lower case letters, digits and underscores, "
            f"starting with a letter, and not {' or '.join(_RESERVED)}"
        )
    if name in _REGISTRY and (not replace or name in PAPER_SHAPES):
        why = "is one of the paper's shapes" if name in PAPER_SHAPES else "is registered"
        raise ValueError(f"shape {name!r} {why}; pick another name (or replace=True)")
    if not isinstance(shape.prism, PrismConfig):
        raise TypeError(f"shape {name!r}: prism must be a PrismConfig")
    shape.check_aspect(shape.prism.aspect, f"shape {name!r}: prism.aspect")
    _normalised(shape.polygon(shape.prism.aspect) if shape.parametric else shape.polygon, name)
    if shape.circumradius_range_m is not None:
        low, high = shape.circumradius_range_m
        if not CIRCUMRADIUS_BOUNDS_M[0] <= low <= high <= CIRCUMRADIUS_BOUNDS_M[1]:
            raise ValueError(
                f"shape {name!r}: circumradius_range_m {shape.circumradius_range_m} must be "
                f"ordered and inside {CIRCUMRADIUS_BOUNDS_M}"
            )
    _REGISTRY[name] = shape
    _unit.cache_clear()
    return shape


def unregister_shape(name: str) -> None:
    """Remove a shape (not one of the paper's); a model built with it keeps it."""
    if name in PAPER_SHAPES:
        raise ValueError(f"shape {name!r} is one of the paper's shapes and stays registered")
    if name not in _REGISTRY:
        raise ValueError(f"shape {name!r} is not registered: {', '.join(_REGISTRY)}")
    del _REGISTRY[name]
    _unit.cache_clear()


def shape_names() -> tuple[str, ...]:
    """Every registered shape, the paper's first, in the order they were registered."""
    return tuple(_REGISTRY)


def get_shape(name: str) -> Shape:
    """The registry entry of ``name``.

    Raises:
        ValueError: an unknown shape (the message lists the registered ones).
    """
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"shape {name!r} is not one of {', '.join(_REGISTRY)}") from None


@lru_cache(maxsize=256)
def _unit(name: str, aspect: float | None) -> np.ndarray:
    shape = get_shape(name)
    poly = _normalised(shape.polygon(aspect) if shape.parametric else shape.polygon, name)
    poly.setflags(write=False)
    return poly


def unit_polygon(name: str, aspect: float | None = None) -> np.ndarray:
    """The shape's top face at circumradius 1 (n, 2), counter-clockwise, centroid at 0
    (read-only). ``aspect``: a parametric shape's (None: its default)."""
    shape = get_shape(name)
    if aspect is None:
        aspect = shape.prism.aspect
    shape.check_aspect(aspect, f"shape {name!r}: aspect")
    return _unit(name, aspect)


# ------------------------------------------------------------------ the shapes shipped
for _shape in (
    # The paper's objects: a triangular prism, a cuboid and a pentagonal prism.
    Shape("triangle", regular_polygon(3), description="the paper's triangular prism"),
    Shape(
        "rectangle",
        _rectangle,
        PrismConfig(aspect=0.6),  # ours: short side / long side of the cuboid's top face
        aspect_bounds=(0.2, 1.0),
        description="the paper's cuboid: a rectangle, its long side along x",
    ),
    Shape("pentagon", regular_polygon(5), description="the paper's pentagonal prism"),
    # Ours, beyond the paper: a regular hexagon, and a kite that no circle passes through
    # (tip and tail on the x axis at 1 and 0.8, the sides at ±0.55: the diagonals' segments
    # 1 x 0.8 != 0.55², so its corners lie up to 4.9 px off any circle at 5 cm and 0.5 m).
    Shape("hexagon", regular_polygon(6), description="a regular hexagonal prism"),
    Shape(
        "kite",
        ((1.0, 0.0), (0.0, 0.55), (-0.8, 0.0), (0.0, -0.55)),
        description="a kite prism, not cyclic: its centroid is no circle's centre",
    ),
):
    register_shape(_shape)
del _shape
