"""The MuJoCo scene and its parts: model contents, the arm under twists, suction and the
gripper, reach, the object and its geometry, the camera's queries."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from ebvs_gym.config import ConfigError
from ebvs_gym.sim import PAPER_SHAPES, Scene, SceneConfig
from ebvs_gym.sim.gripper import _touching
from ebvs_gym.sim.model import ACTUATOR_NAMES, JOINT_NAMES, _build_spec
from ebvs_gym.sim.robot import rotation_vector, yaw_error


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def _tilt_deg(rotation_wc: np.ndarray) -> float:
    return math.degrees(math.acos(np.clip(-rotation_wc[2, 2], -1.0, 1.0)))


def _servo_to(scene: Scene, target: np.ndarray, yaw: float, reference: str, t_max: float = 8.0):
    """Proportional twist servo of the reference point to a top-down pose; returns the error."""
    while scene.time_s < t_max:
        rotation, centre = scene.camera_pose()
        point = centre if reference == "camera" else scene.gripper.center()
        error = target - point
        v = rotation.T @ (4.0 * error)
        v *= min(1.0, 0.3 / max(np.linalg.norm(v), 1e-12))
        wz = float(
            np.clip(4.0 * yaw_error(rotation, np.array([np.cos(yaw), np.sin(yaw), 0])), -0.6, 0.6)
        )
        scene.arm.command_twist([*v, 0.0, 0.0, wz], reference)
        scene.step(10)
        if np.linalg.norm(error) < 2e-4 and abs(wz) < 1e-3:
            break
    point = scene.camera_pose()[1] if reference == "camera" else scene.gripper.center()
    return np.linalg.norm(target - point), _tilt_deg(scene.camera_pose()[0])


# ---------------------------------------------------------------- the model
def test_model_names_and_home_keyframe(scene: Scene) -> None:
    model = scene.model
    for name in JOINT_NAMES:
        assert model.joint(name).type == mujoco.mjtJoint.mjJNT_HINGE
    for name in (*ACTUATOR_NAMES, "suction_left", "suction_right"):
        model.actuator(name)
    for name in ("camera_site", "cups_center", "cup_left_site", "cup_right_site"):
        model.site(name)
    assert model.cam("event_camera").id >= 0 and model.cam("scene_view").id >= 0
    assert model.key("home").id == 0
    cam = scene.config.camera
    assert model.cam_fovy[model.cam("event_camera").id] == pytest.approx(
        math.degrees(2 * math.atan(cam.height / 2 / cam.focal_length_px))
    )
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (cam.width, cam.height)
    assert model.vis.quality.offsamples == 4 and model.vis.quality.shadowsize == 0
    assert model.vis.headlight.active == 0
    assert not model.light_castshadow.any()
    assert np.all(model.mat_specular == 0) and np.all(model.mat_shininess == 0)
    scene.reset()
    rotation, centre = scene.camera_pose()
    assert scene.camera_height_m() == pytest.approx(scene.config.working_height_m, abs=1e-9)
    np.testing.assert_allclose(centre[:2], scene.config.arm.home_xy_m, atol=1e-9)
    assert _tilt_deg(rotation) < 1e-6
    np.testing.assert_allclose(scene.data.qpos[scene.arm.qpos_adr], model.key_qpos[0, :6])


def test_link_masses_follow_ur_description(scene: Scene) -> None:
    masses = [
        scene.model.body_mass[scene.model.body(n).id]
        for n in (
            "shoulder_link",
            "upper_arm_link",
            "forearm_link",
            "wrist_1_link",
            "wrist_2_link",
            "wrist_3_link",
        )
    ]
    np.testing.assert_allclose(masses, scene.config.arm.link_masses_kg)
    assert scene.model.opt.timestep <= 0.002


def test_random_twists_for_one_second_raise_no_warning(scene: Scene) -> None:
    scene.reset()
    scene.gripper.set_suction(True)
    rng = np.random.default_rng(0)
    for _ in range(50):
        scene.arm.command_twist(rng.uniform(-1, 1, 6) * [0.15, 0.15, 0.1, 0.6, 0.6, 0.6])
        scene.step(10)
    assert scene.time_s == pytest.approx(1.0)
    assert [w.number for w in scene.data.warning] == [0] * len(scene.data.warning)
    assert scene.warning_counts() == {}


# ---------------------------------------------------------------- motion
@pytest.mark.parametrize(
    ("axis", "speed", "reference"),
    [
        (0, 0.1, "camera"),
        (1, -0.1, "camera"),
        (2, -0.08, "camera"),
        (0, 0.1, "cups"),
        (5, 0.5, "cups"),
    ],
)
def test_twist_moves_the_reference_at_the_commanded_speed(scene, axis, speed, reference) -> None:
    scene.reset()
    twist = np.zeros(6)
    twist[axis] = speed
    for k in range(10):  # 0.2 s ramp
        scene.arm.command_twist(twist * (k + 1) / 10, reference)
        scene.step(10)
    r0, _ = scene.camera_pose()
    p0 = scene.camera_pose()[1] if reference == "camera" else scene.gripper.center()
    t0 = scene.time_s
    for _ in range(50):
        scene.arm.command_twist(twist, reference)
        scene.step(10)
    r1, _ = scene.camera_pose()
    p1 = scene.camera_pose()[1] if reference == "camera" else scene.gripper.center()
    motion = np.concatenate([r0.T @ (p1 - p0), r0.T @ rotation_vector(r1 @ r0.T)])
    motion /= scene.time_s - t0
    assert motion[axis] == pytest.approx(speed, rel=0.05)
    others = np.delete(np.arange(6), axis)
    drift = motion[others] * (scene.time_s - t0)
    assert np.all(np.abs(drift[others < 3]) < 1e-3)  # metres, over the measured second
    assert np.all(np.degrees(np.abs(drift[others >= 3])) < 0.5)
    assert _tilt_deg(r1) < 0.5
    np.testing.assert_allclose(scene.camera_twist(reference)[axis], speed, rtol=0.05)


@pytest.mark.parametrize("shape", PAPER_SHAPES)
def test_suction_lifts_only_when_both_cups_touch(scene: Scene, shape: str) -> None:
    prism = scene.config.object.prism(shape)
    for offset, expect_lift in ((0.0, True), (None, False)):
        scene.reset()
        rotation, _ = scene.camera_pose()
        if offset is None:  # the right cup fully beyond the polygon, along the cup line
            reach = float(np.max(prism_extent_along_x(scene, shape, prism.circumradius_m)))
            offset = (
                reach
                + scene.config.gripper.cup_radius_m
                + 0.005
                - (scene.config.gripper.cup_spacing_m / 2)
            )
        xy = scene.gripper.center()[:2] - rotation[:2, 0] * offset
        scene.object.set(shape, prism.circumradius_m, prism.height_m, xy, 0.0)
        while scene.time_s < 4.0:
            gap = scene.gripper.center()[2] - prism.height_m
            scene.arm.command_twist([0.0, 0.0, 0.25 if gap > 0.02 else 0.03, 0, 0, 0], "cups")
            scene.step(10)
            if all(scene.gripper.contacts()) or (any(scene.gripper.contacts()) and gap < -0.003):
                break
        assert all(scene.gripper.contacts()) == expect_lift
        scene.arm.command_twist(np.zeros(6), "cups")
        scene.gripper.set_suction(True)
        scene.step(25)
        z0 = scene.object.pose()[0][2]
        for _ in range(50):
            # −z: up (the optical axis points down)
            scene.arm.command_twist([0.0, 0.0, -0.05, 0, 0, 0], "cups")
            scene.step(10)
        lift = scene.object.pose()[0][2] - z0
        if expect_lift:
            assert lift > 0.04 and scene.gripper.attached() and not scene.object.toppled()
            assert scene.object.velocity()[2] == pytest.approx(0.05, rel=0.1)
        else:
            assert lift < 0.005 and not scene.gripper.attached()
        assert scene.warning_counts() == {}


def prism_extent_along_x(scene: Scene, shape: str, radius: float) -> np.ndarray:
    from ebvs_gym.sim.model import prism_polygon

    return prism_polygon(shape, radius, scene.config.object.rectangle_aspect)[:, 0]


def test_sampling_region_corners_are_reachable_top_down(scene: Scene) -> None:
    assert all(scene.workspace.contains(c) for c in scene.sampling_region.corners())
    height = scene.config.working_height_m
    for corner in scene.sampling_region.corners():
        for reference, z, yaw in (
            ("camera", height, 0.0),
            ("cups", 0.03, math.pi / 2),
            ("cups", 0.03, -math.pi / 2),
        ):
            scene.reset()
            error, tilt = _servo_to(scene, np.array([*corner, z]), yaw, reference)
            assert error < 2e-3, (corner, reference, yaw)
            assert tilt < 0.5
            assert not scene.arm_touches_table()
    assert scene.warning_counts() == {}


# ---------------------------------------------------------------- objects
def test_set_object_in_place_matches_a_fresh_compile(scene: Scene) -> None:
    shape, radius, height, mass = "triangle", 0.045, 0.07, 0.3
    scene.reset()
    scene.object.set(shape, radius, height, (0.8, 0.2), 0.4, mass_kg=mass)
    versions = scene.object.meshes.versions
    scene.object.set(shape, radius, height, (0.8, 0.2), 0.4, mass_kg=mass)  # no size change
    np.testing.assert_array_equal(scene.object.meshes.versions, versions)
    spec = _build_spec(scene.config)
    mesh = spec.mesh(f"prism_{shape}")
    verts = np.array(mesh.uservert).reshape(-1, 3) * [radius, radius, height / 0.2]
    mesh.uservert = verts.ravel().tolist()
    for other in scene.object.shapes:
        if other != shape:
            spec.geom(f"object_{other}").contype = spec.geom(f"object_{other}").conaffinity = 0
    geom = spec.geom(f"object_{shape}")
    geom.mass = mass
    for name in scene.object.shapes:
        spec.geom(f"object_{name}").mass = mass if name == shape else 0.0
    fresh = spec.compile()
    fdata = mujoco.MjData(fresh)
    fdata.qpos[:] = scene.data.qpos
    mujoco.mj_forward(fresh, fdata)
    g = scene.object.geom_id

    def world_vertices(model, data):
        mesh_id = model.geom_dataid[g]
        local = model.mesh_vert[model.mesh_vertadr[mesh_id] :][: model.mesh_vertnum[mesh_id]]
        world = local @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        return world[np.lexsort(np.round(world, 6).T)]

    np.testing.assert_allclose(
        world_vertices(scene.model, scene.data), world_vertices(fresh, fdata), atol=1e-6
    )
    body = scene.model.body("object").id
    # Bounding volumes enclose the scaled vertices tightly (they drive the broad phase).
    local = scene.model.mesh_vert[scene.model.mesh_vertadr[scene.model.geom_dataid[g]] :][:6]
    centre, half = scene.model.geom_aabb[g, :3], scene.model.geom_aabb[g, 3:]
    np.testing.assert_allclose(local.max(axis=0), centre + half, atol=1e-7)
    np.testing.assert_allclose(local.min(axis=0), centre - half, atol=1e-7)
    farthest = np.linalg.norm(local, axis=1).max()
    assert farthest <= scene.model.geom_rbound[g] < 1.5 * farthest
    assert scene.model.body_mass[body] == pytest.approx(fresh.body_mass[body])

    def tensor(model, data):
        rot = data.ximat[body].reshape(3, 3)
        return rot @ np.diag(model.body_inertia[body]) @ rot.T

    np.testing.assert_allclose(tensor(scene.model, scene.data), tensor(fresh, fdata), atol=1e-9)
    np.testing.assert_allclose(
        scene.model.body_invweight0[body], fresh.body_invweight0[body], rtol=1e-5
    )
    # Dropped from 2 cm, both come to the same rest on the table.
    scene.data.qpos[scene.object.qpos_adr + 2] += 0.02
    fdata.qpos[scene.object.qpos_adr + 2] += 0.02
    for _ in range(250):
        mujoco.mj_step(fresh, fdata)
    scene.step(250)
    np.testing.assert_allclose(scene.object.pose()[0], fdata.xpos[body], atol=1e-5)
    assert scene.object.pose()[0][2] == pytest.approx(height / 2, abs=5e-4)


@pytest.mark.parametrize("shape", PAPER_SHAPES)
def test_object_queries_follow_the_geometry(scene: Scene, shape: str) -> None:
    scene.reset()
    n = {"triangle": 3, "rectangle": 4, "pentagon": 5}[shape]
    scene.object.set(shape, 0.06, 0.05, (0.9, -0.1), 0.25, rgba=(0.2, 0.1, 0.0, 1.0))
    assert scene.object.shape == shape
    vertices = scene.object.vertices_xy()
    assert vertices.shape == (n, 2)
    np.testing.assert_allclose(np.linalg.norm(vertices - [0.9, -0.1], axis=1), 0.06, atol=1e-9)
    edges = np.roll(vertices, -1, axis=0) - vertices
    turns = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    assert np.all(turns > 0)  # counter-clockwise
    np.testing.assert_allclose(scene.object.top_center(), [0.9, -0.1, 0.05], atol=1e-9)
    assert scene.object.yaw() == pytest.approx(0.25)
    g = scene.object.geom_id
    np.testing.assert_allclose(scene.model.geom_rgba[g], (0.2, 0.1, 0.0, 1.0))
    hidden = [scene.model.geom(f"object_{s}").id for s in PAPER_SHAPES if s != shape]
    assert np.all(scene.model.geom_contype[hidden] == 0) and np.all(
        scene.model.geom_rgba[hidden, 3] == 0
    )
    assert scene.model.geom_contype[g] == 1
    assert scene.object.in_workspace() and not scene.object.toppled()
    np.testing.assert_allclose(scene.object.velocity(), 0.0)
    scene.object.set(shape, 0.06, 0.05, (1.4, 0.0), 0.0)
    assert not scene.object.in_workspace()
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, np.array([1.0, 0.0, 0.0]), math.radians(30))
    scene.data.qpos[scene.object.qpos_adr + 3 : scene.object.qpos_adr + 7] = quat
    mujoco.mj_forward(scene.model, scene.data)
    assert scene.object.toppled()


def test_mesh_versions_flag_only_resized_meshes(scene: Scene) -> None:
    scene.reset()
    scene.object.set("pentagon", 0.05, 0.03, (0.7, 0.0), 0.0)
    before = scene.object.meshes.versions
    scene.object.set("pentagon", 0.05, 0.03, (0.8, 0.1), 1.0, rgba=(0.3, 0.0, 0.0, 1.0))
    # Pose and colour: no upload.
    np.testing.assert_array_equal(scene.object.meshes.versions, before)
    scene.object.set("pentagon", 0.06, 0.03, (0.8, 0.1), 1.0)
    changed = np.flatnonzero(scene.object.meshes.versions != before)
    np.testing.assert_array_equal(changed, [scene.model.geom_dataid[scene.object.geom_id]])


def test_arm_touches_table_when_the_cups_reach_it(scene: Scene) -> None:
    scene.reset()
    scene.object.set("triangle", 0.05, 0.04, (1.0, 0.4), 0.0)  # out of the way
    assert not scene.arm_touches_table()
    while scene.time_s < 3.0 and not scene.arm_touches_table():
        scene.arm.command_twist([0.0, 0.0, 0.25, 0.0, 0.0, 0.0], "cups")
        scene.step(10)
    assert scene.arm_touches_table()
    assert scene.gripper.center()[2] < 0.002
    assert scene.gripper.contacts() == (False, False)


def test_reset_restores_home_and_keeps_the_object(scene: Scene) -> None:
    scene.reset()
    scene.object.set("pentagon", 0.05, 0.03, (0.6, 0.3), 1.0)
    scene.gripper.set_suction(True)
    for _ in range(20):
        scene.arm.command_twist([0.1, 0.05, 0.0, 0.0, 0.0, 0.4])
        scene.step(10)
    scene.reset()
    assert scene.time_s == 0.0 and not scene.gripper.suction
    np.testing.assert_allclose(scene.data.qpos[scene.arm.qpos_adr], scene.home_qpos)
    np.testing.assert_allclose(scene.data.qvel, 0.0)
    np.testing.assert_allclose(scene.object.pose()[0], [0.6, 0.3, 0.015])
    np.testing.assert_allclose(scene.arm.qdot, 0.0)


def test_object_geometry_follows_its_simulated_pose(scene: Scene) -> None:
    """The object's queries read the simulated pose, not the one it was set at; reset puts it
    back there."""
    scene.reset()
    xy, height = np.array([0.8, -0.05]), 0.04
    scene.object.set("rectangle", 0.06, height, xy, 0.0)
    rest = np.array([*xy, height / 2])
    local = scene.object.corners() - rest  # yaw 0: the body frame's axes are the world's
    position = np.array([0.7, 0.2, 0.3])
    quat = np.zeros(4)
    axis = np.array([1.0, 2.0, 3.0]) / math.sqrt(14.0)
    mujoco.mju_axisAngle2Quat(quat, axis, 0.7)
    adr = scene.object.qpos_adr
    scene.data.qpos[adr : adr + 7] = [*position, *quat]
    dof = scene.model.jnt_dofadr[scene.model.joint("object_freejoint").id]
    spin = np.array([0.1, -0.2, 0.3])  # a free joint's angular velocity is in the body frame
    scene.data.qvel[dof : dof + 6] = [0.01, 0.02, 0.03, *spin]
    mujoco.mj_forward(scene.model, scene.data)
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, quat)
    rotation = rotation.reshape(3, 3)
    corners = local @ rotation.T + position
    np.testing.assert_allclose(scene.object.corners(), corners, atol=1e-12)
    np.testing.assert_allclose(scene.object.vertices_xy(), corners[:4, :2], atol=1e-12)
    np.testing.assert_allclose(
        scene.object.top_center(), position + rotation[:, 2] * height / 2, atol=1e-12
    )
    np.testing.assert_allclose(scene.object.pose()[0], position, atol=1e-12)
    np.testing.assert_allclose(scene.object.pose()[1], quat, atol=1e-12)
    assert scene.object.yaw() == pytest.approx(math.atan2(rotation[1, 0], rotation[0, 0]))
    np.testing.assert_allclose(scene.object.velocity(), [0.01, 0.02, 0.03, *(rotation @ spin)])
    assert scene.object.toppled()  # its axis tilts 24 deg (more than the 20 deg limit)
    scene.reset()
    np.testing.assert_allclose(scene.object.pose()[0], rest, atol=1e-12)
    np.testing.assert_allclose(scene.object.corners(), local + rest, atol=1e-12)


# ---------------------------------------------------------------- the gripper
@pytest.mark.parametrize(("shape", "radius", "along", "touching"), [
    ("pentagon", 0.05, 0.0, (True, True)),  # under both cups
    ("triangle", 0.02, 0.5, (False, True)),  # under the right cup alone
])  # fmt: skip
def test_gripper_attaches_only_with_suction_on_and_both_cups_touching(
    scene: Scene, shape: str, radius: float, along: float, touching: tuple[bool, bool]
) -> None:
    """attached() and the adhesion controls need the suction command and both cups'
    contacts: neither the command alone nor one cup pulls."""
    adhesion = [scene.model.actuator(n).id for n in ("suction_left", "suction_right")]
    scene.reset()
    rotation, _ = scene.camera_pose()
    cups = scene.gripper.center()
    offset = along * scene.config.gripper.cup_spacing_m * rotation[:2, 0]  # the camera's x
    height = 0.04
    scene.object.set(shape, radius, height, cups[:2] + offset, 0.0)
    assert scene.gripper.contacts() == (False, False)  # on the table, far below the cups
    scene.gripper.set_suction(True)
    assert not scene.gripper.attached()
    # Raised until its top face is 0.5 mm into the cup lips.
    scene.data.qpos[scene.object.qpos_adr + 2] = cups[2] - height / 2 + 0.0005
    mujoco.mj_forward(scene.model, scene.data)
    assert scene.gripper.contacts() == touching
    for suction in (False, True):
        scene.gripper.set_suction(suction)
        scene.gripper.adhere()
        attached = suction and all(touching)
        assert scene.gripper.attached() == attached and scene.gripper.suction == suction
        np.testing.assert_array_equal(scene.data.ctrl[adhesion], float(attached))
    scene.reset()
    assert not scene.gripper.suction
    np.testing.assert_array_equal(scene.data.ctrl[adhesion], 0.0)


# ---------------------------------------------------------------- camera geometry
def test_camera_cups_geometry(scene: Scene) -> None:
    scene.reset()
    rotation, centre = scene.camera_pose()
    offset = np.asarray(scene.config.camera.offset_from_cups_m)
    np.testing.assert_allclose(
        np.linalg.norm(centre - scene.gripper.center()), np.linalg.norm(offset), atol=1e-9
    )
    left, right = (
        scene.data.site_xpos[scene.model.site(f"cup_{s}_site").id] for s in ("left", "right")
    )
    assert np.linalg.norm(right - left) == pytest.approx(scene.config.gripper.cup_spacing_m)
    assert (rotation.T @ (right - left))[0] > 0  # right cup towards image +x
    assert scene.gripper.axis_yaw() == pytest.approx(scene.camera_yaw(), abs=1e-9)
    # Design: the cups' centre on the table projects at c + f·d/Z.
    f, cx, cy = scene.intrinsics
    d = (rotation.T @ (scene.gripper.center() - centre))[:2]
    below = np.array([*scene.gripper.center()[:2], 0.0])
    np.testing.assert_allclose(scene.project(below), [cx, cy] + f * d / centre[2], atol=1e-6)
    # The cup lips stay out of view: they project outside the sensor.
    for lip in (left, right):
        ring = lip + scene.config.gripper.cup_radius_m * np.array(
            [[math.cos(a), math.sin(a), 0.0] for a in np.linspace(0, 2 * math.pi, 16)]
        )
        pix = scene.project(ring)
        inside = (
            (pix[:, 0] >= -0.5)
            & (pix[:, 0] <= scene.config.camera.width - 0.5)
            & (pix[:, 1] >= -0.5)
            & (pix[:, 1] <= scene.config.camera.height - 0.5)
        )
        assert not inside.any()
    # Points behind the camera do not project; in a batch, only their rows are NaN.
    behind = centre + np.array([0.0, 0.0, 0.1])
    assert np.isnan(scene.project(behind)).all()
    batch = scene.project(np.stack([behind, below, behind]))
    assert np.isnan(batch[[0, 2]]).all()
    np.testing.assert_array_equal(batch[1], scene.project(below))


def test_render_matches_projection_after_a_resize(scene: Scene) -> None:
    """The renderer re-uploads resized meshes: what it draws is what project() predicts."""
    from ebvs_gym.camera import FrameRenderer

    camera = scene.config.camera
    renderer = FrameRenderer(
        scene.model, scene.data, "event_camera", camera.width, camera.height,
        mesh_versions=lambda: scene.object.meshes.versions,
    )  # fmt: skip
    try:
        scene.reset()
        _, centre = scene.camera_pose()
        for shape, radius, yaw in (
            ("triangle", 0.05, 0.3),
            ("pentagon", 0.09, 1.0),
            ("rectangle", 0.07, -0.4),
        ):
            scene.object.set(shape, radius, 0.04, centre[:2] + np.array([0.004, -0.003]), yaw)
            gray = renderer.render_rgb().mean(axis=2)
            table, dark = np.median(gray), gray.min()
            coverage = np.clip((table - gray) / (table - dark), 0.0, 1.0)  # MSAA area weights
            top = scene.object.vertices_xy()
            pixels = scene.project(np.column_stack([top, np.full(len(top), 0.04)]))
            x, y = pixels[:, 0], pixels[:, 1]
            area = 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
            assert coverage.sum() == pytest.approx(area, rel=0.01)
            ys, xs = np.mgrid[: gray.shape[0], : gray.shape[1]]
            rendered = [
                (coverage * xs).sum() / coverage.sum(),
                (coverage * ys).sum() / coverage.sum(),
            ]
            expected = scene.project(scene.object.top_center())
            np.testing.assert_allclose(rendered, expected, atol=0.1)
    finally:
        renderer.close()


# ---------------------------------------------------------------- bad input
def test_bad_input_raises_clear_errors(scene: Scene) -> None:
    with pytest.raises(ValueError, match="finite"):
        scene.arm.command_twist([np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="finite"):
        scene.arm.command_twist([0, 0, np.inf, 0, 0, 0])
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        scene.arm.command_twist([0.0] * 5)
    with pytest.raises(TypeError, match="twist6"):
        scene.arm.command_twist("fast")
    with pytest.raises(ValueError, match="reference 'tool'"):
        scene.arm.command_twist(np.zeros(6), reference="tool")
    with pytest.raises(ValueError, match="'octagon' is not one of"):
        scene.object.set("octagon", 0.05, 0.04, (0.7, 0.0), 0.0)
    with pytest.raises(ValueError, match="circumradius_m"):
        scene.object.set("triangle", 0.5, 0.04, (0.7, 0.0), 0.0)
    with pytest.raises(ValueError, match="xy_m"):
        scene.object.set("triangle", 0.05, 0.04, (0.7, 0.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="yaw_rad"):
        scene.object.set("triangle", 0.05, 0.04, (0.7, 0.0), math.nan)
    with pytest.raises(ValueError, match="rgba"):
        scene.object.set("triangle", 0.05, 0.04, (0.7, 0.0), 0.0, rgba=(2, 0, 0, 1))
    with pytest.raises(TypeError, match="suction"):
        scene.gripper.set_suction(1)
    with pytest.raises(ValueError, match="n_substeps"):
        scene.step(0)
    with pytest.raises(ValueError, match="points_w"):
        scene.project(np.zeros((4, 2)))
    with pytest.raises(ConfigError, match=r"'bogus'.*SceneConfig\.arm"):
        SceneConfig.from_dict({"arm": {"bogus": 1}})
    with pytest.raises(ConfigError, match="physics_timestep_s"):
        SceneConfig.from_dict({"physics_timestep_s": 0.01})
    with pytest.raises(ConfigError, match="locked_axes"):
        SceneConfig.from_dict({"inner_loop": {"locked_axes": ["wq"]}})
    with pytest.raises(ConfigError, match="sampling_region_m"):
        SceneConfig.from_dict({"table": {"sampling_region_m": [0.0, 2.0, -0.5, 0.5]}})
    with pytest.raises(ConfigError, match="home_xy_m"):
        Scene(SceneConfig.from_dict({"arm": {"home_xy_m": [1.9, 0.0]}}))
    with pytest.raises(TypeError, match="SceneConfig"):
        Scene({"arm": {}})


@pytest.mark.parametrize(
    ("pairs", "expected"),
    [
        ([], (False, False)),
        ([[9, 4], [4, 2]], (True, False)),  # the object (9) with the left cup (4) only
        ([[5, 9], [4, 5]], (False, True)),  # with the right cup (5); the cups touching: no
        ([[4, 9], [9, 5], [0, 9]], (True, True)),
    ],
)
def test_cup_contacts_are_the_pairs_with_the_object(pairs, expected):
    assert _touching(np.array(pairs, np.int32).reshape(-1, 2), 9, 4, 5) == expected
