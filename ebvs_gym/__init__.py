"""ebvs-gym: event-based visual servoing in MuJoCo.

The data path, one sub-package per stage::

    sim/         MuJoCo scene: UR10, flange camera, suction cups, table, prism objects
    camera/      frames rendered through EGL -> event camera model -> events
    events.py    the event dtype and event files
    perception/  SAE + corner detector, SACE heat-map + tracking, SAVE (numpy/numba/OpenCV)
    envs/        Gymnasium environments joining the stages

Importing the package sets ``MUJOCO_GL=egl`` when unset (headless rendering; see
:func:`ebvs_gym.gl.check_gl_backend` for what happens when mujoco was imported first) and
``LP_NUM_THREADS=1`` (Mesa's CPU renderer: a 240 x 180 frame gains nothing from a second
thread, and training runs several envs in parallel processes; bench/RESULTS.md).
"""

from __future__ import annotations

import os
import warnings

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "1")

__version__ = "0.2.0"

# Each id's entry point and time limit (steps).
_ENV_SPECS = {
    "ebvs_gym/EBVSPick-v0": ("ebvs_gym.envs.pick:EBVSPickEnv", 1500),  # 30 s at 20 ms
    "ebvs_gym/EBVSReach-v0": ("ebvs_gym.envs.reach:EBVSReachEnv", 750),  # 15 s
    "ebvs_gym/EBVSPick-v1": ("ebvs_gym.envs.pick:EBVSPickV1Env", 300),  # 30 s at 0.1 s
    "ebvs_gym/EBVSReach-v1": ("ebvs_gym.envs.reach:EBVSReachV1Env", 200),  # 20 s
    "ebvs_gym/EBVSPickAndPlace-v1": ("ebvs_gym.envs.place:EBVSPickAndPlaceV1Env", 500),  # 50 s
}
ENV_IDS = tuple(_ENV_SPECS)


def register_envs() -> None:
    """Register the environment ids with Gymnasium (idempotent; runs on import)."""
    import gymnasium as gym

    for env_id, (entry_point, max_steps) in _ENV_SPECS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=entry_point, max_episode_steps=max_steps)


register_envs()
# v0 is the paper's task, kept as published, not outdated by v1 (the learnable variant):
# Gymnasium's "is out of date" warning on making it would mislead. (After Gymnasium's import,
# whose own filter for its deprecations would otherwise come first.)
warnings.filterwarnings("ignore", message=r".*ebvs_gym/EBVS\w+-v0 is out of date")


def __getattr__(name: str):
    """The stages as attributes (``ebvs_gym.envs.EBVSPickEnv``), imported on first use: a bare
    ``import ebvs_gym`` stays light (it only registers the ids)."""
    if name in ("camera", "envs", "events", "perception", "sim"):
        import importlib

        return importlib.import_module(f"ebvs_gym.{name}")
    raise AttributeError(f"module 'ebvs_gym' has no attribute {name!r}")
