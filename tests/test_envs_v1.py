"""The learnable v1 envs: defaults, the goal block, the cost reward, and v0 left as it was."""

import itertools

import gymnasium as gym
import numpy as np
import pytest

from ebvs_gym.camera import DVSConfig, SamplingConfig
from ebvs_gym.camera.sampling import points_near_image
from ebvs_gym.envs import FeatureLayout
from ebvs_gym.envs.base import STATE_NAMES_GOAL
from ebvs_gym.envs.config import base_config_of
from ebvs_gym.envs.sensor import EventSensor
from ebvs_gym.sim import Scene

PICK_V1, REACH_V1 = "ebvs_gym/EBVSPick-v1", "ebvs_gym/EBVSReach-v1"
STATE = {name: i for i, name in enumerate(STATE_NAMES_GOAL)}


def still(env) -> np.ndarray:
    return np.array([0, 0, 0, 0, -1], np.float32)


def test_v1_defaults_and_spaces(make_env):
    env = make_env(REACH_V1, obs_mode="features")
    cfg = env.unwrapped.config
    assert (cfg.control_period_s, cfg.action.reference, cfg.task.reward_scheme) == (
        0.1,
        "cups",
        "cost",
    )
    assert env.observation_space.shape == (FeatureLayout(8, goal=True).size,) == (58,)
    assert make_env(PICK_V1, obs_mode="state").observation_space.shape == (24,)
    assert gym.spec(REACH_V1).max_episode_steps == 200
    assert gym.spec(PICK_V1).max_episode_steps == 300
    assert base_config_of("ebvs_gym/EBVSReach-v0") is None


def test_a_user_config_is_laid_over_the_v1_defaults(make_env):
    env = make_env(REACH_V1, obs_mode="state", config="noisy")
    assert env.unwrapped.config.control_period_s == 0.1  # v1's, kept
    assert env.unwrapped.config.dvs.shot_noise_rate_hz == 5.0  # the preset's
    env = make_env(REACH_V1, obs_mode="state", config={"task": {"reach_hold_s": 0.5}})
    assert env.unwrapped.config.task.reach_hold_s == 0.5
    assert env.unwrapped.config.observation.goal


def test_the_state_goal_is_the_truth_in_the_action_frame(make_env):
    env = make_env(REACH_V1, obs_mode="state")
    obs, _ = env.reset(seed=4)
    scene = env.unwrapped.scene
    rotation, _ = scene.camera_pose()
    truth = rotation.T @ (scene.object.top_center() - scene.gripper.center())
    offset = 0.5 * obs[[STATE["goal_dx"], STATE["goal_dy"]]]
    np.testing.assert_allclose(offset, truth[:2], atol=1e-5)
    # +vx for one 0.1 s step (0.15 m/s) takes 15 mm off goal_dx and leaves goal_dy.
    after, *_ = env.step(np.array([1, 0, 0, 0, -1], np.float32))
    moved = offset - 0.5 * after[[STATE["goal_dx"], STATE["goal_dy"]]]
    assert moved[0] == pytest.approx(0.015, abs=0.004)
    assert abs(moved[1]) < 0.002


def test_turning_about_the_cups_reduces_the_goal_angle_and_keeps_them_in_place(make_env):
    env = make_env(REACH_V1, obs_mode="state")
    obs, _ = env.reset(seed=4)
    angle, cups = obs[STATE["goal_angle"]] * np.pi / 2, env.unwrapped.scene.gripper.center()
    turn = np.array([0, 0, 0, np.sign(angle), -1], np.float32)  # 0.6 rad/s for 0.1 s
    after, *_ = env.step(turn)
    turned = abs(angle) - abs(after[STATE["goal_angle"]] * np.pi / 2)
    assert turned == pytest.approx(0.06, abs=0.015)
    assert np.linalg.norm(env.unwrapped.scene.gripper.center()[:2] - cups[:2]) < 0.002


