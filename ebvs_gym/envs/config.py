"""Configuration of the environments: one frozen dataclass per part, loaded from YAML.

`EnvConfig` nests the configuration of every stage of the data path (scene, event camera,
perception) and of the env's own parts (action, observation, task). Its defaults are the
paper's setting; the YAML files under ``configs/env/`` are overlays of it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ebvs_gym.camera import DVSConfig, SamplingConfig, flicker_frame_substeps
from ebvs_gym.config import Config, ConfigError, bounds, choices, load_yaml
from ebvs_gym.configs import config_path, shipped_names
from ebvs_gym.perception import PerceptionConfig
from ebvs_gym.sim import SceneConfig
from ebvs_gym.sim.config import TWIST_AXES

__all__ = [
    "AXES",
    "MIN_DEPTH_M",
    "OBS_MODES",
    "REWARD_MODES",
    "ActionConfig",
    "EnvConfig",
    "ObservationConfig",
    "TaskConfig",
    "base_config_of",
    "load_env_config",
    "preset_names",
]

AXES = TWIST_AXES  # the twist's axes, named once (ebvs_gym.sim.config)
OBS_MODES = ("surfaces", "features", "dict", "state")  # what `gym.make(obs_mode=...)` takes
REWARD_MODES = ("dense", "sparse")
MIN_DEPTH_M = 0.05  # depths below this count as this: the cups' lips are about this far down


@dataclass(frozen=True)
class ActionConfig(Config):
    """How a normalised action in [-1, 1] becomes a camera twist."""

    # The paper constrains the camera to the plane, rotation about and travel along the axis.
    free_axes: tuple[str, ...] = ("vx", "vy", "vz", "wz")
    max_planar_speed_m_s: float = field(default=0.15, metadata=bounds(0.001, 1.0))
    max_axial_speed_m_s: float = field(default=0.10, metadata=bounds(0.001, 1.0))
    max_angular_speed_rad_s: float = field(default=0.6, metadata=bounds(0.01, 3.0))
    # The twist is about the camera's optical centre ("camera") or the cups' centre ("cups").
    reference: str = field(default="camera", metadata=choices("camera", "cups"))

    def __post_init__(self) -> None:
        super().__post_init__()
        unknown = [a for a in self.free_axes if a not in AXES]
        if unknown or len(set(self.free_axes)) != len(self.free_axes) or not self.free_axes:
            raise ConfigError(
                f"ActionConfig.free_axes={list(self.free_axes)!r} must be distinct names "
                f"from {', '.join(AXES)}"
            )
        if tuple(a for a in AXES if a in self.free_axes) != self.free_axes:
            raise ConfigError(
                f"ActionConfig.free_axes={list(self.free_axes)!r} must follow the order "
                f"{', '.join(AXES)}"
            )

    @property
    def scales(self) -> tuple[float, ...]:
        """Maximum speed of each free axis (m/s or rad/s), in action order."""
        per_axis = {
            "vx": self.max_planar_speed_m_s,
            "vy": self.max_planar_speed_m_s,
            "vz": self.max_axial_speed_m_s,
            "wx": self.max_angular_speed_rad_s,
            "wy": self.max_angular_speed_rad_s,
            "wz": self.max_angular_speed_rad_s,
        }
        return tuple(per_axis[a] for a in self.free_axes)


@dataclass(frozen=True)
class ObservationConfig(Config):
    """What the agent sees."""

    # Surfaces are downsampled by area averaging to (width, height); None keeps the sensor
    # resolution. SB3's NatureCNN needs at least 36 x 36.
    surface_size: tuple[int, int] | None = field(default=None, metadata=bounds(36, 4096))
    max_corners: int = field(default=8, metadata=bounds(1, 16))  # K, the corners the features hold
    # Where the robot believes the cups' centre sits in the camera frame (m): the desired
    # point p_cc is computed from it. None: the true mount (a perfectly calibrated robot);
    # set it to the nominal mount when the scene's camera is misaligned on purpose.
    calibrated_cups_offset_m: tuple[float, float, float] | None = field(
        default=None, metadata=bounds(-0.5, 0.5)
    )
    # The v1 blocks (ebvs_gym.envs.features): the goal in the action's frame, estimated from
    # the corners ("features") or true ("state"), the previous action and the elapsed time.
    goal: bool = False
    # A "proprioception" entry in the "dict" observations: the features' entries that come
    # from the arm, not from events (FeatureLayout.proprioception_names), so that a learner
    # can see the events as surfaces alone and still know where the arm is.
    proprioception: bool = False
    # The place target block (EBVSPickAndPlace-v1): the target on the table relative to the
    # cups, in the action's frame, in the features, the "proprioception" entry and the state
    # (`ebvs_gym.envs.features.TARGET`). The robot knows it, as the paper's did: it is no
    # estimate. Only an env whose task has a place target takes it.
    place_target: bool = False
    # The search block's sweep (`ebvs_gym.envs.search`): how far the view's edge passes the
    # objects' region at its lane ends (m). 0: it just reaches the border (v1); the clutter
    # preset's 0.06 shows an object centred at the border whole, not a corner at a time.
    search_past_border_m: float = field(default=0.0, metadata=bounds(0.0, 1.0))


@dataclass(frozen=True)
class TaskConfig(Config):
    """Object sampling, success, failure and reward shaping (ours unless noted)."""

    # Prism size: circumradius of the top face and height (m), drawn uniformly per reset.
    circumradius_range_m: tuple[float, float] = field(
        default=(0.05, 0.07), metadata=bounds(0.02, 0.2)
    )
    height_range_m: tuple[float, float] = field(default=(0.04, 0.06), metadata=bounds(0.01, 0.2))
    # Pick success: held by both cups and lifted this high.
    lift_height_m: float = field(default=0.10, metadata=bounds(0.01, 0.5))
    # Reach success: cups' centre over the top-face centre and cup axis along a grasp direction,
    # held this long.
    reach_position_tolerance_m: float = field(default=0.005, metadata=bounds(0.0005, 0.1))
    reach_angle_tolerance_deg: float = field(default=5.0, metadata=bounds(0.1, 90.0))
    reach_hold_s: float = field(default=0.5, metadata=bounds(0.0, 5.0))
    # The suction cups are compliant: with False, a cup on the table is no failure (v1).
    cups_touching_table_fail: bool = True
    # Dense reward (the terms are reported in info). "terms" (v0): distance, alignment and,
    # for Pick, contact and lift paid every step. "cost" (v1): every step costs (<= 0), the
    # more the further from done; Pick's stages (not attached, attached) order the costs so
    # that attaching always pays, and only success pays anything. "staged" (robosuite's Lift):
    # every step pays (>= 0), the more the nearer done, each stage more than the one before;
    # a failure forfeits what the rest of the episode would pay, and success pays at least
    # that (configs/env/staged.yaml: success_bonus >= episode steps x the most a step pays).
    reward_scheme: str = field(default="terms", metadata=choices("terms", "cost", "staged"))
    # Each weight weighs the term of its name, in whichever scheme has that term.
    distance_weight: float = field(default=1.0, metadata=bounds(0.0, 100.0))
    precision_weight: float = field(default=0.0, metadata=bounds(0.0, 100.0))  # tanh(d / 1 cm)
    alignment_weight: float = field(default=0.3, metadata=bounds(0.0, 100.0))
    height_weight: float = field(default=0.0, metadata=bounds(0.0, 100.0))  # cost only
    stage_weight: float = field(default=0.0, metadata=bounds(0.0, 100.0))  # cost, staged
    contact_weight: float = field(default=0.5, metadata=bounds(0.0, 100.0))  # terms, staged
    lift_weight: float = field(default=5.0, metadata=bounds(0.0, 100.0))  # terms, staged
    success_bonus: float = field(default=10.0, metadata=bounds(0.0, 1000.0))
    # Every scheme: at the step the cups first attach, a "grasp" term of -this x e_grasp (per
    # mm), so that a learner trades time against the grasp's precision; 0: none (v0, v1).
    grasp_error_weight: float = field(default=0.0, metadata=bounds(0.0, 100.0))
    failure_penalty: float = field(default=5.0, metadata=bounds(0.0, 10_000.0))
    # Pick and place (EBVSPickAndPlace-v1; issue 24). The target is drawn in the sampling
    # region at least this far from the object's start (m); success: released, upright, at
    # rest on the table, the top-face centre within the tolerance of it in the table plane
    # (m; Fetch's PickAndPlace: 5 cm); released with its lowest point higher than the drop
    # height (m) is a failure (`object_dropped`).
    place_tolerance_m: float = field(default=0.02, metadata=bounds(0.001, 0.2))
    place_min_distance_m: float = field(default=0.25, metadata=bounds(0.0, 0.6))
    place_drop_height_m: float = field(default=0.02, metadata=bounds(0.001, 0.2))

    @property
    def nominal_height_m(self) -> float:
        """The object height a robot assumes (the middle of the drawn range): its prior, where
        the true height is privileged."""
        low, high = self.height_range_m
        return (low + high) / 2.0


@dataclass(frozen=True)
class EnvConfig(Config):
    """Everything an environment is made of; defaults are the paper's setting."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    dvs: DVSConfig = field(default_factory=DVSConfig)
    sampling: SamplingConfig = field(default_factory=SamplingConfig)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    action: ActionConfig = field(default_factory=ActionConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    # A control step: one action, its physics substeps, frames, events and perception.
    control_period_s: float = field(default=0.02, metadata=bounds(0.002, 0.2))

    def __post_init__(self) -> None:
        super().__post_init__()
        ratio = self.control_period_s / self.scene.physics_timestep_s
        if abs(ratio - round(ratio)) > 1e-6:
            raise ConfigError(
                f"EnvConfig.control_period_s={self.control_period_s} must be a whole multiple "
                f"of scene.physics_timestep_s={self.scene.physics_timestep_s}"
            )
        held = sorted(set(self.action.free_axes) & set(self.scene.inner_loop.locked_axes))
        if held:
            raise ConfigError(
                f"EnvConfig.action.free_axes and scene.inner_loop.locked_axes share "
                f"{', '.join(held)}: an action on a locked axis would be ignored; free it in "
                "one, or lock it in the other"
            )
        self._check_scene_for_sampling()

    def _check_scene_for_sampling(self) -> None:
        """The sampling's speed-ups assume a plain table; a flicker needs its frame rate."""
        texture = self.scene.table.texture.kind
        if texture != "none":
            on = [
                name
                for name in ("skip_empty_views", "render_object_region")
                if getattr(self.sampling, name)
            ]
            if on:
                raise ConfigError(
                    f"scene.table.texture.kind={texture!r} fires events wherever the camera "
                    f"moves, but sampling.{' and sampling.'.join(on)} assume(s) a plain "
                    "table (no events outside the object's image box); turn them off with a "
                    "texture"
                )
        render = self.scene.render
        if render.flicker_depth > 0.0:
            per_period = self.sampling.flicker_frames_per_period
            if not flicker_frame_substeps(
                render.flicker_hz, per_period, self.scene.physics_timestep_s
            ):
                raise ConfigError(
                    f"sampling.flicker_frames_per_period={per_period} frames in a period of "
                    f"scene.render.flicker_hz={render.flicker_hz} need frames closer than one "
                    f"physics substep (scene.physics_timestep_s="
                    f"{self.scene.physics_timestep_s}); ask fewer, or take a shorter timestep"
                )

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return round(self.control_period_s / self.scene.physics_timestep_s)


def preset_names() -> list[str]:
    """Names of the overlays shipped under ``configs/env/``."""
    return shipped_names("env")


def base_config_of(env_id: str) -> str | tuple[str, ...] | None:
    """The preset (or presets, laid in turn) an env id's defaults come from (its class's
    ``base_config``; v0: None)."""
    import importlib

    import gymnasium as gym

    module, _, name = str(gym.spec(env_id).entry_point).partition(":")
    return getattr(getattr(importlib.import_module(module), name), "base_config", None)


def _preset(name: str) -> dict[str, Any]:
    return load_yaml(config_path("env", name))


def load_env_config(
    config: EnvConfig | Mapping[str, Any] | str | Path | None,
    base: str | tuple[str, ...] | EnvConfig | None = None,
) -> EnvConfig:
    """Resolve the ``config`` argument of the envs.

    Args:
        config: None (the defaults), an EnvConfig (taken as it is), a mapping laid over the
            defaults, a preset name shipped in ``configs/env/`` (e.g. ``"paper"``,
            ``"noisy"``) or a YAML file path, laid over the defaults too; names joined by
            ``+`` (``"textured+clutter"``) are laid in turn, left to right.
        base: the defaults: a preset (an env version's, e.g. ``"v1"``) or presets laid in
            turn (``("v1", "place")``: EBVSPickAndPlace-v1's), an EnvConfig (a trained
            agent's), or None (the code's).

    Raises:
        ConfigError: unknown preset or file, unknown key, value out of range.
    """
    if isinstance(base, EnvConfig):
        defaults = base
    else:
        defaults = EnvConfig()
        for name in (base,) if isinstance(base, str) else base or ():
            defaults = defaults.merged(_preset(name))
    if config is None:
        return defaults
    if isinstance(config, EnvConfig):
        return config
    if isinstance(config, Mapping):
        return defaults.merged(config)
    if isinstance(config, str) and "+" in config and not Path(config).is_file():
        # Presets composed, "textured+clutter": each laid over the ones before it.
        for part in config.split("+"):
            if not part:
                raise ConfigError(f"config={config!r}: an empty name between its '+'")
            defaults = load_env_config(part, defaults)
        return defaults
    if isinstance(config, (str, Path)):
        path = Path(config)
        if path.suffix in (".yaml", ".yml"):  # a file that exists, else the shipped one
            return defaults.merged(load_yaml(config_path("env", path)))
        name = str(config)
        if name in preset_names():
            return defaults.merged(_preset(name))
        raise ConfigError(
            f"config={name!r} is neither a YAML file nor a preset; presets: "
            f"{', '.join(preset_names())}"
        )
    raise ConfigError(
        f"config must be None, an EnvConfig, a dict, a preset name or a YAML path, "
        f"not {type(config).__name__}"
    )
