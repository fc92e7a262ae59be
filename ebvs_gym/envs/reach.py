"""EBVSReach-v0: servo the cups over the object's centre, aligned, and hold."""

from __future__ import annotations

from ebvs_gym.envs.base import EBVSEnv
from ebvs_gym.envs.task import ReachTask

__all__ = ["EBVSReachEnv", "EBVSReachV1Env"]


class EBVSReachEnv(EBVSEnv):
    """
    ## Description

    The first half of `EBVSPick-v0` as a task of its own, easier to learn: find the prism and
    hold the cups' centre over its top-face centre with the cup axis along a grasp direction.
    Scene, sensor and perception are those of `EBVSPickEnv` (see its manual).

    ## Action Space

    As `EBVSPickEnv`: `Box(-1, 1, (5,), float32)`, (vx, vy, vz, wz, suction), scaled by
    0.15 m/s, 0.15 m/s, 0.1 m/s, 0.6 rad/s; suction has no use here.

    ## Observation Space

    As `EBVSPickEnv` (`obs_mode` "surfaces", "features", "dict" or "state").

    ## Rewards

    Dense: `distance` (-|cups' centre - top-face centre| in the table plane / 0.1 m),
    `alignment` (-0.3 x angle to the nearest grasp direction / 45 deg), `success` (+10),
    `failure` (-5). Sparse: 1 on success.

    ## Starting State

    As `EBVSPickEnv`.

    ## Episode End

    Terminates on success: the cups' centre within 5 mm of the top-face centre (table plane)
    and the cup axis within 5 deg of a grasp direction (modulo the shape's symmetry), held
    for 0.5 s; or on failure as in `EBVSPickEnv`. Truncates after 750 steps (15 s).

    ## Info

    As `EBVSPickEnv`.

    ## Arguments

    As `EBVSPickEnv`.

    ## Version History

    - v0: initial release.
    """

    task_class = ReachTask
    env_id = "ebvs_gym/EBVSReach-v0"
    goal_state_env_id = "ebvs_gym/EBVSReach-v1"


