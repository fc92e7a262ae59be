"""Configuration of the MuJoCo scene: arm, flange camera, suction cups, table, object, rendering.

Every default cites its source: the paper (``paper``), the project's brief (``design``), the
UR10 datasheet or ``ur_description`` (``UR``), MuJoCo Menagerie's UR10e model (``menagerie``), or
marks a choice of ours (``ours``). Frames: world z is up, the table top is the plane z = 0,
the robot base axis passes through the world origin and the workspace lies in front of it,
along +x (see :class:`TableConfig`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ebvs_gym.config import Config, ConfigError, bounds, choices
from ebvs_gym.sim.shapes import (
    CIRCUMRADIUS_BOUNDS_M,
    HEIGHT_BOUNDS_M,
    MASS_BOUNDS_KG,
    PAPER_SHAPES,
    PrismConfig,
    get_shape,
    shape_names,
)

__all__ = [
    "CIRCUMRADIUS_BOUNDS_M",
    "HEIGHT_BOUNDS_M",
    "MASS_BOUNDS_KG",
    "PAPER_SHAPES",
    "TWIST_AXES",
    "ArmConfig",
    "CameraMountConfig",
    "ClutterConfig",
    "GripperConfig",
    "InnerLoopConfig",
    "ObjectConfig",
    "PrismConfig",
    "RenderConfig",
    "SceneConfig",
    "TableConfig",
    "TextureConfig",
]

TWIST_AXES = ("vx", "vy", "vz", "wx", "wy", "wz")
DISTRACTOR_KINDS = ("prism", "cylinder", "sheet")
"""What a distractor can be: a prism of another registered shape, a can, a sheet of paper."""
"""Names of the camera-twist components, in the order of the twist vector."""

_RGBA = bounds(0.0, 1.0)


@dataclass(frozen=True)
class ArmConfig(Config):
    """The UR10 arm: masses, limits and joint servos (kinematics: standard DH, model.UR10_DH)."""

    link_masses_kg: tuple[float, ...] = field(
        default=(7.1, 12.7, 4.27, 2.0, 2.0, 0.365),  # UR: ur_description ur10 shoulder..wrist_3
        metadata=bounds(0.01, 100.0),
    )
    base_mass_kg: float = field(default=4.0, metadata=bounds(0.1, 100.0))  # UR: ur_description
    link_radii_m: tuple[float, ...] = field(
        default=(0.075, 0.06, 0.045, 0.045, 0.045, 0.045),  # ours: capsules the size of the links
        metadata=bounds(0.01, 0.2),
    )
    joint_lower_rad: tuple[float, ...] = field(
        default=(-2 * math.pi, -2 * math.pi, -math.pi, -2 * math.pi, -2 * math.pi, -2 * math.pi),
        metadata=bounds(-2 * math.pi, 2 * math.pi),  # UR: ±360°; menagerie: elbow ±180°
    )
    joint_upper_rad: tuple[float, ...] = field(
        default=(2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi),
        metadata=bounds(-2 * math.pi, 2 * math.pi),
    )
    joint_speed_limits_deg_s: tuple[float, ...] = field(
        default=(120.0, 120.0, 180.0, 180.0, 180.0, 180.0),  # UR10 datasheet, design
        metadata=bounds(1.0, 360.0),
    )
    torque_limits_nm: tuple[float, ...] = field(
        default=(330.0, 330.0, 150.0, 56.0, 56.0, 56.0),  # menagerie (UR max joint torques)
        metadata=bounds(1.0, 1000.0),
    )
    armature_kg_m2: float = field(default=0.1, metadata=bounds(0.0, 10.0))  # menagerie
    servo_bandwidth_hz: float = field(default=8.0, metadata=bounds(0.5, 30.0))  # ours
    servo_damping_ratio: float = field(default=1.0, metadata=bounds(0.1, 5.0))  # ours: critical
    base_height_m: float = field(default=0.3, metadata=bounds(0.0, 1.0))
    """Height of the base mounting plane above the table top (ours: a 0.3 m riser lets the
    tool-down arm reach ~1.2 m at the 0.5 m working height; on the table itself ~1.05 m)."""
    home_xy_m: tuple[float, float] = field(default=(0.7, 0.0), metadata=bounds(-2.0, 2.0))
    """Optical centre of the camera at the ``home`` keyframe, world xy (ours: the middle of the
    sampling region; the keyframe looks straight down from the working height)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in (
            "link_masses_kg",
            "link_radii_m",
            "joint_lower_rad",
            "joint_upper_rad",
            "joint_speed_limits_deg_s",
            "torque_limits_nm",
        ):
            if len(getattr(self, name)) != 6:
                raise ConfigError(f"ArmConfig.{name} needs 6 values (one per joint)")
        for i, (lo, hi) in enumerate(zip(self.joint_lower_rad, self.joint_upper_rad, strict=True)):
            if not lo < hi:
                raise ConfigError(f"ArmConfig joint {i}: joint_lower_rad must be < joint_upper_rad")


