"""The MuJoCo model of the scene, built in code with :class:`mujoco.MjSpec` from a SceneConfig.

World frame: z up, the table top is z = 0, the UR10's base axis is the z axis and the arm
reaches along +x, where the workspace lies. Contents (names are the public handle; every joint,
actuator, site and camera is named, Menagerie style):

- ``base`` (static, on a pedestal ``base_height_m`` above the table) and the chain
  ``shoulder_link`` ... ``wrist_3_link``, ``flange`` following the UR10's standard DH parameters:
  body i is DH frame i-1 turned by the hinge ``*_joint`` about its z axis, so joint zero is DH
  zero. Links are capsules with the ur_description masses; every robot body has
  ``gravcomp=1`` (MuJoCo cancels its weight through ``qfrc_gravcomp``), and the joints are driven
  by the position servos ``shoulder_pan`` ... ``wrist_3``.
- at the flange: camera ``event_camera`` (MuJoCo axes) with site ``camera_site`` at its optical
  centre carrying the OpenCV axes (x right, y down, z along the optical axis, parallel to the
  tool axis), where the robot's calibration puts it; site ``sensor_site`` (OpenCV axes) is
  where the sensor really is: the same pose unless a hand-eye error is configured
  (``sensor_offset_m``, ``sensor_tilt_deg``), and ``event_camera`` sits there; the cup
  bodies ``cup_left`` / ``cup_right`` (at -x / +x of the camera frame)
  with their lips at the body origins, adhesion actuators ``suction_left`` / ``suction_right``,
  and site ``cups_center`` midway between the lips, with the camera's axes.
- ``table`` (a box whose top is z = 0), ``floor``, and the ``object`` body with a free joint and
  one convex mesh ``prism_<name>`` and geom ``object_<name>`` per registered shape
  (:mod:`ebvs_gym.sim.shapes`: ``object_triangle`` ...); the Scene hides all but the active
  one (group 5, alpha 0) and turns their collisions off; see :mod:`ebvs_gym.sim.scene`.
- with ``TableConfig.texture``, texture ``table_texture`` on the materials ``table`` and
  ``floor`` (the pedestal's is the table's); none by default.
- cameras ``event_camera`` and ``scene_view``; one directional light ``top_light`` without
  shadows; no headlight; every material has zero specular and shininess (design: a moving
  highlight fires events over a uniform table).
- with ``clutter.slots`` > 0 (else nothing of it): the bodies ``distractor_<i>``, each with a free
  joint and a geom per kind: ``distractor_<i>_prism_<shape>`` (mesh ``distractor_prism_<shape>``
  at the clutter's prism size), ``distractor_<i>_cylinder`` and ``distractor_<i>_sheet`` (a box),
  all hidden and parked, compensated for gravity, until :mod:`ebvs_gym.sim.distractors` places
  them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ebvs_gym.config import ConfigError
from ebvs_gym.sim.config import SceneConfig, TextureConfig
from ebvs_gym.sim.robot import solve_top_down_ik
from ebvs_gym.sim.shapes import get_shape, shape_names, unit_polygon
from ebvs_gym.sim.textures import texture_image

__all__ = [
    "ACTUATOR_NAMES",
    "CUP_NAMES",
    "DISTRACTOR_PARK_Z_M",
    "HIDDEN_GEOM_GROUP",
    "JOINT_NAMES",
    "LINK_NAMES",
    "REFERENCE_PRISM_HEIGHT",
    "UR10_DH",
    "WORLD_CONTACT_BITS",
    "BuiltModel",
    "DHParameters",
    "build_model",
    "camera_rotation_in_flange",
    "model_shapes",
    "prism_inertia",
    "prism_polygon",
    "sensor_tilt_rotation",
]


@dataclass(frozen=True)
class DHParameters:
    """Standard Denavit-Hartenberg table: T_i = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i)."""

    d_m: tuple[float, ...]
    a_m: tuple[float, ...]
    alpha_rad: tuple[float, ...]


UR10_DH = DHParameters(  # Universal Robots' DH parameters of the UR10 (design)
    d_m=(0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922),
    a_m=(0.0, -0.612, -0.5723, 0.0, 0.0, 0.0),
    alpha_rad=(math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0),
)

LINK_NAMES = (
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)
JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
ACTUATOR_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
CUP_NAMES = ("cup_left", "cup_right")

REFERENCE_PRISM_HEIGHT = 0.2
"""Height of the compiled unit-circumradius prism meshes; PrismObject.set scales them. Flat
(h << r), so the prism axis is MuJoCo's unique largest principal axis of the mesh."""

