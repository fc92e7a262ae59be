"""A hand-eye calibration error (the sensor off the frame the robot moves) and the
controller's calibration from events: the scene's sensor pose, the measured correction of
p_cc, grasps with it, and ``ebvs-calibrate``."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import yaml
from ebvs_gym.train import calibrate as calibrate_cli
from ebvs_gym.train.agents import load_policy, scripted_config
from ebvs_gym.train.episodes import run_episode

from ebvs_gym.config import ConfigError
from ebvs_gym.envs.config import load_env_config
from ebvs_gym.sim import Scene, SceneConfig

HAND_EYE_OFFSET_M = np.array([0.0045, -0.004])  # configs/env/hand_eye_error.yaml's
PICK = "ebvs_gym/EBVSPick-v0"


def _scene(offset=(0.0, 0.0, 0.0), tilt=(0.0, 0.0)) -> Scene:
    camera = SceneConfig().camera.replace(sensor_offset_m=offset, sensor_tilt_deg=tilt)
    return Scene(SceneConfig().replace(camera=camera))


def test_without_an_error_the_sensor_is_the_calibrated_camera() -> None:
    scene = _scene()
    for calibrated, sensor in zip(scene.camera_pose(), scene.sensor_pose(), strict=True):
        np.testing.assert_array_equal(calibrated, sensor)


def test_the_sensor_sits_and_looks_where_the_error_puts_it() -> None:
    scene = _scene(offset=(0.0045, -0.004, 0.002), tilt=(1.5, 0.0))
    (r_cal, c_cal), (r_sensor, c_sensor) = scene.camera_pose(), scene.sensor_pose()
    np.testing.assert_allclose(r_cal.T @ (c_sensor - c_cal), [0.0045, -0.004, 0.002], atol=1e-12)
    assert math.degrees(math.acos(r_cal[:, 2] @ r_sensor[:, 2])) == pytest.approx(1.5)
    # a turn about x tilts the axis towards -y: a point on the calibrated axis shows below it
    tilted = _scene(tilt=(1.5, 0.0))
    rotation, centre = tilted.camera_pose()
    f, cx, cy = tilted.intrinsics
    pixel = tilted.project(centre + 0.3 * rotation[:, 2])
    np.testing.assert_allclose(pixel - [cx, cy], [0.0, f * math.tan(math.radians(1.5))], atol=1e-6)


def test_a_tilt_beyond_its_bounds_is_refused_by_name() -> None:
    with pytest.raises(ConfigError, match="sensor_tilt_deg"):
        load_env_config({"scene": {"camera": {"sensor_tilt_deg": [20.0, 0.0]}}})


@pytest.mark.parametrize(
    ("preset", "expected_m"),
    [
        ("hand_eye_error", -HAND_EYE_OFFSET_M),  # the cups show where the sensor moved from
        ("paper", np.zeros(2)),
        # the same offset, the frame the robot turns about moved with the sensor: the turn
        # is then about the believed cups, and the arm's kinematics show the cups moving
        ("misaligned", -HAND_EYE_OFFSET_M),
    ],
)
def test_the_turn_measures_what_the_events_can_show(preset, expected_m) -> None:
    (measured,) = calibrate_cli.calibrate(PICK, preset, episodes=1, seed=100_000, progress=False)
    assert measured is not None
    np.testing.assert_allclose(measured, expected_m, atol=0.0015)


@pytest.mark.parametrize(("shape", "seed"), [("triangle", 1), ("pentagon", 0)])
def test_the_correction_brings_the_grasp_back_to_the_calibrated_robots(shape, seed, tmp_path):
    errors = {}
    for name, preset, correction in (
        ("calibrated robot", "paper", None),
        ("hand-eye error", "hand_eye_error", None),
        ("corrected", "hand_eye_error", (-HAND_EYE_OFFSET_M).tolist()),
    ):
        path = tmp_path / f"{preset}.yaml"
        path.write_text(yaml.safe_dump({"pcc_correction_m": correction}))
        env = gym.make(PICK, shape=shape, config=preset)
        result = run_episode(env, load_policy(f"ebvs:{path}", env), seed=seed)
        env.close()
        assert result.success, name
        errors[name] = result.grasp_error_mm
    assert errors["hand-eye error"] > errors["calibrated robot"] + 2.0, errors
    assert abs(errors["corrected"] - errors["calibrated robot"]) < 1.0, errors


def test_ebvs_calibrate_writes_a_policy_yaml_the_controller_loads(tmp_path, capsys) -> None:
    base = tmp_path / "fast.yaml"
    base.write_text("reach_speed_m_s: 0.2\ncalibrate_turn_deg: 90.0\n")
    out = tmp_path / "calibrated.yaml"
    argv = ["--config", "hand_eye_error", "--episodes", "1", "--policy", f"ebvs:{base}"]
    assert calibrate_cli.main([*argv, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "seed 100000:" in printed and f"policy: ebvs:{out}" in printed
    config = scripted_config(f"ebvs:{out}")
    assert config.reach_speed_m_s == 0.2 and config.calibrate_turn_deg == 0.0
    np.testing.assert_allclose(config.pcc_correction_m, [-0.0045, 0.004], atol=0.0012)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--turn-deg", "5"], "--turn-deg must lie in [10, 180]"),
        (["--policy", "ppo:model.zip"], "only the scripted controller calibrates"),
        (["--config", "no_such_preset"], "no_such_preset"),
    ],
)
def test_ebvs_calibrate_refuses_bad_arguments_in_one_line(argv, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        calibrate_cli.main([*argv, "--out", str(tmp_path / "c.yaml")])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "c.yaml").exists()


def test_ebvs_calibrate_keeps_an_existing_file(tmp_path, capsys) -> None:
    out = tmp_path / "c.yaml"
    out.write_text("mine\n")
    with pytest.raises(SystemExit):
        calibrate_cli.main(["--episodes", "1", "--out", str(out)])
    assert "--overwrite" in capsys.readouterr().err and out.read_text() == "mine\n"