class EBVSReachV1Env(EBVSReachEnv):
    """
    ## Description

    The first half of the paper's pick task as a task of its own (`EBVSReach-v0` made
    learnable: same scene, sensor, perception and task), with the defaults of
    `configs/env/v1.yaml`. A UR10 carries an event camera (DAVIS240C, 240 x 180) and two
    vacuum cups at its flange, 0.5 m above a table; a prism lies somewhere in the
    1.2 m x 1.0 m workspace, usually outside the camera's initial view. The agent must find
    it and hold the cups' centre over its top-face centre with the cup axis along a grasp
    direction, seeing only what the event camera and the arm's own sensors tell it. Every
    difference from v0 is listed under Version History.

    ## Action Space

    `Box(-1, 1, (5,), float32)`: a twist of the camera's axes (OpenCV: x right, y down, z
    along the optical axis) about the cups' centre (`config.action.reference="cups"`: turning
    does not move the cups), each component scaled by its maximum speed and held for the
    0.1 s control period, and the suction command (of no use here). The other axes are
    locked and held by the inner loop (`config.action.free_axes`).

    | Num | Action                                    | Scale (max)   | Unit  |
    |-----|-------------------------------------------|---------------|-------|
    | 0   | vx: velocity along the camera's x (right) | 0.15          | m/s   |
    | 1   | vy: velocity along the camera's y (down)  | 0.15          | m/s   |
    | 2   | vz: velocity along the optical axis       | 0.10          | m/s   |
    | 3   | wz: angular velocity about the cups' axis | 0.6           | rad/s |
    | 4   | suction: on when > 0                      | -             | -     |

    An action outside [-1, 1], with NaN or of the wrong shape raises a ValueError.

    ## Observation Space

    `obs_mode` chooses:

    - `"surfaces"`: `Box(0, 255, (3, H, W), uint8)`, channel first: the SAE time surface,
      the SACE corner heat-map and the SAVE. H x W is 180 x 240, or
      `config.observation.surface_size`.
    - `"features"`: `Box(-1, 1, (58,), float32)` (entries scaled to [-1, 1]), named by
      `env.unwrapped.feature_names` (`ebvs_gym.envs.features`): 33 from events (centroid and
      its validity, corner-evidence age, desired point p_cc, 8 corners ordered by angle about
      the centroid and their mask, tracking state, contiguity count, number of switches); 9
      of proprioception (cups' position in the workspace, cup-axis yaw as sin and cos,
      suction command, each cup's contact, attached); the goal block, 8 (the object's centre
      relative to the cups in the action's frame, coarse and fine, and the rotation onto a
      grasp direction, estimated from the corners and carried by the arm's kinematics while
      out of view; whether it is known, visible, its age); the motion block, 5 (the previous
      action's twist, the elapsed time); the search block, 3 (direction and distance to the
      next waypoint of the lane sweep the scripted controller makes).
    - `"dict"` (default): `Dict(surfaces=..., features=..., proprioception=...)`, the last
      `Box(-1, 1, (17,), float32)`: the features' entries that come from the arm, not from
      events (proprioception, motion and search blocks; `FeatureLayout.proprioception_names`),
      for a learner that sees events as surfaces only.
    - `"state"`: `Box(-5, 5, (24,), float32)`, privileged ground truth for upper-bound
      baselines: the goal block from the true pose, the cups' height over the top face, the
      object's size, proprioception and the motion block (`ebvs_gym.envs.base.STATE_NAMES_GOAL`;
      any registered shape, no one-hot). The event camera is not simulated then unless
      `render_mode` or `return_events` asks for it.

    Nothing but `"state"` carries ground truth about the object.

    ## Rewards

    `reward_mode="dense"` (default; `task.reward_scheme: cost`): every step costs `distance`
    (-0.1 x min(d / 0.1 m, 3), d the cups' centre to the top-face centre in the table plane),
    `precision` (-0.1 x tanh(d / 1 cm)) and `alignment` (-0.1 x the angle to the nearest
    grasp direction / 45 deg), each reported in `info` as `reward_<term>`; success pays +10,
    a failure costs 300 (more than any whole episode of step costs). `config="staged"` pays
    instead of costing (`task.reward_scheme: staged`). `reward_mode="sparse"`: 1 on success,
    else 0.

    ## Starting State

    The arm at its `home` keyframe (camera looking straight down, 0.5 m above the table, over
    the workspace centre), suction off. The object's shape (`shape`: a registered shape's
    name, or `"random"`: one of the paper's three), size (circumradius 5-7 cm, height
    4-6 cm), position in the reachable workspace and yaw are drawn from the task's random
    stream; sensor noise from its own stream. `reset(seed=...)` fixes both.

    ## Episode End

    Terminates on success: the cups' centre within 15 mm of the top-face centre and the cup
    axis within 30 deg of a grasp direction, held for 0.2 s (the region where a straight
    descent with suction grasps and lifts every shape, 100 % of 864 trials in
    `bench/bench_grasp_tolerance.py`); or on failure (`info["failure"]`:
    `object_left_workspace`, `object_toppled`, `arm_hit_table`, `wrong_object` with
    `scene.clutter`; a cup touching the table is none). Truncates after 200 steps (20 s: a
    sweep of the whole region from home takes up to 15 s, `bench/bench_explore.py`).

    ## Info

    `is_success`, `n_switch` (tracking losses), `shape`, `n_events` (this step),
    `frames_rendered` (cumulative), `failure`, the reward terms; `events` (the step's raw
    events) with `return_events=True`.

    ## Arguments

    `gym.make("ebvs_gym/EBVSReach-v1", shape="random", obs_mode="dict", reward_mode="dense",
    render_mode=None, config=None, return_events=False)`. `config` is laid over the v1
    defaults: a preset name (`ebvs_gym.envs.config.preset_names()`, each described in its
    YAML under `configs/env/`), a YAML path, a dict, or an `EnvConfig`.
    `render_mode="rgb_array"` makes `render()` return a mosaic of the scene, the step's
    events, the heat-map and the SAVE; `"human"` shows it in a pygame window (the `video`
    extra and a display).

    ## Version History

    - v1: 0.1 s control period, 200 steps (20 s; v0: 15 s); twist about the cups; goal,
      motion and search blocks in the observations; cost-only dense reward with a failure
      dearer than any search; success tolerance 15 mm / 30 deg held 0.2 s (v0: 5 mm /
      5 deg, 0.5 s); a cup touching the table is not a failure; no frames rendered while
      neither the object nor a table border can be in view (`sampling.skip_empty_views`:
      such frames are identical, so the events are v0's but for noise draws) and a frame
      rate bounded by the object's own image motion; over the plain table only the object's
      image box is rendered (`sampling.render_object_region`: the same frames up to the
      projection's rounding); the dict observation's `"proprioception"` entry.
    - v0: initial release.
    """

    base_config = "v1"
    env_id = "ebvs_gym/EBVSReach-v1"