@dataclass(frozen=True)
class CameraMountConfig(Config):
    """The event camera at the flange (DAVIS240C) and its offset from the cups."""

    width: int = field(default=240, metadata=bounds(16, 4096))  # paper: DAVIS240C 240 x 180
    height: int = field(default=180, metadata=bounds(16, 4096))
    focal_length_px: float = field(default=243.0, metadata=bounds(10.0, 10000.0))
    """Design: 4.5 mm lens / 18.5 µm pixels ≈ 243 px; fovy = 2·atan(height / 2 / f)."""
    offset_from_cups_m: tuple[float, float, float] = field(
        default=(0.06, 0.0, -0.10), metadata=bounds(-0.5, 0.5)
    )
    """Optical centre minus the cups' centre (the centre of the two cup lips), in the flange
    frame (z along the tool axis, out of the flange). Ours: 6 cm along the flange's x; the
    optical centre 10 cm behind the lips keeps the cups out of view (design: the desired pixel
    of the cups' centre leaves the sensor close to contact)."""
    sensor_offset_m: tuple[float, float, float] = field(
        default=(0.0, 0.0, 0.0), metadata=bounds(-0.05, 0.05)
    )
    """A hand-eye calibration error (ours): the sensor's true optical centre minus the
    calibrated one, in the calibrated camera frame (OpenCV axes). The robot moves, and computes
    p_cc, with the calibrated frame (site ``camera_site``); the events come from the true one
    (camera ``event_camera``, site ``sensor_site``)."""
    sensor_tilt_deg: tuple[float, float] = field(default=(0.0, 0.0), metadata=bounds(-10.0, 10.0))
    """The true optical axis' tilt from the calibrated one (ours): a turn about the calibrated
    x axis, then about the turned y axis (degrees)."""


@dataclass(frozen=True)
class GripperConfig(Config):
    """Two vacuum cups on a bracket at the flange (ours: the paper's custom gripper is not
    specified beyond "two vacuum grippers")."""

    cup_spacing_m: float = field(default=0.04, metadata=bounds(0.01, 0.2))
    cup_radius_m: float = field(default=0.01, metadata=bounds(0.002, 0.05))
    cup_length_m: float = field(default=0.14, metadata=bounds(0.05, 0.5))
    """Flange face to the cup lips, along the tool axis."""
    adhesion_gain_n: float = field(default=10.0, metadata=bounds(0.0, 500.0))
    """Suction force of one cup at full command (MuJoCo adhesion actuator gain)."""
    mass_kg: float = field(default=0.4, metadata=bounds(0.0, 10.0))
    """Bracket, cups and camera together."""


