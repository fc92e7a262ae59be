"""ebvs-record: expert episodes into a Minari dataset, read back with Minari's own API."""

import math
import os
import re

import gymnasium as gym
import minari
import numpy as np
import pytest
from ebvs_gym.train import record as rec

import ebvs_gym

REACH = "ebvs_gym/EBVSReach-v0"
assert REACH in ebvs_gym.ENV_IDS
STEPS = 6  # a short time limit: the episodes are truncated after this many steps


def test_features_episodes_read_back_with_minari(tmp_path, monkeypatch, make_env):
    dataset = rec.record(
        "ebvs",
        REACH,
        2,
        "features",
        "reach-expert",
        shapes=["triangle", "pentagon"],
        seed=3,
        max_episode_steps=STEPS,
        data_path=tmp_path,
        progress=False,
    )
    assert dataset.id == "ebvs/reach-expert-v0"
    assert "MINARI_DATASETS_PATH" not in os.environ  # set only while recording
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ebvs"]  # no temporary folders left

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    loaded = minari.load_dataset("ebvs/reach-expert-v0")
    env = make_env(REACH, obs_mode="features", shape="triangle")
    assert loaded.observation_space == env.observation_space
    assert loaded.action_space == env.action_space
    assert loaded.total_episodes == 4

    meta = rec.episode_metadata(loaded)
    assert [m["seed"] for m in meta] == [3, 4, 3, 4]  # seed + i, for every shape in turn
    assert [m["shape"] for m in meta] == ["triangle", "triangle", "pentagon", "pentagon"]
    for episode, m in zip(loaded.iterate_episodes(), meta, strict=True):
        assert len(episode) == m["steps"] == m["total_steps"] == STEPS
        assert episode.observations.shape == (STEPS + 1, *env.observation_space.shape)
        assert episode.observations.dtype == np.float32
        assert episode.actions.shape == (STEPS, *env.action_space.shape)
        assert np.all(np.abs(episode.actions) <= 1.0)
        assert episode.truncations[-1] and not episode.terminations.any()
        assert m["is_success"] is False and m["failure"] == "" and m["n_switch"] >= 0
        assert math.isnan(m["grasp_error_mm"])  # Reach never attaches the cups
        assert m["rewards_sum"] == pytest.approx(float(episode.rewards.sum()))
    # Observation t + 1 is what action t led to: replayed on the same scene, the same rows.
    first = next(loaded.iterate_episodes())
    obs, _ = env.reset(seed=3)
    replayed = [obs] + [env.step(action)[0] for action in first.actions]
    np.testing.assert_array_equal(first.observations, np.stack(replayed))

    made = loaded.storage.metadata[rec.METADATA_KEY]
    assert made["env_id"] == REACH and made["obs_mode"] == "features" and made["policy"] == "ebvs"
    assert made["shapes"] == ["triangle", "pentagon"] and made["episodes_per_shape"] == 2
    assert made["env_config"] == env.unwrapped.config.to_dict()
    assert made["max_episode_steps"] == STEPS


def test_dart_noise_moves_the_env_but_the_dataset_keeps_the_experts_actions(tmp_path, make_env):
    from ebvs_gym.train.agents import load_policy

    common = {"shapes": "triangle", "seed": 5, "max_episode_steps": 12, "progress": False}
    clean, noisy = (
        next(
            rec.record(
                "ebvs", REACH, 1, "features", f"dart-{noise * 10:.0f}", data_path=tmp_path,
                action_noise=noise, **common,
            ).iterate_episodes()
        )
        for noise in (0.0, 0.5)
    )  # fmt: skip
    assert not np.array_equal(clean.observations[1:], noisy.observations[1:])
    # The stored actions are the expert's answers to what it saw, not the noisy ones done.
    env = make_env(REACH, obs_mode="features", shape="triangle")
    expert = load_policy("ebvs", env)
    answers = [
        expert.predict(obs, episode_start=np.array([t == 0]), deterministic=True)[0]
        for t, obs in enumerate(noisy.observations[:-1])
    ]
    np.testing.assert_array_equal(noisy.actions, np.stack(answers))
    err = re.escape("action_noise must be in [0, 1]")
    with pytest.raises(rec.RecordError, match=err):
        rec.record("ebvs", REACH, 1, "features", "x", data_path=tmp_path, action_noise=-1, **common)


