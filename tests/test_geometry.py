"""The controller's servo geometry against poses: the view's centre, depths, frames, actions.

Expected values come from rotation matrices built here (a top-down camera of yaw psi has the
axes x = (cos psi, sin psi, 0), y = (sin psi, -cos psi, 0), z = (0, 0, -1) in the world) or
from the MuJoCo scene's own poses, never from the geometry under test.
"""

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from ebvs_gym.policies import ServoGeometry

from ebvs_gym.envs.config import MIN_DEPTH_M, TaskConfig
from ebvs_gym.sim import Scene

# Asymmetric on purpose: every offset, scale and size differs from its neighbour.
GEOMETRY = ServoGeometry(
    focal_px=250.0,
    center_px=np.array([119.5, 89.5]),
    sensor_size=(240, 180),
    cups_offset_m=np.array([0.03, 0.06, 0.1]),
    cup_axis_image_angle=0.0,
    workspace_low=np.array([0.25, -0.6]),
    workspace_high=np.array([1.25, 0.6]),
    explore_region=(np.array([0.33, -0.52]), np.array([1.12, 0.52])),
    working_height_m=0.5,
    nominal_object_height_m=0.05,
    free_axes=("vx", "vy", "vz", "wz"),
    action_scales=np.array([0.15, 0.2, 0.1, 0.6]),
)
CENTRE, HALF = np.array([0.75, 0.0]), np.array([0.5, 0.6])  # of GEOMETRY's workspace, by hand


def _top_down(yaw: float) -> np.ndarray:
    """Camera-to-world rotation of a camera looking straight down with x at heading ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def _yaw_of(rotation: np.ndarray) -> float:
    return math.atan2(rotation[1, 0], rotation[0, 0])


def _obs(cups_xy, yaw: float, gripper_z: float = -0.2, centre=CENTRE, half=HALF) -> dict:
    x, y = (np.asarray(cups_xy) - centre) / half
    return {
        "gripper_x": x,
        "gripper_y": y,
        "gripper_z": gripper_z,
        "camera_yaw_sin": math.sin(yaw),
        "camera_yaw_cos": math.cos(yaw),
    }


# ---------------------------------------------------------------- where the camera looks
@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.2, 3.0])
def test_camera_xy_is_the_cups_centre_less_their_rotated_offset(yaw):
    cups = np.array([0.9, -0.2])
    expected = cups - (_top_down(yaw) @ GEOMETRY.cups_offset_m)[:2]
    np.testing.assert_allclose(GEOMETRY.camera_xy(_obs(cups, yaw)), expected, atol=1e-12)
    assert GEOMETRY.camera_yaw(_obs(cups, yaw)) == pytest.approx(yaw)


@pytest.fixture(scope="module")
def turned_scene() -> Scene:
    """The nominal scene with the last wrist joint turned 0.8 rad: the camera's yaw is not 0."""
    scene = Scene()
    scene.data.qpos[scene.model.joint("wrist_3_joint").qposadr[0]] += 0.8
    mujoco.mj_forward(scene.model, scene.data)
    return scene


def test_nominal_geometry_reads_the_scene_poses_back(turned_scene):
    """From the entries the env writes of this pose, the geometry of the nominal scene finds
    the camera's centre over the table and the depth of a nominal object's top face."""
    scene = turned_scene
    geometry = ServoGeometry.from_env_config()
    rotation, camera = scene.camera_pose()
    yaw = scene.camera_yaw()
    assert abs(math.sin(yaw)) > 0.5  # both axes mix
    np.testing.assert_allclose(rotation, _top_down(yaw), atol=1e-9)
    cups = scene.gripper.center()
    work = scene.workspace
    centre = np.array([(work.x_min + work.x_max) / 2, (work.y_min + work.y_max) / 2])
    half = np.array([(work.x_max - work.x_min) / 2, (work.y_max - work.y_min) / 2])
    obs = _obs(cups[:2], yaw, cups[2] / scene.config.working_height_m - 1.0, centre, half)
    np.testing.assert_allclose(geometry.gripper_xy(obs), cups[:2], atol=1e-12)
    np.testing.assert_allclose(geometry.camera_xy(obs), camera[:2], atol=1e-9)
    assert geometry.cups_height_m(obs) == pytest.approx(cups[2], abs=1e-12)
    top = TaskConfig().nominal_height_m  # a nominal object's top face over the table (z = 0)
    assert geometry.object_depth_m(obs) == pytest.approx(camera[2] - top, abs=1e-9)