# Collision bits: robot geoms (contype 2, conaffinity 1) touch the table, floor and object
# (contype 1, conaffinity 1) but not each other: links are overlapping capsules at the joints.
_ROBOT_BITS = (2, 1)
WORLD_CONTACT_BITS = (1, 1)
"""(contype, conaffinity) of the table, floor and active object geoms."""
DISTRACTOR_PARK_Z_M = -2.0
"""Height of an unused distractor slot's body: under the floor, out of every view."""
HIDDEN_GEOM_GROUP = 5
"""Geom group of the inactive object shapes: hidden by mjvOption's default (groups 0-2 shown)."""
# Geom groups: 0 what the event camera looks at (table, object), 1 the cups (they may enter
# its view near contact), 2 the scenery it never sees (floor, pedestal, arm links, housing),
# which a renderer of the flange camera can skip: llvmpipe shades every hidden sample.
_CUP_GROUP = 1
SCENERY_GEOM_GROUP = 2
EVENT_CAMERA_GEOM_GROUPS = (0, _CUP_GROUP)
_SCENE_VIEW_EYE = (0.4, -2.6, 2.0)  # ours: an overview from the robot's right
_TEXTURE = "table_texture"
_TEXTURED = ("table", "floor")  # the materials that carry TableConfig.texture
_MATERIALS = {  # ours; geoms take their material's colour (a geom rgba would override it)
    "floor": (0.45, 0.45, 0.45, 1.0),
    "robot_blue": (0.49, 0.68, 0.8, 1.0),
    "robot_grey": (0.7, 0.7, 0.7, 1.0),
    "robot_dark": (0.1, 0.1, 0.1, 1.0),
}


def camera_rotation_in_flange() -> np.ndarray:
    """The OpenCV camera axes (columns) in the flange frame: z along the tool axis, y = -x_flange.

    The camera sits at +x_flange from the cups, so the cups lie towards +y (image bottom),
    along the axis with the narrower field of view, which keeps them out of view.
    """
    return np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def sensor_tilt_rotation(tilt_deg: tuple[float, float]) -> np.ndarray:
    """The true sensor axes (columns) in the calibrated camera frame: turned about x, then y."""
    a, b = np.radians(tilt_deg)
    about_x = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(a), -np.sin(a)], [0.0, np.sin(a), np.cos(a)]])
    about_y = np.array([[np.cos(b), 0.0, np.sin(b)], [0.0, 1.0, 0.0], [-np.sin(b), 0.0, np.cos(b)]])
    return about_x @ about_y


def prism_polygon(shape: str, circumradius_m: float, aspect: float | None = None) -> np.ndarray:
    """Counter-clockwise top-face vertices (n, 2) about the centroid (the registry's polygon).

    Args:
        shape: a registered shape (:mod:`ebvs_gym.sim.shapes`). The paper's: a vertex
            towards +x; the rectangle's long side along x.
        circumradius_m: centroid to the farthest vertex (the rectangle: half its diagonal).
        aspect: a parametric shape's (the rectangle's short side / long side); None: the
            registry's default. Ignored by shapes of fixed vertices (the regular polygons).

    Returns:
        float64 (n, 2).

    Raises:
        ValueError: an unknown shape, or an aspect out of the shape's bounds.
    """
    if not get_shape(shape).parametric:
        aspect = None
    return circumradius_m * unit_polygon(shape, aspect)


