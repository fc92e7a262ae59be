"""The environment junction: scene, event sensor, perception and task, joined in `step`.

Concrete environments (`EBVSPickEnv`, `EBVSReachEnv`) choose the task and carry the manual
in their docstrings; everything they share lives here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from ebvs_gym.envs.config import (
    AXES,
    MIN_DEPTH_M,
    OBS_MODES,
    REWARD_MODES,
    EnvConfig,
    load_env_config,
)
from ebvs_gym.envs.estimate import (
    GoalEstimate,
    GoalEstimator,
    desired_point_px,
    goal_block,
    target_block,
)
from ebvs_gym.envs.features import (
    GOAL,
    MOTION,
    PROPRIOCEPTION,
    SEARCH,
    TARGET,
    FeatureLayout,
    pixels_to_entries,
)
from ebvs_gym.envs.render import HumanWindow, composite_view
from ebvs_gym.envs.search import SweepPlan, SweepProgress
from ebvs_gym.envs.sensor import EventSensor
from ebvs_gym.envs.task import PickAndPlaceTask, Task, shape_choices, signed_alignment_rad
from ebvs_gym.events import empty_events
from ebvs_gym.perception import EventPipeline, ImageMotion
from ebvs_gym.perception.grouping import TargetPrior, interior_angles_deg
from ebvs_gym.sim import Scene
from ebvs_gym.sim.shapes import PAPER_SHAPES, get_shape, unit_polygon

__all__ = [
    "OBS_MODES",
    "REWARD_MODES",
    "STATE_NAMES",
    "STATE_NAMES_GOAL",
    "STATE_NAMES_PLACE",
    "EBVSEnv",
    "UnsupportedShapeError",
    "make_observation_space",
]

SENSOR_STREAM = 0x5E4507  # spawn key of the sensor's random stream (the task uses np_random)
STATE_BOUND = 5.0  # the privileged state is in metres and unit-free ratios, clipped here
SETTLE_S = 0.1  # the object settles on the table before the episode's clock starts
ELAPSED_SCALE_S = 10.0  # the "elapsed" entry is tanh(t / this)


# v0's state: a one-hot of the paper's shapes (is_triangle, is_rectangle, is_pentagon), as
# published; another shape has no entry there (see EBVSEnv.check_state_shape).
STATE_NAMES = (
    "object_dx", "object_dy", "object_dz", "alignment_sin", "alignment_cos", "object_radius",
    *(f"is_{shape}" for shape in PAPER_SHAPES), *PROPRIOCEPTION,
)  # fmt: skip
# With config.observation.goal (v1): the true goal in the action's frame, as the features'
# goal block estimates it, the cups' height over the top face, the size, and the motion.
STATE_NAMES_GOAL = (*GOAL, "goal_dz", "object_radius", *PROPRIOCEPTION, *MOTION)
# With config.observation.place_target too (EBVSPickAndPlace-v1): the target block after them.
STATE_NAMES_PLACE = (*STATE_NAMES_GOAL, *TARGET)


def state_names(config: EnvConfig) -> tuple[str, ...]:
    """The entries of the "state" observation of an env of ``config``."""
    if not config.observation.goal:
        return STATE_NAMES
    return STATE_NAMES_PLACE if config.observation.place_target else STATE_NAMES_GOAL


class UnsupportedShapeError(ValueError):
    """A shape this env's observation cannot express (v0's "state": the paper's three)."""


def make_observation_space(config: EnvConfig, obs_mode: str) -> spaces.Space:
    """The observation space of an env of this config and obs mode (no env is built)."""
    if obs_mode not in OBS_MODES:
        raise ValueError(f"obs_mode={obs_mode!r} is not one of {', '.join(OBS_MODES)}")
    camera = config.scene.camera
    w, h = config.observation.surface_size or (camera.width, camera.height)
    surfaces = spaces.Box(0, 255, (3, h, w), np.uint8)
    goal = config.observation.goal
    layout = FeatureLayout.of(config)
    features = spaces.Box(-1.0, 1.0, (layout.size,), np.float32)
    if obs_mode == "surfaces":
        return surfaces
    if obs_mode == "features":
        return features
    if obs_mode == "dict":
        entries = {"surfaces": surfaces, "features": features}
        if config.observation.proprioception:
            n = len(layout.proprioception_names)
            entries["proprioception"] = spaces.Box(-1.0, 1.0, (n,), np.float32)
        return spaces.Dict(entries)
    names = state_names(config) if goal else STATE_NAMES
    return spaces.Box(-STATE_BOUND, STATE_BOUND, (len(names),), np.float32)


