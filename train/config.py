"""The training configuration: one YAML file per experiment under ``configs/train/``."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from ebvs_gym.configs import config_path
from ebvs_gym.policies.residual import RESIDUAL_MODES

from ebvs_gym.config import Config, ConfigError, bounds, choices, load_yaml
from ebvs_gym.envs.config import (
    OBS_MODES,
    REWARD_MODES,
    EnvConfig,
    base_config_of,
    load_env_config,
)

if TYPE_CHECKING:
    import gymnasium as gym

__all__ = [
    "EvalConfig",
    "NormalizeConfig",
    "PretrainConfig",
    "ResidualConfig",
    "TrainConfig",
    "apply_overrides",
    "load_train_config",
]


@dataclass(frozen=True)
class EvalConfig(Config):
    """Periodic evaluation on fixed seeds during training."""

    freq_steps: int = field(default=20_000, metadata=bounds(1, None))  # env steps, all envs
    episodes: int = field(default=10, metadata=bounds(1, 10_000))
    seed: int = 10_000  # the evaluation scenes: seeds seed, seed + 1, ... at every evaluation


@dataclass(frozen=True)
class NormalizeConfig(Config):
    """SB3's VecNormalize around the training envs, saved beside every model it trained.

    Raw observations mix metres, pixels and flags, and dense rewards of a few hundredths a
    step; running standardisation of both is what SB3's zoo does for such tasks.
    """

    observations: bool = True
    rewards: bool = True
    clip_obs: float = field(default=10.0, metadata=bounds(0.1, 1000.0))


@dataclass(frozen=True)
class PretrainConfig(Config):
    """Behaviour cloning of the config's SB3 policy from a Minari dataset, before any RL."""

    dataset: str = ""  # a Minari dataset id, e.g. ebvs/reach-v1-expert-v0
    # More datasets cloned with its episodes: the same spaces, recorded under other env
    # configs (presets), which `minari combine` refuses to join (their env specs differ).
    extra_datasets: tuple[str, ...] = ()
    data_path: str | None = None  # where the dataset lives; None: Minari's default
    epochs: int = field(default=30, metadata=bounds(1, 10_000))
    batch_size: int = field(default=256, metadata=bounds(1, 1_000_000))
    learning_rate: float = field(default=1e-3, metadata=bounds(1e-7, 1.0))
    validation_fraction: float = field(default=0.1, metadata=bounds(0.0, 0.9))
    # The loss weight of a transition where the expert switches the suction (the action's
    # last entry changes sign from the step before): a release is one step of a pick-and-place
    # demonstration, in a state much like the grasp's, whose label is to lift with suction on.
    switch_weight: float = field(default=1.0, metadata=bounds(1.0, 10_000.0))
    # DAgger: rounds of the learner acting while the expert labels the states it visits.
    dagger_rounds: int = field(default=0, metadata=bounds(0, 100))
    dagger_episodes: int = field(default=10, metadata=bounds(1, 10_000))
    expert: str = "ebvs"  # the labelling policy for DAgger (a --policy spec)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.dataset:
            raise ConfigError("PretrainConfig.dataset must name a Minari dataset id")


@dataclass(frozen=True)
class ResidualConfig(Config):
    """Residual RL (`ebvs_gym.policies.residual.ResidualEnv`): the agent learns a bounded
    correction of a base policy's actions (added to them, a gain per axis, or one gain: its
    speed), and sees the base's action beside the features. ``ebvs-eval`` builds the base
    from the run's config.yaml.
    """

    base: str = "ebvs"  # the scripted controller: "ebvs" (its defaults) or "ebvs:POLICY.yaml"
    mode: str = field(default="additive", metadata=choices(*RESIDUAL_MODES))
    # The bound: a share of each axis's range (additive) or of the base's action (the gains)
    scale: float = field(default=0.5, metadata=bounds(0.0, 2.0))

    def __post_init__(self) -> None:
        super().__post_init__()
        from ebvs_gym.train.agents import is_scripted

        if not is_scripted(self.base):
            raise ConfigError(
                f"ResidualConfig.base={self.base!r} must be the scripted controller: 'ebvs' or "
                "'ebvs:POLICY.yaml'"
            )


