"""Frame stacking (ebvs-train's frame_stack) in cloning, DAgger and loaded agents: the
observations a student learns from and acts on are those SB3's VecFrameStack makes in RL."""

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest
import test_pretrain
import yaml
from ebvs_gym.train import evaluate
from ebvs_gym.train.agents import FrameStackedPolicy, PolicyError, load_policy
from ebvs_gym.train.config import TrainConfig
from ebvs_gym.train.pretrain import _rollout, behaviour_clone, load_transitions
from ebvs_gym.train.record import datasets_root
from ebvs_gym.train.train import train
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack
from test_pretrain import DATASET, ShadowingExpert, config, make_reach, ppo

from ebvs_gym.config import ConfigError

data_path = test_pretrain.data_path  # the fixture: three expert episodes of EBVSReach-v0
N_STACK = 3
DICT_SPACE = spaces.Dict({
    "vector": spaces.Box(-1.0, 1.0, (4,), np.float32),
    "image": spaces.Box(0, 255, (2, 6, 6), np.uint8),  # channels first: stacked on them
})  # fmt: skip


class Replay(gym.Env):
    """An env whose observations are a given episode's, one per step."""

    def __init__(self, space: spaces.Space, observations: list):
        self.observation_space, self.action_space = space, spaces.Box(-1.0, 1.0, (1,))
        self.observations, self.t = observations, 0

    def reset(self, *, seed=None, options=None):
        self.t = 0
        return self.observations[0], {}

    def step(self, action):
        self.t += 1
        return self.observations[self.t], 0.0, False, False, {}


def vec_frame_stacked(space: spaces.Space, observations: list, n_stack: int = N_STACK) -> list:
    """What VecFrameStack shows an agent on an episode of ``observations``."""
    envs = VecFrameStack(DummyVecEnv([lambda: Replay(space, observations)]), n_stack)
    shown = [envs.reset()]
    shown += [envs.step(np.zeros((1, 1)))[0] for _ in observations[1:]]
    envs.close()
    if isinstance(space, spaces.Dict):
        return [{k: v[0] for k, v in obs.items()} for obs in shown]
    return [obs[0] for obs in shown]


def assert_same(got: list, expected: list) -> None:
    assert len(got) == len(expected)
    for a, b in zip(got, expected, strict=True):
        for key in a if isinstance(a, dict) else [None]:
            x, y = (a, b) if key is None else (a[key], b[key])
            assert x.dtype == y.dtype
            np.testing.assert_array_equal(x, y)


def stacked_ppo(n_stack: int = N_STACK, **kwargs):
    return ppo(VecFrameStack(DummyVecEnv([lambda: make_reach(**kwargs)]), n_stack))


def raw_episodes(data_path: str) -> tuple[spaces.Space, list[np.ndarray]]:
    """The dataset's observation space, and its episodes' observations one per action."""
    import minari

    with datasets_root(data_path):
        dataset = minari.load_dataset(DATASET)
        episodes = [e.observations[: len(e.actions)] for e in dataset.iterate_episodes()]
        return dataset.observation_space, episodes


def test_dataset_episodes_are_stacked_as_vec_frame_stack_stacks_them(data_path):
    obs, actions = load_transitions(DATASET, data_path, stacked_ppo())
    space, episodes = raw_episodes(data_path)
    assert obs.shape == (sum(map(len, episodes)), N_STACK * 42) and len(actions) == len(obs)
    expected = [row for e in episodes for row in vec_frame_stacked(space, list(e))]
    assert_same(list(obs), expected)  # each episode starts on zeros, not on the last one's end


def test_a_dataset_unlike_the_stacked_model_is_refused(data_path, tmp_path):
    with pytest.raises(ConfigError, match=f"{DATASET}.*2 stacked"):
        behaviour_clone(stacked_ppo(2, obs_mode="state"), config(data_path), tmp_path)


