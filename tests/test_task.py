"""The v1 tasks' reward terms for known poses, each from its formula (TaskConfig's weights)."""

import gymnasium as gym
import numpy as np
import pytest


@pytest.fixture
def pick(make_env):
    env = make_env("ebvs_gym/EBVSPick-v1", obs_mode="state")
    env.reset(seed=0)
    return env.unwrapped


def place(env, offset_xy, yaw_rad=0.0, height_m=0.05):
    """The object's top-face centre ``offset_xy`` from the cups' centre, resting on the table."""
    scene = env.scene
    xy = scene.gripper.center()[:2] + np.asarray(offset_xy)
    scene.object.set("rectangle", circumradius_m=0.06, height_m=height_m, xy_m=xy, yaw_rad=yaw_rad)
    env.task._initial_height = float(scene.object.pose()[0][2])


@pytest.mark.parametrize("offset_m", [0.004, 0.03, 0.5])
def test_pick_cost_terms_before_attaching_follow_their_formulas(pick, offset_m):
    place(pick, [offset_m, 0.0])
    cfg, task, scene = pick.config.task, pick.task, pick.scene
    status = task.evaluate(pick.config.control_period_s)
    terms = status.terms
    height = scene.gripper.center()[2] - scene.object.top_center()[2]
    distance = np.linalg.norm(scene.gripper.center()[:2] - scene.object.top_center()[:2])
    assert distance == pytest.approx(offset_m, abs=1e-6)
    assert terms["reward_stage"] == pytest.approx(-2 * cfg.stage_weight)
    assert terms["reward_distance"] == pytest.approx(-cfg.distance_weight * min(offset_m / 0.1, 3))
    assert terms["reward_precision"] == pytest.approx(
        -cfg.precision_weight * np.tanh(offset_m / 0.01)
    )
    assert terms["reward_height"] == pytest.approx(-cfg.height_weight * np.clip(height / 0.1, 0, 3))
    angle = task.alignment_error_rad()
    assert 0.0 <= angle <= np.pi / 4 + 1e-9  # a rectangle has a grasp direction within 45 deg
    assert terms["reward_alignment"] == pytest.approx(-cfg.alignment_weight * angle / (np.pi / 4))
    assert status.reward == pytest.approx(sum(terms.values()))
    assert -task.max_step_cost() <= status.reward < 0.0  # no step pays; none costs more
    assert not status.success and status.failure is None


def test_pick_pays_nothing_for_hovering_and_a_failure_costs_more_than_any_episode(pick):
    place(pick, [0.0, 0.0])
    cfg, task = pick.config.task, pick.task
    hover = task.evaluate(pick.config.control_period_s).reward
    assert hover < -2 * cfg.stage_weight + 1e-9  # even centred, a step before attaching costs
    steps = gym.spec("ebvs_gym/EBVSPick-v1").max_episode_steps
    assert cfg.failure_penalty > steps * task.max_step_cost()
    task.reward_mode = "sparse"
    assert task.evaluate(pick.config.control_period_s).reward == 0.0


def test_reach_cost_terms_and_success_after_the_hold(make_env):
    env = make_env("ebvs_gym/EBVSReach-v1", obs_mode="state").unwrapped
    env.reset(seed=0)
    cfg = env.config.task
    place(env, [0.005, 0.0], yaw_rad=0.5)  # inside the 15 mm, 30 deg tolerance (2.3 deg)
    dt = env.config.control_period_s
    assert np.degrees(env.task.alignment_error_rad()) < cfg.reach_angle_tolerance_deg
    statuses = [env.task.evaluate(dt) for _ in range(round(cfg.reach_hold_s / dt))]
    terms = statuses[0].terms
    assert set(terms) == {"reward_distance", "reward_precision", "reward_alignment"}
    assert terms["reward_distance"] == pytest.approx(-cfg.distance_weight * 0.05)
    assert terms["reward_precision"] == pytest.approx(-cfg.precision_weight * np.tanh(0.5))
    assert [s.success for s in statuses] == [False] * (len(statuses) - 1) + [True]
    assert statuses[-1].terms["reward_success"] == cfg.success_bonus
    place(env, [0.05, 0.0])  # outside: the hold starts again
    assert not env.task.evaluate(dt).success


# -- the "staged" scheme (configs/env/staged.yaml) ------------------------------------------
@pytest.fixture
def staged(make_env):
    env = make_env("ebvs_gym/EBVSPick-v1", obs_mode="state", config="staged")
    env.reset(seed=0)
    return env.unwrapped