# ---------------------------------------------------------------- heights and depths
def test_cups_height_and_object_depth_from_the_arm_entry():
    obs = _obs([0.9, -0.2], 0.0, gripper_z=-0.2)
    assert GEOMETRY.cups_height_m(obs) == pytest.approx(0.4)  # (1 - 0.2) x 0.5 m
    # camera 0.1 m over the cups, the object's top 0.05 m over the table
    assert GEOMETRY.object_depth_m(obs) == pytest.approx(0.4 + 0.1 - 0.05)
    obs["gripper_z"] = 0.5
    assert GEOMETRY.cups_height_m(obs) == pytest.approx(0.75)
    assert GEOMETRY.object_depth_m(obs) == pytest.approx(0.8)


def test_object_depth_is_floored_at_the_minimum_depth():
    tall = dataclasses.replace(GEOMETRY, nominal_object_height_m=0.09)
    obs = _obs([0.9, -0.2], 0.0, gripper_z=-1.0)  # cups on the table: camera 0.1 m up
    assert tall.object_depth_m(obs) == MIN_DEPTH_M == 0.05  # not 0.1 - 0.09
    obs["gripper_z"] = -0.9  # camera 0.15 m up: 0.06 m above the floor's reach
    assert tall.object_depth_m(obs) == pytest.approx(0.06)


def test_view_half_extent_per_sensor_axis():
    """Half of 240 x 180 px at f = 250 px seen from 0.45 m: 0.45 x 120 / 250, 0.45 x 90 / 250."""
    np.testing.assert_allclose(GEOMETRY.view_half_extent_m(0.45), [0.216, 0.162], rtol=1e-12)
    np.testing.assert_allclose(GEOMETRY.view_half_extent_m(0.9), [0.432, 0.324], rtol=1e-12)


# ---------------------------------------------------------------- frames
@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.2, 3.0])
def test_camera_twist_moves_the_camera_at_the_world_velocity(yaw):
    """The twist's linear part, turned into the world by the camera's rotation, is the world
    velocity asked for (with no vertical part); nothing turns."""
    world = np.array([0.03, -0.05])
    twist = GEOMETRY.camera_twist_from_world(world, _obs([0.9, -0.2], yaw))
    np.testing.assert_allclose(_top_down(yaw) @ twist[:3], [*world, 0.0], atol=1e-15)
    np.testing.assert_array_equal(twist[2:], 0.0)


def test_the_camera_axes_in_the_world_plane_are_the_scenes(turned_scene):
    """Rows of `camera_axes_xy`: the camera's x and y axes over the table, as the scene's own
    camera rotation has them; a vector goes between the frames and back unchanged."""
    scene = turned_scene
    rotation, _ = scene.camera_pose()
    yaw = scene.camera_yaw()
    axes = GEOMETRY.camera_axes_xy(_obs([0.9, -0.2], yaw))
    np.testing.assert_allclose(axes, rotation[:2, :2].T, atol=1e-9)
    vector = np.array([0.04, -0.013])
    np.testing.assert_allclose(axes.T @ (axes @ vector), vector, atol=1e-15)


@pytest.mark.parametrize("yaw", [0.3, -2.0])
def test_rotation_about_the_camera_axis_changes_the_world_yaw_by_minus_as_much(yaw):
    turn = 0.25
    after = _top_down(yaw) @ np.array(
        [[math.cos(turn), -math.sin(turn), 0.0], [math.sin(turn), math.cos(turn), 0.0], [0, 0, 1]]
    )
    change = _yaw_of(after) - _yaw_of(_top_down(yaw))
    assert ServoGeometry.yaw_change_for(turn) == pytest.approx(change)
    assert ServoGeometry.yaw_change_for(turn) == pytest.approx(-0.25)
    # the camera's wz that turns the world yaw at 0.4 rad/s, held 0.1 s
    wz = ServoGeometry.camera_wz_for_yaw_rate(0.4)
    step = wz * 0.1
    held = _top_down(yaw) @ np.array(
        [[math.cos(step), -math.sin(step), 0.0], [math.sin(step), math.cos(step), 0.0], [0, 0, 1]]
    )
    assert (_yaw_of(held) - _yaw_of(_top_down(yaw))) / 0.1 == pytest.approx(0.4)


