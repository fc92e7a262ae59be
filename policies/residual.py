"""Residual policy learning: a learner that corrects a base policy's actions.

The learner's action is a bounded correction of the base's (Silver et al., "Residual Policy
Learning", 2018; Johannink et al., "Residual Reinforcement Learning for Robot Control",
2019), added to it or scaling it:

- "additive": the env executes ``clip(base + scale x residual, -1, 1)``;
- "multiplicative": ``clip(base x (1 + scale x residual), -1, 1)``, a learned gain per axis:
  where the base commands nothing (a servo at its set point) the learner cannot push, so its
  exploration and its drift never move the base's equilibria, only how fast it gets there;
- "speed": the same with one gain for every axis (the residual is one number): a learned
  speed for the base, which keeps the direction of every action it takes (and, with a scale
  below 1, every sign: a suction command stays what it was).

The learner observes the env's observation and the action the base is about to take, so a
residual of zero is the base policy exactly, and what the learner adds to it is learned, not
tuned into the base.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

if TYPE_CHECKING:
    from ebvs_gym.train.agents import PolicyPredictor

__all__ = ["RESIDUAL_MODES", "ResidualEnv"]

RESIDUAL_MODES = ("additive", "multiplicative", "speed")


class ResidualEnv(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """``env`` as a residual learner over ``base`` sees it.

    Observation: the wrapped env's vector observation, then the base's next action (in
    [-1, 1], the action space's order). Action: the residual, in [-1, 1] per axis (one
    number in mode "speed"), added to the base's action or scaling it (``mode``, above).
    ``info["base_action"]`` is what the base chose at that step.

    Args:
        env: an env with a vector (Box) observation and a Box action space in [-1, 1].
        base: the base policy (SB3's ``predict``), fed ``env``'s observations, reset with
            each episode.
        scale: the residual's bound: a share of each axis's range ("additive") or of the
            base's action ("multiplicative", "speed"); 0: the base alone.
        mode: "additive", "multiplicative" or "speed".

    Raises:
        ValueError: a non-vector observation, an action space other than [-1, 1], a scale
            below 0, an unknown mode.
    """

    def __init__(self, env: gym.Env, base: PolicyPredictor, scale: float, mode: str = "additive"):
        gym.utils.RecordConstructorArgs.__init__(self, scale=scale, mode=mode)
        super().__init__(env)
        obs_space, act_space = env.observation_space, env.action_space
        if not isinstance(obs_space, spaces.Box) or len(obs_space.shape) != 1:
            raise ValueError(
                f"a residual learner needs a vector observation (obs_mode 'features'), not "
                f"{obs_space}"
            )
        if not isinstance(act_space, spaces.Box) or not (
            np.all(act_space.low == -1.0) and np.all(act_space.high == 1.0)
        ):
            raise ValueError(f"a residual needs actions in [-1, 1], not {act_space}")
        if not scale >= 0.0:
            raise ValueError(f"the residual's scale must be >= 0, not {scale}")
        if mode not in RESIDUAL_MODES:
            raise ValueError(f"the residual's mode must be one of {RESIDUAL_MODES}, not {mode!r}")
        self.base, self.scale, self.mode = base, float(scale), mode
        if mode == "speed":
            self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)
        self.observation_space = spaces.Box(
            np.concatenate([obs_space.low, act_space.low]).astype(np.float32),
            np.concatenate([obs_space.high, act_space.high]).astype(np.float32),
            dtype=np.float32,
        )
        self._base_action = np.zeros(act_space.shape, dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        return self._observe(obs, episode_start=True), info

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        residual = np.asarray(action, dtype=np.float32)
        if residual.shape != self.action_space.shape or not np.all(np.isfinite(residual)):
            raise ValueError(
                f"the residual must be {self.action_space.shape[0]} finite numbers, got "
                f"{np.asarray(action).tolist()}"
            )
        base, correction = self._base_action, np.float32(self.scale) * residual
        corrected = base + correction if self.mode == "additive" else base * (1 + correction)
        executed = np.clip(corrected, -1.0, 1.0)
        obs, reward, terminated, truncated, info = self.env.step(executed)
        info["base_action"] = base
        return self._observe(obs, episode_start=False), reward, terminated, truncated, info

    def _observe(self, obs: np.ndarray, episode_start: bool) -> np.ndarray:
        """The observation with the base's action for it, which the next step executes."""
        start = np.array([episode_start])
        self._base_action, _ = self.base.predict(obs, episode_start=start, deterministic=True)
        return np.concatenate([obs, self._base_action]).astype(np.float32)
