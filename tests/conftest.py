"""Shared fixtures: headless rendering and small, fast environment factories."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np
import pytest

import ebvs_gym  # noqa: F401  (registers the ids)


@pytest.fixture
def make_env():
    """gym.make that closes what it made at the end of the test."""
    made = []

    def factory(env_id: str = "ebvs_gym/EBVSPick-v0", **kwargs):
        env = gym.make(env_id, **kwargs)
        made.append(env)
        return env

    yield factory
    for env in made:
        env.close()


@pytest.fixture(scope="session")
def ray_local():
    """A local Ray runtime of 2 CPUs on the loopback interface, for the tests that need one."""
    import ray
    from ebvs_gym.train.parallel import init_ray

    init_ray("local", num_cpus=2)
    yield ray
    ray.shutdown()


def _state_pick_action(obs: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """A scripted pick from the true state: centre, align, descend with suction, lift."""
    from ebvs_gym.envs.estimate import goal_offset_m

    e = dict(zip(names, obs, strict=True))
    offset, angle = goal_offset_m(e), e["goal_angle"] * np.pi / 2
    action = np.zeros(5, np.float32)
    if e["attached"] > 0.5:
        action[2], action[4] = -1.0, 1.0  # up, holding
        return action
    action[:2] = np.clip(offset / 0.015, -1, 1)
    action[3] = np.clip(angle / 0.06, -1, 1)
    if np.linalg.norm(offset) < 0.005 and abs(angle) < 0.05:
        action[2], action[4] = (1.0 if e["goal_dz"] * 0.1 > 0.03 else 0.3), 1.0
    else:
        action[4] = -1.0
    return action


@pytest.fixture
def state_pick_action():
    """A scripted pick from the true state, ``(obs, state names) -> action``."""
    return _state_pick_action