@dataclass(frozen=True)
class TextureConfig(Config):
    """A grey texture on the table top and the floor (:mod:`ebvs_gym.sim.textures`).

    The moving camera sees it fire events everywhere; "none" (the default) keeps the plain
    matte table of v0 and v1, whose model has no texture at all.
    """

    kind: str = field(default="none", metadata=choices("none", "noise", "wood"))
    """"noise": a smoothed random pattern; "wood": a grain of bent parallel rings."""
    contrast: float = field(default=0.3, metadata=bounds(0.0, 0.9))
    """Michelson contrast of the image, (max - min) / (max + min) (ours: a worn workbench's
    grain; 0.3 spans a log intensity of ln(1.3 / 0.7) = 0.62, three 0.2 DVS thresholds)."""
    scale_m: float = field(default=0.005, metadata=bounds(0.0005, 0.2))
    """Feature scale on the table: the noise's smoothing standard deviation, the wood's ring
    spacing (ours: 5 mm, 2.4 px from the 0.5 m working height)."""
    tile_m: float = field(default=0.5, metadata=bounds(0.05, 4.0))
    """Side of the square the image covers; it repeats beyond, seamlessly (ours)."""
    texels: int = field(default=512, metadata=bounds(16, 4096))
    """Image side in texels (ours: 1 mm texels at the default tile, half a pixel at the
    working height)."""
    seed: int = field(default=0, metadata=bounds(0, 2**32 - 1))
    """Seed of the pattern, its own stream (nothing else draws from it)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.scale_m > self.tile_m / 2:
            raise ConfigError(
                f"TextureConfig.scale_m={self.scale_m} must be at most half of "
                f"tile_m={self.tile_m}: a tile holds at least two features"
            )


@dataclass(frozen=True)
class TableConfig(Config):
    """The table, the 1.2 m x 1.0 m workspace on it, and the region objects are sampled from.

    World frame: the table top is z = 0, the base axis is x = y = 0 and the workspace spans
    x in [near_edge, near_edge + depth], y in [-width / 2, width / 2].
    """

    workspace_depth_m: float = field(default=1.0, metadata=bounds(0.1, 3.0))  # paper: 1.2 x 1.0
    workspace_width_m: float = field(default=1.2, metadata=bounds(0.1, 3.0))
    workspace_near_edge_m: float = field(default=0.25, metadata=bounds(0.0, 2.0))
    """Distance of the workspace's near edge from the base axis (ours: clear of the base)."""
    margin_m: float = field(default=0.45, metadata=bounds(0.0, 2.0))
    """Table beyond every workspace edge (design: no table edge in view; ours: the footprint's
    half diagonal at 0.5 m, 0.31 m, plus the camera offset and yaw)."""
    sampling_region_m: tuple[float, float, float, float] = field(
        default=(0.33, 1.12, -0.52, 0.52), metadata=bounds(-3.0, 3.0)
    )
    """(x_min, x_max, y_min, y_max) of object centres: the workspace less a margin of the
    largest object's circumradius (0.08 m), cut to where the arm reaches tool-down (ours;
    design: shrink to the reachable part: tool-down, the arm misses the far corners, x > 1.18 m
    at |y| = 0.52, and 1.12 keeps 5 cm to spare)."""
    rgba: tuple[float, float, float, float] = field(default=(0.8, 0.8, 0.8, 1.0), metadata=_RGBA)
    """Light matte table (design: contrasting with dark objects)."""
    pedestal_radius_m: float = field(default=0.1, metadata=bounds(0.02, 0.5))
    texture: TextureConfig = TextureConfig()
    """The table top's and the floor's texture; none by default."""

    def __post_init__(self) -> None:
        super().__post_init__()
        x0, x1, y0, y1 = self.sampling_region_m
        ws = self.workspace_near_edge_m, self.workspace_near_edge_m + self.workspace_depth_m
        if not (ws[0] <= x0 < x1 <= ws[1]):
            raise ConfigError(
                f"TableConfig.sampling_region_m x range [{x0}, {x1}] must be non-empty and "
                f"inside the workspace's x range [{ws[0]}, {ws[1]}]"
            )
        half = self.workspace_width_m / 2
        if not (-half <= y0 < y1 <= half):
            raise ConfigError(
                f"TableConfig.sampling_region_m y range [{y0}, {y1}] must be non-empty and "
                f"inside the workspace's y range [{-half}, {half}]"
            )


