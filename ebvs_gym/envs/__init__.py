"""Gymnasium environments: the junction of scene, event sensor, perception and task."""

from ebvs_gym.envs.base import OBS_MODES, REWARD_MODES, EBVSEnv
from ebvs_gym.envs.config import EnvConfig, load_env_config
from ebvs_gym.envs.features import FeatureLayout
from ebvs_gym.envs.pick import EBVSPickEnv
from ebvs_gym.envs.reach import EBVSReachEnv

__all__ = [
    "OBS_MODES",
    "REWARD_MODES",
    "EBVSEnv",
    "EBVSPickEnv",
    "EBVSReachEnv",
    "EnvConfig",
    "FeatureLayout",
    "load_env_config",
]
