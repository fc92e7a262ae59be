"""A goal-conditioned view of the v1 envs for Hindsight Experience Replay (SB3's HER).

Gymnasium-Robotics' convention (Fetch, panda-gym): the observation is a dict of
``observation``, ``achieved_goal`` and ``desired_goal``, and ``compute_reward`` is vectorised
so that HER can relabel stored transitions with goals achieved later. The achieved goal is
computed from what the agent observes (the goal block: perception's estimate in "features",
the truth in "state"; the arm's own entries), never from the simulator:

- Reach: where the object is relative to the cups, its offset in the action's frame (m) and
  the rotation onto a grasp direction (rad). The desired goal is (0, 0, 0), the object centred
  under the cups and aligned; HER's relabelled goals ask for the object at another offset and
  angle, skills the reach is made of.
- Pick: the same, then the object's height relative to the cups (m; from the cups' height
  over the table and the nominal object height) and its lift (m; how far the cups rose since
  they attached). Once attached, the object is at the cups: offset, angle and height 0. The
  desired goal is (0, 0, 0, 0, lift height): held and lifted. Relabelled goals ask for the
  cups at a point above, beside or on the object, and for lesser lifts, so the descent and
  the grasp are skills HER can credit before the first pick.
- Pick and place (Fetch's PickAndPlace form): the object's position in the world (m): x and
  y of its centre (the cups' position from the arm's kinematics plus the goal block's offset,
  turned by the camera's yaw; at the cups while held) and its lift (how far the cups rose
  since they attached; 0 when not held), then whether it is held (1) or not (0). The desired
  goal is the target on the table (the target block, read at reset), lift 0, released: an
  object held on the table over the target is not placed. Relabelled goals ask for the object
  anywhere it was carried to or left, held or not, so carrying it is a skill HER credits
  before the first place.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ebvs_gym.envs.base import STATE_NAMES_GOAL, state_names
from ebvs_gym.envs.estimate import TARGET_SCALE_M
from ebvs_gym.envs.task import PickAndPlaceTask, PickTask

__all__ = ["GoalConditionedEnv"]

UNKNOWN_OFFSET_M = 1.0  # the achieved goal before the object was ever seen: far from any goal
GOAL_BOUND = 5.0  # offsets (m) and rotations (rad) are well inside


class GoalConditionedEnv(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """``observation / achieved_goal / desired_goal`` over a v1 env's vector observation.

    Args:
        env: an env with ``config.observation.goal`` (the v1 ids) and obs mode "features" or
            "state".
        position_tolerance_m, angle_tolerance_deg: a goal is achieved inside both; None: the
            task's Reach tolerance.

    The reward is 0 when the achieved goal is within tolerance of the desired one, else -1:
    the offset (Pick: with the height) within the position tolerance, the rotation within the
    angle's, and (Pick) the lift at least the desired one; pick and place: the object within
    the position tolerance (None: the task's place tolerance, 20 mm) of the target in 3-D, as
    Fetch's, and held as desired. Episodes end as the wrapped env's do.
    """

    def __init__(
        self,
        env: gym.Env,
        position_tolerance_m: float | None = None,
        angle_tolerance_deg: float | None = None,
    ):
        gym.utils.RecordConstructorArgs.__init__(
            self,
            position_tolerance_m=position_tolerance_m,
            angle_tolerance_deg=angle_tolerance_deg,
        )
        gym.Wrapper.__init__(self, env)
        base: Any = env.unwrapped
        if not base.config.observation.goal or base.obs_mode not in ("features", "state"):
            raise ValueError(
                "GoalConditionedEnv needs a v1 env (config.observation.goal) with obs_mode "
                f"'features' or 'state', got obs_mode={base.obs_mode!r} and "
                f"goal={base.config.observation.goal}"
            )
        self.place = isinstance(base.task, PickAndPlaceTask)
        names = base.feature_names if base.obs_mode == "features" else STATE_NAMES_GOAL
        entries = ("goal_known", "goal_dx", "goal_dy", "goal_angle", "gripper_z", "attached")
        if self.place:
            names = base.feature_names if base.obs_mode == "features" else state_names(base.config)
            entries += ("gripper_x", "gripper_y", "camera_yaw_sin", "camera_yaw_cos")
            entries += ("target_dx", "target_dy")
            self._workspace = base.scene.workspace
        self._index = {n: names.index(n) for n in entries}
        task = base.config.task
        if self.place:
            position_tolerance_m = position_tolerance_m or task.place_tolerance_m
        self.position_tolerance_m = position_tolerance_m or task.reach_position_tolerance_m
        self.angle_tolerance_rad = np.radians(angle_tolerance_deg or task.reach_angle_tolerance_deg)
        self.pick = isinstance(base.task, PickTask)
        self._working_height_m = base.scene.config.working_height_m
        self._nominal_top_m = task.nominal_height_m
        self._attach_height_m: float | None = None
        self.desired_goal = np.zeros(4 if self.place else 5 if self.pick else 3, np.float32)
        if self.pick and not self.place:
            self.desired_goal[4] = task.lift_height_m
        goal = spaces.Box(-GOAL_BOUND, GOAL_BOUND, self.desired_goal.shape, np.float32)
        self.observation_space = spaces.Dict(
            {"observation": env.observation_space, "achieved_goal": goal, "desired_goal": goal}
        )

    def _cups_and_axes(self, observation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The cups' centre in the world plane (m) and the action frame's x and y axes there
        (columns: the camera looks straight down), from the arm's entries."""
        i, ws = self._index, self._workspace
        cups = np.array([observation[i["gripper_x"]], observation[i["gripper_y"]]], np.float64)
        cups = cups * ws.size / 2.0 + ws.center
        yaw = np.arctan2(observation[i["camera_yaw_sin"]], observation[i["camera_yaw_cos"]])
        c, s = np.cos(yaw), np.sin(yaw)
        return cups, np.array([[c, s], [s, -c]])

    def target_goal(self, observation: np.ndarray) -> np.ndarray:
        """Pick and place's desired goal: the target (x, y) in the world (m) from the target
        block, lift 0, released."""
        i = self._index
        cups, axes = self._cups_and_axes(observation)
        offset = TARGET_SCALE_M * np.array(
            [observation[i["target_dx"]], observation[i["target_dy"]]]
        )
        return np.array([*(cups + axes @ offset), 0.0, 0.0], np.float32)

    def _cups_height_m(self, observation: np.ndarray) -> float:
        return (observation[self._index["gripper_z"]] + 1.0) * self._working_height_m

    def _held_lift_m(self, observation: np.ndarray) -> float | None:
        """How far the cups rose since they attached (m), the attach remembered; None while
        they hold nothing."""
        if observation[self._index["attached"]] < 0.5:
            self._attach_height_m = None
            return None
        height = self._cups_height_m(observation)
        if self._attach_height_m is None:
            self._attach_height_m = height
        return height - self._attach_height_m

    def _place_goal(self, observation: np.ndarray) -> np.ndarray:
        i = self._index
        cups, axes = self._cups_and_axes(observation)
        lift = self._held_lift_m(observation)
        if lift is not None:
            return np.array([*cups, lift, 1.0], np.float32)
        if observation[i["goal_known"]] < 0.5:
            return np.array([*(cups + UNKNOWN_OFFSET_M), 0.0, 0.0], np.float32)
        offset = 0.5 * np.array([observation[i["goal_dx"]], observation[i["goal_dy"]]])
        return np.array([*(cups + axes @ offset), 0.0, 0.0], np.float32)

    def achieved_goal(self, observation: np.ndarray) -> np.ndarray:
        """Reach: (dx, dy) (m) and the rotation (rad) the observation's goal block holds;
        Pick: then the object's height relative to the cups and its lift (m); pick and place:
        the object's (x, y) in the world, its lift (m) and whether it is held (1, else 0)."""
        if self.place:
            return self._place_goal(observation)
        i = self._index
        if observation[i["goal_known"]] < 0.5:
            planar = [UNKNOWN_OFFSET_M, UNKNOWN_OFFSET_M, 0.0]
        else:
            planar = [
                0.5 * observation[i["goal_dx"]],  # the block holds offset / 0.5 m
                0.5 * observation[i["goal_dy"]],
                observation[i["goal_angle"]] * np.pi / 2,  # and rotation / 90 deg
            ]
        if not self.pick:
            return np.array(planar, np.float32)
        lift = self._held_lift_m(observation)
        if lift is None:
            height = self._nominal_top_m - self._cups_height_m(observation)
            return np.array([*planar, height, 0.0], np.float32)
        return np.array([0.0, 0.0, 0.0, 0.0, lift], np.float32)

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any
    ) -> np.ndarray | float:
        """0 where the achieved goal is within tolerance of the desired one, else -1; takes
        batches (leading axes) as HER does."""
        achieved, desired = np.asarray(achieved_goal), np.asarray(desired_goal)
        if self.place:
            distance = np.linalg.norm(achieved[..., :3] - desired[..., :3], axis=-1)
            held_as_desired = np.abs(achieved[..., 3] - desired[..., 3]) < 0.5
            inside = (distance <= self.position_tolerance_m) & held_as_desired
            reward = inside.astype(np.float32) - 1.0
            return float(reward) if reward.ndim == 0 else reward
        position = [0, 1, 3] if self.pick else [0, 1]
        offset = np.linalg.norm(achieved[..., position] - desired[..., position], axis=-1)
        turn = np.abs((achieved[..., 2] - desired[..., 2] + np.pi / 2) % np.pi - np.pi / 2)
        inside = (offset <= self.position_tolerance_m) & (turn <= self.angle_tolerance_rad)
        if self.pick:
            inside &= achieved[..., 4] >= desired[..., 4]
        reward = inside.astype(np.float32) - 1.0
        return float(reward) if reward.ndim == 0 else reward

    def _goal_observation(self, observation: np.ndarray) -> dict[str, np.ndarray]:
        return {
            "observation": observation,
            "achieved_goal": self.achieved_goal(observation),
            "desired_goal": self.desired_goal.copy(),
        }

    def reset(self, **kwargs: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        self._attach_height_m = None
        observation, info = self.env.reset(**kwargs)
        if self.place:
            self.desired_goal = self.target_goal(observation)
        return self._goal_observation(observation), info

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], SupportsFloat, bool, bool, dict[str, Any]]:
        observation, _, terminated, truncated, info = self.env.step(action)
        goal_obs = self._goal_observation(observation)
        reward = self.compute_reward(goal_obs["achieved_goal"], self.desired_goal, info)
        return goal_obs, reward, terminated, truncated, info