def prism_corners(polygon: np.ndarray, height_m: float) -> np.ndarray:
    """A prism's corners (2n, 3) in its own frame, centred: the top face's n, then the
    bottom face's (a centroid-centred polygon (n, 2) extruded by ``height_m``)."""
    half = height_m / 2
    return np.concatenate(
        [np.column_stack([polygon, np.full(len(polygon), z)]) for z in (half, -half)]
    )


def prism_inertia(polygon: np.ndarray, height_m: float, mass_kg: float) -> np.ndarray:
    """Inertia tensor (3, 3) about the centroid of a uniform prism with a centred polygon base.

    Args:
        polygon: (n, 2) counter-clockwise vertices, centroid at the origin.
        height_m: extrusion length along z.
        mass_kg: total mass.

    Returns:
        The 3 x 3 inertia tensor in the prism's frame (kg m²).
    """
    x, y = polygon[:, 0], polygon[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2
    s_yy = (cross * (y * y + y * yn + yn * yn)).sum() / 12  # ∫ y² dA
    s_xx = (cross * (x * x + x * xn + xn * xn)).sum() / 12  # ∫ x² dA
    s_xy = (cross * (x * yn + 2 * x * y + 2 * xn * yn + xn * y)).sum() / 24
    sigma = mass_kg / area  # mass per unit base area
    axial = mass_kg * height_m**2 / 12
    return np.array(
        [
            [sigma * s_yy + axial, -sigma * s_xy, 0.0],
            [-sigma * s_xy, sigma * s_xx + axial, 0.0],
            [0.0, 0.0, sigma * (s_xx + s_yy)],
        ]
    )


@dataclass(frozen=True)
class BuiltModel:
    """The compiled model and what was computed to build it."""

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    home_qpos: np.ndarray
    """Arm joint angles (6,) of the ``home`` keyframe."""
    servo_kp: np.ndarray
    servo_kv: np.ndarray
    shapes: tuple[str, ...] = ()
    """The shapes the model holds a mesh and geom of (the registry's when it was built)."""


def build_model(config: SceneConfig) -> BuiltModel:
    """Build and compile the scene; solve the ``home`` keyframe and the servo gains.

    The home pose is found by inverse kinematics on a first compile; the servo gains follow
    from the home mass matrix (kp = M_ii·ω², kv = 2ζ·M_ii·ω, ω = 2π·servo_bandwidth_hz), so every
    joint has the same bandwidth; then the spec is compiled again with both.

    Raises:
        ConfigError: the home pose is out of the arm's reach.
    """
    spec = _build_spec(config)
    model = spec.compile()
    data = mujoco.MjData(model)
    arm_qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in JOINT_NAMES])
    arm_dadr = np.array([model.jnt_dofadr[model.joint(n).id] for n in JOINT_NAMES])
    seed = np.array([0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0])
    target = np.array([*config.arm.home_xy_m, config.working_height_m])
    q_home, err = solve_top_down_ik(
        model, data, model.site("camera_site").id, target, 0.0, seed, arm_qadr, arm_dadr
    )
    if err > 1e-6:
        raise ConfigError(
            f"ArmConfig.home_xy_m={config.arm.home_xy_m} is out of reach tool-down at "
            f"working_height_m={config.working_height_m} (residual {err:.3g})"
        )
    data.qpos[arm_qadr] = q_home
    mujoco.mj_forward(model, data)
    mass_matrix = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass_matrix)
    m_ii = mass_matrix[arm_dadr, arm_dadr]
    omega = 2 * math.pi * config.arm.servo_bandwidth_hz
    kp = m_ii * omega**2
    kv = 2 * config.arm.servo_damping_ratio * m_ii * omega
    for name, kp_i, kv_i in zip(ACTUATOR_NAMES, kp, kv, strict=True):
        actuator = spec.actuator(name)
        actuator.gainprm[0] = kp_i
        actuator.biasprm[1] = -kp_i
        actuator.biasprm[2] = -kv_i
    qpos = model.qpos0.copy()
    qpos[arm_qadr] = q_home
    ctrl = np.zeros(model.nu)
    ctrl[:6] = q_home
    spec.add_key(name="home", qpos=qpos.tolist(), ctrl=ctrl.tolist())
    return BuiltModel(
        spec=spec,
        model=spec.compile(),
        home_qpos=q_home,
        servo_kp=kp,
        servo_kv=kv,
        shapes=model_shapes(model),
    )


