"""The shape registry: names and spaces derived from it, the shapes beyond the paper's
(hexagon, kite) in every env whose spaces express them, and the paper's three unchanged."""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from ebvs_gym.policies import EBVSPolicy, EBVSPolicyConfig, Phase

import ebvs_gym
from ebvs_gym.config import ConfigError
from ebvs_gym.envs.base import STATE_NAMES, STATE_NAMES_GOAL, UnsupportedShapeError
from ebvs_gym.envs.config import EnvConfig
from ebvs_gym.envs.task import shape_choices
from ebvs_gym.geometry import polygon_area_centroid
from ebvs_gym.perception.polygon import circumcentre, polygon_centroid
from ebvs_gym.sim import Scene, SceneConfig
from ebvs_gym.sim.model import _build_spec, prism_inertia, prism_polygon
from ebvs_gym.sim.shapes import (
    PAPER_SHAPES,
    PrismConfig,
    Shape,
    register_shape,
    shape_names,
    unit_polygon,
    unregister_shape,
)

# An irregular quadrilateral (no symmetry: its inertia has off-diagonal terms), far off-centre.
QUAD = ((1.2, 0.3), (0.4, 1.0), (-0.6, 0.7), (0.0, -0.5))


@pytest.fixture
def quad():
    """A shape registered for one test only (a model built meanwhile holds it)."""
    prism = PrismConfig(mass_kg=0.2, rgba=(0.2, 0.1, 0.1, 1))
    shape = register_shape(Shape("quad", QUAD, prism, circumradius_range_m=(0.03, 0.035)))
    yield shape
    unregister_shape("quad")


# ---------------------------------------------------------------- the registry
def test_a_registered_shape_appears_in_every_name_and_the_model(quad):
    from ebvs_gym.train.compare import build_parser as compare_parser
    from ebvs_gym.train.evaluate import build_parser as eval_parser

    assert shape_names()[-1] == "quad" and "quad" in shape_choices()
    for parser in (eval_parser(), compare_parser()):
        (option,) = [a for a in parser._actions if "--shape" in a.option_strings]
        assert "quad" in option.choices and "all" in option.choices
    config = EnvConfig()
    assert config.scene.object.quad.mass_kg == 0.2  # the registry's defaults
    assert "quad" in config.to_dict()["scene"]["object"]
    overlaid = config.merged({"scene": {"object": {"quad": {"height_m": 0.05}}}})
    assert overlaid.scene.object.prism("quad") == PrismConfig(
        mass_kg=0.2, rgba=(0.2, 0.1, 0.1, 1), height_m=0.05
    )
    assert EnvConfig.from_dict(overlaid.to_dict()) == overlaid
    spec = _build_spec(SceneConfig())
    assert spec.mesh("prism_quad") is not None and spec.geom("object_quad") is not None


def test_a_registered_shape_is_drawn_in_its_own_size_range(quad, make_env):
    env = make_env("ebvs_gym/EBVSPick-v1", shape="quad", obs_mode="state")
    for seed in range(3):
        _, info = env.reset(seed=seed)
        assert info["shape"] == "quad"
        assert 0.03 <= env.unwrapped.scene.object.circumradius_m <= 0.035


def test_a_registered_shape_rests_and_answers_the_geometric_queries(quad):
    scene = Scene()
    assert scene.object.shapes == (*PAPER_SHAPES, "hexagon", "kite", "quad")
    scene.object.set("quad", 0.06, 0.04, (0.8, 0.1), 0.4)
    inertia = prism_inertia(prism_polygon("quad", 0.06), 0.04, 0.2)
    assert abs(inertia[0, 1]) > 1e-6 * inertia[2, 2]  # not symmetric: principal axes
    body = scene.model.body("object").id
    np.testing.assert_allclose(
        np.sort(scene.model.body_inertia[body]), np.linalg.eigvalsh(inertia), rtol=1e-9
    )
    scene.step(500)  # a second on the table
    assert not scene.object.toppled() and scene.warning_counts() == {}
    assert scene.object.pose()[0][2] == pytest.approx(0.02, abs=5e-4)
    _assert_mesh_matches_corners(scene)


def test_a_scene_built_before_a_shape_was_registered_refuses_it():
    scene = Scene()
    register_shape(Shape("late", ((1, 0), (0, 1), (-1, 0), (0, -0.5))))
    try:
        with pytest.raises(ValueError, match="needs a new Scene"):
            scene.object.set("late", 0.06, 0.04, (0.8, 0.1), 0.0)
    finally:
        unregister_shape("late")


