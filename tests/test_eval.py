"""The main job: the scripted controller on seeded episodes, and SB3's evaluation helper."""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from ebvs_gym.policies import EBVSPolicy
from ebvs_gym.train import evaluate, pictures, records, tables
from ebvs_gym.train.agents import algorithm_class, saved_algorithm
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import ebvs_gym

PICK, REACH, PICK_V1, REACH_V1 = ebvs_gym.ENV_IDS[:4]
# One short episode of Reach-v1 (an override may follow: argparse takes the last).
SHORT = ["--env", REACH_V1, "--shape", "triangle", "--episodes", "1", "--max-episode-steps", "3"]


def test_smoke_evaluation_grasps_every_shape(tmp_path, capsys):
    """One seeded episode per shape: success, and the grasp error within the target's max."""
    out = tmp_path / "eval"
    plot = tmp_path / "path.png"
    args = ["--episodes", "1", "--seed", "0", "--out", str(out), "--plot", str(plot)]
    assert evaluate.main(args) == 0
    assert "Paper's values" in capsys.readouterr().out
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
    pictures.write_video(frames, path, fps=50)
    import cv2

    capture = cv2.VideoCapture(str(path))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 10
    capture.release()


def test_table_shows_a_dash_where_no_episode_defines_a_value():
    """Reach never attaches and a failed shape has no time to grasp: '-', not 'nan'."""
    failed = records.EpisodeResult("rectangle", 9, False, np.nan, 0, 0, 750, 15.0, 3.3, "", 1198)
    table = tables.format_table(tables.summarise([failed]), with_paper=False)
    row = table.splitlines()[2]
    assert "nan" not in table
    assert row == "| rectangle | 1 (-) | 0% | - | - | 0 | - |"


def one_line_error(capsys, argv: list[str]) -> str:
    """ebvs-eval's stderr for ``argv``, checked to be one line with exit status 2."""
    with pytest.raises(SystemExit) as exit_info:
        evaluate.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ebvs-eval: error: "), err
    return err


def saved_model(algo: str, folder: Path) -> Path:
    """An untrained model of ``algo`` on Pendulum (3 observations, 1 action), saved."""
    kwargs = {"buffer_size": 10} if algo == "sac" else {}
    model = algorithm_class(algo)("MlpPolicy", gym.make("Pendulum-v1"), device="cpu", **kwargs)
    model.save(folder / f"{algo}.zip")
    return folder / f"{algo}.zip"


@pytest.fixture(scope="module")
def ppo_zip(tmp_path_factory) -> Path:
    return saved_model("ppo", tmp_path_factory.mktemp("models"))


def test_the_saving_algorithm_is_read_from_the_zip(tmp_path):
    """A2C, PPO and TRPO share their policy classes: the saved hyperparameters tell them apart."""
    for algo in ("a2c", "ppo", "trpo", "sac"):
        assert saved_algorithm(saved_model(algo, tmp_path)) is algorithm_class(algo)


