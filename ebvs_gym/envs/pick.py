"""EBVSPick-v0: the paper's pick task."""

from __future__ import annotations

from ebvs_gym.envs.base import EBVSEnv
from ebvs_gym.envs.task import PickTask

__all__ = ["EBVSPickEnv", "EBVSPickV1Env"]


class EBVSPickEnv(EBVSEnv):
    """
    ## Description

    The experiment of *Neuromorphic Eye-in-Hand Visual Servoing* (Muthusamy et al.) in
    MuJoCo. A UR10 carries an event camera (DAVIS240C, 240 x 180) and two vacuum cups at its
    flange, 0.5 m above a table; a prism (the paper's triangular, cuboid or pentagonal one,
    or any shape of the registry, `ebvs_gym.sim.shapes`) lies somewhere in
    the 1.2 m x 1.0 m workspace, usually outside the camera's initial view. The agent must
    find it (explore), bring the cups over its centre (reach), turn the cup axis toward a
    corner (align), descend along the optical axis, switch the suction on and lift the object
    by 10 cm. It sees only what an event camera and the arm's own sensors tell it.

    ## Action Space

    `Box(-1, 1, (5,), float32)` with the paper's locks (the free axes are configurable,
    `config.action.free_axes`). Each component is scaled by its maximum speed and gives a
    twist of the camera in its own frame (OpenCV axes: x right, y down, z along the optical
    axis), about the camera's optical centre (`config.action.reference="cups"` turns about
    the cups' centre instead). Locked axes are held by the inner loop.

    | Num | Action                                    | Scale (max)   | Unit  |
    |-----|-------------------------------------------|---------------|-------|
    | 0   | vx: camera velocity along its x (right)   | 0.15          | m/s   |
    | 1   | vy: camera velocity along its y (down)    | 0.15          | m/s   |
    | 2   | vz: velocity along the optical axis       | 0.10          | m/s   |
    | 3   | wz: angular velocity about the axis       | 0.6           | rad/s |
    | 4   | suction: on when > 0                      | -             | -     |

    An action outside [-1, 1], with NaN or of the wrong shape raises a ValueError.

    ## Observation Space

    `obs_mode` chooses:

    - `"surfaces"`: `Box(0, 255, (3, H, W), uint8)`, channel first: the SAE time surface
      (exponential decay), the SACE corner heat-map and the SAVE (centroid's virtual events,
      desired point, corners). H x W is 180 x 240, or `config.observation.surface_size`.
    - `"features"`: `Box(-1, 1, (42,), float32)` (entries scaled to [-1, 1], clipped),
      in the layout of `env.unwrapped.feature_names` (documented in
      `ebvs_gym.envs.features`): centroid and its validity, corner-evidence age, desired
      point, K = 8 corners ordered by angle about the centroid and their mask, tracking
      state, contiguity count, number of switches; then proprioception (cups' position in
      the workspace, cup-axis yaw, suction command, each cup's contact, attached).
    - `"dict"` (default): `Dict(surfaces=..., features=...)`.
    - `"state"`: `Box(-5, 5, (18,), float32)`, privileged ground truth (object position
      relative to the cups, alignment, size, a one-hot of the paper's three shapes) plus
      proprioception: for upper-bound baselines only. Another shape has no one-hot entry:
      it is refused (a ValueError naming `EBVSPick-v1`, whose state has no one-hot).
      Nothing reads the event camera then, so it is not simulated (4-6x faster in
      training, `bench/RESULTS.md`; `info["n_events"]` and `info["frames_rendered"]` stay
      0) unless `render_mode` or `return_events` asks for it.

    Nothing but `"state"` carries ground truth about the object.

    ## Rewards

    `reward_mode="dense"` (default) sums terms reported in `info` as `reward_<term>`:
    `distance` (-|cups' centre - top-face centre| / 0.1 m), `alignment` (-angle to the nearest
    grasp direction / 45 deg, weight 0.3), `contact` (+0.5 per cup touching, halved),
    `lift` (+5 x lift / 10 cm while attached), `success` (+10), `failure` (-5). Weights are
    in `config.task`. `reward_mode="sparse"`: 1 on success, else 0.

    ## Starting State

    The arm at its `home` keyframe (camera looking straight down, 0.5 m above the table, over
    the workspace centre), suction off. The object's shape (`shape`: a registered shape's
    name, or `"random"`: one of the paper's three, drawn as published), size (circumradius,
    its centroid to its farthest vertex, 5-7 cm; height 4-6 cm), position anywhere in the
    reachable workspace and yaw are drawn from the task's random stream; sensor noise from
    its own stream. `reset(seed=...)` fixes both.

    ## Episode End

    Terminates on success (the object held by both cups and lifted at least 10 cm) or failure
    (`info["failure"]`: object pushed out of the workspace or toppled, arm hits the table).
    Truncates after 1500 steps (30 s at the 20 ms control period).

    ## Info

    `is_success`, `grasp_error_mm` (the paper's e_grasp: cups' centre to the object's
    centroid in the table plane when the cups first attach; the key appears then, so read it
    with `info.get("grasp_error_mm", nan)`), `n_switch` (tracking
    losses), `shape`, `n_events` (this step), `frames_rendered` (cumulative), `failure`, the
    reward terms; `events` (the step's raw events) with `return_events=True`.

    ## Arguments

    `gym.make("ebvs_gym/EBVSPick-v0", shape="random", obs_mode="dict", reward_mode="dense",
    render_mode=None, config=None, return_events=False)`. `config` is a preset name
    (`ebvs_gym.envs.config.preset_names()`, each described in its YAML under
    `configs/env/`), a YAML path, a dict laid over the defaults, or an `EnvConfig`.
    `render_mode="rgb_array"` makes `render()` return a mosaic of the scene, the step's
    events, the heat-map and the SAVE (`gymnasium.wrappers.RecordVideo` films it, with the
    `video` extra); `"human"` shows it in a pygame window every step (the `video` extra and
    a display; refused at construction without one).

    ## Version History

    - v0: initial release.
    """

    task_class = PickTask
    env_id = "ebvs_gym/EBVSPick-v0"
    goal_state_env_id = "ebvs_gym/EBVSPick-v1"