# ---------------------------------------------------------------- actions
@pytest.mark.parametrize(("axis", "index"), [("vx", 0), ("vy", 1), ("vz", 2), ("wz", 5)])
def test_each_free_axis_lands_on_its_own_action_entry_scaled(axis, index):
    """One twist component at a time: it appears only at its free axis' position, over that
    axis' scale; the suction entry is last."""
    position = GEOMETRY.free_axes.index(axis)
    twist = np.zeros(6)
    twist[index] = 0.5 * GEOMETRY.action_scales[position]
    expected = np.zeros(5)
    expected[position], expected[4] = 0.5, -1.0
    np.testing.assert_allclose(GEOMETRY.action_from(twist, suction=False), expected)


def test_action_scales_each_axis_apart_and_clips_both_ends():
    twist = np.array([0.075, -0.1, 0.02, 0.0, 0.0, -0.3])  # half of each scale, or a fifth
    np.testing.assert_allclose(GEOMETRY.action_from(twist, True), [0.5, -0.5, 0.2, -0.5, 1.0])
    big = np.array([0.9, -3.0, -0.5, 0.0, 0.0, 2.5])
    np.testing.assert_array_equal(GEOMETRY.action_from(big, False), [1.0, -1.0, -1.0, 1.0, -1.0])
    edge = np.array([0.15, -0.2, 0.1, 0.0, 0.0, -0.6])  # exactly each scale
    np.testing.assert_allclose(GEOMETRY.action_from(edge, True), [1.0, -1.0, 1.0, -1.0, 1.0])


def test_suction_entry_is_plus_or_minus_one():
    assert GEOMETRY.action_from(np.zeros(6), True)[-1] == 1.0
    assert GEOMETRY.action_from(np.zeros(6), False)[-1] == -1.0


@pytest.mark.parametrize(("index", "name"), [(3, "wx"), (4, "wy")])
def test_a_twist_on_a_locked_axis_is_refused_and_named(index, name):
    twist = np.zeros(6)
    twist[index] = -0.01
    with pytest.raises(ValueError, match=rf"the twist uses locked axes \['{name}'\]"):
        GEOMETRY.action_from(twist, True)


def test_rounding_residue_on_a_locked_axis_is_accepted():
    """A locked axis at 1e-9 or below (a rounding residue) passes; the free ones are read."""
    twist = np.array([0.075, 0.0, 0.0, 1e-9, -1e-9, 0.0])
    np.testing.assert_allclose(GEOMETRY.action_from(twist, False), [0.5, 0.0, 0.0, 0.0, -1.0])


def test_planar_axes_lock_vz_and_give_a_shorter_action():
    planar = dataclasses.replace(
        GEOMETRY, free_axes=("vx", "vy", "wz"), action_scales=np.array([0.15, 0.2, 0.6])
    )
    twist = np.array([0.03, 0.04, 0.0, 0.0, 0.0, 0.12])
    np.testing.assert_allclose(planar.action_from(twist, True), [0.2, 0.2, 0.2, 1.0])
    with pytest.raises(ValueError, match=r"locked axes \['vz', 'wx'\]"):
        planar.action_from(np.array([0.0, 0.0, 0.05, 0.02, 0.0, 0.0]), True)


# ---------------------------------------------------------------- the features' pixels
@pytest.mark.parametrize(("entry", "corner"), [
    ((-1, -1), (0, 0)), ((1, -1), (240, 0)), ((1, 1), (240, 180)), ((-1, 1), (0, 180)),
])  # fmt: skip
def test_entries_of_plus_minus_one_are_the_sensor_corners(entry, corner):
    """Each corner of a 240 x 180 sensor: about the sensor's centre (120, 90) the entries +-1
    reach 0 and the full width or height; read about the principal point (119.5, 89.5) they
    land half a pixel lower on both axes."""
    entry, corner = np.array(entry, float), np.array(corner, float)
    np.testing.assert_allclose(GEOMETRY.pixels(entry), corner, atol=1e-12)
    np.testing.assert_allclose(GEOMETRY.pixels(entry, "principal_point"), corner - 0.5, atol=1e-12)
    # one axis at a time: half the entry moves a quarter of that axis' size only
    np.testing.assert_allclose(
        GEOMETRY.pixels(entry * [0.5, 0.0]), [120 + 60 * entry[0], 90.0], atol=1e-12
    )
    np.testing.assert_allclose(
        GEOMETRY.pixels(entry * [0.0, 0.5]), [120.0, 90 + 45 * entry[1]], atol=1e-12
    )