def model_shapes(model: mujoco.MjModel) -> tuple[str, ...]:
    """The shapes a compiled model holds (its ``object_<name>`` geoms), in geom order."""
    body = model.body("object").id
    names = (model.geom(i).name for i in np.flatnonzero(model.geom_bodyid == body))
    return tuple(n.removeprefix("object_") for n in names if n.startswith("object_"))


def _quat_from_matrix(rotation: np.ndarray) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).ravel())
    return quat.tolist()


def _axis_angle_quat(axis: tuple[float, float, float], angle: float) -> list[float]:
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, dtype=float), angle)
    return quat.tolist()


def _material(spec: mujoco.MjSpec, name: str, rgba, texture: TextureConfig | None = None) -> None:
    # Zero specular and shininess: MuJoCo's default material is shiny (0.5), and a moving
    # highlight fires events all over a uniform surface.
    material = spec.add_material(
        name=name, rgba=list(rgba), specular=0.0, shininess=0.0, reflectance=0.0
    )
    if texture is not None and texture.kind != "none":
        # Repeated 1 / tile_m times per metre on every face, whatever the geom's size.
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = _TEXTURE
        material.texuniform = True
        material.texrepeat = [1.0 / texture.tile_m] * 2


def _texture(spec: mujoco.MjSpec, texture: TextureConfig) -> None:
    """Add the table's texture image (linear values: the frames are linear intensity)."""
    image = texture_image(texture)
    spec.add_texture(
        name=_TEXTURE,
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        colorspace=mujoco.mjtColorSpace.mjCOLORSPACE_LINEAR,
        width=image.shape[1],
        height=image.shape[0],
        nchannel=3,
        data=image.ravel(),
    )


def _build_spec(config: SceneConfig) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = "ebvs_ur10_scene"
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.option.timestep = config.physics_timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST  # implicit servo damping
    _visual(spec, config)
    texture = config.table.texture
    if texture.kind != "none":
        _texture(spec, texture)
    for name, rgba in (("table", config.table.rgba), *_MATERIALS.items()):
        _material(spec, name, rgba, texture if name in _TEXTURED else None)
    _world(spec, config)
    flange = _arm(spec, config)
    _tool(spec, config, flange)
    _object(spec, config)
    if config.clutter.enabled:  # nothing of it otherwise: the plain scene's model as it was
        _distractors(spec, config)
    return spec


def _visual(spec: mujoco.MjSpec, config: SceneConfig) -> None:
    vis = spec.visual
    vis.headlight.active = 0
    vis.headlight.ambient = [0.0, 0.0, 0.0]
    vis.headlight.diffuse = [0.0, 0.0, 0.0]
    vis.headlight.specular = [0.0, 0.0, 0.0]
    vis.quality.shadowsize = 0
    vis.quality.offsamples = config.render.msaa_samples
    vis.global_.offwidth = config.camera.width  # a small buffer renders much faster
    vis.global_.offheight = config.camera.height
    spec.stat.extent = 2.0  # fixed, so that the clip planes below are in metres / 2
    vis.map.znear = config.render.znear_m / spec.stat.extent
    vis.map.zfar = 20.0 / spec.stat.extent


def _workspace_centre(config: SceneConfig) -> np.ndarray:
    table = config.table
    return np.array([table.workspace_near_edge_m + table.workspace_depth_m / 2, 0.0, 0.0])


