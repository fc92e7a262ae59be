"""EBVSPickAndPlace-v1: the paper's whole task, pick and place (issue 24)."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ebvs_gym.envs.pick import EBVSPickEnv
from ebvs_gym.envs.task import PickAndPlaceTask

__all__ = ["EBVSPickAndPlaceV1Env"]


class EBVSPickAndPlaceV1Env(EBVSPickEnv):
    """
    ## Description

    The paper's whole task, its fifth stage included: "the vacuum grippers are activated to
    grasp the target and relocate it to a desired location" (Experimental setup). The scene,
    sensor, perception and Pick task of `EBVSPick-v1` (a UR10 with an event camera, DAVIS240C
    240 x 180, and two vacuum cups at its flange, 0.5 m above a table; a prism somewhere in
    the 1.2 m x 1.0 m workspace, usually outside the camera's initial view), then the place
    stage: carry the object to a target point on the table and set it down there. The robot
    knows the target in its own frame, as the paper's knew its desired location; it finds,
    grasps and lifts the object from what the event camera and its own sensors tell it, then
    lowers the object until it touches the table and switches the suction off. Fetch's and
    panda-gym's PickAndPlace are the learning anchors.

    ## Action Space

    `Box(-1, 1, (5,), float32)`: a twist of the camera's axes (OpenCV: x right, y down, z
    along the optical axis) about the cups' centre (`config.action.reference="cups"`), each
    component scaled by its maximum speed and held for the 0.1 s control period, and the
    suction command. The other axes are locked and held by the inner loop.

    | Num | Action                                    | Scale (max)   | Unit  |
    |-----|-------------------------------------------|---------------|-------|
    | 0   | vx: velocity along the camera's x (right) | 0.15          | m/s   |
    | 1   | vy: velocity along the camera's y (down)  | 0.15          | m/s   |
    | 2   | vz: velocity along the optical axis       | 0.10          | m/s   |
    | 3   | wz: angular velocity about the cups' axis | 0.6           | rad/s |
    | 4   | suction: on when > 0                      | -             | -     |

    An action outside [-1, 1], with NaN or of the wrong shape raises a ValueError.

    ## Observation Space

    `EBVSPick-v1`'s, each with the target block after it (`ebvs_gym.envs.features.TARGET`:
    the target minus the cups' centre in the action's frame, over 1.5 m and as tanh(offset /
    1 cm); known, not estimated). `obs_mode` chooses:

    - `"surfaces"`: `Box(0, 255, (3, H, W), uint8)`, channel first: the SAE time surface,
      the SACE corner heat-map and the SAVE; 180 x 240 or `config.observation.surface_size`.
      The only observation without the target: use `"dict"` for a learner from surfaces.
    - `"features"`: `Box(-1, 1, (62,), float32)`, named by `env.unwrapped.feature_names`: 33
      from events, 9 of proprioception, the goal block (8: the object's centre relative to
      the cups, estimated from the corners; while the object is held, at the cups), the
      motion block (5), the search block (3) and the target block (4).
    - `"dict"` (default): `Dict(surfaces=..., features=..., proprioception=...)`, the last
      `Box(-1, 1, (21,), float32)`: the entries from the arm, not from events
      (proprioception, motion, search and target blocks).
    - `"state"`: `Box(-5, 5, (28,), float32)`, privileged ground truth for upper-bound
      baselines: `EBVSPick-v1`'s 24 (`ebvs_gym.envs.base.STATE_NAMES_GOAL`) and the target
      block (`STATE_NAMES_PLACE`). The event camera is not simulated then unless
      `render_mode` or `return_events` asks for it.

    Nothing but `"state"` carries ground truth about the object.

    ## Rewards

    `reward_mode="dense"` (default; `task.reward_scheme: cost`) never pays for not finishing;
    the terms are reported in `info` as `reward_<term>`, s the stage weight (0.1). Three
    stages, every step of one dearer than any of the next's. Picking (not holding the object,
    not placed): Pick-v1's costs before attaching with `stage` -3 s. Carrying (held):
    `stage` -s, `place_distance` -s x (1 - nearness of the top-face centre to the target in
    the table plane, half linear over 0.8 m, half 1 - tanh(d / 2 cm)), `clearance` -s / 2 x
    the lift still to go (of 10 cm) away from the target, or within 20 mm of it the height
    of the object's lowest point still to lower (over 10 cm). Placed (released on the target,
    coming to rest): `stage` -s / 2. Success pays +10; a failure costs 600 (more than any
    episode of step costs, at most 1.05 a step). `config="staged_place"` pays instead of
    costing (`task.reward_scheme: staged`, `configs/env/staged.yaml`'s weights): picking as
    staged Pick before attaching (at most 0.7), carrying 0.8 plus a third of 1.2 each for the
    lift (whole at the target), the nearness and the lowering at the target, placed 2.0, and
    success 1000 (500 steps x 2.0; `"staged"` alone keeps Pick's 600). `reward_mode="sparse"`:
    1 on success, else 0.

    ## Starting State

    As `EBVSPick-v1`: the arm at its `home` keyframe, suction off; the object's shape, size,
    position and yaw drawn from the task's random stream, so that a seed places the object
    as it does in `EBVSPick-v1`. Then the target, from the same stream: uniform over the
    sampling region (`config.scene.table.sampling_region_m`, where the arm reaches tool
    down, with the object held or not), at least 0.25 m from the object's start
    (`task.place_min_distance_m`). Sensor noise from its own stream. `reset(seed=...)`
    fixes all of them.

    ## Episode End

    Terminates on success: the object released (suction off, no cup holding it) after a
    grasp, at rest, upright on the table, not dropped, its top-face centre within 20 mm of
    the target in the table plane (`task.place_tolerance_m`; Fetch's is 50 mm). Terminates
    on failure (`info["failure"]`): `object_left_workspace`, `object_toppled`,
    `arm_hit_table`, `wrong_object` (with `scene.clutter`: suction on and a cup on a
    distractor) or `object_dropped` (released with its lowest point higher than 2 cm over the
    table, `task.place_drop_height_m`: its height at the last step it was held).
    A release off the target is no failure: the object may be picked again. Truncates after
    500 steps (50 s at 0.1 s).

    ## Info

    `is_success`, `grasp_error_mm` (as Pick's: cups' centre to the top-face centre in the
    table plane when the cups first attach; the key appears then), `place_error_mm` (the
    top-face centre to the target in the table plane when the object comes to rest after a
    release, updated at every release and at success; the key appears then), `n_switch`, `shape`,
    `n_events`, `frames_rendered`, `failure`, the reward terms; `events` with
    `return_events=True`. The target is `env.unwrapped.task.target_xy` (m, world).

    ## Arguments

    `gym.make("ebvs_gym/EBVSPickAndPlace-v1", shape="random", obs_mode="dict",
    reward_mode="dense", render_mode=None, config=None, return_events=False)`. `config` is
    laid over the id's defaults (`configs/env/v1.yaml`, then `configs/env/place.yaml`): a
    preset name, a YAML path, a dict, or an `EnvConfig` (one without
    `observation.place_target` is refused). `render_mode="rgb_array"` makes `render()` return
    the mosaic of the scene (the target drawn on the table, a cross in a 20 mm ring), the
    step's events, the heat-map and the SAVE; `"human"` shows it in a pygame window.
    `ebvs_gym.envs.goal_conditioned.GoalConditionedEnv` gives the Fetch-style
    `observation / achieved_goal / desired_goal` view for HER.

    ## Version History

    - v1: initial release (issue 24), on `EBVSPick-v1`'s defaults.
    """

    task_class = PickAndPlaceTask
    base_config = ("v1", "place")
    env_id = "ebvs_gym/EBVSPickAndPlace-v1"
    goal_state_env_id = ""

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        if not self.config.observation.place_target:
            self.close()
            raise ValueError(
                "EBVSPickAndPlace-v1 needs config.observation.place_target (its defaults, "
                "configs/env/place.yaml, set it): without the target the robot cannot know "
                "where to put the object"
            )

    def _update_memory(self) -> None:
        super()._update_memory()
        if self.config.observation.goal and self.scene.gripper.attached():
            # Held, the object moves with the cups: so does the goal estimate's memory, and
            # the goal block says it is at them (a close view's corners are false ones).
            self.goal_estimator.hold(self.scene.gripper.center()[:2])
            if self._goal.known:
                self._goal = replace(self._goal, offset_m=np.zeros(2))

    def _picture_extras(self) -> dict[str, Any]:
        """The target on the scene panel: its centre and its tolerance ring on the table."""
        angles = np.linspace(0.0, 2.0 * np.pi, 48, endpoint=False)
        radius = self.config.task.place_tolerance_m
        ring = self.task.target_xy + radius * np.column_stack([np.cos(angles), np.sin(angles)])
        points = np.vstack([self.task.target_xy, ring])
        pixels = self._scene_view_pixels(np.column_stack([points, np.zeros(len(points))]))
        return {"target": (pixels[0], pixels[1:])}

    def _scene_view_pixels(self, points_w: np.ndarray) -> np.ndarray:
        """World points (N, 3) in the overview camera's pixels at the sensor's size (the
        scene panel's; MuJoCo's camera looks along its -z with y up)."""
        model, data = self.scene.model, self.scene.data
        cam = model.camera("scene_view").id
        rotation, centre = data.cam_xmat[cam].reshape(3, 3), data.cam_xpos[cam]
        local = (np.asarray(points_w, dtype=np.float64) - centre) @ rotation
        width, height = self.sensor.width, self.sensor.height
        focal = (height / 2.0) / np.tan(np.radians(model.cam_fovy[cam]) / 2.0)
        depth = -local[:, 2]
        u = (width - 1) / 2.0 + focal * local[:, 0] / depth
        v = (height - 1) / 2.0 - focal * local[:, 1] / depth
        return np.column_stack([u, v])

    def _info(
        self, n_events: int, terms: dict[str, float], success: bool, failure: str | None
    ) -> dict[str, Any]:
        info = super()._info(n_events, terms, success, failure)
        if np.isfinite(self.task.place_error_mm):  # once at rest after a release
            info["place_error_mm"] = self.task.place_error_mm
        return info