@dataclass(frozen=True)
class TrainConfig(Config):
    """One training run. ``algo_kwargs`` and ``policy_kwargs`` go to the SB3 constructor."""

    name: str = "run"
    env_id: str = "ebvs_gym/EBVSReach-v0"
    shape: str = "random"
    obs_mode: str = field(default="features", metadata=choices(*OBS_MODES))
    reward_mode: str = field(default="dense", metadata=choices(*REWARD_MODES))
    env_preset: str | None = None  # a configs/env/ preset or YAML path; None: the defaults
    env_config: dict[str, Any] = field(default_factory=dict)  # laid over the preset
    max_episode_steps: int | None = field(default=None, metadata=bounds(1, None))  # None: the id's
    algo: str = "ppo"  # any SB3 or sb3-contrib algorithm by name
    policy: str = "MlpPolicy"
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    # Nested YAML, e.g. {net_arch: [256, 256], activation_fn: tanh}; names, never code.
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    n_envs: int = field(default=2, metadata=bounds(1, 256))
    vec_env: str = field(default="subproc", metadata=choices("subproc", "dummy"))
    frame_stack: int = field(default=1, metadata=bounds(1, 64))
    # ebvs_gym.envs.goal_conditioned: observation / achieved_goal / desired_goal, for HER
    # (algo_kwargs.replay_buffer_class: HerReplayBuffer, policy MultiInputPolicy).
    goal_conditioned: bool = False
    # Of a "dict" observation, the entries the agent sees (gymnasium's FilterObservation),
    # e.g. [surfaces, proprioception]: the others (the features a DAgger expert reads) stay
    # out of its input. None: every entry.
    obs_keys: tuple[str, ...] | None = field(
        default=None, metadata=choices("surfaces", "features", "proprioception")
    )
    total_steps: int = field(default=1_000_000, metadata=bounds(0, None))  # 0: pretrain only
    # A wall-clock budget (min, pretraining included): training stops, evaluates and saves as
    # at the end of its steps once what is left is shorter than the longest evaluation so
    # far, so that the final one ends about at the budget. None: no budget.
    budget_minutes: float | None = field(default=None, metadata=bounds(0.1, None))
    checkpoint_freq_steps: int = field(default=50_000, metadata=bounds(1, None))
    seed: int = 0
    # PyTorch's intra-op threads: one, so that the envs' processes keep the other cores
    # (small MLPs gain nothing from more, and threads that spin against busy cores lose).
    torch_threads: int = field(default=1, metadata=bounds(1, 256))
    eval: EvalConfig = field(default_factory=EvalConfig)
    normalize: NormalizeConfig | None = None  # None: raw observations and rewards
    pretrain: PretrainConfig | None = None  # None: reinforcement learning from scratch
    residual: ResidualConfig | None = None  # None: the agent's action is the env's
    runs_dir: str = "runs"

    def __post_init__(self) -> None:
        super().__post_init__()
        from ebvs_gym.envs.task import shape_choices

        if self.shape not in shape_choices():
            raise ConfigError(
                f"shape {self.shape!r} is not one of {', '.join(shape_choices())} (a shape of "
                f"one's own must be registered first: ebvs_gym.sim.shapes.register_shape)"
            )
        if self.obs_keys is not None and (self.obs_mode != "dict" or not self.obs_keys):
            raise ConfigError(
                f"obs_keys={list(self.obs_keys)} picks entries of a 'dict' observation: "
                f"set obs_mode: dict (not {self.obs_mode!r}) and name at least one entry"
            )
        if self.residual is not None and (self.obs_mode != "features" or self.goal_conditioned):
            raise ConfigError(
                "residual: the base controller and its corrector read the features: set "
                f"obs_mode: features (not {self.obs_mode!r}) and goal_conditioned: false"
            )

    @property
    def run_dir(self) -> Path:
        return Path(self.runs_dir) / self.name

    def agent_view(self, env: gym.Env) -> gym.Env:
        """``env`` as the agent sees it: its ``obs_keys`` only, goal-conditioned for HER, or
        as the residual over its base policy."""
        from gymnasium.wrappers import FilterObservation

        from ebvs_gym.envs.goal_conditioned import GoalConditionedEnv

        if self.obs_keys is not None:
            env = FilterObservation(env, list(self.obs_keys))
        if self.residual is not None:
            from ebvs_gym.policies import EBVSPolicy
            from ebvs_gym.policies.residual import ResidualEnv
            from ebvs_gym.train.agents import scripted_config

            base = EBVSPolicy.from_env(env, scripted_config(self.residual.base))
            env = ResidualEnv(env, base, self.residual.scale, self.residual.mode)
        return GoalConditionedEnv(env) if self.goal_conditioned else env

    def resolved_env_config(self) -> EnvConfig:
        """The envs' config: ``env_config`` laid over ``env_preset``, over the id's defaults.

        Raises:
            ConfigError: unknown preset, unknown key, value out of range, unknown env id.
        """
        import gymnasium as gym

        import ebvs_gym  # noqa: F401  (registers the ids)

        try:
            base = base_config_of(self.env_id.split(":")[-1])
        except gym.error.Error as exc:
            raise ConfigError(f"env_id={self.env_id!r}: {exc}") from None
        return load_env_config(self.env_preset, base=base).merged(self.env_config)


