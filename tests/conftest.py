"""Shared fixtures: headless rendering and small, fast environment factories."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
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
