"""Policies for the EBVS environments: the paper's scripted controller and its control law.

Anything with Stable-Baselines3's ``predict(obs, state, episode_start, deterministic)``
(SB3's PolicyPredictor protocol) is evaluable by the same code: `EBVSPolicy` and trained
SB3 agents alike.
"""

from ebvs_gym.policies.ebvs import EBVSPolicy, EBVSPolicyConfig, Phase
from ebvs_gym.policies.geometry import ServoGeometry

__all__ = ["EBVSPolicy", "EBVSPolicyConfig", "Phase", "ServoGeometry"]