@dataclass(frozen=True)
class ObjectConfig(Config):
    """The prism objects: one per registered shape (:mod:`ebvs_gym.sim.shapes`).

    In a mapping (YAML), each shape's defaults are a key of its name, laid over the registry's
    (``object: {kite: {mass_kg: 0.2}}``), beside the fields below; ``rectangle_aspect`` is
    v0's key for ``rectangle.aspect`` (it wins where both are given). In code,
    :meth:`prism` (or the attribute of the shape's name, ``config.object.triangle``) gives a
    shape's :class:`PrismConfig`, and :meth:`replace` takes shape names too.
    """

    prisms: tuple[tuple[str, PrismConfig], ...] = ()
    """The shapes whose defaults differ from the registry's, by name (sorted: a config has
    one spelling)."""
    default_shape: str = "rectangle"
    """The shape of a Scene before any reset: one of the registered shapes."""
    friction: float = field(default=1.0, metadata=bounds(0.1, 2.0))
    toppled_tilt_deg: float = field(default=20.0, metadata=bounds(1.0, 90.0))
    """PrismObject.toppled: the prism's axis tilts more than this from vertical (ours)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        names = shape_names()
        if self.default_shape not in names:
            raise ConfigError(
                f"ObjectConfig.default_shape={self.default_shape!r} is not one of "
                f"{', '.join(names)}"
            )
        prisms = {}
        for name, prism in self.prisms:
            if name not in names:
                raise ConfigError(
                    f"ObjectConfig.{name}: no such shape; registered: {', '.join(names)}"
                )
            if name in prisms:
                raise ConfigError(f"ObjectConfig.prisms names {name!r} twice")
            try:
                get_shape(name).check_aspect(prism.aspect, f"ObjectConfig.{name}.aspect")
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
            if prism != get_shape(name).prism:
                prisms[name] = prism
        object.__setattr__(self, "prisms", tuple(sorted(prisms.items())))

    def prism(self, shape: str) -> PrismConfig:
        """The defaults of ``shape`` (a registered shape's name).

        Raises:
            ValueError: an unknown shape.
        """
        entry = get_shape(shape)
        return dict(self.prisms).get(shape, entry.prism)

    @property
    def rectangle_aspect(self) -> float:
        """Short side / long side of the cuboid's top face (``rectangle.aspect``)."""
        return self.prism("rectangle").aspect

    def __getattr__(self, name: str) -> PrismConfig:
        # Only for names that are not attributes: a shape's defaults (config.object.kite).
        if name.startswith("_") or name == "prisms" or name not in shape_names():
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        return self.prism(name)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, _where: str = "") -> ObjectConfig:
        """Build from a mapping of the fields and of shape names; errors name the key."""
        where = _where or cls.__name__
        if not isinstance(data, Mapping):
            raise ConfigError(f"{where} must be a mapping, not {type(data).__name__}")
        names = shape_names()
        plain = ("default_shape", "friction", "toppled_tilt_deg")
        allowed = (*plain, *names, "rectangle_aspect")
        unknown = sorted(set(data) - set(allowed))
        if unknown:
            raise ConfigError(
                f"unknown key(s) {', '.join(map(repr, unknown))} in {where}; "
                f"allowed: {', '.join(sorted(allowed))}"
            )
        prisms = {}
        for name in names:
            if name not in data:
                continue
            value = data[name]
            if isinstance(value, Mapping):
                base = get_shape(name).prism.to_dict()
                value = PrismConfig.from_dict({**base, **value}, _where=f"{where}.{name}")
            elif not isinstance(value, PrismConfig):
                raise ConfigError(f"{where}.{name} must be a mapping, not {type(value).__name__}")
            prisms[name] = value
        if "rectangle_aspect" in data:  # v0's key
            aspect = data["rectangle_aspect"]
            if isinstance(aspect, bool) or not isinstance(aspect, (int, float)):
                raise ConfigError(f"{where}.rectangle_aspect must be a number, got {aspect!r}")
            try:
                get_shape("rectangle").check_aspect(float(aspect), f"{where}.rectangle_aspect")
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
            rectangle = prisms.get("rectangle", get_shape("rectangle").prism)
            prisms["rectangle"] = rectangle.replace(aspect=float(aspect))
        fields = {k: data[k] for k in plain if k in data}
        fields["prisms"] = tuple(prisms.items())
        return super().from_dict(fields, _where=where)

    def to_dict(self) -> dict[str, Any]:
        """Every registered shape's defaults by name, then the fields (YAML-serialisable)."""
        out: dict[str, Any] = {name: self.prism(name).to_dict() for name in shape_names()}
        out.update(
            default_shape=self.default_shape,
            friction=self.friction,
            toppled_tilt_deg=self.toppled_tilt_deg,
        )
        return out

    def replace(self, **changes: Any) -> ObjectConfig:
        """A copy with fields or shapes' defaults changed (``replace(kite=PrismConfig(...))``)."""
        shapes = {k: changes.pop(k) for k in list(changes) if k in shape_names()}
        if "rectangle_aspect" in changes:
            aspect = changes.pop("rectangle_aspect")
            shapes["rectangle"] = shapes.get("rectangle", self.prism("rectangle")).replace(
                aspect=aspect
            )
        if shapes:
            changes["prisms"] = tuple({**dict(self.prisms), **shapes}.items())
        return super().replace(**changes)


