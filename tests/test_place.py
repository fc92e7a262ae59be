"""EBVSPickAndPlace-v1 (issue 24): the target's draw, the place error, drops, the rewards, the
goal-conditioned view, the scripted controller and the evaluation's table."""

import json
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from ebvs_gym.policies import EBVSPolicy, Phase
from ebvs_gym.train.agents import scripted_config
from gymnasium.utils.env_checker import check_env, data_equivalence

from ebvs_gym.envs.base import STATE_NAMES_PLACE
from ebvs_gym.envs.goal_conditioned import GoalConditionedEnv
from ebvs_gym.envs.place import EBVSPickAndPlaceV1Env
from ebvs_gym.envs.render import TARGET_COLOUR

PLACE = "ebvs_gym/EBVSPickAndPlace-v1"
PICK_V1 = "ebvs_gym/EBVSPick-v1"


def release_here(env) -> None:
    """Mark the object as just let go on the table by the cups (the task's release state),
    without a grasp: the arm stays at home, far above it."""
    task = env.unwrapped.task
    task._ever_attached = task._was_attached = True
    task._held_lowest_m = task.lowest_point_m()


def put_object(env, xy) -> None:
    """The object, as drawn, resting at ``xy`` instead (m, world), its yaw kept."""
    obj = env.unwrapped.scene.object
    obj.set(obj.shape, obj.circumradius_m, obj.height_m, xy, obj.yaw())


# ---------------------------------------------------------------- the target
def test_the_target_is_seeded_far_enough_reachable_and_leaves_picks_draws(make_env):
    env, pick = make_env(PLACE, obs_mode="state"), make_env(PICK_V1, obs_mode="state")
    task, region = env.unwrapped.task, env.unwrapped.scene.sampling_region
    targets = []
    for seed in range(20):
        env.reset(seed=seed)
        pick.reset(seed=seed)
        start, _ = env.unwrapped.scene.object.pose()
        # The object is placed as Pick-v1 places it for that seed: the target comes after.
        np.testing.assert_array_equal(start, pick.unwrapped.scene.object.pose()[0])
        assert np.linalg.norm(task.target_xy - start[:2]) >= 0.25
        assert region.contains(task.target_xy)  # where the arm reaches tool down
        targets.append(task.target_xy.copy())
    env.reset(seed=7)
    np.testing.assert_array_equal(task.target_xy, targets[7])
    assert len({tuple(t) for t in targets}) == 20


def test_the_observations_know_the_target_in_the_action_frame(make_env):
    env = make_env(PLACE, obs_mode="state")
    obs, _ = env.reset(seed=2)
    base = env.unwrapped
    rotation, _ = base.scene.camera_pose()
    offset = rotation.T[:2, :2] @ (base.task.target_xy - base.scene.gripper.center()[:2])
    entries = dict(zip(STATE_NAMES_PLACE, obs, strict=True))
    np.testing.assert_allclose([entries["target_dx"], entries["target_dy"]], offset / 1.5, 1e-6)
    features = make_env(PLACE, obs_mode="dict")
    obs, _ = features.reset(seed=2)
    layout = features.unwrapped.layout
    for key in ("features", "proprioception"):
        names = layout.names if key == "features" else layout.proprioception_names
        assert names[-4:] == ("target_dx", "target_dy", "target_dx_fine", "target_dy_fine")
        np.testing.assert_allclose(obs[key][-4:], entries_target(entries), atol=1e-6)


def entries_target(entries):
    return [entries[n] for n in ("target_dx", "target_dy", "target_dx_fine", "target_dy_fine")]


def test_pick_refuses_the_place_target():
    with pytest.raises(ValueError, match="EBVSPickAndPlace-v1"):
        gym.make(PICK_V1, config={"observation": {"place_target": True}})