@pytest.mark.parametrize("offset_xy", [(0.0, 0.004), (0.03, 0.0), (0.0, -0.3), (-0.4, 0.2)])
def test_staged_terms_before_attaching_follow_their_formulas(staged, offset_xy):
    place(staged, offset_xy)
    task, scene = staged.task, staged.scene
    status = task.evaluate(staged.config.control_period_s)
    terms = status.terms
    height = scene.gripper.center()[2] - scene.object.top_center()[2]
    assert 0.3 < height < 0.4  # the cups at their home height
    distance = float(np.hypot(np.hypot(*offset_xy), height))  # to the top-face centre, in 3-D
    far, near = max(1.0 - distance / 0.8, 0.0), 1.0 - np.tanh(distance / 0.02)
    assert set(terms) == {"reward_distance", "reward_alignment", "reward_contact"}
    assert terms["reward_distance"] == pytest.approx(0.4 * 0.5 * (far + near))
    assert terms["reward_contact"] == 0.0  # the cups are high above
    angle = task.alignment_error_rad()
    assert terms["reward_alignment"] == pytest.approx(0.1 * (1.0 - angle / (np.pi / 2)))
    assert status.reward == pytest.approx(sum(terms.values()))
    assert 0.0 < status.reward <= 0.7 and not status.success


def test_staged_pick_pays_each_stage_more_and_success_most(make_env, state_pick_action):
    from ebvs_gym.envs.base import STATE_NAMES_GOAL

    env = make_env("ebvs_gym/EBVSPick-v1", obs_mode="state", config="staged")
    task = env.unwrapped.task
    obs, _ = env.reset(seed=3)
    rewards, attached = [], []
    for _ in range(300):
        action = state_pick_action(obs, STATE_NAMES_GOAL)
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        attached.append(env.unwrapped.scene.gripper.attached())
        if terminated or truncated:
            break
    assert info["is_success"] and terminated
    rewards, attached = np.array(rewards[:-1]), np.array(attached[:-1])  # the last: success
    assert attached.any() and (~attached).any()
    assert rewards[~attached].max() <= 0.7 <= rewards[attached].min()
    assert rewards[attached].max() <= task.max_step_reward() == pytest.approx(2.0)
    # success pays what the rest of the longest episode could: finishing always pays most
    steps = gym.spec("ebvs_gym/EBVSPick-v1").max_episode_steps
    assert info["reward_success"] == env.unwrapped.config.task.success_bonus
    assert info["reward_success"] >= steps * task.max_step_reward()
    assert "reward_failure" not in info


def test_staged_failure_forfeits_the_rest_and_costs_nothing_more(staged):
    staged.scene.object.set(
        "rectangle", circumradius_m=0.06, height_m=0.05, xy_m=[5.0, 0.0], yaw_rad=0.0
    )
    status = staged.task.evaluate(staged.config.control_period_s)
    assert status.failure == "object_left_workspace"
    assert status.terms["reward_failure"] == 0.0 and status.reward >= 0.0


def test_staged_reach_pays_nearness_and_alignment(make_env):
    env = make_env("ebvs_gym/EBVSReach-v1", obs_mode="state", config="staged").unwrapped
    env.reset(seed=0)
    place(env, [0.0, 0.03])
    terms = env.task.evaluate(env.config.control_period_s).terms
    assert set(terms) == {"reward_distance", "reward_alignment"}
    assert terms["reward_distance"] == pytest.approx(0.2 * (1 - 0.03 / 0.8 + 1 - np.tanh(1.5)))


def test_staged_lift_is_signed_and_never_below_a_step_before_attaching(staged):
    cfg, task = staged.config.task, staged.task
    assert task._staged_terms(True, 0.05, 0.0) == {"stage": 0.8, "lift": pytest.approx(0.6)}
    assert task._staged_terms(True, 0.2, 0.0)["lift"] == pytest.approx(1.2)  # at most the lift's
    pressed = task._staged_terms(True, -0.003, 0.0)  # the object pressed 3 mm into the table
    assert pressed["lift"] == pytest.approx(-1.2 * 0.03)
    deep = sum(task._staged_terms(True, -0.05, 0.0).values())
    assert deep == pytest.approx(0.7) == 0.4 + 0.1 + 0.2  # a step before attaching, at most
    assert cfg.lift_height_m == 0.1
