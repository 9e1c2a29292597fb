"""Gymnasium environments over the physics layer (registered on ``import suspension_env``)."""

from .core import SuspensionEnv
from .rewards import RewardWeights
from .specs import ENV_SPECS, EnvSpec

__all__ = ["ENV_SPECS", "EnvSpec", "RewardWeights", "SuspensionEnv"]