def _world(spec: mujoco.MjSpec, config: SceneConfig) -> None:
    table = config.table
    world = spec.worldbody
    thickness = 0.75  # a workbench down to the floor
    x0 = table.workspace_near_edge_m - table.margin_m
    x1 = table.workspace_near_edge_m + table.workspace_depth_m + table.margin_m
    half_y = table.workspace_width_m / 2 + table.margin_m
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[4.0, 4.0, 0.1],
        pos=[0.0, 0.0, -thickness],
        material="floor",
        group=SCENERY_GEOM_GROUP,
        contype=WORLD_CONTACT_BITS[0],
        conaffinity=WORLD_CONTACT_BITS[1],
    )
    world.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[(x1 - x0) / 2, half_y, thickness / 2],
        pos=[(x0 + x1) / 2, 0.0, -thickness / 2],
        material="table",
        contype=WORLD_CONTACT_BITS[0],
        conaffinity=WORLD_CONTACT_BITS[1],
    )
    if config.arm.base_height_m > 0:
        # Same matte colour as the table: seen from above it shows no edge against it.
        world.add_geom(
            name="pedestal",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[table.pedestal_radius_m, config.arm.base_height_m / 2, 0.0],
            pos=[0.0, 0.0, config.arm.base_height_m / 2],
            material="table",
            group=SCENERY_GEOM_GROUP,
            contype=WORLD_CONTACT_BITS[0],
            conaffinity=WORLD_CONTACT_BITS[1],
        )
    centre = _workspace_centre(config)
    world.add_light(
        name="top_light",
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        pos=[centre[0], 0.0, 3.0],
        dir=[0.0, 0.0, -1.0],
        castshadow=False,
        diffuse=[config.render.light_diffuse] * 3,
        ambient=[config.render.light_ambient] * 3,
        specular=[0.0, 0.0, 0.0],
    )
    eye = np.asarray(_SCENE_VIEW_EYE)
    forward = centre - eye
    forward /= np.linalg.norm(forward)
    x_axis = np.cross(forward, [0.0, 0.0, 1.0])
    x_axis /= np.linalg.norm(x_axis)
    y_axis = np.cross(-forward, x_axis)  # MuJoCo cameras look along -z with y up
    world.add_camera(
        name="scene_view",
        pos=eye.tolist(),
        quat=_quat_from_matrix(np.column_stack([x_axis, y_axis, -forward])),
        fovy=45.0,
    )


def _capsule(body, name: str, p0, p1, radius: float, mass: float, material: str) -> None:
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[*p0, *p1],
        size=[radius, 0.0, 0.0],
        mass=mass,
        material=material,
        group=SCENERY_GEOM_GROUP,
        contype=_ROBOT_BITS[0],
        conaffinity=_ROBOT_BITS[1],
    )


