"""The main job: the scripted controller on seeded episodes, and SB3's evaluation helper."""

import json

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import ebvs_gym
from policies import EBVSPolicy
from train import evaluate

PICK, REACH = ebvs_gym.ENV_IDS[:2]


def test_smoke_evaluation_grasps_every_shape(tmp_path):
    """One seeded episode per shape: success, and the grasp error within the target's max."""
    out = tmp_path / "eval"
    plot = tmp_path / "path.png"
    args = ["--episodes", "1", "--seed", "0", "--out", str(out), "--plot", str(plot)]
    assert evaluate.main(args) == 0
    episodes = json.loads((out / "episodes.json").read_text())
    assert [e["shape"] for e in episodes] == ["triangle", "rectangle", "pentagon"]
    for episode in episodes:
        assert episode["success"], episode
        assert episode["grasp_error_mm"] < 20.0, episode
        assert episode["n_switch"] <= episode["n_switch_total"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["all"]["success_rate"] == 1.0
    assert plot.stat().st_size > 10_000
    assert (out / "episodes.csv").read_text().count("\n") == 4


def test_evaluate_policy_runs_the_script_on_a_vector_env():
    def make():
        return Monitor(gym.make(PICK, obs_mode="features", shape="rectangle"))

    vec = DummyVecEnv([make, make])
    vec.seed(3)
    policy = EBVSPolicy(vec.observation_space, vec.action_space)
    successes = []

    def record(locals_, _globals):
        if locals_["done"]:
            successes.append(locals_["info"]["is_success"])

    try:
        rewards, lengths = evaluate_policy(
            policy, vec, n_eval_episodes=2, return_episode_rewards=True, callback=record
        )
    finally:
        vec.close()
    assert successes == [True, True]
    assert all(length < 1500 for length in lengths)
    assert np.all(np.isfinite(rewards))


def test_video_writer_writes_an_mp4(tmp_path):
    frames = [np.full((64, 96, 3), i * 20, np.uint8) for i in range(10)]
    path = tmp_path / "clip.mp4"
    evaluate.write_video(frames, path, fps=50)
    import cv2

    capture = cv2.VideoCapture(str(path))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 10
    capture.release()


def test_bad_policy_spec_is_a_clear_error():
    with pytest.raises(ValueError, match="must be 'ebvs' or 'ALGO:PATH'"):
        evaluate.main(["--policy", "ppo", "--episodes", "1", "--shape", "triangle"])
    with pytest.raises(FileNotFoundError, match="no trained model at"):
        evaluate.main(["--policy", "ppo:missing.zip", "--episodes", "1", "--shape", "triangle"])


def test_table_shows_a_dash_where_no_episode_defines_a_value():
    """Reach never attaches and a failed shape has no time to grasp: '-', not 'nan'."""
    failed = evaluate.EpisodeResult("rectangle", 9, False, np.nan, 0, 0, 750, 15.0, 3.3, "", 1198)
    table = evaluate.format_table(evaluate.summarise([failed]), with_paper=False)
    row = table.splitlines()[2]
    assert "nan" not in table
    assert row == "| rectangle | 1 (-) | 0% | - | - | 0 | - |"