class EBVSEnv(gym.Env, EzPickle):
    """Base of the EBVS environments; see `EBVSPickEnv` for the manual."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array", "human"],
        "render_fps": 50,
    }
    task_class: ClassVar[type[Task]]
    # The preset a version's defaults come from (configs/env/NAME.yaml); None: the code's.
    base_config: ClassVar[str | tuple[str, ...] | None] = None
    # This class's id, and the id whose "state" observation has no shape one-hot (v1's).
    env_id: ClassVar[str] = ""
    goal_state_env_id: ClassVar[str] = ""

    def __init__(
        self,
        shape: str = "random",
        obs_mode: str = "dict",
        reward_mode: str = "dense",
        render_mode: str | None = None,
        config: EnvConfig | Mapping[str, Any] | str | Path | None = None,
        return_events: bool = False,
    ):
        EzPickle.__init__(self, shape, obs_mode, reward_mode, render_mode, config, return_events)
        if shape not in shape_choices():
            raise ValueError(f"shape={shape!r} is not one of {', '.join(shape_choices())}")
        if obs_mode not in OBS_MODES:
            raise ValueError(f"obs_mode={obs_mode!r} is not one of {', '.join(OBS_MODES)}")
        if reward_mode not in REWARD_MODES:
            raise ValueError(f"reward_mode={reward_mode!r} is not one of {', '.join(REWARD_MODES)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            modes = ", ".join(["None", *self.metadata["render_modes"]])
            raise ValueError(f"render_mode={render_mode!r} is not one of {modes}")
        self.config = load_env_config(config, base=self.base_config)
        self.obs_mode, self.reward_mode, self.render_mode = obs_mode, reward_mode, render_mode
        if shape != "random":
            self.check_state_shape(shape)
        self.return_events = return_events
        # The class lists every mode; an env, those that work here (Gymnasium's checker
        # makes one env per listed mode): "human" only where a window can open.
        modes = [
            m for m in self.metadata["render_modes"] if m != "human" or HumanWindow.available()
        ]
        fps = round(1.0 / self.config.control_period_s)
        self.metadata = {**self.metadata, "render_modes": modes, "render_fps": fps}
        # A window needs a display and pygame: refused here, before anything is built.
        self._window = HumanWindow(self.metadata["render_fps"]) if render_mode == "human" else None
        # The event camera runs only where something reads it: "state" observations do not
        # (PPO from the state trained 5.6x faster on Reach-v0), a render or return_events do.
        self.senses = obs_mode != "state" or render_mode is not None or return_events

        cfg = self.config
        self.scene = Scene(cfg.scene)
        self.sensor = EventSensor(self.scene, cfg.dvs, cfg.sampling)
        width, height = self.sensor.width, self.sensor.height
        self.perception = EventPipeline(cfg.perception, width=width, height=height)
        self._shape_prior: TargetPrior | None = None  # the task's shape's, named at reset
        self.task = self.task_class(cfg.task, self.scene, shape, reward_mode)
        if cfg.observation.place_target and not isinstance(self.task, PickAndPlaceTask):
            raise ValueError(
                f"config.observation.place_target: {type(self.task).__name__} has no place "
                "target; use ebvs_gym/EBVSPickAndPlace-v1, or leave place_target false"
            )
        if cfg.observation.place_target and not cfg.observation.goal:
            raise ValueError(
                "config.observation.place_target needs config.observation.goal (the v1 blocks)"
            )
        self.layout = FeatureLayout.of(cfg)
        self._arm_entries = self.layout.proprioception_indices()
        f, _, _ = self.scene.intrinsics
        axis_angle = (self.scene.camera_yaw() - self.scene.gripper.axis_yaw() + np.pi / 2) % np.pi
        self.goal_estimator = GoalEstimator(f, axis_angle - np.pi / 2)
        region = self.scene.sampling_region
        self.search = SweepProgress(
            SweepPlan(
                (region.x_min, region.y_min),
                (region.x_max, region.y_max),
                cfg.observation.search_past_border_m,
            )
        )
        self._goal = GoalEstimate(False, False, 0.0, np.zeros(2), 0.0)
        self._waypoint = np.zeros(2)
        self._last_twist = np.zeros(6)
        self._nominal_height_m = cfg.task.nominal_height_m  # read every step (_depth_m)
        self._free = np.array([AXES.index(a) for a in cfg.action.free_axes])
        self._scales = np.array(cfg.action.scales)
        self._scene_view = None  # renderer of the overview camera, made on the first render()
        self._sensor_rng: np.random.Generator | None = None
        self._closed = False

        n = len(cfg.action.free_axes) + 1
        self.action_space = spaces.Box(-1.0, 1.0, (n,), np.float32)
        self.observation_space = make_observation_space(cfg, obs_mode)
        self._last_events = None

    # -- Gymnasium API -----------------------------------------------------------------------
    def check_state_shape(self, shape: str, obs_mode: str | None = None) -> None:
        """Raise UnsupportedShapeError (a ValueError) where the observation ``obs_mode`` (None:
        this env's) cannot express ``shape``: v0's "state" has a one-hot of the paper's three
        shapes only (STATE_NAMES)."""
        mode = obs_mode or self.obs_mode
        if mode != "state" or self.config.observation.goal or shape in PAPER_SHAPES:
            return
        name = self.env_id or type(self).__name__
        instead = "obs_mode 'features', 'dict' or 'surfaces', which express every shape"
        if self.goal_state_env_id:
            instead = f"use {self.goal_state_env_id} (its state has no shape one-hot) or {instead}"
        raise UnsupportedShapeError(
            f"shape={shape!r}: the 'state' observation of {name} has a one-hot of the paper's "
            f"shapes only ({', '.join(PAPER_SHAPES)}); {instead}"
        )

    @property
    def feature_names(self) -> tuple[str, ...]:
        """Names of the entries of the "features" observation, in order."""
        return self.layout.names

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None or self._sensor_rng is None:
            entropy = seed if seed is not None else int(self.np_random.integers(2**63))
            self._sensor_rng = np.random.default_rng([entropy, SENSOR_STREAM])
        self.scene.reset()
        self.task.np_random = self.np_random
        self.task.reset()
        self.scene.step(round(SETTLE_S / self.scene.model.opt.timestep))
        self.perception.reset()
        self._name_target(reset=True)
        self.goal_estimator.reset()
        self.search.reset()
        self._last_twist = np.zeros(6)
        if self.senses:
            self.sensor.reset(seed=int(self._sensor_rng.integers(2**63)))
            self.perception.process(self.sensor.collect(), until_us=self._time_us())
            self._update_memory()
        self._last_events = self.sensor.collect() if self.senses else empty_events()
        if self._window is not None:
            self._window.show(self._picture())
        return self._observation(), self._info(0, {}, success=False, failure=None)

    def step(self, action: np.ndarray):
        twist, suction = self._action_to_command(action)
        self._last_twist = twist
        self.scene.arm.command_twist(twist, reference=self.config.action.reference)
        self.scene.gripper.set_suction(suction)
        events = self._simulate(twist)
        self._perceive(events, twist)
        status = self.task.evaluate(self.config.control_period_s)
        terminated = status.success or status.failure is not None
        info = self._info(len(events), status.terms, status.success, status.failure)
        if self.return_events:
            info["events"] = events
        if self._window is not None:
            self._window.show(self._picture())
        return self._observation(), status.reward, terminated, False, info

    def render(self) -> np.ndarray | None:
        """The composite picture (``rgb_array``); None otherwise (``human`` draws every step)."""
        return self._picture() if self.render_mode == "rgb_array" else None

    def _picture(self) -> np.ndarray:
        """The scene beside what the controller sees (`ebvs_gym.envs.render.composite_view`)."""
        if self._scene_view is None:
            from ebvs_gym.camera import FrameRenderer

            scene = self.scene
            self._scene_view = FrameRenderer(
                scene.model,
                scene.data,
                "scene_view",
                self.sensor.width,
                self.sensor.height,
                mesh_versions=lambda: scene.object.meshes.versions,
            )
        return composite_view(
            scene_rgb=self._scene_view.render_rgb(),
            events=self._last_events,
            surfaces=self.perception.surfaces(),
            corners=self.perception.corners,
            centroid=self.perception.centroid,
            desired=self._desired_point(),
            sensor_size=(self.sensor.width, self.sensor.height),
            time_s=max(self.scene.time_s - SETTLE_S, 0.0),  # the episode's clock
            tracking=self.perception.tracking,
            **self._picture_extras(),
        )

    def _picture_extras(self) -> dict[str, Any]:
        """More for `composite_view` (keywords): a task's own marks; none here."""
        return {}

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.sensor.close()
        if self._scene_view is not None:
            self._scene_view.close()
        if self._window is not None:
            self._window.close()

    # -- the parts of a step -----------------------------------------------------------------
    def _action_to_command(self, action: np.ndarray) -> tuple[np.ndarray, bool]:
        """Validate a normalised action and scale it into a camera twist and suction."""
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(
                f"action has shape {action.shape}, expected {self.action_space.shape}: "
                f"({', '.join(self.config.action.free_axes)}, suction)"
            )
        if not np.all(np.isfinite(action)):
            raise ValueError(f"action {action.tolist()} contains NaN or infinity")
        outside = np.flatnonzero(np.abs(action) > 1.0 + 1e-6)
        if outside.size:
            i = int(outside[0])
            raise ValueError(f"action[{i}]={action[i]:.4g} is outside [-1, 1]")
        twist = np.zeros(6)
        twist[self._free] = np.clip(action[:-1], -1.0, 1.0) * self._scales
        return twist, bool(action[-1] > 0.0)

    def _simulate(self, twist: np.ndarray) -> np.ndarray:
        """Physics substeps of one control step, with frames rendered where they are needed."""
        if not self.senses:
            self.scene.step(self.config.substeps)
            return self._last_events
        chunks, rest = self.sensor.plan(self.config.substeps, twist)
        for k in chunks:
            self.scene.step(k)
            self.sensor.capture()
        if rest:
            self.scene.step(rest)
        if not chunks and self.sensor.still:
            self.sensor.advance()  # a still scene: the clock (and noise) still moves
        self._last_events = self.sensor.collect()
        return self._last_events

    def _perceive(self, events: np.ndarray, twist: np.ndarray) -> None:
        if not self.senses:
            return
        f, cx, cy = self.scene.intrinsics
        motion = ImageMotion.from_twist(
            twist, depth_m=self._depth_m(), focal_px=f, center_px=(cx, cy)
        )
        self.perception.set_desired_point(self._desired_point())
        self._name_target()
        # Events are known up to the sensor's last frame (at most a pixel of motion ago).
        self.perception.process(events, until_us=self.sensor.time_us, motion=motion)
        self._update_memory()

    def _update_memory(self) -> None:
        """The v1 blocks' memory: the goal estimate and the search's next waypoint."""
        if not self.config.observation.goal:
            return
        rotation, centre = self.scene.camera_pose()  # the camera looks straight down
        f, _, _ = self.scene.intrinsics
        size = np.array([self.sensor.width, self.sensor.height], dtype=np.float64)
        half_extent = self._depth_m() * size / (2.0 * f)
        self._waypoint = self.search.next_waypoint(centre[:2], self.scene.camera_yaw(), half_extent)
        self._goal = self.goal_estimator.update(
            self.perception.features(),
            desired_px=self._desired_point(),
            depth_m=self._depth_m(),
            camera_rotation=rotation,
            cups_xy=self.scene.gripper.center()[:2],
            camera_yaw=self.scene.camera_yaw(),
            time_s=self.scene.time_s,
        )

    # -- observations --------------------------------------------------------------------------
    def _observation(self):
        if self.obs_mode == "surfaces":
            return self._surfaces()
        if self.obs_mode == "features":
            return self._features()
        if self.obs_mode == "dict":
            features = self._features()
            obs = {"surfaces": self._surfaces(), "features": features}
            if self.config.observation.proprioception:
                obs["proprioception"] = features[self._arm_entries]
            return obs
        return self._state()

    def _surfaces(self) -> np.ndarray:
        surfaces = self.perception.surfaces()
        size = self.config.observation.surface_size
        if size is None:
            return surfaces
        # Area averaging: every sensor pixel contributes, no aliasing of events.
        resized = cv2.resize(
            np.ascontiguousarray(surfaces.transpose(1, 2, 0)), size, interpolation=cv2.INTER_AREA
        )
        return np.ascontiguousarray(resized.transpose(2, 0, 1))

    def _features(self) -> np.ndarray:
        feats = self.perception.features()
        size = (self.sensor.width, self.sensor.height)
        desired = pixels_to_entries(self._desired_point(), size)
        entries = {
            "corner_age": 2.0 * np.tanh(min(feats.corner_age_s, 1e6) / 0.5) - 1.0,
            "desired_x": desired[0],
            "desired_y": desired[1],
            "tracking": float(feats.tracking),
            "contiguity": self.layout.encode_contiguity(feats.contiguity),
            "n_switch": np.tanh(feats.n_switch / 3.0),
            **dict(zip(PROPRIOCEPTION, self._proprioception(), strict=True)),
        }
        corners = np.asarray(feats.corners, dtype=np.float64).reshape(-1, 2)
        if feats.centroid is not None:
            centroid = pixels_to_entries(feats.centroid, size)
            entries |= {"centroid_x": centroid[0], "centroid_y": centroid[1], "centroid_valid": 1.0}
            rel = corners - np.asarray(feats.centroid)
            corners = corners[np.argsort(np.arctan2(rel[:, 1], rel[:, 0]))]
        if self.layout.goal:
            blocks = np.concatenate([goal_block(self._goal), self._motion(), self._search()])
            entries |= dict(zip(GOAL + MOTION + SEARCH, blocks, strict=True))
        if self.layout.place_target:
            entries |= dict(zip(TARGET, self._target(), strict=True))
        corners = pixels_to_entries(corners[: self.layout.max_corners], size)
        vec = self.layout.pack(entries, corners)
        # p_cc leaves the sensor close to contact and the gripper may leave the workspace:
        # both saturate at the edge of [-1, 1].
        return np.clip(vec, -1.0, 1.0).astype(np.float32)

    def _proprioception(self) -> np.ndarray:
        scene = self.scene
        cups = scene.gripper.center()
        xy = (cups[:2] - scene.workspace.center) / (scene.workspace.size / 2.0)
        z = cups[2] / scene.config.working_height_m - 1.0  # the table top is z = 0
        yaw = scene.camera_yaw()
        gripper = scene.gripper
        contacts = gripper.touches()  # the object's or a distractor's: a sensor's view
        return np.array([
            xy[0], xy[1], z, np.sin(yaw), np.cos(yaw),
            float(gripper.suction), float(contacts[0]), float(contacts[1]),
            float(gripper.attached()),
        ])  # fmt: skip

    def _motion(self) -> np.ndarray:
        """The previous action's twist over each axis' maximum speed, and the elapsed time."""
        act = self.config.action
        scales = [act.max_planar_speed_m_s] * 2 + [act.max_axial_speed_m_s]
        twist = self._last_twist
        elapsed = 2.0 * np.tanh(self.scene.time_s / ELAPSED_SCALE_S) - 1.0
        return np.array([*(twist[:3] / scales), twist[5] / act.max_angular_speed_rad_s, elapsed])

    def _search(self) -> np.ndarray:
        """The sweep's next waypoint relative to the view's centre, in the action's frame."""
        rotation, centre = self.scene.camera_pose()  # the camera looks straight down
        offset = rotation[:2, :2].T @ (self._waypoint - centre[:2])
        distance = float(np.linalg.norm(offset))
        return np.append(offset / max(distance, 1e-9), distance / 1.5)

    def _target(self) -> np.ndarray:
        """The place target block: the target minus the cups' centre in the action's frame
        (the robot knows the target in its own frame; no estimate)."""
        rotation, _ = self.scene.camera_pose()  # the camera looks straight down
        offset = self.task.target_xy - self.scene.gripper.center()[:2]
        return target_block(rotation[:2, :2].T @ offset)

    def _state(self) -> np.ndarray:
        """Privileged state: true object pose relative to the cups (upper-bound baselines)."""
        scene, task = self.scene, self.task
        top = scene.object.top_center()
        rel = top - scene.gripper.center()
        vertices = scene.object.vertices_xy()
        angle = signed_alignment_rad(scene.gripper.axis_yaw(), top[:2], vertices)
        radius = np.max(np.linalg.norm(vertices - top[:2], axis=1)) / 0.1
        if self.config.observation.goal:
            rotation, _ = scene.camera_pose()
            # The camera's z points down: a world turn by +angle is a camera turn by -angle.
            truth = GoalEstimate(True, True, 0.0, (rotation.T @ rel)[:2], -angle)
            height = -rel[2] / 0.1
            parts = [goal_block(truth), [height, radius], self._proprioception(), self._motion()]
            if self.config.observation.place_target:
                parts.append(self._target())
        else:
            self.check_state_shape(task.current_shape, "state")  # whoever asks for it
            shape = np.array([task.current_shape == s for s in PAPER_SHAPES], dtype=np.float64)
            trig = [np.sin(angle), np.cos(angle), radius]
            parts = [rel, trig, shape, self._proprioception()]
        return np.clip(np.concatenate(parts), -STATE_BOUND, STATE_BOUND).astype(np.float32)

    # -- geometry the observations need (calibration, not ground truth) -------------------
    def _depth_m(self) -> float:
        """Depth of the expected object top along the optical axis (from the gripper height)."""
        return max(self.scene.camera_height_m() - self._nominal_height_m, MIN_DEPTH_M)

    def _desired_point(self) -> np.ndarray:
        """p_cc = c + f·d/Z: where the cups' centre projects at the current depth."""
        f, cx, cy = self.scene.intrinsics
        offset = self.config.observation.calibrated_cups_offset_m
        if offset is None:
            rotation, centre = self.scene.camera_pose()
            offset = rotation.T @ (self.scene.gripper.center() - centre)
        return desired_point_px(np.asarray(offset), self._depth_m(), f, np.array([cx, cy]))

    def _name_target(self, reset: bool = False) -> None:
        """With ``perception.grouping``, name the task's shape to perception: its corner count,
        interior angles and shade against the table (found at ``reset``, once an episode) and
        its size range (the task's, not the drawn size) in pixels at the current depth."""
        if not self.config.perception.grouping.enabled:
            return
        shape = self.task.current_shape
        if reset:
            polygon = unit_polygon(shape, self.config.scene.object.prism(shape).aspect)
            angles = tuple(float(a) for a in interior_angles_deg(polygon))
            self._shape_prior = TargetPrior(len(polygon), (1.0, 1.0), angles, self._contrast())
        low, high = get_shape(shape).circumradius_range_m or self.config.task.circumradius_range_m
        scale = self.scene.intrinsics[0] / self._depth_m()
        size = (low * scale, high * scale)
        self.perception.set_target(dataclasses.replace(self._shape_prior, size_px_range=size))

    def _contrast(self) -> int:
        """The object against the table: +1 the brighter, -1 the darker (mean of RGB), 0 alike."""
        scene = self.scene
        shade = float(np.mean(scene.model.geom_rgba[scene.object.geom_id][:3]))
        return int(np.sign(round(shade - float(np.mean(self.config.scene.table.rgba[:3])), 6)))

    def _time_us(self) -> int:
        return round(self.scene.time_s * 1e6)

    def _info(
        self, n_events: int, terms: dict[str, float], success: bool, failure: str | None
    ) -> dict[str, Any]:
        info = {
            "is_success": success,
            "n_switch": int(self.perception.n_switch),
            "shape": self.task.current_shape,
            "n_events": int(n_events),
            "failure": failure or "",
            "frames_rendered": int(self.sensor.frames_rendered),
            **terms,
        }
        # Present only once the cups have attached: a NaN placeholder would make two equal
        # infos compare unequal (Gymnasium's determinism check uses ==).
        if np.isfinite(self.task.grasp_error_mm):
            info["grasp_error_mm"] = self.task.grasp_error_mm
        return info