def test_cost_reward_never_pays_and_a_failure_costs_more_than_any_episode(make_env):
    for env_id in (REACH_V1, PICK_V1):
        env = make_env(env_id, obs_mode="state")
        env.reset(seed=1)
        rewards = [env.step(env.action_space.sample())[1] for _ in range(10)]
        assert max(rewards) <= 0.0
        task, steps = env.unwrapped.task, gym.spec(env_id).max_episode_steps
        assert task.config.failure_penalty > task.max_step_cost() * steps
        assert -min(rewards) <= task.max_step_cost() + 1e-9


def test_pick_v1_attaching_always_pays(make_env):
    task = make_env(PICK_V1, obs_mode="state").unwrapped.task
    attached = sum(task._cost_terms(True, 0.0, 0.0).values())
    # Before attaching, even with the cups on the goal the stage term alone costs more.
    assert task._cost_terms(False, 0.0, 0.0)["stage"] < attached < 0.0
    assert sum(task._cost_terms(True, 1.0, 0.0).values()) == 0.0


@pytest.mark.parametrize(("env_id", "fails"), [("ebvs_gym/EBVSPick-v0", True), (PICK_V1, False)])
def test_a_cup_on_the_table_fails_v0_only(make_env, env_id, fails):
    env = make_env(env_id, obs_mode="state")
    for seed in range(20):  # an object well away from the cups' path down
        env.reset(seed=seed)
        scene = env.unwrapped.scene
        if np.linalg.norm(scene.object.top_center()[:2] - scene.gripper.center()[:2]) > 0.25:
            break
    down = np.array([0, 0, 1, 0, -1], np.float32)
    failure = ""
    for _ in range(gym.spec(env_id).max_episode_steps):
        _, _, terminated, truncated, info = env.step(down)
        failure = info["failure"]
        if terminated or truncated or any(scene.arm_touches_table() for _ in [0]):
            break
    assert scene.arm_touches_table()  # the cups reached the table
    assert (failure == "arm_hit_table") == fails


def test_the_estimated_goal_follows_the_true_one_under_the_expert(make_env):
    from ebvs_gym.train.agents import load_policy

    env = make_env(REACH_V1, obs_mode="features")
    layout = env.unwrapped.layout
    policy = load_policy("ebvs", env)
    obs, _ = env.reset(seed=2)
    errors, start = [], np.ones(1, bool)
    for _ in range(200):
        action, _ = policy.predict(obs, episode_start=start)
        start[:] = False
        obs, _, terminated, truncated, info = env.step(action)
        named = dict(zip(layout.names, obs, strict=True))
        if named["goal_visible"] > 0.5:
            scene = env.unwrapped.scene
            rotation, _ = scene.camera_pose()
            truth = (rotation.T @ (scene.object.top_center() - scene.gripper.center()))[:2]
            errors.append(
                np.linalg.norm(0.5 * np.array([named["goal_dx"], named["goal_dy"]]) - truth)
            )
        if terminated or truncated:
            break
    assert info["is_success"]
    assert len(errors) >= 10 and np.median(errors) < 0.006  # within a few pixels (1.8 mm each)


@pytest.mark.parametrize(
    ("env_id", "obs_mode"),
    [
        (env_id, mode)
        for env_id in ("ebvs_gym/EBVSPick-v0", REACH_V1)
        for mode in ("features", "state")
    ]
    + [(REACH_V1, "dict"), (PICK_V1, "dict")],
)
def test_the_manual_states_the_built_spaces(make_env, env_id, obs_mode):
    """The docstrings' Observation Space entries match the spaces built, so they cannot drift."""
    env = make_env(env_id, obs_mode=obs_mode)
    box = env.observation_space
    if obs_mode == "dict":
        box = box["proprioception"]
    low, high = (int(v) for v in (box.low.flat[0], box.high.flat[0]))
    documented = f"`Box({low}, {high}, {box.shape}, float32)`"
    assert documented in " ".join(type(env.unwrapped).__doc__.split()), documented


