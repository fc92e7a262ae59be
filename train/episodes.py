"""Running seeded episodes: the env and policy of a task (`open_episode_env`), one episode's
outcome (`run_episode`), and episodes as tasks a worker process runs (`EpisodeTask`,
`EpisodeRunner`, `run_episode_task`: see `ebvs_gym.train.parallel`)."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from ebvs_gym.train.agents import (
    PolicyError,
    PolicyPredictor,
    load_policy,
    policy_obs_mode,
    run_agent_view,
    run_env_config,
)
from ebvs_gym.train.cli import EvaluationError
from ebvs_gym.train.pictures import annotated_frame
from ebvs_gym.train.records import EpisodeResult

import ebvs_gym
from ebvs_gym.config import ConfigError
from ebvs_gym.envs.base import OBS_MODES, UnsupportedShapeError
from ebvs_gym.envs.config import EnvConfig, load_env_config
from ebvs_gym.envs.task import PickAndPlaceTask
from ebvs_gym.sim.shapes import PAPER_SHAPES, Shape, register_shape, shape_names

__all__ = [
    "SERVO_HEIGHT_FRACTION",
    "EpisodeRunner",
    "EpisodeTask",
    "check_policy",
    "obs_mode_for",
    "open_episode_env",
    "run_episode",
    "run_episode_task",
]

# The paper counts N_switch while servoing; in the descent the corners leave the view and
# tracking is lost by design. Switches count while the cups stay above this share of their
# starting height.
SERVO_HEIGHT_FRACTION = 0.9


def run_episode(env: gym.Env, policy: Any, seed: int, frames: list | None = None) -> EpisodeResult:
    """Run one seeded episode; append composite frames to ``frames`` when given."""
    from ebvs_gym.policies import EBVSPolicy

    start = time.perf_counter()
    obs, info = env.reset(seed=seed)
    episode_start = np.ones(1, dtype=bool)
    state = None
    steps, done = 0, False
    path: list[tuple[float, float, int]] = []
    scene = env.unwrapped.scene
    servo_height = SERVO_HEIGHT_FRACTION * scene.gripper.center()[2]
    n_switch_servo = 0
    while not done:
        action, state = policy.predict(
            obs, state=state, episode_start=episode_start, deterministic=True
        )
        episode_start[:] = False
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        done = terminated or truncated
        phase = int(policy.phase()) if isinstance(policy, EBVSPolicy) else -1
        cups = scene.gripper.center()
        path.append((float(cups[0]), float(cups[1]), phase))
        if cups[2] >= servo_height:
            n_switch_servo = int(info["n_switch"])
        if frames is not None:
            frames.append(annotated_frame(env, policy, phase))
    dt = env.unwrapped.config.control_period_s
    place = None
    if isinstance(env.unwrapped.task, PickAndPlaceTask):
        place = float(info.get("place_error_mm", np.nan))
    return EpisodeResult(
        shape=info["shape"],
        seed=seed,
        success=bool(info["is_success"]),
        grasp_error_mm=float(info.get("grasp_error_mm", np.nan)),
        n_switch=n_switch_servo,
        n_switch_total=int(info["n_switch"]),
        steps=steps,
        time_s=steps * dt,
        wall_s=time.perf_counter() - start,
        failure=info["failure"],
        frames_rendered=int(info["frames_rendered"]),
        path=path,
        place_error_mm=place,
    )


@dataclass(frozen=True)
class EpisodeTask:
    """One seeded episode of an evaluation: everything a worker needs to run it, the shape's
    registry entry too (a shape registered in the calling process is unknown to a fresh one),
    and whether the policy's pickles are trusted (`ebvs_gym.train.agents.load_policy`).
    """

    policy: str
    env_id: str
    shape: str
    seed: int
    config: EnvConfig | Mapping[str, Any] | str | Path | None
    obs_mode: str
    max_episode_steps: int | None
    shape_entry: Shape
    trust_pickle: bool = False


class EpisodeRunner:
    """Runs episode tasks, keeping the env and policy of the last kind of task open."""

    def __init__(self) -> None:
        self._key: tuple | None = None
        self._opened: tuple[gym.Env, PolicyPredictor] | None = None

    def open(self, task: EpisodeTask, render_mode: str | None = None):
        """The env and policy for ``task``, opened unless the last task's are the same."""
        key = (task.policy, task.env_id, task.shape, repr(task.config), task.obs_mode,
               task.max_episode_steps, render_mode, task.trust_pickle)  # fmt: skip
        if key != self._key:
            self.close()
            self._opened = open_episode_env(
                task.policy, task.env_id, task.shape, task.config, task.obs_mode,
                task.max_episode_steps, render_mode, task.trust_pickle,
            )  # fmt: skip
            self._key = key
        return self._opened

    def run(self, task: EpisodeTask, frames: list | None = None) -> EpisodeResult:
        """Run ``task``'s episode (filming it into ``frames`` when given)."""
        env, agent = self.open(task, render_mode=None if frames is None else "rgb_array")
        return run_episode(env, agent, seed=task.seed, frames=frames)

    def close(self) -> None:
        if self._opened is not None:
            self._opened[0].close()
        self._key = self._opened = None