class EBVSPickV1Env(EBVSPickEnv):
    """
    ## Description

    The paper's pick task (`EBVSPick-v0`: same scene, sensor, perception and task) made
    learnable, with the defaults of `configs/env/v1.yaml`. A UR10 carries an event camera
    (DAVIS240C, 240 x 180) and two vacuum cups at its flange, 0.5 m above a table; a prism
    lies somewhere in the 1.2 m x 1.0 m workspace, usually outside the camera's initial view.
    The agent must find it, bring the cups over its centre, turn the cup axis toward a corner,
    descend, switch the suction on and lift the object by 10 cm, seeing only what the event
    camera and the arm's own sensors tell it. Every difference from v0 is listed under
    Version History.

    ## Action Space

    `Box(-1, 1, (5,), float32)`: a twist of the camera's axes (OpenCV: x right, y down, z
    along the optical axis) about the cups' centre (`config.action.reference="cups"`: turning
    does not move the cups), each component scaled by its maximum speed and held for the
    0.1 s control period, and the suction command. The other axes are locked and held by the
    inner loop (`config.action.free_axes`).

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

    `reward_mode="dense"` (default; `task.reward_scheme: cost`) never pays for not finishing;
    the terms are reported in `info` as `reward_<term>`. Before the cups attach a step costs
    `stage` (-0.2) plus `distance` (-0.1 x min(d / 0.1 m, 3), d the cups' centre to the
    top-face centre in the table plane), `precision` (-0.1 x tanh(d / 1 cm)), `alignment`
    (-0.1 x the angle to the nearest grasp direction / 45 deg) and `height` (-0.05 x min(h /
    0.1 m, 3), h the cups' height over the top face); once attached it costs only `stage`,
    -0.1 x the share of the 10 cm lift still to go, so attaching always pays. Success pays
    +10, a failure costs 300 (more than any episode of step costs). `config="staged"` pays
    instead of costing (`task.reward_scheme: staged`: every step pays, each stage more, success
    most). `reward_mode="sparse"`: 1 on success, else 0.

    ## Starting State

    The arm at its `home` keyframe (camera looking straight down, 0.5 m above the table, over
    the workspace centre), suction off. The object's shape (`shape`: a registered shape's
    name, or `"random"`: one of the paper's three), size (circumradius 5-7 cm, height
    4-6 cm), position in the reachable workspace and yaw are drawn from the task's random
    stream; sensor noise from its own stream. `reset(seed=...)` fixes both.

    ## Episode End

    Terminates on success (the object held by both cups and lifted at least 10 cm) or failure
    (`info["failure"]`: `object_left_workspace`, `object_toppled`, `arm_hit_table`, and with
    `scene.clutter` `wrong_object`: suction on and a cup on a distractor; a cup touching the
    table is no failure). Truncates after 300 steps (30 s at 0.1 s).

    ## Info

    `is_success`, `grasp_error_mm` (cups' centre to the top-face centre in the table plane
    when the cups first attach; the key appears then: read it with `info.get(
    "grasp_error_mm", nan)`), `n_switch` (tracking losses), `shape`, `n_events` (this step),
    `frames_rendered` (cumulative), `failure`, the reward terms; `events` (the step's raw
    events) with `return_events=True`.

    ## Arguments

    `gym.make("ebvs_gym/EBVSPick-v1", shape="random", obs_mode="dict", reward_mode="dense",
    render_mode=None, config=None, return_events=False)`. `config` is laid over the v1
    defaults: a preset name (`ebvs_gym.envs.config.preset_names()`, each described in its
    YAML under `configs/env/`), a YAML path, a dict, or an `EnvConfig`.
    `render_mode="rgb_array"` makes `render()` return a mosaic of the scene, the step's
    events, the heat-map and the SAVE; `"human"` shows it in a pygame window (the `video`
    extra and a display).

    ## Version History

    - v1: 0.1 s control period (300 steps); twist about the cups; goal, motion and search
      blocks in the observations; cost-only staged dense reward with a failure dearer than any
      search; a cup touching the table is not a failure; no frames rendered while neither
      the object nor a table border can be in view and a frame rate bounded by the object's
      own image motion (`sampling.skip_empty_views`); over the plain table only the
      object's image box rendered (`sampling.render_object_region`); the dict
      observation's `"proprioception"` entry.
    - v0: initial release.
    """

    base_config = "v1"
    env_id = "ebvs_gym/EBVSPick-v1"
