"""Registration of the environment ids with gymnasium (idempotent)."""

from __future__ import annotations

import gymnasium as gym

from .specs import ENV_SPECS


def register_envs() -> None:
    for env_id, spec in ENV_SPECS.items():
        if env_id in gym.registry:
            continue
        gym.register(id=env_id, entry_point="suspension_env.envs.core:SuspensionEnv",
                     vector_entry_point="suspension_env.envs.vector:SuspensionVectorEnv",
                     kwargs={"env_id": env_id}, max_episode_steps=spec.max_episode_steps)