def test_bad_entries_and_config_keys_raise_errors_naming_them():
    with pytest.raises(ValueError, match="convex"):
        register_shape(Shape("dart", ((1, 0), (0, 0.5), (0.2, 0), (0, -0.5))))
    with pytest.raises(ValueError, match="paper's shapes"):
        register_shape(Shape("triangle", QUAD), replace=True)
    with pytest.raises(ValueError, match="not random or all"):
        register_shape(Shape("random", QUAD))
    with pytest.raises(ValueError, match="paper's shapes"):
        unregister_shape("pentagon")
    for data, message in (
        ({"kite": {"mass_kg": 5.0}}, r"EnvConfig\.scene\.object\.kite\.mass_kg=5\.0 is outside"),
        ({"kite": {"aspect": 0.5}}, r"EnvConfig\.scene\.object\.kite\.aspect.*fixed vertices"),
        ({"rectangle_aspect": 1.5}, r"EnvConfig\.scene\.object\.rectangle_aspect=1\.5 is out"),
        ({"hexagonn": {}}, r"unknown key\(s\) 'hexagonn' in EnvConfig\.scene\.object.*kite"),
        ({"default_shape": "disc"}, r"EnvConfig\.scene\.object\.default_shape='disc' is not"),
    ):
        with pytest.raises(ConfigError, match=message):
            EnvConfig.from_dict({"scene": {"object": data}})


def test_v0_config_keys_keep_their_meaning():
    """``rectangle_aspect`` and the per-shape sections, as a v0 user's YAML has them (the
    config's dict before the registry: no ``aspect`` keys, no new shapes)."""
    prism = {"circumradius_m": 0.07, "height_m": 0.04, "rgba": [0.1, 0.1, 0.1, 1], "mass_kg": 0.3}
    old = {"triangle": prism, "rectangle": prism, "pentagon": prism, "rectangle_aspect": 0.5,
           "default_shape": "pentagon", "friction": 0.9, "toppled_tilt_deg": 25.0}  # fmt: skip
    obj = EnvConfig.from_dict({"scene": {"object": old}}).scene.object
    assert obj.rectangle_aspect == 0.5 and obj.rectangle.aspect == 0.5
    assert obj.triangle.mass_kg == 0.3 and obj.hexagon == PrismConfig()
    assert (obj.default_shape, obj.friction) == ("pentagon", 0.9)
    over = EnvConfig().merged({"scene": {"object": {"rectangle_aspect": 0.4}}})
    assert over.scene.object.rectangle_aspect == 0.4
    assert over.merged({"scene": {"object": {"rectangle": {"aspect": 0.3}}}}) != over
    assert EnvConfig().scene.object.replace(rectangle_aspect=0.4) == over.scene.object
    assert EnvConfig() == EnvConfig.from_dict(EnvConfig().to_dict())


def test_the_paper_polygons_are_the_published_ones_to_the_bit():
    def before(shape: str, radius: float, aspect: float = 0.6) -> np.ndarray:  # the old code
        if shape == "rectangle":
            phi = math.atan(aspect)
            angles = np.array([phi, math.pi - phi, math.pi + phi, 2 * math.pi - phi])
        else:
            n = {"triangle": 3, "pentagon": 5}[shape]
            angles = 2 * math.pi * np.arange(n) / n
        return radius * np.column_stack([np.cos(angles), np.sin(angles)])

    for shape in PAPER_SHAPES:
        for radius in (0.05, 0.0613, 0.07):
            np.testing.assert_array_equal(prism_polygon(shape, radius), before(shape, radius))
    np.testing.assert_array_equal(
        prism_polygon("rectangle", 0.06, 0.4), before("rectangle", 0.06, 0.4)
    )