def test_v1_skips_only_frames_identical_to_the_last(make_env):
    """Where neither the object nor a table border can show, a frame repeats the last one
    exactly (a matte, evenly lit table), so v1 skips it; v0 renders every frame."""
    every = make_env(
        REACH_V1, obs_mode="features", config={"sampling": {"skip_empty_views": False}}
    )
    sensor = every.unwrapped.sensor
    plan, render = sensor.plan, sensor._render
    frames, empty = [], []

    def planned(n_substeps, twist):
        chunks, rest = plan(n_substeps, twist)
        margin = 2.0 * 500.0 * n_substeps * sensor.scene.model.opt.timestep + 1.0
        scene = sensor.scene
        empty.append(
            not points_near_image(scene.project(scene.object.corners()), 240, 180, margin)
            and sensor._table_fills_view(margin)
        )
        return chunks, rest

    def rendered():
        render()
        frames.append((len(empty), sensor._frame.copy()))

    sensor.plan, sensor._render = planned, rendered
    skipping = make_env(REACH_V1, obs_mode="features")
    actions = np.random.default_rng(3).uniform(-1, 1, (20, 5)).astype(np.float32)
    counts = []
    for env in (every, skipping):
        env.reset(seed=0)  # the object out of view
        counts.append([env.step(a)[4]["frames_rendered"] for a in actions][-1])
    repeats = [
        np.array_equal(frame, previous)
        for (_, previous), (step, frame) in itertools.pairwise(frames)
        if empty[step - 1]
    ]
    assert len(repeats) > 50 and all(repeats)
    assert counts[1] < counts[0] / 5
    assert not gym.make("ebvs_gym/EBVSReach-v0").unwrapped.config.sampling.skip_empty_views


def test_v1_renders_the_object_region_alone_and_gets_the_full_frames(make_env):
    """Over the plain table v1 renders only the object's image box now and at the last frame;
    each stored frame is then a full render's up to the projection's rounding (a few edge
    pixels, rarely), and the events are those of full frames."""
    envs = [
        make_env(REACH_V1, obs_mode="features", return_events=True, config=config)
        for config in ({"sampling": {"render_object_region": False}}, None)
    ]
    sensor = envs[1].unwrapped.sensor
    render, draw = sensor._render, sensor.renderer.render
    areas, mismatches = [], []

    def drawn(out=None, region=None):
        x0, y0, x1, y1 = region or (0, 0, 240, 180)
        areas.append((x1 - x0) * (y1 - y0))
        return draw(out, region)

    def rendered():
        render()
        mismatches.append(int(np.count_nonzero(draw() != sensor._frame)))

    sensor._render, sensor.renderer.render = rendered, drawn
    actions = np.random.default_rng(1).uniform(-1, 1, (60, 5)).astype(np.float32)
    events = []
    for env in envs:
        env.reset(seed=5)  # the object in view at the right edge
        events.append(sum(len(env.step(a)[4]["events"]) for a in actions))
    areas = np.array(areas[1::2])  # each frame's own render, not the check's full one
    assert len(mismatches) > 100 and np.mean(areas) < 0.5 * 240 * 180
    assert max(mismatches) <= 3 and sum(mismatches) < 1e-5 * 240 * 180 * len(mismatches)
    assert events[0] > 10_000 and abs(events[1] - events[0]) <= 1e-3 * events[0]
    assert not gym.make("ebvs_gym/EBVSReach-v0").unwrapped.config.sampling.render_object_region


def test_v1_dict_proprioception_is_the_arms_part_of_the_features(make_env):
    env = make_env(REACH_V1, obs_mode="dict", config={"observation": {"surface_size": [64, 48]}})
    layout = env.unwrapped.layout
    names = layout.proprioception_names
    assert not {"centroid_x", "corner0_x", "goal_dx", "tracking"} & set(names)
    assert {"gripper_z", "last_vx", "search_dx"} <= set(names)
    obs, _ = env.reset(seed=2)
    for _ in range(3):
        np.testing.assert_array_equal(
            obs["proprioception"], obs["features"][layout.proprioception_indices()]
        )
        obs, *_ = env.step(np.array([0.5, -0.3, 0, 0.2, -1], np.float32))
    assert (
        "proprioception" not in make_env("ebvs_gym/EBVSReach-v0", obs_mode="dict").observation_space
    )


