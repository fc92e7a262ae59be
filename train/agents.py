"""Turning a ``--policy`` argument into something with SB3's ``predict``."""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

__all__ = [
    "NormalizedPolicy",
    "PolicyPredictor",
    "algorithm_class",
    "load_policy",
    "normalizer_path",
    "policy_obs_mode",
]


class PolicyPredictor(Protocol):
    """Stable-Baselines3's protocol: what `evaluate_policy` and `ebvs-eval` need."""

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]: ...


def algorithm_class(name: str) -> type:
    """An SB3 or sb3-contrib algorithm class by (case-insensitive) name, e.g. "ppo".

    Raises:
        ValueError: no such algorithm.
        ImportError: the training extras are not installed.
    """
    try:
        import sb3_contrib
        import stable_baselines3
    except ImportError as exc:
        raise ImportError("training needs the extras: pip install -e '.[train]'") from exc
    algorithms = {
        cls_name.lower(): getattr(module, cls_name)
        for module in (stable_baselines3, sb3_contrib)
        for cls_name in getattr(module, "__all__", [])
        if isinstance(getattr(module, cls_name, None), type)
        and hasattr(getattr(module, cls_name), "learn")
    }
    try:
        return algorithms[name.lower()]
    except KeyError:
        raise ValueError(
            f"unknown algorithm {name!r}; known: {', '.join(sorted(algorithms))}"
        ) from None


def policy_obs_mode(spec: str) -> str | None:
    """The obs mode a policy spec needs: the run's config for agents, "features" for ebvs."""
    if spec == "ebvs":
        return "features"
    _, path = _split(spec)
    run_config = Path(path).parent / "config.yaml"
    if run_config.exists():
        import yaml

        return yaml.safe_load(run_config.read_text()).get("obs_mode")
    return None


def load_policy(spec: str, env: gym.Env) -> PolicyPredictor:
    """The policy named by ``spec``: ``ebvs`` or ``ALGO:PATH`` (``ppo:runs/x/best_model.zip``)."""
    if spec == "ebvs":
        from policies import EBVSPolicy, EBVSPolicyConfig, ServoGeometry

        config = env.unwrapped.config
        return EBVSPolicy(
            env.observation_space,
            env.action_space,
            EBVSPolicyConfig(control_period_s=config.control_period_s),
            ServoGeometry.nominal(config),
            env.unwrapped.layout,
        )
    algo, path = _split(spec)
    if not Path(path).exists():
        raise FileNotFoundError(f"no trained model at {path} (from --policy {spec})")
    model = algorithm_class(algo).load(path, device="cpu")
    stats = normalizer_path(Path(path))
    if not stats.exists():
        return model
    with open(stats, "rb") as fh:  # VecNormalize pickles itself without its envs
        return NormalizedPolicy(model, pickle.load(fh))


def normalizer_path(model_path: Path) -> Path:
    """Where the VecNormalize statistics of a saved model live: ``NAME_vecnormalize.pkl``
    beside ``NAME.zip`` (SB3's checkpoints: ``model_vecnormalize_N_steps.pkl``)."""
    name = model_path.name
    if name.startswith("model_") and name.endswith("_steps.zip"):
        return model_path.with_name(name.replace("model_", "model_vecnormalize_", 1)[:-4] + ".pkl")
    return model_path.with_name(f"{model_path.stem}_vecnormalize.pkl")


class NormalizedPolicy:
    """A trained model that sees observations as its training envs' VecNormalize showed them."""

    def __init__(self, model: Any, normalizer: Any):
        self.model, self.normalizer = model, normalizer

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        normalized = self.normalizer.normalize_obs(observation)
        return self.model.predict(normalized, state, episode_start, deterministic)


def _split(spec: str) -> tuple[str, str]:
    if ":" not in spec:
        raise ValueError(
            f"--policy {spec!r} must be 'ebvs' or 'ALGO:PATH' (e.g. ppo:runs/x/best_model.zip)"
        )
    algo, path = spec.split(":", 1)
    return algo, path