# ---------------------------------------------------------------- release and place error
@pytest.mark.parametrize(("offset_mm", "success"), [((12.0, -5.0), True), ((-24.0, 7.0), False)])
def test_the_place_error_is_the_rest_poses_distance_to_the_target(make_env, offset_mm, success):
    env = make_env(PLACE, obs_mode="state")
    env.reset(seed=1)
    task = env.unwrapped.task
    put_object(env, task.target_xy + np.array(offset_mm) / 1000.0)
    _, _, _, _, info = env.step(np.array([0, 0, 0, 0, -1], np.float32))
    assert "place_error_mm" not in info  # nothing released yet
    release_here(env)
    _, reward, terminated, _, info = env.step(np.array([0, 0, 0, 0, -1], np.float32))
    # 25 ms of settling on the table moves it by microns.
    assert info["place_error_mm"] == pytest.approx(np.hypot(*offset_mm), abs=0.02)
    assert info["is_success"] is success and terminated is success and info["failure"] == ""
    assert (reward > 0) is success  # the cost scheme pays only success


def test_a_drop_from_5_cm_is_a_failure(make_env):
    env = make_env(PLACE, obs_mode="features")
    policy = EBVSPolicy.from_env(env)
    obs, _ = env.reset(seed=0)
    task = env.unwrapped.task
    # The controller carries the object over the target and lowers it; let go at 5 cm.
    for _ in range(400):
        action, _ = policy.predict(obs)
        if policy.phase() == Phase.PLACE and task.lowest_point_m() <= 0.05:
            action[-1] = -1.0
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert task.release_height_m == pytest.approx(0.05, abs=0.011)
    assert terminated and not info["is_success"] and info["failure"] == "object_dropped"
    assert info["reward_failure"] == -600.0


# ---------------------------------------------------------------- the controller
@pytest.fixture(scope="module")
def controller_episode():
    """One seeded episode of the scripted controller through the goal-conditioned view."""
    env = GoalConditionedEnv(gym.make(PLACE, obs_mode="features"))
    policy = EBVSPolicy.from_env(env.env)
    obs, info = env.reset(seed=0)
    steps = [(obs, None, info)]
    done = False
    while not done:
        action, _ = policy.predict(obs["observation"])
        obs, reward, terminated, truncated, info = env.step(action)
        steps.append((obs, reward, info))
        done = terminated or truncated
    yield env, policy, steps
    env.close()


def test_the_controller_picks_and_places_a_seeded_episode(controller_episode):
    env, policy, steps = controller_episode
    _, _, info = steps[-1]
    assert info["is_success"] and info["failure"] == ""
    assert info["place_error_mm"] < 20.0 and info["grasp_error_mm"] < 10.0
    assert policy.phase() == Phase.RELEASE
    task = env.unwrapped.task
    assert abs(task.release_height_m) < 0.005  # set down, not dropped
    # place_error_mm appears once, at the end: the one release came to rest there.
    assert ["place_error_mm" in i for *_, i in steps].index(True) == len(steps) - 1
    grasped = ["grasp_error_mm" in i for *_, i in steps].index(True)
    assert 0 < grasped < len(steps) - 20


@pytest.mark.parametrize(
    ("preset", "handover_mm"), [(None, (0.0, 1.0)), ("place_teacher", (1.0, 10.0))]
)
def test_the_teacher_lowers_from_within_10_mm_and_places_as_well(make_env, preset, handover_mm):
    """configs/policy/place_teacher.yaml hands the carry over to the lowering within 10 mm of
    the target (the default within 1 mm), and still sets the object down on it."""
    env = make_env(PLACE, shape="rectangle", obs_mode="features")
    config = scripted_config(f"ebvs:{preset}") if preset else None
    policy = EBVSPolicy.from_env(env, config)
    obs, info = env.reset(seed=3)
    task, gripper, handover = env.unwrapped.task, env.unwrapped.scene.gripper, None
    for _ in range(500):
        before = policy.phase()
        action, _ = policy.predict(obs)
        if before == Phase.CARRY and policy.phase() == Phase.PLACE:
            handover = 1000.0 * np.linalg.norm(task.target_xy - gripper.center()[:2])
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert handover is not None and handover_mm[0] <= handover < handover_mm[1]
    assert info["is_success"] and info["place_error_mm"] < 5.0


