"""The v1 tasks' reward terms for known poses, each from its formula (TaskConfig's weights)."""

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from ebvs_gym.envs.config import TaskConfig
from ebvs_gym.envs.task import (
    ON_TABLE_M,
    REST_SPEED_M_S,
    REST_SPIN_RAD_S,
    PickAndPlaceTask,
    PickTask,
    ReachTask,
    Task,
    alignment_error_rad,
    shape_choices,
    signed_alignment_rad,
    staged_nearness,
)
from ebvs_gym.sim.shapes import PAPER_SHAPES, Shape, register_shape, shape_names, unregister_shape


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


def test_the_grasp_error_is_the_planar_offset_of_the_scenes_poses(pick, monkeypatch):
    """On the real scene: the object's top-face centre placed 6 mm, -8 mm from the cups'
    centre (the cups 30 cm above), held from this step: e_grasp is 10 mm, once."""
    place(pick, [0.006, -0.008], yaw_rad=0.3)
    task, gripper = pick.task, pick.scene.gripper
    assert np.isnan(task.grasp_error_mm)
    monkeypatch.setattr(gripper, "attached", lambda: True)
    task.record_grasp()
    assert task.grasp_error_mm == pytest.approx(10.0, abs=1e-6)
    place(pick, [0.0, 0.02])
    task.record_grasp()
    assert task.grasp_error_mm == pytest.approx(10.0, abs=1e-6)
    task.reset()
    assert np.isnan(task.grasp_error_mm)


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


# -- the tasks' rules on a stand-in scene ---------------------------------------------------
# A scene whose every reading a test sets: each rule and term alone, sequences of steps, exact
# metrics from the poses set (no physics: a millisecond a test).


class FakeGripper:
    def __init__(self):
        self.cups = np.array([0.0, 0.0, 0.3])
        self.yaw = 0.0
        self.holding = False
        self.touching = (False, False)
        self.suction = False
        self.on_other = False  # a cup on a distractor

    def on_distractor(self):
        return self.on_other

    def center(self):
        return self.cups.copy()

    def axis_yaw(self):
        return self.yaw

    def attached(self):
        return self.holding

    def contacts(self):
        return self.touching


class FakeObject:
    """A square prism: top-face centre ``top``, corners at 0, 90, 180, 270 deg + ``yaw``."""

    shapes = ("triangle", "rectangle", "pentagon")

    def __init__(self):
        self.top = np.array([0.0, 0.0, 0.05])
        self.centroid_z = 0.025
        self.yaw = 0.0
        self.lowest = 0.0
        self.speed = np.zeros(6)
        self.inside, self.fallen = True, False
        self.placements = []

    def set(self, shape, circumradius_m, height_m, xy_m, yaw_rad):
        self.placements.append((shape, circumradius_m, height_m, np.asarray(xy_m), yaw_rad))
        self.top = np.array([*xy_m, height_m])
        self.centroid_z, self.yaw = height_m / 2, yaw_rad

    def pose(self):
        return np.array([*self.top[:2], self.centroid_z]), np.array([1.0, 0, 0, 0])

    def top_center(self):
        return self.top.copy()

    def vertices_xy(self):
        angles = self.yaw + np.arange(4) * np.pi / 2
        return self.top[:2] + 0.05 * np.stack([np.cos(angles), np.sin(angles)], axis=1)

    def corners(self):
        xy = self.vertices_xy()
        return np.vstack(
            [np.c_[xy, np.full(4, self.lowest)], np.c_[xy, np.full(4, self.lowest + 0.05)]]
        )

    def velocity(self):
        return self.speed.copy()

    def in_workspace(self):
        return self.inside

    def toppled(self):
        return self.fallen


class FakeRegion:
    """Samples the points given, in turn and round again (the rng is only recorded)."""

    def __init__(self, points=((0.1, 0.2),)):
        self.points = [np.asarray(p, dtype=float) for p in points]
        self.draws, self.rngs = 0, []

    def sample(self, rng):
        self.rngs.append(rng)
        point = self.points[self.draws % len(self.points)]
        self.draws += 1
        return point.copy()


class FakeScene:
    def __init__(self, region=None):
        self.gripper, self.object = FakeGripper(), FakeObject()
        self.distractors = SimpleNamespace(slots=0)  # a plain scene (tests/test_clutter.py)
        self.sampling_region = region or FakeRegion()
        self.on_table = False
        self.cups_included = []

    def arm_touches_table(self, cups_included):
        self.cups_included.append(cups_included)
        return self.on_table


# weights apart, so that a term read with another's weight shows
WEIGHTS = dict(
    distance_weight=1.5, precision_weight=0.7, alignment_weight=0.3, height_weight=0.9,
    stage_weight=2.0, contact_weight=0.4, lift_weight=1.2, success_bonus=11.0,
    failure_penalty=6.0,
)  # fmt: skip