ERRORS = [  # (arguments over SHORT, what stderr says); {tmp}: the test's folder, {zip}: PPO's
    (["--policy", "ppo"], "--policy 'ppo' must be 'ebvs', 'ebvs:POLICY.yaml', 'ALGO:PATH'"),
    (["--policy", "ebvs:{tmp}/bad.yaml"], "ebvs:{tmp}/bad.yaml: unknown key(s) 'scene' in"),
    (["--policy", "ebvs:{tmp}/no.yaml"], "ebvs:{tmp}/no.yaml: config file {tmp}/no.yaml does not"),
    (["--policy", "ebvs:{tmp}/look.yaml"], "look.yaml: servo_point 'image_centre' does not servo"),
    (["--policy", "nope:x.zip"], "unknown algorithm 'nope'; known: a2c"),
    (["--policy", "ppo:{tmp}/missing.zip"], "no trained model at {tmp}/missing.zip"),
    (["--policy", "ppo:{tmp}/notes.txt"], "{tmp}/notes.txt is not a model saved by Stable-"),
    (["--policy", "sac:{zip}"], "{zip} was saved by PPO, not SAC: use --policy ppo:{zip}"),
    (["--policy", "ppo:{zip}"], "takes observations of shape (3,) but ebvs_gym/EBVSReach-v1"),
    (["--obs-mode", "state"], "--policy ebvs reads the 'features' observation"),
    (["--obs-mode", "pixels"], "argument --obs-mode: invalid choice: 'pixels' (choose from"),
    (["--config", "nonsense"], "neither a YAML file nor a preset; presets: clutter, dim"),
    (["--config", "{tmp}/bad.yaml"], "--config {tmp}/bad.yaml: unknown key(s) 'nonsense'"),
    (["--episodes", "0"], "argument --episodes: must be at least 1 (an integer), got '0'"),
    (["--seed", "-1"], "argument --seed: must be at least 0 (an integer), got '-1'"),
    (["--video", "{tmp}/clip.avi"], "--video {tmp}/clip.avi: the video is an MP4"),
    (["--plot", "{tmp}/path.nope"], "matplotlib writes no .nope file; name it NAME.png"),
    (["--plot", "{tmp}/old.png"], "--plot {tmp}/old.png exists: pass --overwrite"),
    (["--out", "{tmp}/notes.txt"], "--out {tmp}/notes.txt is a file: name a folder"),
    (["--out", "{tmp}/past"], "--out {tmp}/past is not empty (a folder holds one run): pass --"),
    (["--out", "{tmp}", "--overwrite"], "--out {tmp} holds no episodes.json, so no past run"),
    (["--bogus"], "unrecognized arguments: --bogus"),
]


@pytest.mark.parametrize(("extra", "says"), ERRORS, ids=[" ".join(e[0]) for e in ERRORS])
def test_user_errors_are_one_line_with_exit_status_2(tmp_path, capsys, ppo_zip, extra, says):
    (tmp_path / "notes.txt").write_text("not a model\n")
    (tmp_path / "bad.yaml").write_text("scene:\n  nonsense: 1\n")
    (tmp_path / "look.yaml").write_text("servo_point: image_centre\ncalibrate_turn_deg: 90\n")
    (tmp_path / "old.png").write_bytes(b"a past run's")
    (tmp_path / "past").mkdir()
    (tmp_path / "past" / "episodes.json").write_text("[]")
    before = sorted(tmp_path.rglob("*"))
    argv = [
        *SHORT,
        "--out",
        str(tmp_path / "out"),
        *(a.format(tmp=tmp_path, zip=ppo_zip) for a in extra),
    ]
    err = one_line_error(capsys, argv)
    assert says.format(tmp=tmp_path, zip=ppo_zip) in err
    assert sorted(tmp_path.rglob("*")) == before  # nothing written, nothing cleared


def test_an_evaluation_folder_holds_one_evaluation(tmp_path, capsys):
    """A past evaluation is refused, or with --overwrite cleared first: no stale picture."""
    out = tmp_path / "eval"
    argv = [*SHORT, "--out", str(out), "--video", str(out / "episode.mp4")]
    assert evaluate.main(argv) == 0
    capsys.readouterr()
    (out / "old_path.png").write_bytes(b"a past run's")
    err = one_line_error(capsys, argv)
    assert f"--out {out} is not empty" in err and "--overwrite" in err
    assert (out / "old_path.png").exists()

    assert evaluate.main([*argv, "--overwrite", "--max-episode-steps", "2"]) == 0
    written = sorted(p.name for p in out.iterdir())
    assert written == ["episode.mp4", "episodes.csv", "episodes.json", "summary.json", "table.md"]
    (episode,) = json.loads((out / "episodes.json").read_text())
    assert episode["steps"] == 2  # the new run's
    assert "Paper's values" not in capsys.readouterr().out  # Reach is not the paper's task