def _arm(spec: mujoco.MjSpec, config: SceneConfig):
    arm = config.arm
    dh = UR10_DH
    base = spec.worldbody.add_body(
        name="base",
        pos=[0.0, 0.0, arm.base_height_m],
        quat=_axis_angle_quat((0.0, 0.0, 1.0), math.pi),  # DH's arm reaches along -x: turn it
        mass=arm.base_mass_kg,
        inertia=[0.0061, 0.0061, 0.01125],  # ur_description
        explicitinertial=True,
    )
    base.add_geom(
        name="base_geom",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.09, 0.04, 0.0],
        pos=[0.0, 0.0, 0.04],
        material="robot_dark",
        group=SCENERY_GEOM_GROUP,
        contype=0,
        conaffinity=0,  # static on the pedestal: nothing to collide with
    )
    parent = base
    offsets = [((0.0, 0.0, 0.0), [1.0, 0.0, 0.0, 0.0])]  # body 1 sits at DH frame 0
    for i in range(6):
        offsets.append(
            ((dh.a_m[i], 0.0, dh.d_m[i]), _axis_angle_quat((1.0, 0.0, 0.0), dh.alpha_rad[i]))
        )
    # Link geometry in body i's frame (DH frame i-1 after the hinge), from joint to next joint.
    segments = [
        ((0.0, 0.0, 0.09), (0.0, 0.0, dh.d_m[0])),  # clear of the pedestal
        ((0.0, 0.0, 0.0), (dh.a_m[1], 0.0, 0.0)),
        ((0.0, 0.0, 0.0), (dh.a_m[2], 0.0, 0.0)),
        ((0.0, 0.0, 0.0), (0.0, 0.0, dh.d_m[3])),
        ((0.0, 0.0, 0.0), (0.0, 0.0, dh.d_m[4])),
        ((0.0, 0.0, 0.0), (0.0, 0.0, dh.d_m[5] - 0.02)),
    ]
    materials = ("robot_blue", "robot_grey", "robot_grey", "robot_blue", "robot_blue", "robot_dark")
    for i in range(6):
        pos, quat = offsets[i]
        body = parent.add_body(name=LINK_NAMES[i], pos=list(pos), quat=quat, gravcomp=1.0)
        body.add_joint(
            name=JOINT_NAMES[i],
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 0.0, 1.0],
            range=[arm.joint_lower_rad[i], arm.joint_upper_rad[i]],
            armature=arm.armature_kg_m2,
        )
        p0, p1 = segments[i]
        _capsule(
            body,
            f"{LINK_NAMES[i]}_geom",
            p0,
            p1,
            arm.link_radii_m[i],
            arm.link_masses_kg[i],
            materials[i],
        )
        spec.add_actuator(
            name=ACTUATOR_NAMES[i],
            target=JOINT_NAMES[i],
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[1.0] + [0.0] * 9,  # kp, kv: set by build_model from the home mass matrix
            biasprm=[0.0, -1.0, 0.0] + [0.0] * 7,
            forcerange=[-arm.torque_limits_nm[i], arm.torque_limits_nm[i]],
            forcelimited=True,
            ctrllimited=False,  # the inner loop clamps the target to the joint range
        )
        parent = body
    pos, quat = offsets[6]
    return parent.add_body(name="flange", pos=list(pos), quat=quat, gravcomp=1.0)