def test_hexagon_is_regular_and_kite_is_not_cyclic():
    hexagon, kite = unit_polygon("hexagon"), unit_polygon("kite")
    np.testing.assert_allclose(np.linalg.norm(hexagon, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(np.diff(hexagon, axis=0, append=hexagon[:1]), axis=1), 1.0
    )
    for poly in (hexagon, kite):
        centre, area = polygon_area_centroid(poly)
        assert area > 0 and np.linalg.norm(centre) < 1e-12
        assert np.linalg.norm(poly, axis=1).max() == pytest.approx(1.0)
    # The kite's diagonals cross where its sides' x is: cyclic iff tip x tail = side² there
    # (the intersecting chords); the registered one is far from it.
    cross = kite[1, 0]
    tip, tail, side = kite[0, 0] - cross, cross - kite[2, 0], kite[1, 1]
    assert kite[3].tolist() == [cross, -side] and tip * tail > 2.0 * side**2
    assert not np.isclose(kite.mean(axis=0), 0.0).all()  # its mean is not its centroid
    assert circumcentre(30 * kite, 3.0) is None  # seen at 5 cm from 0.5 m: no circle fits


# ---------------------------------------------------------------- the envs
@pytest.mark.parametrize("shape", ["hexagon", "kite"])
@pytest.mark.parametrize("env_id", ebvs_gym.ENV_IDS)
def test_new_shapes_work_in_every_env_with_features(make_env, env_id, shape):
    env = make_env(env_id, shape=shape, obs_mode="features")
    obs, info = env.reset(seed=3)
    assert info["shape"] == shape and env.observation_space.contains(obs)
    for _ in range(3):
        obs, _, terminated, _, info = env.step(env.action_space.sample() * 0.3)
        assert env.observation_space.contains(obs) and not terminated
    scene = env.unwrapped.scene
    assert scene.object.shape == shape and not scene.object.toppled()
    low, high = env.unwrapped.config.task.circumradius_range_m
    assert low <= scene.object.circumradius_m <= high
    # The world polygon is the registry's, turned by the object's yaw and moved to its centre.
    yaw, top = scene.object.yaw(), scene.object.top_center()
    turn = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    expected = scene.object.circumradius_m * unit_polygon(shape) @ turn.T + top[:2]
    np.testing.assert_allclose(scene.object.vertices_xy(), expected, atol=1e-4)
    centroid, _ = polygon_area_centroid(scene.object.vertices_xy())
    np.testing.assert_allclose(centroid, top[:2], atol=1e-9)  # e_grasp's reference: the centroid
    _assert_mesh_matches_corners(scene)


@pytest.mark.parametrize("env_id", ["ebvs_gym/EBVSPick-v0", "ebvs_gym/EBVSReach-v0"])
def test_v0_state_has_no_one_hot_for_a_new_shape_and_names_the_v1_id(make_env, env_id):
    v1 = env_id.replace("-v0", "-v1")
    for shape in ("hexagon", "kite"):
        with pytest.raises(ValueError, match=f"use {v1}") as raised:
            make_env(env_id, shape=shape, obs_mode="state")
        assert isinstance(raised.value, UnsupportedShapeError)
        env = make_env(v1, shape=shape, obs_mode="state")  # v1's state has no one-hot
        obs, _ = env.reset(seed=0)
        assert obs.shape == (len(STATE_NAMES_GOAL),) and not any(
            "is_" in n for n in STATE_NAMES_GOAL
        )
        make_env(env_id, shape=shape, obs_mode="features").reset(seed=0)
    env = make_env(env_id, shape="random", obs_mode="state")
    assert env.observation_space.shape == (18,) and len(STATE_NAMES) == 18
    assert STATE_NAMES[6:9] == ("is_triangle", "is_rectangle", "is_pentagon")
    obs, info = env.reset(seed=11)  # a triangle
    assert info["shape"] == "triangle" and obs[6:9].tolist() == [1.0, 0.0, 0.0]


def test_eval_and_record_refuse_v0_state_with_a_new_shape_in_one_line(tmp_path, capsys):
    from ebvs_gym.train import record
    from ebvs_gym.train.evaluate import EvaluationError, evaluate

    with pytest.raises(EvaluationError, match="EBVSPick-v1"):
        evaluate("ebvs", "ebvs_gym/EBVSPick-v0", ["kite"], 1, obs_mode="state", progress=False)
    argv = ["--policy", "ebvs", "--env", "ebvs_gym/EBVSReach-v0", "--episodes", "1",
            "--obs-mode", "state", "--shape", "hexagon", "--out", "probe",
            "--data-path", str(tmp_path)]  # fmt: skip
    with pytest.raises(SystemExit) as exited:
        record.main(argv)
    assert exited.value.code == 2 and "use ebvs_gym/EBVSReach-v1" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing recorded


# What shape="random" drew for seeds 0-19 before the registry (the code at 3ff703f): shape,
# circumradius (m), x (m) once the reset has settled the scene. The registry must not change a
# draw. The settling moves the object some 30-50 micrometres, differently with the CPU and the
# MuJoCo release (on the 2026-12-23 machine, up to 53 um from the record with mujoco 4.2.0,
# 5 um with 4.0.1): x is compared within 0.2 mm; a draw off the stream puts it centimetres away.
PUBLISHED_DRAWS = [
    ("pentagon", 0.050331, 0.54316), ("rectangle", 0.068973, 1.080866),
    ("pentagon", 0.051838, 0.565811), ("pentagon", 0.061643, 0.517058),
    ("pentagon", 0.051617, 0.733926), ("pentagon", 0.055716, 0.968268),
    ("rectangle", 0.05749, 0.601184), ("pentagon", 0.054504, 1.038819),
    ("pentagon", 0.065771, 1.109924), ("rectangle", 0.065551, 0.556586),
    ("pentagon", 0.052986, 0.49406), ("triangle", 0.050574, 0.72443),
    ("rectangle", 0.053586, 1.077935), ("pentagon", 0.055229, 1.005713),
    ("triangle", 0.067202, 0.615148), ("pentagon", 0.050897, 0.974513),
    ("rectangle", 0.056962, 0.670288), ("pentagon", 0.057362, 0.457146),
    ("pentagon", 0.051654, 0.896726), ("rectangle", 0.051201, 1.061437),
]  # fmt: skip


@pytest.mark.parametrize("env_id", ["ebvs_gym/EBVSPick-v0", "ebvs_gym/EBVSReach-v1"])
def test_random_draws_the_paper_shapes_with_the_published_stream(make_env, env_id):
    env = make_env(env_id, shape="random", obs_mode="state").unwrapped
    draws = []
    for seed in range(20):
        env.reset(seed=seed)
        scene = env.scene
        draws.append(
            (
                env.task.current_shape,
                round(scene.object.circumradius_m, 6),
                float(scene.object.pose()[0][0]),
            )
        )
    assert [d[:2] for d in draws] == [d[:2] for d in PUBLISHED_DRAWS]
    np.testing.assert_allclose([d[2] for d in draws], [d[2] for d in PUBLISHED_DRAWS], atol=2e-4)


# ---------------------------------------------------------------- the controller
def test_polygon_centroid_is_the_centroid_of_any_convex_polygon_seen_whole():
    kite = 100.0 + 30 * unit_polygon("kite")
    np.testing.assert_allclose(polygon_centroid(kite), [100.0, 100.0], atol=1e-9)
    shuffled = kite[[2, 0, 3, 1]]
    np.testing.assert_allclose(polygon_centroid(shuffled), [100.0, 100.0], atol=1e-9)
    inside = np.vstack([kite, [[101.0, 99.0]]])  # a false corner inside: ignored
    np.testing.assert_allclose(polygon_centroid(inside), [100.0, 100.0], atol=1e-9)
    assert polygon_centroid(kite[:2]) is None
    assert polygon_centroid(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])) is None