def _parse_override(text: str) -> tuple[list[str], Any]:
    if "=" not in text:
        raise ConfigError(f"override {text!r} must be key=value (e.g. total_steps=1000)")
    key, value = text.split("=", 1)
    return key.split("."), yaml.safe_load(value)


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Lay ``a.b=value`` overrides (values parsed as YAML) over a nested mapping."""
    data = dict(data)
    for text in overrides:
        keys, value = _parse_override(text)
        node = data
        for key in keys[:-1]:
            node[key] = dict(node.get(key) or {})
            node = node[key]
        node[keys[-1]] = value
    return data


def load_train_config(path: str | os.PathLike, overrides: list[str] | None = None) -> TrainConfig:
    """Read a training YAML (a path, or the name of one shipped in the package, e.g.
    ``ppo_reach_v1_features``: a file that exists wins) and apply command-line overrides.

    Raises:
        ConfigError: no such file or shipped name, unknown key, bad value, malformed override.
    """
    path = config_path("train", path)
    overrides = list(overrides or [])
    data = load_yaml(path)
    data.setdefault("name", path.stem)
    merged = apply_overrides(data, overrides)  # a malformed one is named here
    try:
        return _checked(merged, path)
    except ConfigError:
        if not overrides:
            raise
    _checked(data, path)  # the file's own mistake, named as the file's
    # The file is good: the command line's overrides made the mistake. They are validated
    # together (one may need another), so the ones whose keys the error names are blamed.
    message = _error(merged)
    fault = message.split("; allowed:")[0]  # the keys it names, not the keys it offers
    named = [
        text
        for text in overrides
        if any(re.search(rf"(?<!\w){re.escape(key)}(?!\w)", fault) for key in _keys(text))
    ]
    blamed = " ".join(named or overrides)
    raise ConfigError(f"override {blamed} on the command line: {message}") from None


def _error(data: dict[str, Any]) -> str:
    """The error of `_checked` ``data`` (known to fail), naming no file."""
    try:
        _checked(data, None)
    except ConfigError as exc:
        return str(exc)
    raise AssertionError("the overridden config failed, then passed")


def _keys(override: str) -> list[str]:
    """The key path of a ``a.b=value`` override, e.g. ["a", "b"] (none if malformed)."""
    return override.split("=", 1)[0].split(".") if "=" in override else []


def _checked(data: dict[str, Any], path: Path | None) -> TrainConfig:
    """The TrainConfig of ``data``, its env config resolved too; the errors name ``path``,
    the file ``data`` is, where given.

    Raises:
        ConfigError: unknown key, bad value, in the run's keys or its env config's.
    """
    cfg = TrainConfig.from_dict(data, _where=str(path or ""))
    try:
        cfg.resolved_env_config()
    except ConfigError as exc:
        if path is None or str(path) in str(exc):
            raise
        raise ConfigError(f"{path}: {exc}") from None
    return cfg
