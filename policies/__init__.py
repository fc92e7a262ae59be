"""Policies for the EBVS environments: the paper's scripted controller and its control law.

Anything with Stable-Baselines3's ``predict(obs, state, episode_start, deterministic)``
(SB3's PolicyPredictor protocol) is evaluable by the same code: `EBVSPolicy` and trained
SB3 agents alike. `ResidualEnv` lets a learner correct a base policy's actions (residual RL).
"""

from ebvs_gym.policies.ebvs import EBVSPolicy, EBVSPolicyConfig, Phase
from ebvs_gym.policies.geometry import ServoGeometry
from ebvs_gym.policies.residual import ResidualEnv

__all__ = ["EBVSPolicy", "EBVSPolicyConfig", "Phase", "ResidualEnv", "ServoGeometry"]