@dataclass(frozen=True)
class RenderConfig(Config):
    """Rendering options (design: no shadows, no specular, no headlight) and the light's
    flicker, which the event sensor applies to its frames (:mod:`ebvs_gym.envs.sensor`)."""

    msaa_samples: int = field(default=4, metadata=bounds(0, 16))  # design: 4x multisampling
    light_diffuse: float = field(default=0.7, metadata=bounds(0.0, 1.0))  # ours
    light_ambient: float = field(default=0.3, metadata=bounds(0.0, 1.0))  # ours
    znear_m: float = field(default=0.01, metadata=bounds(0.001, 0.1))  # ours: near clip plane
    flicker_hz: float = field(default=100.0, metadata=bounds(1.0, 10_000.0))
    """Frequency of the light's intensity modulation (design: mains lighting at 50 Hz
    flickers at 100 Hz, twice the mains frequency)."""
    flicker_depth: float = field(default=0.0, metadata=bounds(0.0, 0.5))
    """How deep the light dims, m(t) = 1 - depth (1 - cos 2 pi f t) / 2; 0 (the default): a
    steady light."""


@dataclass(frozen=True)
class InnerLoopConfig(Config):
    """Resolved-rate control: camera twist -> joint velocities (the paper's second loop)."""

    rate_hz: float = field(default=125.0, metadata=bounds(10.0, 2000.0))
    """How often the stored twist is re-resolved on the current Jacobian (ours: the UR CB3
    controller's 125 Hz); rounded to a whole number of physics substeps."""
    locked_axes: tuple[str, ...] = field(default=("wx", "wy"), metadata=choices(*TWIST_AXES))
    """Twist components held by feedback instead of commanded (paper: the tool axis stays
    vertical; design: action (vx, vy, vz, wz)). Commanded values of locked axes are ignored."""
    lock_gain_per_s: float = field(default=10.0, metadata=bounds(0.0, 100.0))  # ours
    dls_damping: float = field(default=0.01, metadata=bounds(0.0, 1.0))  # ours
    joint_limit_margin_rad: float = field(default=0.02, metadata=bounds(0.0, 0.5))  # ours
    limit_horizon_s: float = field(default=0.1, metadata=bounds(0.001, 2.0))
    """q̇ is scaled so that no joint passes its limit (less the margin) within this time."""
    max_tracking_error_rad: float = field(default=0.01, metadata=bounds(0.001, 1.0))
    """Anti-windup: the servo target stays this close to the joint, which bounds the force of
    pushing into the table or the object (ours; free motion lags far less than this)."""

    def __post_init__(self) -> None:
        super().__post_init__()
        if len(set(self.locked_axes)) != len(self.locked_axes):
            raise ConfigError(f"InnerLoopConfig.locked_axes has repeats: {self.locked_axes}")