def test_batched_compute_reward_equals_the_step_rewards(controller_episode):
    env, _, steps = controller_episode
    achieved = np.array([o["achieved_goal"] for o, _, _ in steps[1:]])
    desired = np.array([o["desired_goal"] for o, _, _ in steps[1:]])
    rewards = np.array([r for _, r, _ in steps[1:]])
    batch = env.compute_reward(achieved, desired, [i for *_, i in steps[1:]])
    np.testing.assert_array_equal(batch, rewards)
    assert rewards[0] == -1.0 and rewards[-1] == 0.0  # the place is reached at the end
    # The desired goal is the target, lift 0; the achieved lift rose with the carry.
    np.testing.assert_allclose(desired[0][:2], env.unwrapped.task.target_xy, atol=1e-5)
    assert desired[0][2] == desired[0][3] == 0.0 and achieved[:, 2].max() >= 0.1
    # Held on the table over the target, the object is not placed: the last held step is
    # within the position tolerance, and still -1 (the release is what the goal asks for).
    last_held = np.flatnonzero(achieved[:, 3] == 1.0)[-1]
    close = np.linalg.norm(achieved[last_held, :3] - desired[last_held, :3])
    assert close <= env.position_tolerance_m and rewards[last_held] == -1.0
    assert achieved[-1, 3] == 0.0  # released at the end


def test_the_goal_conditioned_state_view_is_the_true_object(make_env):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = GoalConditionedEnv(make_env(PLACE, obs_mode="state"))
    obs, _ = env.reset(seed=5)
    top = env.unwrapped.scene.object.top_center()
    np.testing.assert_allclose(obs["achieved_goal"], [*top[:2], 0.0, 0.0], atol=1e-5)
    goal = obs["desired_goal"]
    assert env.compute_reward(goal + np.array([0.019, 0, 0, 0]), goal, {}) == 0
    assert env.compute_reward(goal + np.array([0.015, 0, 0.015, 0]), goal, {}) < 0
    assert env.compute_reward(goal + np.array([0, 0, 0, 1]), goal, {}) < 0  # held there: not placed
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*different from the unwrapped")
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)


# ---------------------------------------------------------------- rewards
def test_each_stage_costs_less_and_a_failure_more_than_an_episode(make_env):
    env = make_env(PLACE, obs_mode="state")
    task, steps = env.unwrapped.task, env.spec.max_episode_steps
    assert task.config.failure_penalty > steps * task.max_step_cost()
    staged = make_env(PLACE, obs_mode="state", config="staged_place").unwrapped.task
    assert staged.config.success_bonus >= steps * staged.max_step_reward()
    env.reset(seed=1)
    s = task.config.stage_weight
    picking = task._place_cost_terms(False, False, 0.0, 0.0, False, 0.3)
    carrying = [
        task._place_cost_terms(True, False, lifted, lowered, near, d)
        for lifted, lowered, near, d in [(0, 0, False, 5.0), (1, 0, False, 0.3), (1, 1, True, 0)]
    ]
    placed = task._place_cost_terms(False, True, 0.0, 1.0, True, 0.0)
    assert sum(picking.values()) <= -3 * s < min(sum(c.values()) for c in carrying)
    assert max(sum(c.values()) for c in carrying) <= -s < sum(placed.values()) < 0


def test_the_staged_place_pays_each_stage_more(make_env):
    env = make_env(PLACE, obs_mode="state", config="staged_place")
    env.reset(seed=1)
    task = env.unwrapped.task
    before = task._max_staged_before_attaching()
    carrying = [
        task._place_staged_terms(True, False, lift_m, lowered, near, d)
        for lift_m, lowered, near, d in [
            (-0.1, 0, False, 5.0),
            (0.1, 0, False, 0.3),
            (0.1, 1, True, 0),
        ]
    ]
    placed = task._place_staged_terms(False, True, 0.0, 1.0, True, 0.0)
    assert before <= min(sum(c.values()) for c in carrying)
    assert sum(carrying[0].values()) < sum(carrying[1].values()) < sum(carrying[2].values())
    assert max(sum(c.values()) for c in carrying) <= sum(placed.values()) == 2.0
    assert task.max_step_reward() == 2.0


