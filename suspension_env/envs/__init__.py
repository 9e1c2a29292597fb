"""Gymnasium environments over the physics layer (registered on ``import suspension_env``)."""

from .core import SuspensionEnv
from .rewards import RewardWeights
from .specs import ENV_SPECS, EnvSpec
from .vector import SuspensionVectorEnv

__all__ = ["ENV_SPECS", "EnvSpec", "RewardWeights", "SuspensionEnv", "SuspensionVectorEnv"]
