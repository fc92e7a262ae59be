"""Behaviour cloning and DAgger from a small Minari dataset recorded here by the expert."""

import csv

import gymnasium as gym
import numpy as np
import pytest
from ebvs_gym.train.agents import load_policy
from ebvs_gym.train.config import PretrainConfig
from ebvs_gym.train.pretrain import _losses, _weights, behaviour_clone, dagger, load_transitions
from ebvs_gym.train.record import record

from ebvs_gym.config import ConfigError

DATASET = "ebvs/reach-test-v0"
STEPS = 40
ENV_KWARGS = {"obs_mode": "features", "max_episode_steps": STEPS}


def make_reach(**kwargs) -> gym.Env:
    return gym.make("ebvs_gym/EBVSReach-v0", **{**ENV_KWARGS, **kwargs})


@pytest.fixture(scope="module")
def data_path(tmp_path_factory):
    """Three expert episodes of EBVSReach-v0 ("features"), recorded by ebvs-record's API."""
    path = tmp_path_factory.mktemp("datasets")
    record(
        "ebvs",
        "ebvs_gym/EBVSReach-v0",
        3,
        "features",
        DATASET,
        max_episode_steps=STEPS,
        data_path=path,
        progress=False,
    )
    return str(path)


def config(data_path: str, **kwargs) -> PretrainConfig:
    defaults = {"epochs": 15, "batch_size": 16, "learning_rate": 3e-3}
    defaults["validation_fraction"] = 0.34  # one of the three episodes
    return PretrainConfig(dataset=DATASET, data_path=data_path, **{**defaults, **kwargs})


def ppo(env):
    from stable_baselines3 import PPO

    return PPO("MlpPolicy", env, seed=0, device="cpu")


def test_transitions_are_one_observation_per_action(data_path):
    obs, actions = load_transitions(DATASET, data_path)
    assert obs.shape == (3 * STEPS, 42) and actions.shape == (3 * STEPS, 5)
    assert obs.dtype == np.float32


def test_cloning_lowers_validation_loss_and_logs(data_path, tmp_path):
    env = make_reach()
    summary = behaviour_clone(ppo(env), config(data_path), tmp_path, progress=False)
    env.close()
    with (tmp_path / "pretrain.csv").open() as file:
        rows = list(csv.DictReader(file))
    assert [int(r["epoch"]) for r in rows] == list(range(16))  # epoch 0: before training
    first, last = rows[0], rows[-1]
    assert float(last["val_loss"]) < float(first["val_loss"])
    assert float(last["val_action_mse"]) < float(first["val_action_mse"])
    assert float(last["train_loss"]) < float(first["train_loss"])
    assert (tmp_path / "pretrain_curve.png").stat().st_size > 1000
    assert summary["transitions"] == 3 * STEPS
    assert summary["validation_transitions"] == STEPS
    assert summary["final_val_loss"] == pytest.approx(float(last["val_loss"]))


def test_cloned_model_saves_and_reloads(data_path, tmp_path):
    from stable_baselines3 import PPO

    obs, actions = load_transitions(DATASET, data_path)
    env = make_reach()
    model = ppo(env)
    before = model.predict(obs, deterministic=True)[0]
    behaviour_clone(model, config(data_path), tmp_path, progress=False)
    model.save(tmp_path / "model.zip")
    reloaded = PPO.load(tmp_path / "model.zip", device="cpu")
    env.close()
    cloned = model.predict(obs, deterministic=True)[0]
    np.testing.assert_allclose(reloaded.predict(obs, deterministic=True)[0], cloned, atol=1e-6)
    # What was saved is the cloned policy: it is nearer the expert than the fresh one.
    assert np.mean((cloned - actions) ** 2) < 0.5 * np.mean((before - actions) ** 2)


def test_spaces_other_than_the_models_are_refused(data_path, tmp_path):
    env = make_reach(obs_mode="state")
    with pytest.raises(ConfigError, match=f"{DATASET}.*obs_mode"):
        behaviour_clone(ppo(env), config(data_path), tmp_path, progress=False)
    env.close()