@pytest.mark.parametrize("unfitted", ["mean", "polygon"])
def test_after_the_wait_a_non_cyclic_polygon_is_servoed_on_the_unfitted_centre(unfitted):
    """A kite whose centroid sits on p_cc: no circle fits its four corners, so the controller
    first holds their mean at the image centre; after the wait it servoes ``unfitted_centre``
    onto p_cc: the mean (the default, as published), or the polygon's centroid, already there,
    so that it goes on to align."""
    from test_policy import GEOMETRY, seen

    config = EBVSPolicyConfig(unfitted_centre=unfitted, centred_px=0.2)
    policy = EBVSPolicy(
        gym.spaces.Box(-np.inf, np.inf, (seen((0, 0), 0).size,), np.float32),
        gym.spaces.Box(-1, 1, (5,), np.float32),
        config,
        GEOMETRY,
    )
    desired = np.array([120 + 243 * 0.06 / 0.35, 90.0])
    corners = desired + 30 * unit_polygon("kite")
    mean = corners.mean(axis=0)
    assert (
        np.linalg.norm(mean - desired) > 2 * config.centred_px
        and circumcentre(corners, 3.0) is None
    )
    vec = seen(tuple(mean), contiguity=4, desired_px=tuple(desired), corners=corners)
    wait = round(config.partial_view_patience_s / GEOMETRY.control_period_s)
    for _ in range(wait - 1):
        action = policy.predict(vec)[0]
        assert policy.phase() == Phase.REACH and policy._states[0].partial_s < 2.0
    assert abs(action[0]) > 0.1  # the mean toward the image centre, 42 px off
    phases = []
    for _ in range(config.centred_steps + 3):
        action = policy.predict(vec)[0]
        phases.append(policy.phase())
    if unfitted == "polygon":
        assert Phase.ALIGN in phases  # centred on the centroid
    else:
        assert set(phases) == {Phase.REACH} and np.abs(action[:2]).max() > 1e-4


def _assert_mesh_matches_corners(scene: Scene) -> None:
    """The active geom's mesh, as simulated, has its vertices at PrismObject.corners."""
    model, data, geom = scene.model, scene.data, scene.object.geom_id
    mesh = model.geom_dataid[geom]
    local = model.mesh_vert[model.mesh_vertadr[mesh] :][: model.mesh_vertnum[mesh]]
    world = local @ data.geom_xmat[geom].reshape(3, 3).T + data.geom_xpos[geom]
    corners = scene.object.corners()
    gaps = np.linalg.norm(world[:, None] - corners[None], axis=2)
    assert gaps.min(axis=0).max() < 1e-6 and gaps.min(axis=1).max() < 1e-6
    assert (
        mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"object_{scene.object.shape}") == geom
    )
