"""The goal-conditioned view of the v1 envs, for SB3's HER."""

import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from ebvs_gym.envs.goal_conditioned import UNKNOWN_OFFSET_M, GoalConditionedEnv


@pytest.mark.parametrize(
    ("env_id", "obs_mode"),
    [
        ("ebvs_gym/EBVSReach-v1", "state"),
        ("ebvs_gym/EBVSReach-v1", "features"),
        ("ebvs_gym/EBVSPick-v1", "features"),
    ],
)
def test_checkers_pass(make_env, env_id, obs_mode):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = GoalConditionedEnv(make_env(env_id, obs_mode=obs_mode))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The view is a wrapper by design; Gymnasium's checker notes that, nothing else.
        warnings.filterwarnings("ignore", message=".*different from the unwrapped")
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)


def test_batched_compute_reward_equals_the_step_rewards(make_env):
    env = GoalConditionedEnv(make_env("ebvs_gym/EBVSReach-v1", obs_mode="state"))
    obs, _ = env.reset(seed=3)
    achieved, desired, rewards = [], [], []
    for _ in range(12):
        # Servo on the observed goal: the last steps get within tolerance.
        goal = obs["achieved_goal"]
        action = np.clip([goal[0] / 0.015, goal[1] / 0.015, 0, goal[2] / 0.06, -1], -1, 1)
        obs, reward, *_ = env.step(action.astype(np.float32))
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        rewards.append(reward)
    batch = env.compute_reward(np.array(achieved), np.array(desired), [{}] * len(rewards))
    np.testing.assert_array_equal(batch, rewards)
    assert set(rewards) <= {0.0, -1.0}


def test_the_achieved_goal_is_the_observed_offset_and_far_before_any_sight(make_env):
    env = GoalConditionedEnv(make_env("ebvs_gym/EBVSReach-v1", obs_mode="state"))
    obs, _ = env.reset(seed=4)
    scene = env.unwrapped.scene
    rotation, _ = scene.camera_pose()
    truth = rotation.T @ (scene.object.top_center() - scene.gripper.center())
    np.testing.assert_allclose(obs["achieved_goal"][:2], truth[:2], atol=1e-5)
    unseen = np.zeros(env.observation_space["observation"].shape, np.float32)  # goal_known 0
    assert env.achieved_goal(unseen)[0] == UNKNOWN_OFFSET_M
    assert env.compute_reward(env.achieved_goal(unseen), np.zeros(3), {}) == -1.0
    # Within 15 mm and 30 deg (Reach-v1's tolerance) is success; a half turn is no turn.
    assert env.compute_reward(np.array([0.01, -0.01, np.pi - 0.5]), np.zeros(3), {}) == 0.0
    assert env.compute_reward(np.array([0.012, -0.012, 0.0]), np.zeros(3), {}) == -1.0


def test_v0_or_surfaces_are_refused(make_env):
    with pytest.raises(ValueError, match="v1 env"):
        GoalConditionedEnv(make_env("ebvs_gym/EBVSReach-v0", obs_mode="state"))
    with pytest.raises(ValueError, match="obs_mode='surfaces'"):
        GoalConditionedEnv(make_env("ebvs_gym/EBVSReach-v1", obs_mode="surfaces"))


def test_pick_goal_is_met_exactly_when_the_object_is_held_and_lifted(make_env):
    env = GoalConditionedEnv(make_env("ebvs_gym/EBVSPick-v1", obs_mode="state"))
    obs, _ = env.reset(seed=3)
    np.testing.assert_allclose(obs["desired_goal"], [0, 0, 0, 0, 0.10], atol=1e-7)
    achieved, rewards, successes = [], [], []
    for _ in range(300):  # centre and turn on the observed goal, descend, grasp, lift
        dx, dy, turn = obs["achieved_goal"][:3]
        held = obs["observation"][env._index["attached"]] > 0.5
        descend = 0.0 if np.hypot(dx, dy) > 0.01 else 1.0
        action = [0, 0, -1, 0, 1] if held else [dx / 0.015, dy / 0.015, descend, turn / 0.06, 1]
        action = np.clip(action, -1, 1, dtype=np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        achieved.append(obs["achieved_goal"])
        rewards.append(reward)
        successes.append(info["is_success"])
        if terminated or truncated:
            break
    assert successes[-1] and not any(successes[:-1])
    assert rewards == [-1.0] * (len(rewards) - 1) + [0.0]  # the goal is the env's success
    held = np.array(achieved)[np.array(achieved)[:, 4] > 0]
    np.testing.assert_array_equal(held[:, :4], 0.0)  # held: the object is at the cups
    assert np.all(np.diff(held[:, 4]) > 0) and 0.10 <= held[-1, 4] < 0.12
    batch = env.compute_reward(np.array(achieved), np.tile(env.desired_goal, (len(rewards), 1)), {})
    np.testing.assert_array_equal(batch, rewards)
    # Relabelled: the cups 2 cm over the object's centre is met only at that height.
    above = np.array([0, 0, 0, -0.02, 0], np.float32)
    assert env.compute_reward(above, above, {}) == 0.0
    assert env.compute_reward(above, np.array([0, 0, 0, 0.0, 0], np.float32), {}) == -1.0
