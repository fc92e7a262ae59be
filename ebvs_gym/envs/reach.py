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

    `EBVSReach-v0` made learnable (same scene, sensor, perception and task), with the
    defaults of `configs/env/v1.yaml`; every difference is listed under Version History.

    ## Action Space

    `Box(-1, 1, (5,), float32)` as v0, but the twist is about the cups' centre (turning does
    not move them) and held for a 0.1 s control period.

    ## Observation Space

    As v0, with `config.observation.goal` on: `"features"` is `Box(-1, 1, (58,), float32)`,
    v0's 42 entries then the goal block (the object's centre relative to the cups in the
    action's frame and the rotation onto a grasp direction, estimated from the corners and
    remembered while out of view; see `ebvs_gym.envs.features`) and the motion block (the
    previous action, the elapsed time) and the search block (the next waypoint of the sweep
    the scripted controller makes). `"state"` is `Box(-5, 5, (24,), float32)`: the same
    goal block from ground truth, the cups' height over the top face, the object's size,
    proprioception and the motion block (`ebvs_gym.envs.base.STATE_NAMES_GOAL`). `"dict"`
    adds `"proprioception"`, `Box(-1, 1, (17,), float32)`: the features' entries that come
    from the arm, not from events (proprioception, motion and search blocks;
    `FeatureLayout.proprioception_names`), for a learner that sees events as surfaces only.

    ## Rewards

    Dense (`reward_scheme: cost`): every step costs `distance` (-0.1 x min(d / 0.1 m, 3)),
    `precision` (-0.1 x tanh(d / 1 cm)) and `alignment` (-0.1 x angle / 45 deg); success
    pays +10, a failure costs 300 (more than any whole episode of step costs). Sparse: 1 on
    success.

    ## Episode End

    Terminates on success: the cups' centre within 15 mm of the top-face centre and the cup
    axis within 30 deg of a grasp direction, held for 0.2 s (the region where a straight
    descent with suction grasps and lifts every shape, 100 % of 864 trials in
    `bench/bench_grasp_tolerance.py`); or on failure as v0, except that a cup on the table is
    none. Truncates after 200 steps (20 s: a sweep of the whole region from home takes up to
    15 s, `bench/bench_explore.py`).

    ## Arguments

    As v0; `config` is laid over the v1 defaults.

    ## Version History

    - v1: 0.1 s control period, 200 steps (20 s; v0: 15 s); twist about the cups; goal,
      motion and search blocks in the observations; cost-only dense reward with a failure
      dearer than any search; success tolerance 15 mm / 30 deg held 0.2 s (v0: 5 mm /
      5 deg, 0.5 s); a cup touching the table is not a failure; no frames rendered while
      neither the object nor a table border can be in view (`sampling.skip_empty_views`:
      such frames are identical, so the events are v0's but for noise draws) and a frame
      rate bounded by the object's own image motion; over the plain table only the object's
      image box is rendered (`sampling.render_object_region`: the same frames up to the
      projection's rounding); the dict
      observation's `"proprioception"` entry.
    - v0: initial release.
    """

    base_config = "v1"
    env_id = "ebvs_gym/EBVSReach-v1"
