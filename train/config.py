"""The training configuration: one YAML file per experiment under ``configs/train/``."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from ebvs_gym.config import Config, ConfigError, bounds, choices, load_yaml
from ebvs_gym.envs.config import EnvConfig, load_env_config

__all__ = ["EvalConfig", "TrainConfig", "apply_overrides", "load_train_config"]


@dataclass(frozen=True)
class EvalConfig(Config):
    """Periodic evaluation on fixed seeds during training."""

    freq_steps: int = field(default=20_000, metadata=bounds(1, None))  # env steps, all envs
    episodes: int = field(default=10, metadata=bounds(1, 10_000))
    seed: int = 10_000  # the evaluation scenes: seeds seed, seed + 1, ... at every evaluation


@dataclass(frozen=True)
class TrainConfig(Config):
    """One training run. ``algo_kwargs`` and ``policy_kwargs`` go to the SB3 constructor."""

    name: str = "run"
    env_id: str = "ebvs_gym/EBVSReach-v0"
    shape: str = "random"
    obs_mode: str = field(
        default="features", metadata=choices("surfaces", "features", "dict", "state")
    )
    reward_mode: str = field(default="dense", metadata=choices("dense", "sparse"))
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
    total_steps: int = field(default=1_000_000, metadata=bounds(1, None))
    checkpoint_freq_steps: int = field(default=50_000, metadata=bounds(1, None))
    seed: int = 0
    eval: EvalConfig = field(default_factory=EvalConfig)
    runs_dir: str = "runs"

    @property
    def run_dir(self) -> Path:
        return Path(self.runs_dir) / self.name

    def resolved_env_config(self) -> EnvConfig:
        """The envs' config: ``env_config`` laid over ``env_preset``.

        Raises:
            ConfigError: unknown preset, unknown key, value out of range.
        """
        return load_env_config(self.env_preset).merged(self.env_config)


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
    """Read a training YAML and apply command-line overrides.

    Raises:
        ConfigError: unknown key, bad value, malformed override.
    """
    data = apply_overrides(load_yaml(path), overrides or [])
    data.setdefault("name", Path(path).stem)
    return TrainConfig.from_dict(data, _where=str(path))