def _tool(spec: mujoco.MjSpec, config: SceneConfig, flange) -> None:
    grip, cam = config.gripper, config.camera
    cups_centre = np.array([0.0, 0.0, grip.cup_length_m])
    camera_pos = cups_centre + np.asarray(cam.offset_from_cups_m)
    if camera_pos[2] <= 0.01:
        raise ConfigError(
            "CameraMountConfig.offset_from_cups_m puts the optical centre at the flange or behind "
            f"it ({camera_pos[2]:.3f} m along the tool axis); it must lie below the flange face"
        )
    r_cv = camera_rotation_in_flange()
    plate_x = sorted((min(0.0, camera_pos[0]) - 0.03, max(0.0, camera_pos[0]) + 0.03))
    plate_y = max(grip.cup_spacing_m / 2 + grip.cup_radius_m, abs(camera_pos[1]) + 0.03)
    flange.add_geom(
        name="gripper_plate",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[(plate_x[1] - plate_x[0]) / 2, plate_y, 0.008],
        pos=[(plate_x[0] + plate_x[1]) / 2, 0.0, 0.008],
        mass=grip.mass_kg,
        material="robot_dark",
        group=SCENERY_GEOM_GROUP,
        contype=_ROBOT_BITS[0],
        conaffinity=_ROBOT_BITS[1],
    )
    housing_depth = camera_pos[2] - 0.005 - 0.016  # from the plate to 5 mm behind the lens
    if housing_depth > 0:
        flange.add_geom(
            name="camera_housing",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.02, 0.02, housing_depth / 2],
            pos=[camera_pos[0], camera_pos[1], 0.016 + housing_depth / 2],
            mass=0.0,
            material="robot_dark",
            group=SCENERY_GEOM_GROUP,
            contype=_ROBOT_BITS[0],
            conaffinity=_ROBOT_BITS[1],
        )
    flange.add_site(name="camera_site", pos=camera_pos.tolist(), quat=_quat_from_matrix(r_cv))
    flange.add_site(name="cups_center", pos=cups_centre.tolist(), quat=_quat_from_matrix(r_cv))
    # The sensor where it really is: the calibrated frame, off by the hand-eye error.
    sensor_pos = camera_pos + r_cv @ np.asarray(cam.sensor_offset_m)
    r_sensor = r_cv @ sensor_tilt_rotation(cam.sensor_tilt_deg)
    flange.add_site(name="sensor_site", pos=sensor_pos.tolist(), quat=_quat_from_matrix(r_sensor))
    flange.add_camera(
        name="event_camera",
        pos=sensor_pos.tolist(),
        quat=_quat_from_matrix(r_sensor @ np.diag([1.0, -1.0, -1.0])),  # MuJoCo: -z forward, y up
        fovy=math.degrees(2 * math.atan(cam.height / 2 / cam.focal_length_px)),
    )
    lip_half_height = 0.005
    for name, side in zip(CUP_NAMES, (-1.0, 1.0), strict=True):
        # Cups along the camera's x axis (= the flange's y axis): "left" is image-left.
        lip = cups_centre + side * grip.cup_spacing_m / 2 * r_cv[:, 0]
        flange.add_geom(
            name=f"{name}_stem",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[*lip[:2], 0.016, *lip[:2], lip[2] - 2 * lip_half_height],
            size=[0.006, 0.0, 0.0],
            mass=0.0,
            material="robot_grey",
            group=_CUP_GROUP,
            contype=_ROBOT_BITS[0],
            conaffinity=_ROBOT_BITS[1],
        )
        cup = flange.add_body(name=name, pos=lip.tolist(), gravcomp=1.0)
        cup.add_geom(
            name=f"{name}_geom",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[grip.cup_radius_m, lip_half_height, 0.0],
            pos=[0.0, 0.0, -lip_half_height],
            mass=0.0,
            density=0.0,
            material="robot_dark",
            group=_CUP_GROUP,
            contype=_ROBOT_BITS[0],
            conaffinity=_ROBOT_BITS[1],
        )
        cup.add_site(name=f"{name}_site", pos=[0.0, 0.0, 0.0])
        actuator = spec.add_actuator(
            name=name.replace("cup", "suction"),
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_BODY,
        )
        actuator.set_to_adhesion(grip.adhesion_gain_n)
        actuator.ctrlrange = [0.0, 1.0]
        actuator.ctrllimited = True


def _prism_mesh(shape: str, aspect: float | None) -> tuple[list, list, list, list]:
    """Unit-circumradius prism of REFERENCE_PRISM_HEIGHT centred on its centroid, with one
    normal per face so side faces shade flat (MuJoCo would smooth shared-vertex normals)."""
    poly = prism_polygon(shape, 1.0, aspect)
    n = len(poly)
    half = REFERENCE_PRISM_HEIGHT / 2
    verts = np.vstack(
        [np.column_stack([poly, -half * np.ones(n)]), np.column_stack([poly, half * np.ones(n)])]
    )
    normals = [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]
    faces, face_normals = [], []
    for i in range(1, n - 1):  # fans: bottom (facing -z) and top (facing +z)
        faces += [0, i + 1, i, n, n + i, n + i + 1]
        face_normals += [0, 0, 0, 1, 1, 1]
    for i in range(n):
        j = (i + 1) % n
        edge = poly[j] - poly[i]
        normals.append([edge[1] / np.hypot(*edge), -edge[0] / np.hypot(*edge), 0.0])
        k = len(normals) - 1
        faces += [i, j, n + j, i, n + j, n + i]
        face_normals += [k] * 6
    return verts.ravel().tolist(), faces, np.ravel(normals).tolist(), face_normals


def _add_prism_mesh(
    spec: mujoco.MjSpec,
    name: str,
    shape: str,
    aspect: float | None,
    scale: list[float] | None = None,
) -> None:
    """The mesh ``name`` of a unit ``shape`` prism (`_prism_mesh`), scaled by ``scale``."""
    verts, faces, normals, face_normals = _prism_mesh(shape, aspect)
    mesh = spec.add_mesh(
        name=name, uservert=verts, userface=faces, usernormal=normals, userfacenormal=face_normals
    )
    if scale is not None:
        mesh.scale = scale