class ObservationRecorder(gym.Wrapper):
    """Records the observations the env returns."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.observations: list[np.ndarray] = []

    def reset(self, **kwargs):
        obs, info = super().reset(**kwargs)
        self.observations = [obs]
        return obs, info

    def step(self, action):
        out = super().step(action)
        self.observations.append(out[0])
        return out


def test_dagger_rollouts_feed_and_label_the_learner_stacked(monkeypatch):
    model = stacked_ppo()
    fed: list[np.ndarray] = []
    predict = model.predict

    def spy(obs, **kwargs):
        fed.append(obs)
        return predict(obs, **kwargs)

    monkeypatch.setattr(model, "predict", spy)
    env = ObservationRecorder(make_reach(max_episode_steps=8))
    expert = ShadowingExpert(env)
    (observations, labels), _ = _rollout(model, env, expert, seed=5, vec_normalize=None)
    env.close()
    raw = env.observations[: len(labels)]  # the observation after the last action is unlabelled
    expected = vec_frame_stacked(env.observation_space, raw)
    assert_same(list(observations), expected)
    assert_same(fed, expected)
    assert len(expert.actions) == len(labels) == 8 and expert.starts == [True] + [False] * 7
    assert env.observation_space.shape == (42,)  # the expert reads raw observations


@pytest.mark.parametrize("space", [DICT_SPACE["vector"], DICT_SPACE], ids=["box", "dict"])
def test_a_frame_stacked_policy_sees_what_vec_frame_stack_shows(space):
    seen: list = []

    class Spy:
        def predict(self, obs, state=None, episode_start=None, deterministic=False):
            seen.append(obs)
            return np.zeros(1), state

    space.seed(0)
    episodes = [[space.sample() for _ in range(length)] for length in (5, 2)]
    policy = FrameStackedPolicy(Spy(), N_STACK, space)
    for episode in episodes:
        for t, obs in enumerate(episode):
            policy.predict(obs, episode_start=np.array([t == 0]), deterministic=True)
    assert_same(seen, [row for e in episodes for row in vec_frame_stacked(space, e)])
    with pytest.raises(PolicyError, match="episode_start"):
        policy.predict(episodes[0][0])


@pytest.fixture(scope="module")
def stacked_run(data_path, tmp_path_factory):
    """A run of BC and one DAgger round into PPO on two stacked observations, saved."""
    cfg = TrainConfig.from_dict({
        "name": "stacked", "env_id": "ebvs_gym/EBVSReach-v0", "obs_mode": "features",
        "frame_stack": 2, "normalize": {}, "n_envs": 1, "vec_env": "dummy", "total_steps": 0,
        "max_episode_steps": 10, "eval": {"episodes": 1},
        "runs_dir": str(tmp_path_factory.mktemp("runs")),
        "pretrain": {"dataset": DATASET, "data_path": data_path, "epochs": 2,
                     "dagger_rounds": 1, "dagger_episodes": 1},
    })  # fmt: skip
    model = train(cfg, progress=False)
    assert model.observation_space.shape == (2 * 42,)
    return cfg.run_dir


def test_ebvs_eval_runs_a_stacked_agent(stacked_run, tmp_path):
    out = tmp_path / "eval"
    spec = f"ppo:{stacked_run / 'best_model.zip'}"
    args = ["--policy", spec, "--env", "ebvs_gym/EBVSReach-v0", "--shape", "triangle",
            "--episodes", "2", "--max-episode-steps", "5", "--out", str(out)]  # fmt: skip
    assert evaluate.main(args) == 0
    episodes = json.loads((out / "episodes.json").read_text())
    assert [e["steps"] for e in episodes] == [5, 5]


def test_a_stacked_agent_without_its_stack_is_named(stacked_run, tmp_path):
    run = shutil.copytree(stacked_run, tmp_path / "run")
    data = yaml.safe_load((run / "config.yaml").read_text())
    (run / "config.yaml").write_text(yaml.safe_dump({**data, "frame_stack": 1}))
    env = make_reach()
    with pytest.raises(PolicyError, match=r"\(84,\).*\(42,\).*frame_stack: 2 \(it gives 1"):
        load_policy(f"ppo:{run / 'best_model.zip'}", env)
    env.close()