def make_task(cls=PickTask, shape="rectangle", reward_mode="dense", region=None, **config):
    task = cls(TaskConfig(**{**WEIGHTS, **config}), FakeScene(region), shape, reward_mode)
    task.np_random = np.random.default_rng(0)
    task.reset()
    return task


def put(task, offset_xyz=(0.0, 0.0, 0.0), yaw_rad=0.0):
    """The cups ``offset_xyz`` from the top-face centre (x, y, height above the top)."""
    scene = task.scene
    scene.gripper.cups = scene.object.top + np.array([*offset_xyz[:2], 0.0])
    scene.gripper.cups[2] = scene.object.top[2] + offset_xyz[2]
    scene.gripper.yaw = scene.object.yaw + yaw_rad


def test_staged_nearness_is_the_mean_of_the_linear_and_the_tanh_scale():
    assert staged_nearness(0.0) == 1.0
    assert staged_nearness(0.01) == pytest.approx(0.5 * (1 - 0.01 / 0.8 + 1 - np.tanh(0.5)))
    assert staged_nearness(0.4) == pytest.approx(0.5 * (0.5 + 1 - np.tanh(20.0)))
    assert staged_nearness(0.8) == pytest.approx(0.0, abs=1e-15)
    assert staged_nearness(2.0) == pytest.approx(0.0, abs=1e-15)  # the linear part stops at 0


def test_the_alignment_is_signed_to_the_nearest_grasp_direction_modulo_a_half_turn():
    center = np.array([0.3, -0.2])
    half = np.sqrt(3) / 2
    corners = center + 0.05 * np.array([[1.0, 0.0], [-0.5, half], [-0.5, -half]])
    # corner directions 0, 120, -120 deg; the cup axis a little past 0 deg: -0.1 to reach it
    assert signed_alignment_rad(0.1, center, corners) == pytest.approx(-0.1)
    assert signed_alignment_rad(-0.2, center, corners) == pytest.approx(0.2)
    # the cup pair is symmetric under a half turn: 180 deg + 0.05 is 0.05 from the 0 deg corner
    assert signed_alignment_rad(np.pi + 0.05, center, corners) == pytest.approx(-0.05)
    # 100 deg: nearest is 120 deg (+20), not 0 deg (-100) nor -120 deg == 60 deg (-40)
    assert signed_alignment_rad(np.radians(100), center, corners) == pytest.approx(np.radians(20))
    assert signed_alignment_rad(np.radians(70), center, corners) == pytest.approx(np.radians(-10))
    assert alignment_error_rad(np.radians(70), center, corners) == pytest.approx(np.radians(10))
    assert alignment_error_rad(np.radians(100), center, corners) == pytest.approx(np.radians(20))


def test_shape_choices_are_every_registered_shape_and_random():
    assert shape_choices() == (*shape_names(), "random")


def test_an_unknown_shape_is_refused_with_the_choices():
    with pytest.raises(ValueError, match=r"^shape='blob' is not one of triangle, .*, random$"):
        make_task(shape="blob")
    assert make_task(shape="random").shape == "random"


def test_reset_places_the_shape_asked_within_the_configured_ranges():
    task = make_task(shape="pentagon", region=FakeRegion([(0.4, -0.1)]))
    task.grasp_error_mm = 3.0
    for _ in range(20):
        task.reset()
        shape, radius, height, xy, yaw = task.scene.object.placements[-1]
        assert shape == "pentagon" == task.current_shape
        assert 0.05 <= radius <= 0.07 and 0.04 <= height <= 0.06 and -np.pi <= yaw <= np.pi
        np.testing.assert_array_equal(xy, [0.4, -0.1])
        assert np.isnan(task.grasp_error_mm)
    radii = [p[1] for p in task.scene.object.placements]
    heights = [p[2] for p in task.scene.object.placements]
    yaws = [p[4] for p in task.scene.object.placements]
    assert np.ptp(radii) > 0.005 and np.ptp(heights) > 0.005  # drawn, not fixed
    assert min(yaws) < -2.0 and max(yaws) > 2.0  # both ends of (-pi, pi)
    narrow = make_task(circumradius_range_m=(0.1, 0.1001), height_range_m=(0.02, 0.0201))
    _, radius, height, _, _ = narrow.scene.object.placements[-1]
    assert 0.1 <= radius <= 0.1001 and 0.02 <= height <= 0.0201


def test_a_shape_with_its_own_size_range_is_drawn_in_it_not_in_the_tasks(monkeypatch):
    quad = ((1, 0), (0, 0.7), (-1, 0), (0, -0.7))
    register_shape(Shape("tiny_quad", quad, circumradius_range_m=(0.03, 0.031)))
    try:
        monkeypatch.setattr(FakeObject, "shapes", (*FakeObject.shapes, "tiny_quad"))
        task = make_task(shape="tiny_quad")  # the task's own range: 0.05-0.07 m
        for _ in range(5):
            task.reset()
        assert all(0.03 <= p[1] <= 0.031 for p in task.scene.object.placements)
    finally:
        unregister_shape("tiny_quad")