@dataclass(frozen=True)
class ClutterConfig(Config):
    """Distractors beside the object (issue 26's ``clutter``; ours throughout): a fixed number
    of slots in the model, of which each reset fills a drawn count, the rest parked hidden.

    A distractor is a prism of a registered shape other than the target's (its mesh compiled
    at ``prism_circumradius_m`` x ``prism_height_m``), a can (a cylinder) or a sheet of paper
    (a thin box); its footprint's circumscribed circle keeps ``min_gap_m`` from the object's
    and every other distractor's, its centre in the sampling region.
    """

    slots: int = field(default=0, metadata=bounds(0, 8))
    """Distractor bodies in the model; 0: none (the model of a plain scene)."""
    count_range: tuple[int, int] = field(default=(2, 4), metadata=bounds(0, 8))
    """How many a reset places, drawn uniformly (both ends included; at most ``slots``)."""
    kinds: tuple[str, ...] = field(default=DISTRACTOR_KINDS, metadata=choices(*DISTRACTOR_KINDS))
    """The kinds drawn from, uniformly."""
    min_gap_m: float = field(default=0.04, metadata=bounds(0.0, 0.5))
    """Least distance between two footprints' circumscribed circles (the cups' 2 cm lips
    descend beside the target without touching a neighbour)."""
    prism_circumradius_m: float = field(default=0.06, metadata=bounds(*CIRCUMRADIUS_BOUNDS_M))
    prism_height_m: float = field(default=0.04, metadata=bounds(*HEIGHT_BOUNDS_M))
    cylinder_radius_range_m: tuple[float, float] = field(
        default=(0.03, 0.045), metadata=bounds(0.01, 0.15)
    )
    """A can's radius: a tuna can to a food can."""
    cylinder_height_range_m: tuple[float, float] = field(
        default=(0.04, 0.08), metadata=bounds(0.01, 0.15)
    )
    """Not much taller than the objects: the camera passes over them at the working height."""
    sheet_size_range_m: tuple[float, float] = field(
        default=(0.06, 0.12), metadata=bounds(0.02, 0.3)
    )
    """Each side of a sheet, drawn apart (a note to a half A5 page)."""
    sheet_thickness_m: float = field(default=0.002, metadata=bounds(0.0005, 0.01))
    mass_kg: float = field(default=0.2, metadata=bounds(*MASS_BOUNDS_KG))
    """Every distractor's mass (a sheet's too: it only has to rest)."""
    rgba: tuple[float, float, float, float] = field(default=(0.12, 0.12, 0.12, 1.0), metadata=_RGBA)
    """Prisms and cans: as dark as the objects, so their edges fire as strongly."""
    sheet_rgba: tuple[float, float, float, float] = field(
        default=(0.97, 0.97, 0.97, 1.0), metadata=_RGBA
    )
    """White paper on the light table: weaker edges of the other polarity."""

    def __post_init__(self) -> None:
        super().__post_init__()
        low, high = self.count_range
        if self.slots and not 1 <= low <= high <= self.slots:
            raise ConfigError(
                f"ClutterConfig.count_range={list(self.count_range)} must satisfy "
                f"1 <= low <= high <= slots ({self.slots})"
            )
        if not self.kinds or len(set(self.kinds)) != len(self.kinds):
            raise ConfigError(
                f"ClutterConfig.kinds={list(self.kinds)} must be distinct names from "
                f"{', '.join(DISTRACTOR_KINDS)}"
            )
        for name in ("cylinder_radius_range_m", "cylinder_height_range_m", "sheet_size_range_m"):
            low_v, high_v = getattr(self, name)
            if low_v > high_v:
                raise ConfigError(f"ClutterConfig.{name}: the low end exceeds the high end")

    @property
    def enabled(self) -> bool:
        """The model holds distractors."""
        return self.slots > 0


@dataclass(frozen=True)
class SceneConfig(Config):
    """Everything the MuJoCo scene is built from."""

    arm: ArmConfig = ArmConfig()
    camera: CameraMountConfig = CameraMountConfig()
    gripper: GripperConfig = GripperConfig()
    table: TableConfig = TableConfig()
    object: ObjectConfig = ObjectConfig()
    render: RenderConfig = RenderConfig()
    inner_loop: InnerLoopConfig = InnerLoopConfig()
    physics_timestep_s: float = field(default=0.002, metadata=bounds(1e-4, 0.002))  # 2 ms at most
    working_height_m: float = field(default=0.5, metadata=bounds(0.1, 1.5))
    """Optical centre above the table top at the home keyframe (ours, design: ~0.5 m)."""
    clutter: ClutterConfig = ClutterConfig()
    """Distractors beside the object (off: no slots)."""