def test_an_unknown_pixel_origin_is_refused_by_name():
    with pytest.raises(ValueError, match=r"origin must be one of .*, not 'centre'"):
        GEOMETRY.pixels(np.zeros(2), "centre")


def test_a_scene_with_another_camera_mount_gives_its_offset_and_nominal_keeps_the_datasheet():
    """from_env_config reads the env's scene: a camera mounted 4 cm x 3 cm off the cups' axis and
    12 cm behind the lips puts the cups 0.05 m off the optical axis (in the image plane) and
    0.12 m down it. nominal() keeps the datasheet's mount (6 cm, 10 cm) whatever the scene, but
    the env's action and timing."""
    from ebvs_gym.envs.config import ActionConfig, EnvConfig
    from ebvs_gym.sim import SceneConfig

    scene = SceneConfig.from_dict({"camera": {"offset_from_cups_m": [0.04, 0.03, -0.12]}})
    config = EnvConfig(scene=scene, action=ActionConfig(reference="cups"), control_period_s=0.1)
    mounted = ServoGeometry.from_env_config(config)
    assert np.hypot(*mounted.cups_offset_m[:2]) == pytest.approx(0.05, abs=1e-12)
    assert mounted.cups_offset_m[2] == pytest.approx(0.12, abs=1e-12)
    nominal = ServoGeometry.nominal(config)
    assert np.hypot(*nominal.cups_offset_m[:2]) == pytest.approx(0.06, abs=1e-12)
    assert nominal.cups_offset_m[2] == pytest.approx(0.10, abs=1e-12)
    assert nominal.reference == mounted.reference == "cups"
    assert nominal.control_period_s == mounted.control_period_s == 0.1


def test_from_env_config_reads_every_setting_of_a_non_default_config():
    """Every field from its own setting, each set off its default so none can stand in for
    another: intrinsics from the camera, regions from the table, scales from the action."""
    from ebvs_gym.envs.config import ActionConfig, EnvConfig
    from ebvs_gym.sim import SceneConfig

    scene = SceneConfig.from_dict({
        "camera": {"width": 320, "height": 200, "focal_length_px": 300.0},
        "table": {"workspace_near_edge_m": 0.3, "workspace_depth_m": 0.9,
                  "workspace_width_m": 1.1, "sampling_region_m": [0.4, 1.0, -0.3, 0.45]},
    })  # fmt: skip
    action = ActionConfig(
        free_axes=("vx", "vy", "wz"), max_planar_speed_m_s=0.2, max_angular_speed_rad_s=0.9
    )
    task = TaskConfig(height_range_m=(0.04, 0.10))
    geometry = ServoGeometry.from_env_config(EnvConfig(scene=scene, action=action, task=task))
    assert geometry.focal_px == 300.0 and isinstance(geometry.focal_px, float)
    np.testing.assert_array_equal(geometry.center_px, [159.5, 99.5])  # (w - 1) / 2, (h - 1) / 2
    assert geometry.center_px.dtype == np.float64
    assert geometry.sensor_size == (320, 200)
    np.testing.assert_allclose(geometry.workspace_low, [0.3, -0.55], atol=1e-12)
    np.testing.assert_allclose(geometry.workspace_high, [1.2, 0.55], atol=1e-12)
    np.testing.assert_allclose(geometry.explore_region[0], [0.4, -0.3], atol=1e-12)
    np.testing.assert_allclose(geometry.explore_region[1], [1.0, 0.45], atol=1e-12)
    assert geometry.working_height_m == scene.working_height_m
    assert geometry.nominal_object_height_m == pytest.approx(0.07)  # the range's middle
    assert geometry.free_axes == ("vx", "vy", "wz")
    np.testing.assert_allclose(geometry.action_scales, [0.2, 0.2, 0.9])
    # The cups lie along the camera's x axis: the line through them is horizontal in the image.
    assert isinstance(geometry.cup_axis_image_angle, float)
    assert geometry.cup_axis_image_angle == pytest.approx(0.0, abs=1e-9)
    # nominal(): the datasheet's scene, the env's task and action.
    nominal = ServoGeometry.nominal(EnvConfig(scene=scene, action=action, task=task))
    assert nominal.sensor_size == (240, 180) and nominal.focal_px == 243.0
    assert nominal.nominal_object_height_m == pytest.approx(0.07)
    assert nominal.free_axes == ("vx", "vy", "wz")