_WORKER_RUNNER = EpisodeRunner()  # a worker process's own, kept across its tasks


def run_episode_task(task: EpisodeTask) -> EpisodeResult:
    """Run one episode task in a worker process (see `ebvs_gym.train.parallel`)."""
    if task.shape not in shape_names():
        register_shape(task.shape_entry)
    return _WORKER_RUNNER.run(task)


def check_policy(
    policy: str,
    env_id: str,
    config: EnvConfig | Mapping[str, Any] | str | Path | None = None,
    obs_mode: str | None = None,
    trust_pickle: bool = False,
) -> None:
    """Raise the error `evaluate` would raise for ``policy`` on ``env_id``, running nothing.

    Raises:
        EvaluationError: a bad policy, env id, config or obs mode, a policy that cannot
            take the env's observations, or one that only unpickling loads without
            ``trust_pickle``.
    """
    mode = obs_mode_for(policy, obs_mode)
    env, _ = open_episode_env(
        policy, env_id, PAPER_SHAPES[0], config, mode, None, None, trust_pickle
    )
    env.close()


def obs_mode_for(policy: str, obs_mode: str | None) -> str:
    """The obs mode given, else the one the policy needs, else "features"."""
    try:
        return obs_mode or policy_obs_mode(policy) or "features"
    except PolicyError as exc:
        raise EvaluationError(str(exc)) from None


def open_episode_env(
    policy: str,
    env_id: str,
    shape: str,
    config: EnvConfig | Mapping[str, Any] | str | Path | None,
    obs_mode: str,
    max_episode_steps: int | None,
    render_mode: str | None,
    trust_pickle: bool = False,
) -> tuple[gym.Env, PolicyPredictor]:
    """The env of one shape and the policy loaded for it (EvaluationError for what fails);
    ``trust_pickle`` lets the policy's folder unpickle (`ebvs_gym.train.agents.load_policy`)."""
    if env_id not in ebvs_gym.ENV_IDS:
        raise EvaluationError(f"env {env_id!r} is not one of {', '.join(ebvs_gym.ENV_IDS)}")
    if obs_mode not in OBS_MODES:
        raise EvaluationError(f"obs mode {obs_mode!r} is not one of {', '.join(OBS_MODES)}")
    try:
        trained_on = run_env_config(policy)  # an agent's sizes and presets travel with it
        if trained_on is not None:
            config = load_env_config(config, base=trained_on)
        env = gym.make(
            env_id,
            shape=shape,
            obs_mode=obs_mode,
            config=config,
            render_mode=render_mode,
            max_episode_steps=max_episode_steps,
        )
    except ConfigError as exc:
        named = isinstance(config, (str, Path)) and str(config) not in str(exc)
        where = f"--config {config}: " if named else ""
        raise EvaluationError(f"{where}{exc}") from None
    except (PolicyError, UnsupportedShapeError) as exc:
        raise EvaluationError(str(exc)) from None
    try:
        env = run_agent_view(policy, env)
        return env, load_policy(policy, env, trust_pickle)
    except PolicyError as exc:
        env.close()
        raise EvaluationError(str(exc)) from None
