"""Stable-Baselines3 adapter for the batched vector env (needs the ``train`` extra).

``SB3VecEnv("HalfCarMR-v0", num_envs=N)`` is a ``stable_baselines3`` ``VecEnv`` over
:class:`~suspension_env.envs.vector.SuspensionVectorEnv`: same cars, same physics, with
SB3's conventions: ``reset()`` returns observations only, a finished car is reset in the
same step, its last observation is in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` tells a time-limit end from a termination.
"""

from __future__ import annotations

import numpy as np

from .._optional import require
from .specs import ENV_SPECS
from .vector import SuspensionVectorEnv

_vec_env = require("stable_baselines3.common.vec_env")


class SB3VecEnv(_vec_env.VecEnv):
    """``num_envs`` cars of ``env_id`` for Stable-Baselines3; keywords as for the env."""

    def __init__(self, env_id: str = "HalfCarMR-v0", num_envs: int = 1,
                 max_episode_steps: int | None = None, **kwargs):
        if env_id not in ENV_SPECS:
            raise ValueError(f"unknown env_id {env_id!r}; registered: {sorted(ENV_SPECS)}")
        steps = ENV_SPECS[env_id].max_episode_steps if max_episode_steps is None \
            else max_episode_steps
        self.venv = SuspensionVectorEnv(env_id, num_envs, max_episode_steps=steps, **kwargs)
        super().__init__(num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._seeds: list = [None] * num_envs
        self._actions = None

    def reset(self):
        seeds = self._seeds
        self._seeds = [None] * self.num_envs
        obs, _ = self.venv.reset(seed=seeds if any(s is not None for s in seeds) else None)
        return obs

    def seed(self, seed: int | None = None):
        """Seeds for the next ``reset()`` (car ``i`` gets ``seed + i``)."""
        self._seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        return self._seeds

    def step_async(self, actions) -> None:
        self._actions = np.asarray(actions, dtype=float).reshape(self.num_envs, -1)

    def step_wait(self):
        obs, rewards, term, trunc, vinfo = self.venv.step(self._actions)
        done = term | trunc
        infos = [{} for _ in range(self.num_envs)]
        terms = vinfo.get("reward_terms", {})
        for i in range(self.num_envs):
            infos[i]["reward_terms"] = {k: float(v[i]) for k, v in terms.items()}
        for i in np.flatnonzero(done):
            infos[i]["terminal_observation"] = obs[i].copy()
            infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            if "termination" in vinfo and vinfo["termination"][i]:
                infos[i]["termination"] = vinfo["termination"][i]
            obs[i], _ = self.venv._reset_car(i)  # SB3 resets in the same step
        self.venv._autoreset[:] = False
        return obs, rewards.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv.cars[i], attr_name) for i in self._indices(indices)]

    def set_attr(self, attr_name, value, indices=None) -> None:
        for i in self._indices(indices):
            setattr(self.venv.cars[i], attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        return [getattr(self.venv.cars[i], method_name)(*method_args, **method_kwargs)
                for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._indices(indices)]

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices
