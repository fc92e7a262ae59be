"""Issue 26's clutter: the distractors' model, draw and footprints, ``wrong_object``, the
sensor's speed-ups with distractors in view, and the plain scene unchanged."""

from __future__ import annotations

import itertools
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from ebvs_gym.camera import DVSConfig, FrameRenderer, SamplingConfig
from ebvs_gym.config import ConfigError
from ebvs_gym.envs.config import load_env_config
from ebvs_gym.envs.sensor import EventSensor
from ebvs_gym.envs.task import PickAndPlaceTask, PickTask
from ebvs_gym.sim import Scene, SceneConfig
from ebvs_gym.sim.config import ClutterConfig
from ebvs_gym.sim.distractors import Distractor, draw_distractors, touching_any
from ebvs_gym.sim.gripper import contact_geoms
from ebvs_gym.sim.model import DISTRACTOR_PARK_Z_M, HIDDEN_GEOM_GROUP, _build_spec
from ebvs_gym.sim.region import Region

PRESET = load_env_config("clutter")


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene(PRESET.scene)


def _task(scene: Scene, seed: int, cls=PickTask, shape: str = "random") -> PickTask:
    task = cls(PRESET.task, scene, shape, "dense")
    task.np_random = np.random.default_rng(seed)
    scene.reset()
    task.reset()
    return task


def _slot_geoms(scene: Scene, slot: int) -> list[int]:
    body = scene.model.body(f"distractor_{slot}").id
    return list(np.flatnonzero(scene.model.geom_bodyid == body))


def _footprint(scene: Scene, geom: int) -> np.ndarray:
    """Points (n, 2) on the boundary of a geom's footprint, world xy, from MuJoCo's own state:
    a mesh's vertices, a cylinder's rim every degree, a box's edges every millimetre."""
    model, data = scene.model, scene.data
    rotation, centre = data.geom_xmat[geom].reshape(3, 3), data.geom_xpos[geom]
    kind, size = model.geom_type[geom], model.geom_size[geom]
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        adr, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        local = model.mesh_vert[adr : adr + n]
        return (local @ rotation.T + centre)[:, :2]
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return _circle(centre[:2], size[0])
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) * size[:2]
    edges = []
    for a, b in itertools.pairwise(corners):
        t = np.linspace(0, 1, int(np.linalg.norm(b - a) / 1e-3) + 2)[:, None]
        edges.append(a + t * (b - a))
    local = np.vstack(edges)
    return local @ rotation[:2, :2].T + centre[:2]


def _circle(centre: np.ndarray, radius: float) -> np.ndarray:
    angles = np.radians(np.arange(360))
    return centre + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def _inside_convex(points: np.ndarray, hull: np.ndarray) -> np.ndarray:
    """Which points lie inside the convex hull of ``hull`` (a point set, any order)."""
    centre = hull.mean(axis=0)
    order = np.argsort(np.arctan2(*(hull - centre).T[::-1]))
    ring = hull[order]
    edge = np.roll(ring, -1, axis=0) - ring
    cross = edge[:, 0] * (points[:, None, 1] - ring[:, 1]) - edge[:, 1] * (
        points[:, None, 0] - ring[:, 0]
    )
    return np.all(cross >= 0, axis=1)


def _gap_m(a: np.ndarray, b: np.ndarray) -> float:
    """Least distance between two convex footprints' boundary points; 0 where one holds a
    point of the other."""
    if _inside_convex(a, b).any() or _inside_convex(b, a).any():
        return 0.0
    return float(np.min(np.linalg.norm(a[:, None] - b[None], axis=2)))


# ---------------------------------------------------------------- the model
def test_the_plain_model_is_todays_and_clutter_only_adds_its_slots():
    plain = _build_spec(SceneConfig())
    plain.compile()
    assert not [b for b in plain.bodies if b.name.startswith("distractor")]
    clutter = _build_spec(PRESET.scene)
    for element in (*clutter.bodies, *clutter.meshes, *clutter.materials):
        if element.name.startswith("distractor"):
            clutter.delete(element)
    clutter.compile()
    assert clutter.to_xml() == plain.to_xml()
    assert PRESET.scene.replace(clutter=ClutterConfig()) == SceneConfig()  # off by default


def test_the_preset_places_two_to_four_and_parks_the_rest(scene: Scene):
    counts = set()
    model = scene.model
    for seed in range(30):
        _task(scene, seed)
        n = len(scene.distractors)
        counts.add(n)
        for slot in range(scene.distractors.slots):
            body = model.body(f"distractor_{slot}").id
            geoms = _slot_geoms(scene, slot)
            shown = [g for g in geoms if model.geom_group[g] == 0]
            colliding = [g for g in geoms if model.geom_contype[g] or model.geom_conaffinity[g]]
            if slot < n:
                assert shown == colliding == [scene.distractors.geom_ids[slot]]
                assert model.body_gravcomp[body] == 0.0
                assert scene.data.xpos[body][2] > 0.0
            else:
                assert shown == colliding == []
                assert all(model.geom_group[g] == HIDDEN_GEOM_GROUP for g in geoms)
                assert model.body_gravcomp[body] == 1.0
                assert scene.data.xpos[body][2] == DISTRACTOR_PARK_Z_M
    assert counts == {2, 3, 4}


def test_placed_distractors_rest_where_drawn_and_parked_ones_stay(scene: Scene):
    _task(scene, 3)
    before = [scene.distractors.position(i) for i in range(len(scene.distractors))]
    parked = scene.data.xpos[scene.model.body("distractor_3").id].copy()
    scene.step(500)  # 1 s
    for i, (d, start) in enumerate(zip(scene.distractors.placed, before, strict=True)):
        now = scene.distractors.position(i)
        assert np.allclose(now[:2], d.xy_m, atol=1e-3) and abs(now[2] - start[2]) < 2e-3
        assert now[2] == pytest.approx(d.height_m / 2, abs=2e-3)
    if len(scene.distractors) < 4:
        assert np.array_equal(scene.data.xpos[scene.model.body("distractor_3").id], parked)
    assert scene.warning_counts() == {}


# ---------------------------------------------------------------- the draw
def test_the_draw_is_seeded_and_drawn_after_the_object(scene: Scene):
    plain = Scene()
    layouts = []
    for seed in (7, 7, 8):
        task = _task(scene, seed)
        layouts.append(scene.distractors.placed)
        alone = _task(plain, seed)
        assert task.current_shape == alone.current_shape
        assert np.array_equal(scene.object.pose()[0], plain.object.pose()[0])
        assert task.target_shape == task.current_shape
        assert all(d.shape != task.current_shape for d in layouts[-1])
    assert layouts[0] == layouts[1] != layouts[2]


def test_distractors_never_overlap_the_target_each_other_or_the_place_target(scene: Scene):
    gap = PRESET.scene.clutter.min_gap_m
    region = scene.sampling_region
    kinds = set()
    for seed in range(60):
        task = _task(scene, seed, PickAndPlaceTask)
        mujoco.mj_forward(scene.model, scene.data)
        target = scene.object.vertices_xy()
        prints = [_footprint(scene, g) for g in scene.distractors.geom_ids]
        place_xy = task.target_xy
        for i, (d, footprint) in enumerate(zip(scene.distractors.placed, prints, strict=True)):
            kinds.add(d.kind)
            assert region.contains(np.array(d.xy_m))
            assert _gap_m(footprint, target) >= gap - 1e-3
            assert _gap_m(footprint, _circle(place_xy, scene.object.circumradius_m)) >= gap - 1e-3
            for other in prints[:i]:
                assert _gap_m(footprint, other) >= gap - 1e-3
    assert kinds == {"prism", "cylinder", "sheet"}


def test_a_full_table_says_what_to_change():
    config = ClutterConfig(slots=4, count_range=(4, 4), min_gap_m=0.5)
    rng = np.random.default_rng(0)
    with pytest.raises(RuntimeError, match=r"no room for distractor \d of 4 .*min_gap_m"):
        draw_distractors(rng, config, Region(0.0, 0.3, 0.0, 0.3), [], ["triangle"])


def test_the_draw_follows_its_config():
    config = ClutterConfig(
        slots=3,
        count_range=(3, 3),
        kinds=("sheet",),
        sheet_size_range_m=(0.05, 0.07),
        sheet_thickness_m=0.003,
    )
    layout = draw_distractors(
        np.random.default_rng(1), config, Region(0.0, 2.0, 0.0, 2.0), [], ["triangle"]
    )
    assert len(layout) == 3 and {d.kind for d in layout} == {"sheet"}
    for d in layout:
        assert 0.05 <= d.size_m[0] <= 0.07 and 0.05 <= d.size_m[1] <= 0.07
        assert d.size_m[2] == 0.003 and d.footprint_radius_m == math.hypot(*d.size_m[:2]) / 2


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        (dict(slots=2), r"count_range=\[2, 4\] must satisfy 1 <= low <= high <= slots \(2\)"),
        (dict(slots=4, count_range=(0, 2)), r"count_range=\[0, 2\] must satisfy"),
        (dict(slots=4, count_range=(3, 2)), r"count_range=\[3, 2\] must satisfy"),
        (dict(kinds=()), r"kinds=\[\] must be distinct"),
        (dict(kinds=("sheet", "sheet")), r"kinds=\['sheet', 'sheet'\] must be distinct"),
        (dict(kinds=("box",)), r"ClutterConfig.kinds"),
        (dict(cylinder_radius_range_m=(0.05, 0.03)), r"cylinder_radius_range_m: the low end"),
        (dict(slots=9), r"ClutterConfig.slots=9 is outside \[0, 8\]"),
    ],
)
def test_bad_clutter_config_names_what_is_wrong(changes, message):
    with pytest.raises(ConfigError, match=message):
        ClutterConfig(**changes)


def test_place_refuses_what_the_model_cannot_hold(scene: Scene):
    too_many = [Distractor("cylinder", (0.5, 0.0), 0.0, (0.03, 0.05))] * 5
    with pytest.raises(ValueError, match="5 distractors for 4 slots"):
        scene.distractors.place(too_many)
    with pytest.raises(ValueError, match=r"compiled at that size"):
        scene.distractors.place([Distractor("prism", (0.5, 0.0), 0.0, (0.07, 0.04), "kite")])


# ---------------------------------------------------------------- grasps
def _descend(scene: Scene, height_m: float, t_max: float = 4.0) -> None:
    """Lower the cups onto a top ``height_m`` above the table until both touch something."""
    while scene.time_s < t_max:
        gap = scene.gripper.center()[2] - height_m
        scene.arm.command_twist([0.0, 0.0, 0.25 if gap > 0.02 else 0.03, 0, 0, 0], "cups")
        scene.step(10)
        touching = np.isin(scene.gripper.geoms, contact_geoms(scene.data))
        if touching.all() or gap < -0.003:
            break
    scene.arm.command_twist(np.zeros(6), "cups")


def _under_cups(scene: Scene, offset_m: float = 0.0) -> np.ndarray:
    rotation, _ = scene.camera_pose()
    return scene.gripper.center()[:2] + rotation[:2, 0] * offset_m


def test_suction_never_holds_a_distractor(scene: Scene):
    scene.reset()
    prism = scene.config.clutter
    scene.object.set("triangle", 0.05, 0.04, _under_cups(scene, 0.25), 0.0)
    scene.distractors.place(
        [Distractor("prism", tuple(_under_cups(scene)), 0.0, (0.06, 0.04), "hexagon")]
    )
    _descend(scene, prism.prism_height_m)
    assert scene.gripper.on_distractor() and not any(scene.gripper.contacts())
    assert scene.gripper.touches() == (True, True)  # the sensor cannot tell them apart
    scene.gripper.set_suction(True)
    z0 = scene.distractors.position(0)[2]
    for _ in range(40):
        scene.arm.command_twist([0.0, 0.0, -0.05, 0, 0, 0], "cups")
        scene.step(10)
        assert not scene.gripper.attached()
        assert scene.data.ctrl[scene.model.actuator("suction_left").id] == 0.0
        assert scene.data.ctrl[scene.model.actuator("suction_right").id] == 0.0
    assert scene.distractors.position(0)[2] == pytest.approx(z0, abs=1e-3)


@pytest.mark.parametrize(("cup", "expected"), [(0, (True, False)), (1, (False, True))])
def test_a_distractor_under_one_cup_is_felt_by_that_cup_alone(scene: Scene, cup, expected):
    """A narrow can under one cup's lip: that cup's contact sensor alone reports it."""
    scene.reset()
    scene.object.set("triangle", 0.05, 0.04, _under_cups(scene, 0.25), 0.0)
    site = scene.model.site(("cup_left_site", "cup_right_site")[cup]).id
    xy = scene.data.site_xpos[site][:2].copy()
    scene.distractors.place([Distractor("cylinder", tuple(xy), 0.0, (0.012, 0.04))])
    _descend(scene, 0.04)
    assert scene.gripper.touches() == expected and not any(scene.gripper.contacts())


def test_the_target_still_grasps_among_distractors(scene: Scene):
    scene.reset()
    xy = _under_cups(scene)
    scene.object.set("pentagon", 0.06, 0.05, xy, 0.0)
    scene.distractors.place(
        [
            Distractor("cylinder", (xy[0] + 0.15, xy[1]), 0.0, (0.04, 0.06)),
            Distractor("sheet", (xy[0], xy[1] + 0.17), 0.3, (0.1, 0.08, 0.002)),
        ]
    )
    _descend(scene, 0.05)
    scene.gripper.set_suction(True)
    scene.step(25)
    z0 = scene.object.pose()[0][2]
    for _ in range(50):
        scene.arm.command_twist([0.0, 0.0, -0.05, 0, 0, 0], "cups")
        scene.step(10)
    assert scene.gripper.attached() and scene.object.pose()[0][2] - z0 > 0.04
    assert not scene.gripper.on_distractor()
    assert scene.gripper.touches() == scene.gripper.contacts() == (True, True)


@pytest.mark.parametrize(
    ("pairs", "expected"),
    [
        ([[3, 9]], True),
        ([[9, 4]], True),
        ([[3, 4]], False),  # two of ours
        ([[9, 8]], False),  # two others
        ([[1, 2], [7, 3]], True),
        (np.zeros((0, 2)), False),
    ],
)
def test_touching_any_joins_ours_with_the_others(pairs, expected):
    pairs = np.asarray(pairs, dtype=np.int32).reshape(-1, 2)
    assert touching_any(pairs, np.array([3, 4]), np.array([7, 8, 9])) is expected


def test_wrong_object_ends_an_episode():
    env = gym.make("ebvs_gym/EBVSPick-v0", obs_mode="state", config="clutter")
    try:
        env.reset(seed=0)
        scene = env.unwrapped.scene
        scene.distractors.place(
            [Distractor("prism", tuple(_under_cups(scene)), 0.0, (0.06, 0.04), "hexagon")]
        )
        down_with_suction = np.array([0.0, 0.0, 1.0, 0.0, 1.0], dtype=np.float32)
        steps, terminated, truncated = 0, False, False
        while not (terminated or truncated) and steps < 400:
            _, reward, terminated, truncated, info = env.step(down_with_suction)
            steps += 1
        assert terminated and info["failure"] == "wrong_object" and not info["is_success"]
        assert reward < 0 and scene.gripper.on_distractor() and 100 < steps < 300
    finally:
        env.close()


# ---------------------------------------------------------------- the sensor's speed-ups
def _sensor_scene(scene: Scene, distractors: list[Distractor]) -> EventSensor:
    scene.reset()
    centre = scene.camera_pose()[1][:2]
    scene.object.set("triangle", 0.05, 0.04, centre + np.array([1.0, 0.0]), 0.0)  # out of view
    scene.distractors.place(distractors)
    sampling = SamplingConfig(render_object_region=True, skip_empty_views=True)
    sensor = EventSensor(scene, DVSConfig(), sampling)
    sensor.reset(seed=0)
    return sensor


def test_a_partial_render_equals_a_full_one_with_distractors_in_view(scene: Scene):
    centre = scene.camera_pose()[1][:2]
    sensor = _sensor_scene(
        scene,
        [
            Distractor("cylinder", (centre[0] + 0.08, centre[1] - 0.05), 0.0, (0.035, 0.05)),
            Distractor("prism", (centre[0] - 0.1, centre[1] + 0.06), 0.4, (0.06, 0.04), "kite"),
        ],
    )
    try:
        first = sensor._frame.copy()
        mismatches, areas = [], []
        draw = sensor.renderer.render

        def drawn(out=None, region=None):
            x0, y0, x1, y1 = region or (0, 0, 240, 180)
            areas.append((x1 - x0) * (y1 - y0))
            return draw(out, region)

        sensor.renderer.render = drawn
        for _ in range(8):
            scene.arm.command_twist([0.1, 0.05, 0.0, 0.0, 0.0, 0.2], "camera")
            scene.step(10)
            sensor._render()
            mismatches.append(int(np.count_nonzero(draw() != sensor._frame)))
        assert np.count_nonzero(sensor._frame != first) > 500  # the distractors moved in view
        assert max(areas) < 240 * 180 and max(mismatches) <= 3
    finally:
        sensor.close()


def test_frames_follow_a_distractor_in_view_and_skip_an_empty_table(scene: Scene):
    twist = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    centre = scene.camera_pose()[1][:2]
    for distractors, framed in (
        ([Distractor("sheet", (centre[0] + 0.05, centre[1]), 0.2, (0.1, 0.07, 0.002))], True),
        ([], False),
    ):
        sensor = _sensor_scene(scene, distractors)
        try:
            scene.arm.command_twist(twist, "camera")
            chunks, _ = sensor.plan(10, twist)
            assert bool(chunks) == framed
        finally:
            sensor.close()


