"""The Gymnasium environments: checkers, determinism, spaces, no leaks of ground truth."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import ebvs_gym
from ebvs_gym.config import ConfigError
from ebvs_gym.envs import OBS_MODES, FeatureLayout

PICK, REACH = ebvs_gym.ENV_IDS[:2]
SWEEP = [np.array([0.6, 0.3, 0.0, 0.2, -1.0], np.float32)] * 15


def rollout(env, seed, actions):
    out = [env.reset(seed=seed)]
    out += [env.step(a) for a in actions]
    return out


@pytest.mark.parametrize("env_id", ebvs_gym.ENV_IDS)
@pytest.mark.parametrize("obs_mode", OBS_MODES)
def test_gymnasium_checker_passes_without_warnings(make_env, env_id, obs_mode):
    env = make_env(env_id, obs_mode=obs_mode, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=obs_mode != "dict")


@pytest.mark.parametrize("obs_mode", ["surfaces", "features", "dict"])
def test_sb3_checker_passes(make_env, obs_mode):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = make_env(REACH, obs_mode=obs_mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env.unwrapped, warn=True)


def test_registration_and_limits():
    assert set(ebvs_gym.ENV_IDS) <= set(gym.registry)
    assert gym.spec(PICK).max_episode_steps == 1500
    assert gym.spec(REACH).max_episode_steps == 750


def test_same_seed_and_actions_give_identical_episodes(make_env):
    first = rollout(make_env(obs_mode="dict"), 3, SWEEP)
    second = rollout(make_env(obs_mode="dict"), 3, SWEEP)
    assert data_equivalence(first, second, exact=True)
    assert sum(info["n_events"] for *_, info in first[1:]) > 0  # something was seen


def test_reset_with_the_same_seed_replays(make_env):
    env = make_env(obs_mode="features")
    first = rollout(env, 5, SWEEP[:5])
    rollout(env, 6, SWEEP[:5])
    assert data_equivalence(first, rollout(env, 5, SWEEP[:5]), exact=True)


def test_state_observations_skip_the_event_camera_and_nothing_else(make_env):
    """ "state" renders no frame; its observations equal those of an env that does sense."""
    fast, sensing = make_env(obs_mode="state"), make_env(obs_mode="state", return_events=True)
    a, b = rollout(fast, 3, SWEEP[:8]), rollout(sensing, 3, SWEEP[:8])
    assert [step[0].tolist() for step in a] == [step[0].tolist() for step in b]
    assert a[-1][4]["frames_rendered"] == 0 and a[-1][4]["n_events"] == 0
    assert b[-1][4]["frames_rendered"] > 0 and b[-1][4]["n_events"] > 0


def test_seeds_change_the_scene(make_env):
    env = make_env(obs_mode="state")
    a, _ = env.reset(seed=1)
    b, _ = env.reset(seed=2)
    assert not np.allclose(a, b)


def test_observations_stay_in_their_spaces(make_env):
    env = make_env(obs_mode="dict")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    for action in SWEEP:
        obs, *_ = env.step(action)
        assert env.observation_space.contains(obs)
        assert np.all(np.abs(obs["features"]) <= 1.0 + 1e-6)


def _event_observations(env, object_xy, actions):
    unwrapped = env.unwrapped
    env.reset(seed=0)
    unwrapped.scene.object.set("triangle", 0.06, 0.05, object_xy, 0.4)
    unwrapped.sensor.reset(seed=7)
    unwrapped.perception.reset()
    return [env.step(a)[0] for a in actions]


def test_event_observations_carry_no_ground_truth(make_env):
    """The object moved between two places out of view: surfaces and features do not change."""
    env_a, env_b = make_env(obs_mode="dict"), make_env(obs_mode="dict")
    region = env_a.unwrapped.scene.sampling_region
    far_a, far_b = (region.x_max, region.y_max), (region.x_max, region.y_min)
    obs_a = _event_observations(env_a, far_a, SWEEP[:6])
    obs_b = _event_observations(env_b, far_b, SWEEP[:6])
    assert data_equivalence(obs_a, obs_b, exact=True)
    state_a = make_env(obs_mode="state")
    state_b = make_env(obs_mode="state")
    assert not data_equivalence(
        _event_observations(state_a, far_a, SWEEP[:1]),
        _event_observations(state_b, far_b, SWEEP[:1]),
    )


def test_hand_driven_pick_succeeds(make_env):
    """Descend onto an object under the cups, suction on at contact, lift: success."""
    env = make_env(PICK, obs_mode="features", shape="rectangle")
    layout = FeatureLayout(8)
    env.reset(seed=0)
    scene = env.unwrapped.scene
    scene.object.set(
        "rectangle", 0.06, 0.05, scene.gripper.center()[:2], scene.gripper.axis_yaw() + 0.54
    )
    down, suck = np.array([0, 0, 1.0, 0, -1.0], np.float32), False
    for _ in range(400):
        action = down.copy()
        action[-1] = 1.0 if suck else -1.0
        obs, _, terminated, truncated, info = env.step(action)
        named = layout.unpack(obs)
        suck = suck or named["cup1_contact"] > 0.5 or named["cup2_contact"] > 0.5
        if named["attached"] > 0.5:
            down[2] = -1.0  # lift
        if terminated or truncated:
            break
    assert info["is_success"], info
    assert info["grasp_error_mm"] < 2.0
    assert info["reward_lift"] > 0


def test_reach_success_needs_the_hold(make_env):
    env = make_env(REACH, obs_mode="features", shape="pentagon")
    env.reset(seed=0)
    scene = env.unwrapped.scene
    scene.object.set("pentagon", 0.06, 0.05, scene.gripper.center()[:2], scene.gripper.axis_yaw())
    still = np.zeros(5, np.float32)
    steps = 0
    for _ in range(100):
        *_, terminated, _, info = env.step(still)
        steps += 1
        if terminated:
            break
    assert info["is_success"]
    assert steps == round(0.5 / 0.02)  # held for 0.5 s, not before


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.array([np.nan, 0, 0, 0, 0], np.float32), "NaN or infinity"),
        (np.zeros(4, np.float32), r"shape \(4,\), expected \(5,\)"),
        (np.array([0, 0, 2.0, 0, 0], np.float32), r"action\[2\]=2 is outside \[-1, 1\]"),
    ],
)
def test_bad_actions_are_clear_errors(make_env, action, message):
    env = make_env(obs_mode="features")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"shape": "octagon"}, ValueError, "shape='octagon' is not one of"),
        ({"obs_mode": "pixels"}, ValueError, "obs_mode='pixels' is not one of"),
        ({"reward_mode": "shaped"}, ValueError, "reward_mode='shaped'"),
        ({"config": {"task": {"lift_heigth_m": 0.2}}}, ConfigError, "unknown key.*lift_heigth_m"),
        ({"config": {"control_period_s": 0.003}}, ConfigError, "whole multiple"),
        ({"config": "sunny"}, ConfigError, "neither a YAML file nor a preset"),
        (
            {"config": {"action": {"free_axes": ["vx", "vy", "wx", "wz"]}}},
            ConfigError,
            "free_axes and scene.inner_loop.locked_axes share wx",
        ),
    ],
)
def test_bad_arguments_are_clear_errors(kwargs, error, message):
    with pytest.raises(error, match=message):
        gym.make(PICK, **kwargs)


def test_presets_load_and_differ():
    from ebvs_gym.envs import load_env_config

    names = ebvs_gym.envs.config.preset_names()
    assert {"paper", "noisy", "misaligned", "dim", "learning"} <= set(names)
    configs = {name: load_env_config(name) for name in names}
    assert configs["noisy"].dvs.shot_noise_rate_hz > configs["paper"].dvs.shot_noise_rate_hz
    assert configs["misaligned"].scene != configs["paper"].scene


def test_pickle_and_close_twice(make_env):
    env = make_env(obs_mode="features", shape="triangle")
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    a, _ = env.reset(seed=4)
    b, _ = clone.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    clone.close()
    clone.close()


def test_render_is_a_composite(make_env):
    env = make_env(obs_mode="features", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(SWEEP[0])
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (720, 960, 3)
    assert frame[:360, :480].std() > 5  # the scene view is not blank


def _make_reach():
    return gym.make(REACH, obs_mode="features")


def test_sync_and_async_vector_envs_agree():
    make = _make_reach
    sync = gym.vector.SyncVectorEnv([make, make])
    # This process has rendered already (earlier tests): its children must not be forks.
    asyn = gym.vector.AsyncVectorEnv([make, make], context="forkserver")
    try:
        a, _ = sync.reset(seed=[0, 1])
        b, _ = asyn.reset(seed=[0, 1])
        np.testing.assert_array_equal(a, b)
        actions = np.stack([SWEEP[0], -SWEEP[0]])
        for _ in range(3):
            a, *_ = sync.step(actions)
            b, *_ = asyn.step(actions)
        np.testing.assert_array_equal(a, b)
    finally:
        sync.close()
        asyn.close()


# The worker's error is the point of the test: AsyncVectorEnv reports it as warnings too.
@pytest.mark.filterwarnings("ignore:.*ERROR.*:UserWarning")
def test_a_fork_of_a_rendering_process_fails_clearly(make_env):
    make_env(obs_mode="features").reset(seed=0)  # this process now holds a GL context
    forked = gym.vector.AsyncVectorEnv([_make_reach], context="fork")
    try:
        with pytest.raises(RuntimeError, match="forked from one that had already rendered"):
            forked.reset(seed=0)
    finally:
        forked.close(terminate=True)


def test_sb3_subproc_vec_env_runs():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # Workers start fresh (forkserver): "module:id" makes gym.make import ebvs_gym there.
    vec = make_vec_env(
        f"ebvs_gym:{REACH}", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
        env_kwargs={"obs_mode": "features"},
    )  # fmt: skip
    try:
        obs = vec.reset()
        assert obs.shape == (2, FeatureLayout(8).size)
        obs, rewards, _, infos = vec.step(np.stack([SWEEP[0]] * 2))
        assert rewards.shape == (2,) and "n_events" in infos[0]
    finally:
        vec.close()


def test_gymnasium_record_video_writes_an_episode(tmp_path):
    """RecordVideo, Gymnasium's way to film an env, works with the extras the set-up installs."""
    from gymnasium.wrappers import RecordVideo

    env = gym.make("ebvs_gym/EBVSReach-v1", obs_mode="state", render_mode="rgb_array",
                   max_episode_steps=4)  # fmt: skip
    env = RecordVideo(
        env, str(tmp_path / "videos"), episode_trigger=lambda episode: True, disable_logger=True
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_human_rendering_needs_a_display_and_shows_the_picture_where_there_is_one(monkeypatch):
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER"):
        monkeypatch.delenv(name, raising=False)
    with pytest.raises(RuntimeError, match=r"needs a display.*render_mode='rgb_array'"):
        gym.make("ebvs_gym/EBVSReach-v1", obs_mode="state", render_mode="human")
    headless = gym.make("ebvs_gym/EBVSReach-v1", obs_mode="state")
    assert headless.unwrapped.metadata["render_modes"] == ["rgb_array"]  # what works here
    headless.close()
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # SDL's windowless driver: a real window
    env = gym.make("ebvs_gym/EBVSReach-v1", obs_mode="state", render_mode="human")
    assert env.unwrapped.metadata["render_modes"] == ["rgb_array", "human"]
    env.reset(seed=0)
    env.step(env.action_space.sample())
    import pygame

    shown = pygame.surfarray.array3d(pygame.display.get_surface())
    env.close()
    reference = gym.make("ebvs_gym/EBVSReach-v1", obs_mode="state", render_mode="rgb_array")
    reference.reset(seed=0)
    assert shown.swapaxes(0, 1).shape == reference.render().shape  # pygame's arrays are (x, y)
    assert shown.std() > 10  # the panels, not a blank window
    reference.close()
    with pytest.raises(ValueError, match="is not one of None, rgb_array, human"):
        ebvs_gym.envs.EBVSReachV1Env(render_mode="ansi")