def test_a_task_before_its_first_reset_has_the_first_paper_shape_no_grasp_and_a_stream():
    task = PickTask(TaskConfig(**WEIGHTS), FakeScene(None), "random", "dense")
    assert task.current_shape == PAPER_SHAPES[0] == "triangle"
    assert isinstance(task.grasp_error_mm, float) and np.isnan(task.grasp_error_mm)
    task.reset()  # with its own unseeded stream when no env hands it one
    assert task.current_shape in PAPER_SHAPES


def test_random_draws_the_papers_three_shapes_from_the_stream():
    task = make_task(shape="random")
    drawn = set()
    for seed in range(30):
        task.np_random = np.random.default_rng(seed)
        task.reset()
        assert task.current_shape == str(np.random.default_rng(seed).choice(PAPER_SHAPES))
        drawn.add(task.scene.object.placements[-1][0])
    assert drawn == set(PAPER_SHAPES)


def test_the_distances_to_the_grasp_point_are_planar_and_in_3d():
    task = make_task()
    put(task, (0.003, -0.004, 0.012))
    assert task.cups_to_top_xy_m() == pytest.approx(0.005)
    assert task.cups_to_top_m() == pytest.approx(0.013)
    put(task, (0.0, 0.0, 0.0), yaw_rad=-0.2)  # square: grasp directions every 90 deg
    assert task.alignment_error_rad() == pytest.approx(0.2)


def test_each_failure_rule_alone_and_their_order():
    task = make_task(cups_touching_table_fail=False)
    obj, scene = task.scene.object, task.scene
    assert task.failure() is None and scene.cups_included[-1] is False
    scene.on_table = True
    assert task.failure() == "arm_hit_table"
    obj.fallen = True
    assert task.failure() == "object_toppled"  # before the arm
    obj.inside = False
    assert task.failure() == "object_left_workspace"  # before both
    scene.on_table = obj.fallen = False
    assert task.failure() == "object_left_workspace"
    obj.inside, obj.fallen = True, True
    assert task.failure() == "object_toppled"
    strict = make_task(cups_touching_table_fail=True)
    strict.failure()
    assert strict.scene.cups_included == [True]


def test_the_cost_terms_each_from_their_weight():
    task = make_task(reward_scheme="cost")
    put(task, (0.006, 0.008, 0.05), yaw_rad=np.pi / 8)  # 1 cm off, 22.5 deg off
    terms = task.pose_cost_terms()
    assert terms == {
        "distance": pytest.approx(-1.5 * 0.1),
        "precision": pytest.approx(-0.7 * np.tanh(1.0)),
        "alignment": pytest.approx(-0.3 * 0.5),
    }
    put(task, (0.5, 0.0, 0.05))
    assert task.pose_cost_terms()["distance"] == pytest.approx(-1.5 * 3.0)  # clipped at 3
    assert Task.max_step_cost(task) == pytest.approx(3 * 1.5 + 0.7 + 2 * 0.3)
    assert task.max_step_cost() == pytest.approx(3 * 1.5 + 0.7 + 2 * 0.3 + 2 * 2.0 + 3 * 0.9)


def test_the_staged_pose_terms_and_the_most_a_step_pays():
    task = make_task(reward_scheme="staged")
    put(task, (0.0, 0.0, 0.0), yaw_rad=np.pi / 8)
    terms = task.pose_staged_terms(0.03)
    assert terms["distance"] == pytest.approx(1.5 * staged_nearness(0.03))
    assert terms["alignment"] == pytest.approx(0.3 * (1 - 0.25))
    assert Task.max_step_reward(task) == pytest.approx(1.5 + 0.3)
    assert task.max_step_reward() == pytest.approx(max(1.5 + 0.3 + 0.4, 2.0 + 1.2))
    heavy_contact = make_task(reward_scheme="staged", contact_weight=5.0)
    assert heavy_contact.max_step_reward() == pytest.approx(1.5 + 0.3 + 5.0)


def test_the_grasp_error_is_taken_once_when_the_cups_first_attach():
    """e_grasp is the planar offset (mm) at the first attached step; moving after, or
    attaching again, changes nothing."""
    task = make_task(grasp_error_weight=0.25)
    put(task, (0.003, -0.004, 0.02))
    assert task.record_grasp() == {} and np.isnan(task.grasp_error_mm)  # not attached
    task.scene.gripper.holding = True
    assert task.record_grasp() == {"grasp": pytest.approx(-0.25 * 5.0)}
    assert task.grasp_error_mm == pytest.approx(5.0)  # the height above does not count
    put(task, (0.03, 0.0, 0.0))
    assert task.record_grasp() == {} and task.grasp_error_mm == pytest.approx(5.0)
    task.scene.gripper.holding = False
    task.record_grasp()
    task.scene.gripper.holding = True
    assert task.record_grasp() == {} and task.grasp_error_mm == pytest.approx(5.0)
    unweighted = make_task()  # grasp_error_weight 0: taken, no term
    put(unweighted, (0.0, 0.012, 0.0))
    unweighted.scene.gripper.holding = True
    assert unweighted.record_grasp() == {} and unweighted.grasp_error_mm == pytest.approx(12.0)