def test_surfaces_and_state_store_what_a_learner_sees_while_the_expert_acts_alike(tmp_path):
    common = {
        "shapes": "rectangle",
        "seed": 1,
        "max_episode_steps": STEPS,
        "data_path": tmp_path,
        "progress": False,
    }
    features = rec.record("ebvs", REACH, 1, "features", "f", **common)
    surfaces = rec.record("ebvs", REACH, 1, "surfaces", "s", surface_size=(64, 48), **common)
    state = rec.record("ebvs", REACH, 1, "state", "x", **common)

    assert surfaces.observation_space == gym.spaces.Box(0, 255, (3, 48, 64), np.uint8)
    (episode,) = surfaces.iterate_episodes()
    assert episode.observations.dtype == np.uint8
    assert episode.observations.shape == (STEPS + 1, 3, 48, 64)
    assert episode.observations.any()  # the events of the first steps are there (no JPEG)
    assert surfaces.storage.metadata[rec.METADATA_KEY]["surface_size"] == [64, 48]
    (state_episode,) = state.iterate_episodes()
    assert state_episode.observations.shape == (STEPS + 1, *state.observation_space.shape)
    assert not np.allclose(state_episode.observations[0], 0.0)

    # The expert is fed the features whatever is stored: the same scene, the same actions.
    (feature_episode,) = features.iterate_episodes()
    np.testing.assert_array_equal(episode.actions, feature_episode.actions)
    np.testing.assert_array_equal(state_episode.actions, feature_episode.actions)

    # The env Minari recovers shows what the dataset holds.
    env = surfaces.recover_environment(eval_env=True)
    try:
        assert env.observation_space == surfaces.observation_space
        obs, _ = env.reset(seed=1)
        assert obs.shape == (3, 48, 64)
    finally:
        env.close()


def _one_line_error(capsys, argv: list[str]) -> str:
    with pytest.raises(SystemExit) as exit_info:
        rec.main(argv)
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ebvs-record: error: "), err
    assert "Traceback" not in err
    return err


def cli(tmp_path, *extra: str, **options: str) -> list[str]:
    """An ebvs-record command line: one short episode unless ``options`` say otherwise."""
    args = {
        "policy": "ebvs",
        "env": REACH,
        "episodes": "1",
        "obs_mode": "features",
        "out": "cli",
        "data_path": str(tmp_path),
        **options,
    }
    return [*(x for k, v in args.items() for x in (f"--{k.replace('_', '-')}", v)), *extra]


def test_cli_user_errors_are_one_line_with_exit_status_2(tmp_path, capsys):
    err = _one_line_error(capsys, cli(tmp_path, policy="ppo"))
    assert "'ebvs', 'ebvs:POLICY.yaml', 'ALGO:PATH'" in err
    err = _one_line_error(capsys, cli(tmp_path, policy=f"ppo:{tmp_path}/missing.zip"))
    assert "no trained model at" in err
    assert "unknown algorithm 'nope'" in _one_line_error(capsys, cli(tmp_path, policy="nope:x"))
    err = _one_line_error(capsys, cli(tmp_path, config="nonsense"))
    assert "neither a YAML file nor a preset" in err and "presets:" in err
    err = _one_line_error(capsys, cli(tmp_path, "--surface-size", "8", "48"))
    assert "surface_size[0]=8 is outside [36, 4096]" in err
    err = _one_line_error(capsys, cli(tmp_path, obs_mode="pixels"))
    assert "invalid choice: 'pixels'" in err and "'features'" in err
    err = _one_line_error(capsys, cli(tmp_path, episodes="0"))
    assert "--episodes: must be at least 1" in err
    assert "not a valid dataset name" in _one_line_error(capsys, cli(tmp_path, out="bad name!"))
    assert not any(tmp_path.iterdir())  # nothing was recorded


def test_cli_refuses_an_existing_dataset_unless_overwrite(tmp_path, capsys, monkeypatch):
    argv = cli(tmp_path, max_episode_steps="3")
    assert rec.main(argv) == 0
    assert "ebvs/cli-v0: 1 episodes, 3 steps" in capsys.readouterr().out

    err = _one_line_error(capsys, argv)
    assert "ebvs/cli-v0 already exists" in err and "--overwrite" in err

    assert rec.main(cli(tmp_path, "--overwrite", max_episode_steps="2")) == 0
    capsys.readouterr()
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    dataset = minari.load_dataset("ebvs/cli-v0")
    assert dataset.total_episodes == 1 and dataset.total_steps == 2  # the new one


@pytest.mark.parametrize(
    ("name", "dataset_id"),
    [
        ("pick-expert", "ebvs/pick-expert-v0"),
        ("lab/pick-expert", "lab/pick-expert-v0"),
        ("pick-expert-v3", "ebvs/pick-expert-v3"),
        ("lab/sub/pick_expert-v2", "lab/sub/pick_expert-v2"),
    ],
)
def test_dataset_ids(name, dataset_id):
    assert rec.dataset_id_for(name) == dataset_id


@pytest.mark.parametrize("name", ["", "a/b", "bad name", "x/../y"])
def test_bad_dataset_names(name):
    with pytest.raises(rec.RecordError, match="not a valid dataset name"):
        rec.dataset_id_for(name)