def _object(spec: mujoco.MjSpec, config: SceneConfig) -> None:
    obj = config.object
    start = np.array([*config.arm.home_xy_m, obj.prism(obj.default_shape).height_m / 2])
    body = spec.worldbody.add_body(name="object", pos=start.tolist())
    body.add_freejoint(name="object_freejoint")
    for shape in shape_names():
        _add_prism_mesh(spec, f"prism_{shape}", shape, obj.prism(shape).aspect)
        _material(spec, f"object_{shape}", obj.prism(shape).rgba)
        body.add_geom(
            name=f"object_{shape}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"prism_{shape}",
            material=f"object_{shape}",
            rgba=list(obj.prism(shape).rgba),
            friction=[obj.friction, 0.005, 0.0001],
            group=HIDDEN_GEOM_GROUP,  # PrismObject.set shows the active shape
            # Compiled colliding, so MuJoCo builds the hull graph and the face polygons of
            # multi-point contacts; PrismObject.set disables all but the active shape.
            contype=WORLD_CONTACT_BITS[0],
            conaffinity=WORLD_CONTACT_BITS[1],
        )


def distractor_geom_keys() -> tuple[str, ...]:
    """The geom keys of a distractor slot (``distractor_<i>_<key>``), in geom order: a prism
    per registered shape, the can, the sheet."""
    return (*(f"prism_{shape}" for shape in shape_names()), "cylinder", "sheet")


def _distractors(spec: mujoco.MjSpec, config: SceneConfig) -> None:
    """The clutter's slots: free bodies, parked hidden (see the module docstring)."""
    clutter = config.clutter
    _material(spec, "distractor", clutter.rgba)
    _material(spec, "distractor_sheet", clutter.sheet_rgba)
    scale = [clutter.prism_circumradius_m] * 2 + [clutter.prism_height_m / REFERENCE_PRISM_HEIGHT]
    for shape in shape_names():
        aspect = config.object.prism(shape).aspect
        _add_prism_mesh(spec, f"distractor_prism_{shape}", shape, aspect, scale)
    radius, height = clutter.cylinder_radius_range_m[1], clutter.cylinder_height_range_m[1]
    side = clutter.sheet_size_range_m[1]
    shapes = {  # compiled at the largest; Distractors.place sets each placed one's size
        "cylinder": (mujoco.mjtGeom.mjGEOM_CYLINDER, [radius, height / 2, 0.0]),
        "sheet": (mujoco.mjtGeom.mjGEOM_BOX, [side / 2, side / 2, clutter.sheet_thickness_m / 2]),
    }
    for i in range(clutter.slots):
        body = spec.worldbody.add_body(
            name=f"distractor_{i}",
            pos=[0.0, 0.0, DISTRACTOR_PARK_Z_M],
            gravcomp=1.0,  # parked: it floats; Distractors.place lets a placed one rest
            mass=clutter.mass_kg,
            inertia=[1e-4, 1e-4, 1e-4],  # Distractors.place sets the placed kind's
            explicitinertial=True,
        )
        body.add_freejoint(name=f"distractor_{i}_freejoint")
        for key in distractor_geom_keys():
            common = dict(
                name=f"distractor_{i}_{key}",
                material="distractor_sheet" if key == "sheet" else "distractor",
                rgba=list(clutter.sheet_rgba if key == "sheet" else clutter.rgba),
                friction=[config.object.friction, 0.005, 0.0001],
                group=HIDDEN_GEOM_GROUP,
                # Compiled colliding, as the object's (the hull graph); Distractors parks them.
                contype=WORLD_CONTACT_BITS[0],
                conaffinity=WORLD_CONTACT_BITS[1],
            )
            if key.startswith("prism_"):
                body.add_geom(
                    type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"distractor_{key}", **common
                )
            else:
                kind, size = shapes[key]
                body.add_geom(type=kind, size=size, **common)