def test_a_missing_dataset_names_the_fix(data_path):
    with pytest.raises(ConfigError, match=r"'ebvs/nothing-v0'.*ebvs-record"):
        load_transitions("ebvs/nothing-v0", data_path)


def test_vec_normalize_statistics_come_from_the_dataset(data_path, tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    obs, actions = load_transitions(DATASET, data_path)
    envs = VecNormalize(DummyVecEnv([make_reach]))
    model = ppo(envs)
    summary = behaviour_clone(model, config(data_path), tmp_path, envs, progress=False)
    envs.close()
    np.testing.assert_allclose(envs.obs_rms.mean, obs.mean(axis=0), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(envs.obs_rms.var, obs.var(axis=0), rtol=1e-5, atol=1e-8)
    assert envs.obs_rms.count == len(obs)
    # The policy learnt from normalised observations: raw ones would not give its actions.
    assert summary["final_val_action_mse"] < 0.5 * summary["first_val_action_mse"]
    cloned = model.predict(envs.normalize_obs(obs), deterministic=True)[0]
    raw = model.predict(obs, deterministic=True)[0]
    assert np.mean((cloned - actions) ** 2) < np.mean((raw - actions) ** 2)


def test_switch_weight_marks_each_change_of_the_suction_command():
    # on at 2, off at 5 (0.5 is on, 0 and below off, as the env reads it), on at 7; the
    # twist's own change of sign (at 4) counts not
    suction = np.array([-1, 0, 1, 1, 0.5, 0, -1, 1], np.float32)
    actions = np.column_stack([np.linspace(-1, 1, 8), suction]).astype(np.float32)
    np.testing.assert_array_equal(_weights(actions, 7.0), [1, 1, 7, 1, 1, 7, 1, 7])
    np.testing.assert_array_equal(_weights(actions, 1.0), np.ones(8))
    np.testing.assert_array_equal(_weights(actions[:1], 7.0), [1])  # a one-step episode


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_a_weight_counts_like_that_many_copies_of_the_transition(data_path, algo):
    """The weighted loss of three transitions weighted 1, 1, 5 equals the plain loss of the
    batch with the third repeated five times (the entropy bonus aside: it is per state)."""
    import torch as th
    from stable_baselines3 import PPO, SAC

    obs, _ = load_transitions(DATASET, data_path)
    env = make_reach()
    model = (PPO if algo == "ppo" else SAC)("MlpPolicy", env, seed=0, device="cpu")
    env.close()
    if algo == "ppo":  # a narrow Gaussian: the log-likelihoods of the three differ
        model.policy.log_std.data.fill_(-2.0)
    rows, copies = np.arange(3), np.array([0, 1, 2, 2, 2, 2, 2])
    targets = np.array([[0.0] * 5, [0.3] * 5, [-0.9] * 5], np.float32)  # far apart

    def loss(index, weights):
        tensor, _ = model.policy.obs_to_tensor(obs[10 + index])
        with th.no_grad():
            value, mse = _losses(
                model, tensor, th.as_tensor(targets[index]), th.as_tensor(weights, dtype=th.float32)
            )
            if algo == "ppo":  # take the entropy bonus out: it is averaged over the states
                value = value + 1e-3 * model.policy.get_distribution(tensor).entropy().mean()
        return value.item(), mse.item()

    weighted, mse = loss(rows, [1, 1, 5])
    repeated, _ = loss(copies, np.ones(7))
    assert weighted == pytest.approx(repeated, rel=1e-5)
    assert weighted != pytest.approx(loss(rows, np.ones(3))[0], rel=1e-2)
    assert mse == pytest.approx(loss(rows, np.ones(3))[1])  # the reported MSE is unweighted
    # Every weight 1: the plain mean of before, to the last bit (a batch of 7, 1/7 inexact).
    tensor, _ = model.policy.obs_to_tensor(obs[10 + copies])
    target = th.as_tensor(targets[copies])
    with th.no_grad():
        unit, _ = _losses(model, tensor, target, th.ones(7))
        if algo == "ppo":
            distribution = model.policy.get_distribution(tensor)
            plain = -distribution.log_prob(target).mean() - 1e-3 * distribution.entropy().mean()
        else:
            plain = th.mean((model.policy._predict(tensor, deterministic=True) - target) ** 2)
    assert unit.item() == plain.item()


class ShadowingExpert:
    """The real expert, recording what it is shown and what it answers."""

    def __init__(self, env: gym.Env):
        self.expert = load_policy("ebvs", env)
        self.starts: list[bool] = []
        self.actions: list[np.ndarray] = []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.starts.append(bool(episode_start[0]))
        action, state = self.expert.predict(obs, state, episode_start, deterministic)
        self.actions.append(action)
        return action, state


class ActionRecorder(gym.Wrapper):
    """Records the actions the env is stepped with."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.actions: list[np.ndarray] = []

    def step(self, action):
        self.actions.append(np.asarray(action))
        return super().step(action)


def test_dagger_labels_the_learners_states(data_path, tmp_path):
    experts: list[ShadowingExpert] = []

    def factory(env):
        experts.append(ShadowingExpert(env))
        return experts[-1]

    made: list[ActionRecorder] = []

    def make_env():
        made.append(ActionRecorder(make_reach()))
        return made[-1]

    env = make_reach()
    cfg = config(data_path, epochs=2, dagger_rounds=1, dagger_episodes=1)
    summary = dagger(ppo(env), cfg, make_env, tmp_path, factory, progress=False)
    env.close()
    (result,) = summary["rounds"]
    labelled = result["labelled"]
    assert 0 < labelled <= STEPS
    assert result["transitions"] == 3 * STEPS + labelled
    assert summary["behaviour_cloning"]["transitions"] == 3 * STEPS
    assert result["success_rate"] in (0.0, 1.0)
    starts = experts[-1].starts  # the round's expert saw every step, the episode start first
    assert starts == [True] + [False] * (labelled - 1)
    stepped = np.array(made[-1].actions)  # the learner acts, not the expert
    assert len(stepped) == labelled
    assert not np.allclose(stepped, np.array(experts[-1].actions), atol=1e-3)
    with (tmp_path / "pretrain.csv").open() as file:
        assert {r["round"] for r in csv.DictReader(file)} == {"0", "1"}


def test_dagger_needs_features_for_the_expert(data_path, tmp_path):
    surfaces = {"obs_mode": "surfaces", "config": {"observation": {"surface_size": [64, 48]}}}
    env = make_reach(**surfaces)
    with pytest.raises(ConfigError, match="surfaces"):
        dagger(
            ppo(env), config(data_path, dagger_rounds=1), lambda: make_reach(**surfaces), tmp_path
        )
    env.close()


def test_extra_datasets_recorded_under_another_config_are_cloned_too(data_path, tmp_path):
    """A preset's recording has another env spec (minari combine refuses it): cloned beside."""
    dim = "ebvs/reach-test-dim-v0"
    record(
        "ebvs",
        "ebvs_gym/EBVSReach-v0",
        2,
        "features",
        dim,
        config="dim",
        max_episode_steps=STEPS,
        data_path=data_path,
        progress=False,
    )
    env = make_reach()
    both = config(data_path, extra_datasets=(dim,), epochs=1)
    summary = behaviour_clone(ppo(env), both, tmp_path, progress=False)
    assert summary["transitions"] == 5 * STEPS  # 3 plain episodes and 2 dim ones
    missing = config(data_path, extra_datasets=(dim, "ebvs/nothing-v0"), epochs=1)
    with pytest.raises(ConfigError, match=r"'ebvs/nothing-v0'.*ebvs-record"):
        behaviour_clone(ppo(env), missing, tmp_path / "missing", progress=False)
    env.close()