def test_the_grasp_term_enters_the_pick_reward_at_the_grasp_step_only():
    task = make_task(grasp_error_weight=0.5)
    put(task, (0.004, 0.003, 0.0))
    task.scene.gripper.holding = True
    first = task.evaluate(0.02)
    assert first.terms["reward_grasp"] == pytest.approx(-0.5 * 5.0)
    assert first.reward == pytest.approx(sum(first.terms.values()))
    assert "reward_grasp" not in task.evaluate(0.02).terms


def test_pick_terms_scheme_each_term_and_one_cup_at_a_time():
    task = make_task()
    put(task, (0.03, 0.0, 0.04), yaw_rad=np.pi / 16)
    for touching, share in [((True, False), 0.5), ((False, True), 0.5), ((True, True), 1.0)]:
        task.scene.gripper.touching = touching
        terms = task.evaluate(0.02).terms
        assert terms["reward_contact"] == pytest.approx(0.4 * share), touching
    assert terms["reward_distance"] == pytest.approx(-1.5 * 0.05 / 0.1)  # 3-D: 3 and 4 cm
    assert terms["reward_alignment"] == pytest.approx(-0.3 * 0.25)
    assert terms["reward_lift"] == 0.0
    task.scene.gripper.holding = True
    task.scene.object.centroid_z += 0.04  # lifted 4 of the 10 cm
    assert task.evaluate(0.02).terms["reward_lift"] == pytest.approx(1.2 * 0.4)
    task.scene.object.centroid_z += 0.5
    assert task.evaluate(0.02).terms["reward_lift"] == pytest.approx(1.2)  # clipped


def test_pick_succeeds_held_at_the_lift_height_and_only_held():
    task = make_task(lift_height_m=0.08)
    start = task.scene.object.centroid_z
    task.scene.object.centroid_z = start + 0.0799
    task.scene.gripper.holding = True
    status = task.evaluate(0.02)
    assert not status.success and status.failure is None
    assert task.lift_m(True) == pytest.approx(0.0799) and task.lift_m(False) == 0.0
    task.scene.object.centroid_z = start + 0.08
    status = task.evaluate(0.02)
    assert status.success and status.terms["reward_success"] == 11.0
    assert status.reward == pytest.approx(sum(status.terms.values()))
    task.scene.object.inside = False  # success takes no failure, wherever it is
    assert task.evaluate(0.02).failure is None
    task.scene.gripper.holding = False  # as high, not held: dropped, no success
    status = task.evaluate(0.02)
    assert not status.success and status.failure == "object_left_workspace"
    assert status.terms["reward_failure"] == -6.0 and "reward_success" not in status.terms


def test_sparse_pays_one_for_success_and_nothing_else():
    task = make_task(reward_mode="sparse")
    task.scene.object.inside = False
    status = task.evaluate(0.02)
    assert status.reward == 0.0 and status.terms["reward_failure"] == -6.0
    task.scene.object.inside = True
    task.scene.gripper.holding = True
    task.scene.object.centroid_z += 0.2
    status = task.evaluate(0.02)
    assert status.reward == 1.0 and status.success and isinstance(status.reward, float)


def test_pick_cost_stages_attached_and_not():
    task = make_task(reward_scheme="cost")
    put(task, (0.0, 0.0, 0.05))
    terms = task.evaluate(0.02).terms
    assert terms["reward_stage"] == -4.0
    assert terms["reward_height"] == pytest.approx(-0.9 * 0.5)
    put(task, (0.0, 0.0, 0.5))
    assert task.evaluate(0.02).terms["reward_height"] == pytest.approx(-0.9 * 3.0)
    put(task, (0.0, 0.0, -0.02))  # below the top: no negative cost
    assert task.evaluate(0.02).terms["reward_height"] == 0.0
    task.scene.gripper.holding = True
    task.scene.object.centroid_z += 0.03
    assert task.evaluate(0.02).terms == {"reward_stage": pytest.approx(-2.0 * 0.7)}
    task.scene.object.centroid_z -= 0.05  # pressed in: lifted clips at 0, the whole stage
    assert task.evaluate(0.02).terms == {"reward_stage": pytest.approx(-2.0)}