def test_pick_v1_is_shown_beside_the_paper(tmp_path, capsys):
    argv = [*SHORT, "--env", PICK_V1, "--max-episode-steps", "1", "--out", str(tmp_path / "e")]
    assert evaluate.main(argv) == 0
    assert "Paper's values (real UR10, 5 trials per shape)" in capsys.readouterr().out


def test_evaluate_is_a_python_function(tmp_path):
    out = tmp_path / "run"
    results = evaluate.evaluate(
        "ebvs", REACH_V1, ["triangle", "pentagon"], 2, seed=5, max_episode_steps=2, out=out,
        progress=False,
    )  # fmt: skip
    assert [(r.shape, r.seed, r.steps) for r in results] == [
        ("triangle", 5, 2), ("triangle", 6, 2), ("pentagon", 5, 2), ("pentagon", 6, 2),
    ]  # fmt: skip
    assert len(json.loads((out / "episodes.json").read_text())) == 4
    with pytest.raises(evaluate.EvaluationError, match="episodes must be at least 1, got 0"):
        evaluate.evaluate("ebvs", REACH_V1, ["triangle"], 0)
    with pytest.raises(evaluate.EvaluationError, match="each must be one of triangle"):
        evaluate.evaluate("ebvs", REACH_V1, ["circle"], 1)
    with pytest.raises(evaluate.EvaluationError, match="not empty"):
        evaluate.evaluate("ebvs", REACH_V1, ["triangle"], 1, out=out)


def test_a_policy_yaml_configures_the_scripted_controller(make_env):
    from ebvs_gym.train.agents import load_policy

    env = make_env(REACH_V1, obs_mode="features")
    policy = load_policy("ebvs:configs/policy/exact_pixels.yaml", env)
    assert policy.config.pixel_origin == "sensor_centre"
    assert load_policy("ebvs", env).config.pixel_origin == "principal_point"


def test_the_fast_presets_pick_in_under_half_the_time():
    """configs/policy/fast.yaml with configs/env/fast.yaml (0.5 m/s): the same seeded pick,
    grasped within 4 mm, in under half the default's simulated time."""
    times = {}
    for policy, config in (("ebvs", None), ("ebvs:configs/policy/fast.yaml", "fast")):
        (result,) = evaluate.evaluate(policy, PICK, ["triangle"], 1, config=config, progress=False)
        assert result.success and result.grasp_error_mm < 4.0, policy
        times[policy] = result.time_s
    assert times["ebvs:configs/policy/fast.yaml"] < 0.5 * times["ebvs"]


def test_help_shows_every_default(capsys):
    with pytest.raises(SystemExit) as exit_info:
        evaluate.main(["--help"])
    assert exit_info.value.code == 0
    shown = " ".join(capsys.readouterr().out.split())
    for default in ("ebvs", "ebvs_gym/EBVSPick-v0", "20", "all", "0", "out/eval", "False"):
        assert f"(default: {default})" in shown


AGENTS = sorted((Path(__file__).parents[1] / "docs" / "agents").glob("*/best_model.zip"))


@pytest.mark.parametrize("model", AGENTS, ids=lambda p: p.parent.name)
def test_the_committed_agents_load_and_act_on_their_env(model):
    """The README's agents stay loadable: their observation layout and config still fit."""
    import yaml
    from ebvs_gym.train.evaluate import evaluate

    run = yaml.safe_load((model.parent / "config.yaml").read_text())
    spec = f"{run['algo']}:{model}"
    results = evaluate(spec, run["env_id"], ["triangle"], 1, max_episode_steps=3, progress=False)
    assert results[0].steps == 3 and not results[0].success  # nobody picks within 0.3 s
    from ebvs_gym.train.compare import training

    assert "?" not in training(spec)  # its run's steps and wall time, for ebvs-compare's table