def test_frame_planning_cuts_motion_into_pixel_steps_and_skips_stillness(make_env):
    """EventSensor.plan: a frame whenever the bound's motion reaches a pixel, the remainder
    carried to the next step; a still scene gets one closing frame, then none."""
    env = make_env("ebvs_gym/EBVSReach-v0", obs_mode="features")
    env.reset(seed=1)
    sensor, scene = env.unwrapped.sensor, env.unwrapped.scene
    n = env.unwrapped.config.substeps
    twist = np.array([0.15, 0.0, 0.0, 0.0, 0.0, 0.0])
    # Pure translation along x: the nearest point (the object's top) moves f v / Z, exactly.
    focal, _, _ = scene.intrinsics
    depth = scene.camera_height_m() - scene.object.top_center()[2]
    per_substep = focal * 0.15 / depth * scene.model.opt.timestep
    chunks, rest = sensor.plan(n, twist)
    assert sum(chunks) + rest == n
    assert all(k * per_substep <= 1.0 + 1e-9 for k in chunks)  # at most a pixel per frame
    assert len(chunks) == int(n * per_substep)  # a frame per whole pixel of motion
    assert not sensor.still  # the remainder is carried
    assert sensor.plan(n, np.zeros(6)) == ([n], 0)  # it has stopped: one closing frame
    assert sensor.plan(n, np.zeros(6)) == ([], n) and sensor.still  # then nothing


def test_frames_are_never_closer_than_the_min_frame_interval():
    """sampling.min_frame_interval_us: a floor under the planned frames' spacing, carried
    across control steps, the closing frame of a stop included; the default (100 µs, under one
    2 ms substep) plans what no floor would."""
    scene = Scene()
    twist = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0])  # about 0.35 px a substep at home
    moves, n = [twist] * 6 + [np.zeros(6)] * 3, 10  # 60 substeps of motion, then a stop

    def frames(**sampling) -> list[int]:
        """The substeps after which frames are planned (the sensor still at the end)."""
        sensor = EventSensor(scene, DVSConfig(), SamplingConfig(**sampling))
        try:
            at, t = [], 0
            for move in moves:
                chunks, rest = sensor.plan(n, move)
                at += [int(k) for k in t + np.cumsum(chunks)]
                t += sum(chunks) + rest
            assert sensor.still
            return at
        finally:
            sensor.close()

    free = frames()
    assert free == list(range(3, 61, 3))  # a pixel is about 3 substeps
    # 100 µs is 1/20 of a substep (the default); 1 µs, as small as it goes: no change.
    assert frames(min_frame_interval_us=100) == frames(min_frame_interval_us=1) == free
    assert frames(min_frame_interval_us=10_000) == list(range(5, 61, 5))  # 5 substeps
    # 25 substeps, more than a control step: the stop's closing frame waits for it too
    # (50 + 10 substeps at the end of the first still step are too soon).
    assert frames(min_frame_interval_us=50_000) == [25, 50, 80]


def test_the_search_blocks_sweep_passes_the_border_as_configured(make_env):
    """The first waypoint, a lane end, lies 6 cm farther out with the clutter preset's
    ``observation.search_past_border_m``: the search block says so."""
    offsets = []
    for past in (0.0, 0.06):
        env = make_env(
            PICK_V1, obs_mode="features", config={"observation": {"search_past_border_m": past}}
        )
        named = env.unwrapped.layout.unpack(env.reset(seed=0)[0])
        direction = np.array([named["search_dx"], named["search_dy"]])
        offsets.append(direction * named["search_distance"] * 1.5)
    assert np.linalg.norm(offsets[1] - offsets[0]) == pytest.approx(0.06, abs=1e-5)
    assert np.linalg.norm(offsets[1]) > np.linalg.norm(offsets[0])