def test_pick_staged_before_attaching_pays_in_3d_with_the_contacts():
    task = make_task(reward_scheme="staged")
    put(task, (0.03, 0.0, 0.04))
    task.scene.gripper.touching = (False, True)
    terms = task.evaluate(0.02).terms
    assert terms == {
        "reward_distance": pytest.approx(1.5 * staged_nearness(0.05)),
        "reward_alignment": pytest.approx(0.3),
        "reward_contact": pytest.approx(0.4 * 0.5),
    }
    task.scene.gripper.holding = True
    task.scene.object.centroid_z += 0.05
    assert task.evaluate(0.02).terms == {
        "reward_stage": 2.0,
        "reward_lift": pytest.approx(1.2 * 0.5),
    }
    # the floor: the most before attaching (1.5 + 0.3 + 0.4) less the stage (2.0)
    assert task._staged_lift(-0.1, 1.2) == pytest.approx(max(-1.2, 2.2 - 2.0))
    assert task._staged_lift(-0.001, 1.2) == pytest.approx(max(-0.012, 0.2))
    assert task._staged_lift(0.5, 1.2) == pytest.approx(1.2)  # clipped at the lift height


def test_reach_holds_only_a_continuous_run_inside_both_tolerances():
    """in, out, in, in, in: the hold starts again at the second entry (0.5 s at 0.1 s
    steps: five steps inside in a row)."""
    task = make_task(ReachTask, reach_hold_s=0.5, reach_position_tolerance_m=0.004)
    inside, far = (0.003, 0.0, 0.02), (0.0041, 0.0, 0.02)
    sequence = [inside, inside, far, inside, inside, inside, inside, inside]
    successes = []
    for offset in sequence:
        put(task, offset)
        successes.append(task.evaluate(0.1).success)
    assert successes == [False] * 7 + [True]
    put(task, far)
    assert not task.evaluate(0.1).success  # leaving ends the success
    put(task, inside, yaw_rad=np.radians(5.1))  # the angle alone outside (tolerance 5 deg)
    for _ in range(6):
        assert not task.evaluate(0.1).success
    put(task, inside, yaw_rad=np.radians(4.9))
    assert [task.evaluate(0.1).success for _ in range(5)] == [False] * 4 + [True]
    task.reset()  # a new episode holds from 0
    put(task, inside)
    assert not task.evaluate(0.1).success


def test_reach_terms_and_failure():
    task = make_task(ReachTask)
    put(task, (0.0, 0.02, 0.3), yaw_rad=-np.pi / 8)
    status = task.evaluate(0.02)
    assert status.terms == {
        "reward_distance": pytest.approx(-1.5 * 0.2),  # planar: the height does not count
        "reward_alignment": pytest.approx(-0.3 * 0.5),
    }
    task.scene.object.fallen = True
    assert task.evaluate(0.02).failure == "object_toppled"
    staged = make_task(ReachTask, reward_scheme="staged")
    put(staged, (0.0, 0.02, 0.3))
    assert staged.evaluate(0.02).terms["reward_distance"] == pytest.approx(
        1.5 * staged_nearness(0.02)
    )
    cost = make_task(ReachTask, reward_scheme="cost")
    put(cost, (0.0, 0.02, 0.3))
    assert set(cost.evaluate(0.02).terms) == {
        "reward_distance", "reward_precision", "reward_alignment",
    }  # fmt: skip


# -- pick and place -------------------------------------------------------------------------
def make_place(**config):
    """Pick and place with the object drawn at the origin and the target at (0.3, 0.4): the
    draws before it are nearer than place_min_distance_m."""
    region = FakeRegion([(0.0, 0.0), (0.1, 0.0), (0.2, 0.1), (0.3, 0.4)])
    return make_task(PickAndPlaceTask, region=region, **config)


def carry_to(task, offset_xy, lowest_m):
    """The object held, its top-face centre ``offset_xy`` from the target, lowest corner
    ``lowest_m`` over the table."""
    obj = task.scene.object
    obj.top[:2] = task.target_xy + np.asarray(offset_xy)
    obj.lowest = lowest_m
    task.scene.gripper.cups = obj.top.copy()


def release(task, moving=False):
    task.scene.gripper.holding = task.scene.gripper.suction = False
    task.scene.object.speed[:] = 0.0
    task.scene.object.speed[0] = 0.1 if moving else 0.0


def hold(task):
    task.scene.gripper.holding = task.scene.gripper.suction = True


def test_the_target_is_the_first_draw_far_enough_from_the_object():
    task = make_place()
    np.testing.assert_array_equal(task.target_xy, [0.3, 0.4])
    region = task.scene.sampling_region
    assert region.draws == 4 and task.target_xy.dtype == np.float64
    assert all(rng is task.np_random for rng in region.rngs)  # the object's stream, after it
    assert task.object_to_target_xy_m() == pytest.approx(0.5)
    exact = make_task(PickAndPlaceTask, region=FakeRegion([(0.0, 0.0), (0.0, 0.25)]))
    np.testing.assert_array_equal(exact.target_xy, [0.0, 0.25])  # at the minimum: far enough
    assert np.isnan(exact.place_error_mm) and np.isnan(exact.release_height_m)


