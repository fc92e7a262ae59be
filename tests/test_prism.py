"""`ebvs_gym.sim.prism`: the prism's shape, errors, velocity, hidden shapes and inertia, on
MuJoCo's model (the object's queries under physics are in tests/test_scene.py)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ebvs_gym.envs.config import load_env_config
from ebvs_gym.sim import Scene, SceneConfig
from ebvs_gym.sim.model import HIDDEN_GEOM_GROUP
from ebvs_gym.sim.prism import set_body_inertia


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def test_a_rectangle_takes_its_configured_aspect():
    scene = Scene(SceneConfig.from_dict({"object": {"rectangle": {"aspect": 0.3}}}))
    scene.object.set("rectangle", 0.1, 0.04, (0.7, 0.1), 0.0)
    vertices = scene.object.vertices_xy() - [0.7, 0.1]
    long, short = np.ptp(vertices[:, 0]), np.ptp(vertices[:, 1])  # the long side along x
    assert short / long == pytest.approx(0.3)
    assert np.hypot(long, short) / 2 == pytest.approx(0.1)  # the circumradius: half a diagonal


BAD = [  # (set's arguments changed, the error's words)
    ({"circumradius_m": 0.5}, r"\bcircumradius_m=0.5 is outside \[0.02, 0.15\]"),
    ({"height_m": 0.2}, r"\bheight_m=0.2 is outside \[0.01, 0.15\]"),
    ({"height_m": "tall"}, r"\bheight_m must be a number"),
    ({"xy_m": (0.7, 0.0, 0.0)}, r"\bxy_m must have shape \(2,\)"),
    ({"yaw_rad": np.nan}, r"\byaw_rad must be finite"),
    ({"rgba": (1.0, np.inf, 0.0, 1.0)}, r"\brgba must be finite"),
    ({"rgba": (2.0, 0.0, 0.0, 1.0)}, r"rgba values must lie in \[0, 1\]"),
    ({"mass_kg": 3.0}, r"\bmass_kg=3.0 is outside \[0.005, 2.0\]"),
    ({"mass_kg": np.nan}, r"\bmass_kg must be finite"),
    (
        {"shape": "octagon"},
        r"'octagon' is not one of this scene's triangle, rectangle, pentagon, [^(]*"
        r"\(a shape registered after a Scene was built needs a new Scene\)$",
    ),
]


@pytest.mark.parametrize(("change", "says"), BAD, ids=[str(c) for c, _ in BAD])
def test_each_bad_argument_is_named_with_its_bounds(scene, change, says):
    args = {
        "shape": "triangle", "circumradius_m": 0.05, "height_m": 0.04, "xy_m": (0.7, 0.0),
        "yaw_rad": 0.0,
    } | change  # fmt: skip
    error = TypeError if change.get("height_m") == "tall" else ValueError
    with pytest.raises(error, match=says):
        scene.object.set(**args)


def test_the_velocity_is_the_objects_own_among_the_distractors():
    """Linear velocity as MuJoCo's free joint stores it, angular turned from the body's frame
    into the world's; the distractors' joints, next in qvel, are not read."""
    scene = Scene(load_env_config("clutter").scene)
    assert scene.model.njnt > 8  # the arm's, the object's and the distractors' free joints
    scene.object.set("triangle", 0.05, 0.04, (0.7, 0.0), 0.8)
    adr = scene.model.jnt_dofadr[scene.model.joint("object_freejoint").id]
    assert adr + 6 < scene.model.nv  # something after the object's six
    scene.data.qvel[adr : adr + 6] = [0.1, -0.2, 0.3, 0.5, 0.0, -0.4]
    scene.data.qvel[adr + 6 :] = 7.0
    rotation = scene.data.xmat[scene.model.body("object").id].reshape(3, 3)
    want = np.concatenate([[0.1, -0.2, 0.3], rotation @ [0.5, 0.0, -0.4]])
    np.testing.assert_allclose(scene.object.velocity(), want)


def test_hidden_shapes_neither_touch_nor_show_and_the_shown_keeps_its_colour(scene):
    """After set("pentagon"), resting on the table: every contact of the object is the
    pentagon's geom; the other shapes' geoms are in the group the renderer leaves out and
    transparent; the pentagon's colour is on both its geom and its material (MuJoCo's
    default grey included, where the material's would otherwise win)."""
    grey = (0.5, 0.5, 0.5, 1.0)
    scene.object.set("pentagon", 0.05, 0.04, (0.7, 0.0), 0.3, rgba=grey)
    scene.step(50)  # settled onto the table
    body = scene.model.body("object").id
    model, geoms = scene.model, scene.data.contact.geom[: scene.data.ncon]
    touching = [g for g in geoms.ravel() if model.geom_bodyid[g] == body]
    active = model.geom("object_pentagon").id
    assert touching and set(touching) == {active}
    for shape in ("triangle", "rectangle"):
        hidden = model.geom(f"object_{shape}").id
        assert model.geom_group[hidden] == HIDDEN_GEOM_GROUP and model.geom_rgba[hidden, 3] == 0
        assert model.geom_contype[hidden] == 0 and model.geom_conaffinity[hidden] == 0
    assert model.geom_group[active] == 0
    np.testing.assert_array_equal(model.geom_rgba[active], grey)
    np.testing.assert_array_equal(model.mat_rgba[model.geom_matid[active]], grey)


def test_a_general_inertia_is_set_on_its_principal_axes(scene):
    """An inertia with products (a polygon with no symmetry axis along x or y): MuJoCo's
    principal moments and frame reproduce it, whichever handedness eigh gives its axes (both
    occur here, and right-handed frames whose determinant rounds below 1)."""
    model, body = scene.model, scene.model.body("object").id
    handedness = set()
    for moments in ([2e-4, 5e-4, 6e-4], [6e-4, 2e-4, 5e-4]):
        for angle in np.linspace(0.1, 3.0, 30):
            c, s = np.cos(angle), np.sin(angle)
            turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            inertia = turn @ np.diag(moments) @ turn.T
            handedness.add(bool(np.linalg.det(np.linalg.eigh(inertia)[1]) > 0))
            set_body_inertia(model, body, inertia, 0.3)
            frame = np.zeros(9)
            mujoco.mju_quat2Mat(frame, model.body_iquat[body])
            frame = frame.reshape(3, 3)
            principal = frame @ np.diag(model.body_inertia[body]) @ frame.T
            np.testing.assert_allclose(principal, inertia, rtol=0, atol=1e-12)
    assert handedness == {True, False}
    scene.object.set("triangle", 0.05, 0.04, (0.7, 0.0), 0.0)  # the fixture's object again


def test_set_gives_the_object_its_mass_alone_and_stops_it_alone():
    """The mass lands on the object's body (the arm's links keep theirs), and set() zeroes
    the object's velocity, not the distractor's after it in qvel."""
    scene = Scene(load_env_config("clutter").scene)
    model, data = scene.model, scene.data
    links = model.body_mass[: model.body("object").id].copy()
    adr = model.jnt_dofadr[model.joint("object_freejoint").id]
    data.qvel[adr:] = 0.5
    scene.object.set("pentagon", 0.05, 0.04, (0.7, 0.0), 0.0, mass_kg=0.3)
    assert scene.object.mass_kg == 0.3 and model.body_mass[model.body("object").id] == 0.3
    np.testing.assert_array_equal(model.body_mass[: model.body("object").id], links)
    np.testing.assert_array_equal(data.qvel[adr : adr + 6], 0.0)
    np.testing.assert_array_equal(data.qvel[adr + 6 :], 0.5)
