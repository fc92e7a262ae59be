"""Gymnasium environments: the junction of scene, event sensor, perception and task."""

from ebvs_gym.envs.base import OBS_MODES, REWARD_MODES, EBVSEnv
from ebvs_gym.envs.config import EnvConfig, load_env_config
from ebvs_gym.envs.features import FeatureLayout
from ebvs_gym.envs.pick import EBVSPickEnv, EBVSPickV1Env
from ebvs_gym.envs.reach import EBVSReachEnv, EBVSReachV1Env

__all__ = [
    "OBS_MODES",
    "REWARD_MODES",
    "EBVSEnv",
    "EBVSPickEnv",
    "EBVSPickV1Env",
    "EBVSReachEnv",
    "EBVSReachV1Env",
    "EnvConfig",
    "FeatureLayout",
    "load_env_config",
]