def test_no_target_far_enough_is_a_clear_error_after_the_draws():
    region = FakeRegion([(0.0, 0.0), (0.1, 0.1)])
    with pytest.raises(RuntimeError, match=r"no place target 0.25 m .* in 1000 draws: lower"):
        make_task(PickAndPlaceTask, region=region)
    assert region.draws == 1 + 1000


def test_a_placement_is_judged_where_the_object_first_rests_after_the_release():
    """carry, lower, release (still moving), rest: the release height is the lowest point at
    the last held step, e_place the distance at rest (12, -5 mm: 13 mm)."""
    task = make_place()
    hold(task)
    carry_to(task, (0.1, 0.1), 0.06)
    assert not task.evaluate(0.02).success
    carry_to(task, (0.012, -0.005), 0.015)
    assert not task.evaluate(0.02).success
    release(task, moving=True)
    task.scene.object.lowest = 0.0
    status = task.evaluate(0.02)
    assert task.release_height_m == pytest.approx(0.015) and not task.dropped()
    assert task.placed() and not status.success and status.failure is None
    assert np.isnan(task.place_error_mm)  # not at rest yet
    release(task)
    status = task.evaluate(0.02)
    assert status.success and status.failure is None
    assert task.place_error_mm == pytest.approx(13.0)


def test_a_release_off_the_target_takes_the_place_error_and_fails_nothing():
    task = make_place()
    hold(task)
    carry_to(task, (0.03, 0.04), 0.01)
    task.evaluate(0.02)
    release(task)
    task.scene.object.lowest = 0.0
    status = task.evaluate(0.02)
    assert task.place_error_mm == pytest.approx(50.0)
    assert not status.success and status.failure is None and not task.placed()
    # pushed onto the target later, at rest: success, e_place where it lies now
    task.scene.object.top[:2] = task.target_xy + np.array([0.0, 0.007])
    assert task.evaluate(0.02).success and task.place_error_mm == pytest.approx(7.0)


def test_the_place_error_is_taken_again_after_each_release_only():
    task = make_place()
    hold(task)
    carry_to(task, (0.03, 0.04), 0.01)
    task.evaluate(0.02)
    release(task)
    task.scene.object.lowest = 0.0
    task.evaluate(0.02)
    assert task.place_error_mm == pytest.approx(50.0)
    task.scene.object.top[:2] = task.target_xy + np.array([0.06, 0.08])  # nudged, no release
    task.evaluate(0.02)
    assert task.place_error_mm == pytest.approx(50.0)
    hold(task)  # grasped again and released
    carry_to(task, (0.0, 0.09), 0.005)
    task.evaluate(0.02)
    release(task)
    task.evaluate(0.02)
    assert task.place_error_mm == pytest.approx(90.0) and task.release_height_m == 0.005


def test_a_release_higher_than_the_drop_height_is_a_failure_before_the_others():
    task = make_place(place_drop_height_m=0.02)
    hold(task)
    carry_to(task, (0.0, 0.0), 0.021)
    task.evaluate(0.02)
    release(task)
    task.scene.object.lowest = 0.0
    status = task.evaluate(0.02)
    assert task.dropped() and not task.placed()
    assert not status.success and status.failure == "object_dropped"
    task.scene.object.inside = False
    assert task.evaluate(0.02).failure == "object_dropped"
    low = make_place(place_drop_height_m=0.02)
    hold(low)
    carry_to(low, (0.0, 0.0), 0.02)  # at the drop height: set down
    low.evaluate(0.02)
    release(low)
    low.scene.object.lowest = 0.0
    assert low.evaluate(0.02).success and not low.dropped()


def test_each_condition_of_a_placement_alone():
    task = make_place(place_tolerance_m=0.02)
    obj, gripper = task.scene.object, task.scene.gripper
    carry_to(task, (0.0, 0.0), 0.0)
    release(task)
    assert not task.placed()  # never grasped
    hold(task)
    task.evaluate(0.02)
    release(task)
    task.evaluate(0.02)
    assert task.placed()
    gripper.suction = True
    assert not task.placed()
    gripper.suction, gripper.holding = False, True
    assert not task.placed()
    gripper.holding, obj.fallen = False, True
    assert not task.placed()
    obj.fallen, obj.lowest = False, ON_TABLE_M + 1e-4
    assert not task.placed()
    obj.lowest = ON_TABLE_M
    assert task.placed()
    obj.top[:2] = task.target_xy + np.array([0.0, 0.0201])
    assert not task.placed()
    obj.top[:2] = task.target_xy + np.array([0.0, 0.0199])
    assert task.placed()