def test_sparse_pays_only_the_place(make_env):
    env = make_env(PLACE, obs_mode="state", reward_mode="sparse")
    env.reset(seed=1)
    put_object(env, env.unwrapped.task.target_xy)
    _, reward, *_ = env.step(np.array([0, 0, 0, 0, -1], np.float32))
    assert reward == 0.0
    release_here(env)
    _, reward, terminated, _, info = env.step(np.array([0, 0, 0, 0, -1], np.float32))
    assert reward == 1.0 and terminated and info["is_success"]


# ---------------------------------------------------------------- the env's contract
def test_spaces_match_the_docstring(make_env):
    doc = re.sub(r"\s+", " ", EBVSPickAndPlaceV1Env.__doc__)
    for mode in ("features", "state", "surfaces"):
        space = make_env(PLACE, obs_mode=mode).observation_space
        low, high = int(space.low.min()), int(space.high.max())
        assert f"`Box({low}, {high}, {space.shape}" in doc.replace("(3, H, W)", "(3, 180, 240)")
    spaces = make_env(PLACE, obs_mode="dict").observation_space.spaces
    assert f"Box(-1, 1, {spaces['proprioception'].shape}, float32)" in doc
    assert "Dict(surfaces=..., features=..., proprioception=...)" in doc
    env = make_env(PLACE)
    assert f"`Box(-1, 1, {env.action_space.shape}, float32)`" in doc
    assert f"after {env.spec.max_episode_steps} steps" in doc


def test_seeded_episodes_replay_and_the_checkers_pass(make_env):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    actions = [np.array([0.6, 0.3, 0.0, 0.2, -1.0], np.float32)] * 6

    def rollout(env):
        return [env.reset(seed=3)] + [env.step(a) for a in actions]

    assert data_equivalence(
        rollout(make_env(PLACE, obs_mode="dict")), rollout(make_env(PLACE, obs_mode="dict"))
    )
    for mode in ("features", "state", "dict", "surfaces"):
        env = make_env(PLACE, obs_mode=mode, render_mode="rgb_array")
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped, skip_render_check=mode != "dict")
            sb3_check_env(env.unwrapped, warn=True)


def test_the_picture_shows_the_target(make_env):
    env = make_env(PLACE, obs_mode="features", render_mode="rgb_array")
    env.reset(seed=0)
    picture = env.render()
    centre, ring = env.unwrapped._picture_extras()["target"]
    x, y = np.rint(centre * 2 + 0.5).astype(int)  # the scene tile, magnified 2x
    near = picture[y - 6 : y + 7, x - 6 : x + 7].reshape(-1, 3)
    assert (near == TARGET_COLOUR).all(axis=1).any()
    # The same picture without the target has none of its colour.
    env.unwrapped._picture_extras = dict
    plain = env.render()
    assert not (plain == TARGET_COLOUR).all(axis=-1).any()
    assert len(ring) == 48 and np.linalg.norm(ring - centre, axis=1).max() < 20


# ---------------------------------------------------------------- the evaluation's table
def test_the_table_has_the_place_columns_and_pick_records_stay(tmp_path):
    from ebvs_gym.train.records import EpisodeResult, write_results
    from ebvs_gym.train.tables import format_place_table, summarise

    def result(shape, success, grasp, place, time_s):
        return EpisodeResult(shape, 0, success, grasp, 1, 2, 10, time_s, 1.0, "", 5, [], place)

    placed = [result("triangle", True, 2.0, 3.0, 20.0), result("triangle", False, 4.0, 30.0, 50)]
    rows = summarise(placed)
    assert rows["all"]["mean_place_error_mm"] == 16.5 and rows["all"]["max_place_error_mm"] == 30
    assert rows["all"]["mean_time_to_place_s"] == 20.0 and rows["all"]["success_rate"] == 0.5
    table = format_place_table(rows)
    assert "| all | 2 | 50% | 2.0 | 2.0 | 16.5 | 30.0 | 1 | 20.0 |" in table
    write_results([result("triangle", True, 2.0, None, 20.0)], tmp_path)  # Pick's records
    record = json.loads((tmp_path / "episodes.json").read_text())[0]
    assert "place_error_mm" not in record
    assert "place_error_mm" not in (tmp_path / "episodes.csv").read_text()
