"""The twin suction cups on the real scene: contact per cup, attach only with both, release.

No physics steps: the object is placed and ``mj_forward`` finds the contacts of that state.
"""

import math
import re

import mujoco
import numpy as np
import pytest

from ebvs_gym.sim import Scene
from ebvs_gym.sim.gripper import SuctionGripper
from ebvs_gym.sim.model import CUP_NAMES

HEIGHT = 0.04  # the prisms' height in these tests (m)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return Scene()


def _adhesion_ids(scene: Scene) -> list[int]:
    return [scene.model.actuator(n).id for n in ("suction_left", "suction_right")]


def _site(scene: Scene, name: str) -> np.ndarray:
    return scene.data.site_xpos[scene.model.site(name).id].copy()


def _press_into_cups(scene: Scene, shape: str, radius: float, xy: np.ndarray) -> None:
    """A prism centred at ``xy``, raised until its top face is 0.5 mm into the cups' lips."""
    cups = scene.gripper.center()
    scene.object.set(shape, radius, HEIGHT, xy, 0.0)
    scene.data.qpos[scene.object.qpos_adr + 2] = cups[2] - HEIGHT / 2 + 0.0005
    mujoco.mj_forward(scene.model, scene.data)


@pytest.mark.parametrize(
    ("under", "touching"),
    [("cup_left_site", (True, False)), ("cup_right_site", (False, True))],
)
def test_each_cup_alone_reports_its_own_contact_and_never_attaches(scene, under, touching):
    """A small prism under one cup: that cup's flag alone is set (left first, right second),
    and with suction on neither attached() nor either adhesion control turns on."""
    scene.reset()
    _press_into_cups(scene, "triangle", 0.02, _site(scene, under)[:2])
    assert scene.gripper.contacts() == touching
    scene.gripper.set_suction(True)
    scene.gripper.adhere()
    assert scene.gripper.suction and not scene.gripper.attached()
    np.testing.assert_array_equal(scene.data.ctrl[_adhesion_ids(scene)], [0.0, 0.0])
    scene.reset()


def test_both_cups_with_suction_attach_and_release_turns_both_controls_off(scene):
    """Both cups on a wide prism: the adhesion follows the command, both controls together,
    through on, off, on again and a reset."""
    scene.reset()
    _press_into_cups(scene, "pentagon", 0.05, scene.gripper.center()[:2])
    assert scene.gripper.contacts() == (True, True)
    ids = _adhesion_ids(scene)
    for suction in (True, False, True):
        scene.gripper.set_suction(suction)
        scene.gripper.adhere()
        assert scene.gripper.attached() == suction
        np.testing.assert_array_equal(scene.data.ctrl[ids], [float(suction)] * 2)
    scene.reset()
    assert not scene.gripper.suction and not scene.gripper.attached()
    np.testing.assert_array_equal(scene.data.ctrl[ids], [0.0, 0.0])


def test_adhesion_follows_the_current_contacts_not_a_past_attach(scene):
    """Attached, then the object lowered out of the cups with suction still on: the next
    adhere() turns both controls off (no latch); one cup back in contact is still off; both
    back, on again."""
    scene.reset()
    _press_into_cups(scene, "pentagon", 0.05, scene.gripper.center()[:2])
    ids, z = _adhesion_ids(scene), scene.object.qpos_adr + 2
    pressed = scene.data.qpos[z]
    scene.gripper.set_suction(True)
    steps = [
        (pressed, (True, True), 1.0),
        (pressed - 0.01, (False, False), 0.0),  # 1 cm below the lips
        (pressed, (True, True), 1.0),
    ]
    for height, touching, control in steps:
        scene.data.qpos[z] = height
        mujoco.mj_forward(scene.model, scene.data)
        scene.gripper.adhere()
        assert scene.gripper.contacts() == touching
        assert scene.gripper.attached() == (control == 1.0)
        np.testing.assert_array_equal(scene.data.ctrl[ids], [control] * 2)
    # From attached to one cup alone: the right cup's prism replaces the wide one.
    _press_into_cups(scene, "triangle", 0.02, _site(scene, "cup_right_site")[:2])
    scene.gripper.adhere()
    assert scene.gripper.contacts() == (False, True) and not scene.gripper.attached()
    np.testing.assert_array_equal(scene.data.ctrl[ids], [0.0, 0.0])
    scene.reset()


def test_adhesion_writes_only_the_two_suction_controls(scene):
    """The arm's actuators keep their controls when the cups attach and release."""
    scene.reset()
    _press_into_cups(scene, "pentagon", 0.05, scene.gripper.center()[:2])
    ids = _adhesion_ids(scene)
    others = np.setdiff1d(np.arange(scene.model.nu), ids)
    assert others.size >= 6
    scene.data.ctrl[others] = np.linspace(-0.3, 0.4, others.size)
    before = scene.data.ctrl[others].copy()
    for suction in (True, False):
        scene.gripper.set_suction(suction)
        scene.gripper.adhere()
        np.testing.assert_array_equal(scene.data.ctrl[ids], [float(suction)] * 2)
        np.testing.assert_array_equal(scene.data.ctrl[others], before)
    scene.reset()


