"""Residual RL over the scripted controller (issue 23): the wrapper, its config, the grasp term."""

import gymnasium as gym
import numpy as np
import pytest
from ebvs_gym.policies import EBVSPolicy
from ebvs_gym.policies.residual import ResidualEnv
from ebvs_gym.train.config import TrainConfig
from gymnasium import spaces

from ebvs_gym.config import ConfigError

RESIDUAL = {"env_id": "ebvs_gym/EBVSPick-v1", "obs_mode": "features", "residual": {"scale": 0.5}}


class Recorder(gym.Env):
    """Observation i at step i (six numbers); remembers every action it executed."""

    observation_space = spaces.Box(-100.0, 100.0, (6,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (5,), np.float32)

    def reset(self, *, seed=None, options=None):
        self.t, self.executed = 0, []
        return np.full(6, 0.0, np.float32), {}

    def step(self, action):
        self.executed.append(np.array(action))
        self.t += 1
        return np.full(6, float(self.t), np.float32), 0.0, self.t == 3, False, {}


class ObsBase:
    """A base whose action depends on the observation it is given (the first entry times
    a fixed, asymmetric vector) and that records its episode starts."""

    direction = np.array([0.4, -0.3, 0.1, 0.25, -0.5], np.float32)

    def __init__(self):
        self.starts = []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.starts.append(bool(episode_start[0]))
        return (obs[0] * self.direction).astype(np.float32), None


class Zero:
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.zeros(5, np.float32), None


def test_the_executed_action_is_the_base_plus_the_scaled_residual_clipped():
    env, base = Recorder(), ObsBase()
    wrapped = ResidualEnv(env, base, scale=0.5)
    obs, _ = wrapped.reset()
    np.testing.assert_array_equal(obs, np.zeros(11, np.float32))  # base of obs 0: zeros
    residual = np.array([1.0, 0.6, -1.0, 0.5, 1.0], np.float32)
    obs, *_, info = wrapped.step(residual)
    np.testing.assert_allclose(env.executed[0], [0.5, 0.3, -0.5, 0.25, 0.5], atol=1e-7)
    np.testing.assert_array_equal(info["base_action"], np.zeros(5))
    # The observation carries the base's action for the new observation (1 x direction) ...
    np.testing.assert_allclose(obs[6:], base.direction, atol=1e-7)
    np.testing.assert_array_equal(obs[:6], np.ones(6))
    # ... and the next step executes it: at obs 1, base 0.4 + 0.5 x 1 = 0.9; -0.3 + 0.3 = 0;
    # 0.1 - 0.5 = -0.4; 0.25 + 0.25 = 0.5; -0.5 + 0.5 = 0.
    wrapped.step(residual)
    np.testing.assert_allclose(env.executed[1], [0.9, 0.0, -0.4, 0.5, 0.0], atol=1e-6)
    # At obs 2 the base is 2 x direction: 0.8 + 0.5 and -1 - 0.5 leave the range and clip.
    wrapped.step(residual)
    np.testing.assert_allclose(env.executed[2], [1.0, -0.3, -0.3, 0.75, -0.5], atol=1e-6)
    assert base.starts == [True, False, False, False]
    wrapped.reset()
    assert base.starts[-1] is True  # a new episode restarts the base


def test_a_multiplicative_residual_is_a_gain_that_cannot_move_a_set_point():
    env, base = Recorder(), ObsBase()
    wrapped = ResidualEnv(env, base, scale=1.0, mode="multiplicative")
    wrapped.reset()
    residual = np.array([1.0, 0.6, -1.0, 0.5, 1.0], np.float32)
    wrapped.step(residual)  # at obs 0 the base commands nothing: nothing is executed
    np.testing.assert_array_equal(env.executed[0], np.zeros(5))
    wrapped.step(residual)  # obs 1: direction x (2, 1.6, 0, 1.5, 2)
    np.testing.assert_allclose(env.executed[1], [0.8, -0.48, 0.0, 0.375, -1.0], atol=1e-6)
    wrapped.step(residual)  # obs 2: 2 x direction x the same, clipped
    np.testing.assert_allclose(env.executed[2], [1.0, -0.96, 0.0, 0.75, -1.0], atol=1e-6)


def test_a_speed_residual_is_one_gain_for_every_axis():
    env, base = Recorder(), ObsBase()
    wrapped = ResidualEnv(env, base, scale=0.9, mode="speed")
    assert wrapped.action_space.shape == (1,)
    assert wrapped.observation_space.shape == (11,)  # the base's whole action beside the obs
    wrapped.reset()
    wrapped.step(np.array([0.5], np.float32))
    np.testing.assert_array_equal(env.executed[0], np.zeros(5))
    wrapped.step(np.array([0.5], np.float32))  # obs 1: direction x 1.45
    np.testing.assert_allclose(env.executed[1], 1.45 * base.direction, atol=1e-6)
    wrapped.step(np.array([-1.0], np.float32))  # obs 2: 2 x direction x 0.1, every sign kept
    np.testing.assert_allclose(env.executed[2], 0.2 * base.direction, atol=1e-6)
    with pytest.raises(ValueError, match="the residual must be 1 finite numbers"):
        wrapped.step(np.zeros(5, np.float32))


@pytest.mark.parametrize("bad", [[0.0, 0.0, np.nan, 0.0, 0.0], [0.0] * 4, [0.0, np.inf, 0, 0, 0]])
def test_a_residual_that_is_not_five_finite_numbers_is_refused(bad):
    wrapped = ResidualEnv(Recorder(), Zero(), scale=0.5)
    wrapped.reset()
    with pytest.raises(ValueError, match="the residual must be 5 finite numbers"):
        wrapped.step(np.array(bad))
    assert wrapped.unwrapped.executed == []  # nothing reached the env


def test_a_residual_needs_a_vector_observation_and_a_unit_action_box():
    class DictObs(Recorder):
        observation_space = spaces.Dict({"x": Recorder.observation_space})

    class Wide(Recorder):
        action_space = spaces.Box(-2.0, 2.0, (5,), np.float32)

    with pytest.raises(ValueError, match="needs a vector observation"):
        ResidualEnv(DictObs(), Zero(), 0.5)
    with pytest.raises(ValueError, match=r"needs actions in \[-1, 1\]"):
        ResidualEnv(Wide(), Zero(), 0.5)
    with pytest.raises(ValueError, match="scale must be >= 0"):
        ResidualEnv(Recorder(), Zero(), -0.1)
    with pytest.raises(ValueError, match="mode must be one of"):
        ResidualEnv(Recorder(), Zero(), 0.5, mode="gain")


def test_the_wrapper_declares_exactly_what_it_takes_and_records_its_arguments():
    """The spaces a learner is built from, and the arguments Gymnasium's spec records (what
    SB3 and `gym.make` need to rebuild it)."""
    wrapped = ResidualEnv(Recorder(), Zero(), scale=0.9, mode="speed")
    assert wrapped.action_space == spaces.Box(-1.0, 1.0, (1,), np.float32)
    low = np.concatenate([np.full(6, -100.0), -np.ones(5)]).astype(np.float32)
    assert wrapped.observation_space == spaces.Box(low, -low, dtype=np.float32)
    assert wrapped._saved_kwargs == {"scale": 0.9, "mode": "speed"}
    additive = ResidualEnv(Recorder(), Zero(), scale=0.0)  # a scale of 0 is the base alone
    assert additive.action_space == Recorder.action_space
    assert additive._saved_kwargs == {"scale": 0.0, "mode": "additive"}

    class HalfWide(Recorder):  # [-1, 2]: the low bound alone is right
        action_space = spaces.Box(-1.0, 2.0, (5,), np.float32)

    with pytest.raises(ValueError, match=r"needs actions in \[-1, 1\]"):
        ResidualEnv(HalfWide(), Zero(), 0.5)


def test_the_base_is_asked_deterministically_with_the_episode_start_as_a_bool_array():
    class Asked(ObsBase):
        def predict(self, obs, state=None, episode_start=None, deterministic=False):
            self.asked = (episode_start.dtype, episode_start.tolist(), deterministic)
            return np.full(5, 0.1), None  # float64: the wrapper hands float32 on

    env, base = Recorder(), Asked()
    wrapped = ResidualEnv(env, base, scale=0.5)
    obs, _ = wrapped.reset()
    assert base.asked == (np.dtype(bool), [True], True) and obs.dtype == np.float32
    obs, *_ = wrapped.step(np.zeros(5, np.float32))
    assert base.asked == (np.dtype(bool), [False], True) and obs.dtype == np.float32


def test_the_executed_action_is_computed_in_float32_as_the_env_declares():
    """A float64 residual is cast before it is scaled: the env receives float32 numbers, the
    same bits as float32 arithmetic gives."""
    env, base = Recorder(), ObsBase()
    wrapped = ResidualEnv(env, base, scale=0.3)
    wrapped.reset()
    wrapped.step(np.zeros(5, np.float32))  # to obs 1, where the base is the direction
    residual = np.array([0.1, -0.7, 0.33, 0.9, -0.2])  # float64, none exact in float32
    wrapped.step(residual)
    expected = base.direction + np.float32(0.3) * residual.astype(np.float32)
    assert env.executed[1].dtype == np.float32
    np.testing.assert_array_equal(env.executed[1], np.clip(expected, -1.0, 1.0))


def test_a_bad_residual_is_named_by_its_values_and_stepping_before_a_reset_is_refused():
    wrapped = ResidualEnv(Recorder(), Zero(), scale=0.5)
    with pytest.raises(gym.error.ResetNeeded):
        ResidualEnv(gym.wrappers.OrderEnforcing(Recorder()), Zero(), 0.5).step(np.zeros(5))
    wrapped.reset()
    with pytest.raises(ValueError, match=r"got \[0.5, nan, 0.0\]"):
        wrapped.step([0.5, np.nan, 0.0])


class OptionsSeen(Recorder):
    def reset(self, *, seed=None, options=None):
        self.options = options
        return super().reset(seed=seed, options=options)


def test_reset_options_reach_the_env():
    env = OptionsSeen()
    ResidualEnv(env, Zero(), scale=0.5).reset(seed=3, options={"start": "above"})
    assert env.options == {"start": "above"}


@pytest.mark.parametrize("mode", ["additive", "multiplicative", "speed"])
def test_a_zero_residual_is_the_controller_to_the_digit(make_env, mode):
    """The same seeded Pick-v1 episode, step by step: the controller alone, and a zero
    residual over the controller built from a run config as ebvs-eval builds it."""
    alone = make_env("ebvs_gym/EBVSPick-v1", obs_mode="features")
    policy = EBVSPolicy.from_env(alone)
    config = {**RESIDUAL, "residual": {"scale": 0.5, "mode": mode}}
    wrapped = TrainConfig.from_dict(config).agent_view(
        make_env("ebvs_gym/EBVSPick-v1", obs_mode="features")
    )
    obs_a, _ = alone.reset(seed=2)
    obs_b, _ = wrapped.reset(seed=2)
    done = False
    while not done:
        np.testing.assert_array_equal(obs_b[:-5], obs_a)
        action, _ = policy.predict(obs_a)
        np.testing.assert_array_equal(obs_b[-5:], action)
        obs_a, reward_a, term_a, trunc_a, info_a = alone.step(action)
        obs_b, reward_b, term_b, trunc_b, info_b = wrapped.step(
            np.zeros(wrapped.action_space.shape, np.float32)
        )
        assert (reward_a, term_a, trunc_a) == (reward_b, term_b, trunc_b)
        done = term_a or trunc_a
    assert info_a["is_success"] and info_b["grasp_error_mm"] == info_a["grasp_error_mm"]


@pytest.mark.parametrize(
    ("change", "says"),
    [
        ({"obs_mode": "state"}, "set obs_mode: features"),
        ({"goal_conditioned": True}, "goal_conditioned: false"),
        ({"residual": {"base": "ppo:runs/x/best_model.zip"}}, "must be the scripted controller"),
        ({"residual": {"scale": -1}}, "scale"),
        ({"residual": {"mode": "gain"}}, "mode"),
    ],
)
def test_a_residual_config_that_cannot_work_is_named(change, says):
    with pytest.raises(ConfigError, match=says):
        TrainConfig.from_dict({**RESIDUAL, **change})


def test_the_grasp_term_is_paid_once_at_the_attach_by_its_error(make_env, state_pick_action):
    """-grasp_error_weight x e_grasp (mm) at the step the cups attach, on no other step; no
    term at all with the weight 0 (v1's published rewards)."""
    from ebvs_gym.envs.base import STATE_NAMES_GOAL

    def terms(weight: float) -> list[dict]:
        config = {"task": {"grasp_error_weight": weight}}
        env = make_env("ebvs_gym/EBVSPick-v1", obs_mode="state", config=config)
        obs, _ = env.reset(seed=5)
        infos, done = [], False
        while not done:
            obs, reward, terminated, truncated, info = env.step(
                state_pick_action(obs, STATE_NAMES_GOAL)
            )
            terms_sum = sum(v for k, v in info.items() if k.startswith("reward_"))
            assert reward == pytest.approx(terms_sum)
            infos.append(info)
            done = terminated or truncated
        assert infos[-1]["is_success"]
        return infos

    weighted = terms(2.5)
    grasped = [i for i, info in enumerate(weighted) if "reward_grasp" in info]
    first = next(i for i, info in enumerate(weighted) if "grasp_error_mm" in info)
    assert grasped == [first]
    error = weighted[first]["grasp_error_mm"]
    assert error > 0 and weighted[first]["reward_grasp"] == pytest.approx(-2.5 * error)
    assert not any("reward_grasp" in info for info in terms(0.0))