def test_at_rest_needs_both_speeds_below_their_bounds():
    task = make_place()
    speed = task.scene.object.speed
    assert task.at_rest()
    for index, bound in [(0, REST_SPEED_M_S), (2, REST_SPEED_M_S), (3, REST_SPIN_RAD_S),
                         (5, REST_SPIN_RAD_S)]:  # fmt: skip
        speed[:] = 0.0
        speed[index] = 0.99 * bound
        assert task.at_rest(), index
        speed[index] = bound
        assert not task.at_rest(), index


def test_place_terms_scheme_lift_away_from_the_target_distance_once_grasped():
    task = make_place()
    put(task, (0.03, 0.04, 0.1), yaw_rad=np.pi / 8)
    task.scene.gripper.touching = (True, False)
    terms = task.evaluate(0.02).terms
    assert terms["reward_distance"] == pytest.approx(-1.5 * 0.5)  # planar, cups to the top
    assert terms["reward_alignment"] == pytest.approx(-0.3 * 0.5)
    assert terms["reward_contact"] == pytest.approx(0.4 * 0.5)
    assert terms["reward_place_distance"] == 0.0  # not grasped yet
    hold(task)
    task.scene.object.centroid_z += 0.05
    terms = task.evaluate(0.02).terms
    assert terms["reward_lift"] == pytest.approx(1.2 * 0.5)
    assert terms["reward_place_distance"] == pytest.approx(-1.5 * 0.5 / 0.1)
    carry_to(task, (0.01, 0.0), 0.05)  # at the target: the lift no longer pays
    terms = task.evaluate(0.02).terms
    assert terms["reward_lift"] == 0.0
    assert terms["reward_place_distance"] == pytest.approx(-1.5 * 0.1)


def test_place_cost_stages():
    task = make_place(reward_scheme="cost", lift_height_m=0.1, place_tolerance_m=0.02)
    put(task, (0.0, 0.0, 0.05))
    terms = task.evaluate(0.02).terms
    assert terms["reward_stage"] == -6.0 and terms["reward_height"] == pytest.approx(-0.45)
    hold(task)
    task.scene.object.centroid_z += 0.04
    carry_to(task, (0.3, 0.4), 0.04)  # away from the target: the lift still to go
    assert task.evaluate(0.02).terms == {
        "reward_stage": -2.0,
        "reward_place_distance": pytest.approx(-2.0 * (1 - staged_nearness(0.5))),
        "reward_clearance": pytest.approx(-0.5 * 2.0 * 0.6),
    }
    carry_to(task, (0.0, 0.01), 0.015)  # at the target: the height still to lower
    assert task.evaluate(0.02).terms == {
        "reward_stage": -2.0,
        "reward_place_distance": pytest.approx(-2.0 * (1 - staged_nearness(0.01))),
        "reward_clearance": pytest.approx(-0.5 * 2.0 * 0.15),
    }
    carry_to(task, (0.0, 0.01), 0.0)
    release(task, moving=True)
    assert task.evaluate(0.02).terms == {"reward_stage": -1.0}
    assert task.max_step_cost() == pytest.approx(PickTask.max_step_cost(task) + 2.0)


def test_place_staged_stages():
    task = make_place(reward_scheme="staged", lift_height_m=0.1, place_tolerance_m=0.02)
    put(task, (0.03, 0.0, 0.04))
    assert task.evaluate(0.02).terms["reward_distance"] == pytest.approx(
        1.5 * staged_nearness(0.05)
    )
    hold(task)
    task.scene.object.centroid_z += 0.05
    carry_to(task, (0.3, 0.4), 0.05)
    third = 1.2 / 3
    assert task.evaluate(0.02).terms == {
        "reward_stage": 2.0,
        "reward_lift": pytest.approx(max(third * 0.5, 2.2 - 2.0)),
        "reward_place_distance": pytest.approx(third * staged_nearness(0.5)),
        "reward_lower": 0.0,
    }
    carry_to(task, (0.0, 0.01), 0.015)
    assert task.evaluate(0.02).terms == {
        "reward_stage": 2.0,
        "reward_lift": pytest.approx(third),
        "reward_place_distance": pytest.approx(third * staged_nearness(0.01)),
        "reward_lower": pytest.approx(third * 0.85),
    }
    carry_to(task, (0.0, 0.01), 0.0)
    release(task, moving=True)
    assert task.evaluate(0.02).terms == {"reward_stage": 2.0, "reward_place": 1.2}


def test_the_target_is_far_enough_from_where_the_object_starts():
    """The object at (0.2, 0): (0.3, 0) is 10 cm from it (too near), (0.2, 0.3) 30 cm."""
    region = FakeRegion([(0.2, 0.0), (0.3, 0.0), (0.2, 0.3)])
    task = make_task(PickAndPlaceTask, region=region)
    np.testing.assert_array_equal(task.target_xy, [0.2, 0.3])