def test_a_tall_can_bounds_the_frame_interval(scene: Scene):
    """The whole-sensor bound takes the highest top in view: a can nearer the camera than the
    object moves faster in the image, so frames come sooner."""
    centre = scene.camera_pose()[1][:2]
    twist = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    counts = []
    for height in (0.01, 0.15):
        scene.reset()
        scene.object.set("triangle", 0.05, 0.01, centre + np.array([0.3, 0.0]), 0.0)
        scene.distractors.place([Distractor("cylinder", tuple(centre), 0.0, (0.03, height))])
        sensor = EventSensor(scene, DVSConfig(), SamplingConfig())
        try:
            sensor.reset(seed=0)
            scene.arm.command_twist(twist, "camera")
            counts.append(len(sensor.plan(50, twist)[0]))
        finally:
            sensor.close()
    assert counts[1] > 1.2 * counts[0]  # depths 0.49 m and 0.35 m: 1.4 times the speed


def test_the_overview_picture_shows_the_distractors(scene: Scene):
    """env.render()'s scene view renders the model's default groups: a placed distractor
    shows there, a parked one does not."""
    scene.reset()
    scene.object.set("triangle", 0.05, 0.04, (0.4, -0.4), 0.0)
    view = FrameRenderer(scene.model, scene.data, "scene_view", 240, 180)
    try:
        pictures = []
        for distractors in ([], [Distractor("cylinder", (0.9, 0.3), 0.0, (0.045, 0.08))]):
            scene.distractors.place(distractors)
            pictures.append(view.render_rgb().astype(int))
        changed = np.abs(pictures[1] - pictures[0]).sum(axis=2) > 30
        assert 20 < np.count_nonzero(changed) < 200  # the can: 44 px of the 240 x 180 overview
    finally:
        view.close()


# ---------------------------------------------------------------- v0 and v1 unchanged
@pytest.mark.parametrize("env_id", ["ebvs_gym/EBVSPick-v0", "ebvs_gym/EBVSPickAndPlace-v1"])
def test_the_first_seed_is_todays_with_and_without_clutter(env_id):
    """Seed 0's object, as published (recorded before clutter existed), with clutter too."""
    for config in (None, "clutter"):
        env = gym.make(env_id, obs_mode="state", config=config)
        try:
            env.reset(seed=0)
            task, scene = env.unwrapped.task, env.unwrapped.scene
            assert task.current_shape == "pentagon"
            assert scene.object.circumradius_m == 0.05033055271057058
            np.testing.assert_allclose(
                scene.object.pose()[0],
                [0.5431650118691312, -0.47740218145293567, 0.028011248504187396],
                rtol=0,
                atol=1e-9,
            )
            if env_id.endswith("PickAndPlace-v1"):
                assert task.target_xy.tolist() == [0.8092422628560721, 0.23867642342335837]
            assert len(scene.distractors) == (0 if config is None else 3)
        finally:
            env.close()


# ---------------------------------------------------------------- the controller there
def test_the_controller_aligns_on_the_named_object_without_losing_it():
    """Rectangle seed 0 among three distractors: turning slowly over the cuboid, its corners
    fire a few events per re-check; without velocity-aware tracking (the preset's) they failed
    their checks, two N_switch and 28 s to grasp instead of 11 s."""
    from ebvs_gym.train.agents import load_policy
    from ebvs_gym.train.episodes import run_episode

    env = gym.make("ebvs_gym/EBVSPick-v0", shape="rectangle", obs_mode="features", config="clutter")
    try:
        result = run_episode(env, load_policy("ebvs:clutter", env), seed=0)
    finally:
        env.close()
    assert len(env.unwrapped.scene.distractors) >= 2
    assert result.success and result.failure == ""
    assert result.n_switch == 0 and result.time_s < 15.0  # servoing (the descent loses it)


@pytest.mark.parametrize(
    ("shape", "seed", "why"),
    [
        # A pentagon's four corners in full view, never closed, were taken for the cuboid's
        # part and grasped (grouping.confirm_margin_px).
        ("rectangle", 2000, "a distractor's part in full view"),
        # The triangle at the region's border (y = -0.50 m) was seen a corner at a time at the
        # lane ends and never chosen (sweep_past_border_m).
        ("triangle", 1001, "an object at the region's border"),
    ],
)
def test_the_clutter_controller_picks_the_named_object(shape, seed, why):
    from ebvs_gym.train.agents import load_policy
    from ebvs_gym.train.episodes import run_episode

    env = gym.make("ebvs_gym/EBVSPick-v0", shape=shape, obs_mode="features", config="clutter")
    try:
        result = run_episode(env, load_policy("ebvs:clutter", env), seed=seed)
    finally:
        env.close()
    assert result.success and result.failure == "", why
    assert result.grasp_error_mm < 5.0, why