def test_a_new_gripper_starts_off_and_drives_only_the_suction_actuators(scene):
    """Built on a state where both cups touch the object, a new gripper does not pull until
    told to; then it sets the two suction controls and no other."""
    scene.reset()
    _press_into_cups(scene, "pentagon", 0.05, scene.gripper.center()[:2])
    ids = _adhesion_ids(scene)
    others = np.setdiff1d(np.arange(scene.model.nu), ids)
    scene.data.ctrl[others] = 0.25
    fresh = SuctionGripper(scene.model, scene.data, scene.object)
    assert fresh.suction is False
    assert fresh.contacts() == (True, True) and not fresh.attached()
    assert fresh.touches() == (True, True) and not fresh.on_distractor()  # none to feel
    fresh.adhere()
    np.testing.assert_array_equal(scene.data.ctrl[ids], [0.0, 0.0])
    fresh.set_suction(True)
    fresh.adhere()
    np.testing.assert_array_equal(scene.data.ctrl[ids], [1.0, 1.0])
    np.testing.assert_array_equal(scene.data.ctrl[others], 0.25)
    fresh.reset()
    np.testing.assert_array_equal(scene.data.ctrl[ids], [0.0, 0.0])
    np.testing.assert_array_equal(scene.data.ctrl[others], 0.25)
    scene.reset()


def test_contacts_count_only_the_target_object(scene):
    """The object far from the cups, 1 mm into the table: contacts, none of them a cup's."""
    scene.reset()
    away = scene.gripper.center()[:2] + np.array([0.15, 0.1])
    scene.object.set("rectangle", 0.03, HEIGHT, away, 0.0)
    scene.data.qpos[scene.object.qpos_adr + 2] -= 0.001
    mujoco.mj_forward(scene.model, scene.data)
    assert scene.data.ncon > 0  # the object touches the table
    assert scene.gripper.contacts() == (False, False)
    scene.gripper.set_suction(True)
    assert not scene.gripper.attached()
    scene.reset()


def test_geoms_are_the_left_then_the_right_cup(scene):
    expected = [scene.model.geom(f"{name}_geom").id for name in CUP_NAMES]
    assert scene.gripper.geoms.tolist() == expected
    assert CUP_NAMES == ("cup_left", "cup_right")


@pytest.mark.parametrize("value", [True, False, np.bool_(True), np.bool_(False)])
def test_set_suction_takes_bools_and_stores_a_python_bool(scene, value):
    scene.gripper.set_suction(not value)
    scene.gripper.set_suction(value)
    assert scene.gripper.suction is bool(value)
    scene.gripper.reset()


@pytest.mark.parametrize("value", [1, 0, 1.0, "on", None])
def test_set_suction_rejects_non_bools_and_names_the_value(scene, value):
    scene.gripper.reset()
    with pytest.raises(TypeError, match=f"suction must be a bool, got {re.escape(repr(value))}"):
        scene.gripper.set_suction(value)
    assert scene.gripper.suction is False  # unchanged


def test_center_is_the_midpoint_of_the_cup_lips_and_a_copy(scene):
    scene.reset()
    left, right = _site(scene, "cup_left_site"), _site(scene, "cup_right_site")
    centre = scene.gripper.center()
    np.testing.assert_allclose(centre, (left + right) / 2, atol=1e-12)
    centre[:] = 0.0  # the caller's array, not the simulation's
    np.testing.assert_allclose(scene.gripper.center(), (left + right) / 2, atol=1e-12)


@pytest.mark.parametrize("turn", [0.4, -0.9, 2.0, -2.5])
def test_axis_yaw_is_the_cup_line_heading_wrapped_to_half_a_turn(scene, turn):
    """Turned about the last wrist joint, the cup line's heading (from the two lips' positions,
    as a line without sign) is reported in [-pi/2, pi/2)."""
    scene.reset()
    joint = scene.model.joint("wrist_3_joint")
    scene.data.qpos[joint.qposadr[0]] += turn
    mujoco.mj_forward(scene.model, scene.data)
    left, right = _site(scene, "cup_left_site"), _site(scene, "cup_right_site")
    heading = math.atan2(right[1] - left[1], right[0] - left[0])
    yaw = scene.gripper.axis_yaw()
    assert -math.pi / 2 <= yaw < math.pi / 2
    # The same line: the heading differs by a whole number of half turns.
    half_turns = (heading - yaw) / math.pi
    assert half_turns == pytest.approx(round(half_turns), abs=1e-9)
    # The cups lie along the camera's x axis, so the line's heading is the camera's yaw.
    camera = math.atan2(math.sin(scene.camera_yaw()), math.cos(scene.camera_yaw()))
    expected = camera - math.pi * math.floor(camera / math.pi + 0.5)
    assert yaw == pytest.approx(expected, abs=1e-9)
    scene.reset()