def test_nothing_is_released_before_a_grasp_even_after_an_episode_ending_held():
    """A new episode starts with nothing held and nothing awaiting rest: an object at rest
    that was never grasped in it has no release height and no place error."""
    task = make_place()
    hold(task)
    carry_to(task, (0.0, 0.0), 0.01)
    task.evaluate(0.02)  # the last step of an episode, held
    task.reset()
    task.scene.gripper.holding = task.scene.gripper.suction = False
    carry_to(task, (0.005, 0.0), 0.0)
    for _ in range(2):
        status = task.evaluate(0.02)
        assert np.isnan(task.release_height_m) and np.isnan(task.place_error_mm)
        assert not status.success and not task.placed() and status.failure is None


def test_at_the_tolerance_the_object_is_at_the_target():
    """At exactly place_tolerance_m from the target: placed, and the lift no longer pays."""
    offset = np.array([0.0, 0.0175])
    target = np.array([0.3, 0.4])
    tolerance = float(np.linalg.norm((target + offset) - target))
    task = make_place(place_tolerance_m=tolerance)
    hold(task)
    task.scene.object.centroid_z += 0.05
    carry_to(task, offset, 0.05)
    assert task.object_to_target_xy_m() == tolerance
    assert task.evaluate(0.02).terms["reward_lift"] == 0.0
    carry_to(task, offset, 0.0)  # set down, then let go
    task.evaluate(0.02)
    release(task)
    assert task.evaluate(0.02).success and task.placed()


def test_place_lift_and_lowering_shares_are_clipped():
    """Terms scheme: the lift's share is 0 pressed into the table, 1 above the lift height;
    the lowering's share 1 below the table top, 0 above the lift height (at the target)."""
    task = make_place(lift_height_m=0.1)
    hold(task)
    start = task.scene.object.centroid_z
    carry_to(task, (0.3, 0.0), 0.2)
    task.scene.object.centroid_z = start + 0.25
    assert task.evaluate(0.02).terms["reward_lift"] == pytest.approx(1.2)
    task.scene.object.centroid_z = start - 0.01
    assert task.evaluate(0.02).terms["reward_lift"] == 0.0
    cost = make_place(reward_scheme="cost", lift_height_m=0.1)
    hold(cost)
    cost.scene.object.centroid_z -= 0.01  # pressed in, away from the target
    carry_to(cost, (0.3, 0.0), -0.01)
    assert cost.evaluate(0.02).terms["reward_clearance"] == pytest.approx(-0.5 * 2.0)
    carry_to(cost, (0.0, 0.0), 0.25)  # at the target, high above the lift height
    assert cost.evaluate(0.02).terms["reward_clearance"] == pytest.approx(-0.5 * 2.0)
    carry_to(cost, (0.0, 0.0), -0.002)  # at the target, below the table top
    assert cost.evaluate(0.02).terms["reward_clearance"] == 0.0
    staged = make_place(reward_scheme="staged", lift_height_m=0.1)
    hold(staged)
    carry_to(staged, (0.0, 0.0), 0.25)
    assert staged.evaluate(0.02).terms["reward_lower"] == 0.0
    carry_to(staged, (0.0, 0.0), -0.002)
    assert staged.evaluate(0.02).terms["reward_lower"] == pytest.approx(1.2 / 3)


def test_a_deep_press_costs_at_most_the_whole_lift_weight():
    """The lift's share is clipped at -1 (pressed in by the lift height or more), seen where
    the floor is far below: a stage weight well above what a step before attaching pays."""
    task = make_task(reward_scheme="staged", stage_weight=10.0, lift_height_m=0.1)
    assert task._staged_lift(-0.2, 1.2) == pytest.approx(-1.2)
    assert task._staged_lift(-0.05, 1.2) == pytest.approx(-0.6)


def test_reach_tolerances_are_inclusive_and_success_takes_no_failure():
    """At exactly the position and the angle tolerance the cups are inside; a success reports
    no failure, even with the object toppled at that step."""
    offset, top = np.array([0.003, 0.004]), np.array([0.1, 0.2])  # FakeRegion's first point
    distance = float(np.linalg.norm((top + offset) - top))  # the bound, to the last bit
    task = make_task(ReachTask, reach_hold_s=0.1, reach_position_tolerance_m=distance)
    put(task, (*offset, 0.02))
    assert task.evaluate(0.1).success  # one step of 0.1 s inside holds long enough
    put(task, (*(offset * 1.001), 0.02))
    assert not task.evaluate(0.1).success  # just outside
    put(task, (0.0, 0.0, 0.02), yaw_rad=0.0625)
    angle = float(np.degrees(task.alignment_error_rad()))  # the bound: this very angle
    on_the_bound = make_task(ReachTask, reach_hold_s=0.1, reach_angle_tolerance_deg=angle)
    put(on_the_bound, (0.0, 0.0, 0.02), yaw_rad=0.0625)
    assert on_the_bound.evaluate(0.1).success
    on_the_bound.scene.object.fallen = True
    status = on_the_bound.evaluate(0.1)
    assert status.success and status.failure is None and "reward_failure" not in status.terms
