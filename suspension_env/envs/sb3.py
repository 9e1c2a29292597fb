"""Stable-Baselines3 adapter for the batched vector env (needs the ``train`` extra).

``SB3VecEnv("HalfCarMR-v0", num_envs=N)`` is a ``stable_baselines3`` ``VecEnv`` over
:class:`~suspension_env.envs.vector.SuspensionVectorEnv`: same cars, same physics, with
SB3's conventions, as ``DummyVecEnv`` over N single envs has them:

- ``reset()`` returns observations only, with the seeds of :meth:`seed` and the options
  of ``set_options`` (per car: a dict for all, or a list), each used once, and each car's
  reset info in ``reset_infos``;
- a finished car is reset in the same step (:meth:`SuspensionVectorEnv.reset_car`), its
  last observation in ``infos[i]["terminal_observation"]``, and
  ``infos[i]["TimeLimit.truncated"]`` tells a time-limit end from a termination;
- like SB3's ``Monitor``, the step that ends an episode reports ``infos[i]["episode"] =
  {"r": return, "l": length, "t": seconds since the adapter was made}``, so SB3 logs
  ``rollout/ep_rew_mean`` without a wrapper, and ``env_is_wrapped(Monitor)`` says so:
  ``evaluate_policy`` then counts whole episodes with their unnormalised returns, also
  under ``VecNormalize``; the episode's comfort and safety summary is in
  ``infos[i]["episode_metrics"]``;
- ``get_attr``, ``set_attr`` and ``env_method`` address the cars'
  :class:`~suspension_env.envs.car.CarSimulation` objects (``get_attr`` falls back to the
  vector env for what a car does not have, such as ``render_mode``); ``set_attr`` changes
  what a live car can change (:data:`SETTABLE`: ``reward_weights``, rebuilt into the
  kernel's constants) and refuses anything else with an error naming what can be set.

``copy.deepcopy`` and ``pickle`` give an adapter that steps exactly as the original
(bit for bit, same episode ends) and independently of it.  Constructing one changes no
process-wide setting: torch's thread count is the training code's business
(:func:`agents.training.set_torch_threads`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .._optional import require
from .config import EnvConfig, EnvOptions, Unpack
from .vector import SuspensionVectorEnv

if TYPE_CHECKING:
    import gymnasium as gym
    from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

_vec_env = require("stable_baselines3.common.vec_env")
_monitor = require("stable_baselines3.common.monitor")

#: the car attributes ``set_attr`` can change on live cars (the vector env's setter for
#: each: it rebuilds what depends on the value)
SETTABLE = ("reward_weights",)


class SB3VecEnv(_vec_env.VecEnv):
    """``num_envs`` cars of ``env_id`` for Stable-Baselines3; the configuration as for the
    vector env (an :class:`~suspension_env.envs.config.EnvConfig` or its fields as
    keywords), plus its ``num_threads``."""

    def __init__(self, env_id: str = "HalfCarMR-v0", num_envs: int = 1,
                 config: EnvConfig | None = None, *, num_threads: int | None = None,
                 **options: Unpack[EnvOptions]):
        self.venv = SuspensionVectorEnv(env_id, num_envs, config, num_threads=num_threads,
                                        **options)
        super().__init__(self.venv.num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._actions = None
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=np.int64)
        self._t0 = time.perf_counter()

    def __getstate__(self):
        """For ``copy.deepcopy`` and ``pickle`` (the vector env inside copies its cars
        exactly, :meth:`SuspensionVectorEnv.__getstate__`).  The episode clock
        ``infos[i]["episode"]["t"]`` is kept as seconds elapsed, so that a copy loaded in
        another process goes on counting from there (``perf_counter`` has no common
        origin across processes)."""
        state = self.__dict__.copy()
        state["_t0"] = time.perf_counter() - self._t0  # (elapsed, in the state)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._t0 = time.perf_counter() - state["_t0"]

    def reset(self) -> np.ndarray:
        """Reset every car with the seeds of :meth:`seed` and the options of
        ``set_options`` (then forgotten, as SB3's ``DummyVecEnv`` does); returns the
        observations, ``(num_envs, m)`` float32, each car's info in ``reset_infos``."""
        obs = np.zeros((self.num_envs, *self.observation_space.shape), dtype=np.float32)
        for i in range(self.num_envs):
            obs[i], self.reset_infos[i] = self.venv.reset_car(
                i, seed=self._seeds[i], options=self._options[i] or None)
        self._reset_seeds()
        self._reset_options()
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Take the actions of the next step, ``(num_envs, n)`` (stepped by
        :meth:`step_wait`)."""
        self._actions = np.asarray(actions, dtype=float).reshape(self.num_envs, -1)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every car with the actions of :meth:`step_async`: ``(observations,
        rewards, dones, infos)``, a finished car reset in the same step (its last
        observation in ``infos[i]["terminal_observation"]``)."""
        obs, rewards, term, trunc, vinfo = self.venv.step(self._actions)
        done = term | trunc
        self._returns += rewards
        self._lengths += 1
        infos = [{} for _ in range(self.num_envs)]
        terms = vinfo.get("reward_terms", {})
        for i in range(self.num_envs):
            infos[i]["reward_terms"] = {k: float(v[i]) for k, v in terms.items()}
        metrics = vinfo.get("episode_metrics", {})
        for i in np.flatnonzero(done):
            info = infos[i]
            info["terminal_observation"] = obs[i].copy()
            info["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
            if term[i]:
                info["termination"] = vinfo["termination"][i]
            info["episode"] = {"r": float(self._returns[i]), "l": int(self._lengths[i]),
                               "t": round(time.perf_counter() - self._t0, 6)}
            info["episode_metrics"] = {k: _row(v, i) for k, v in metrics.items()
                                       if not k.startswith("_")}
            obs[i], self.reset_infos[i] = self.venv.reset_car(i)  # SB3 resets in the step
            self._returns[i] = 0.0
            self._lengths[i] = 0
        return obs, rewards.astype(np.float32), done, infos

    def close(self) -> None:
        """Close the vector env inside."""
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """``attr_name`` of each car of ``indices`` (default all), read from the vector env
        for what a car does not have."""
        return [getattr(self.venv.cars[i], attr_name) if hasattr(self.venv.cars[i], attr_name)
                else getattr(self.venv, attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Change ``attr_name`` on the cars: only what :data:`SETTABLE` lists (each through
        the vector env's setter, which rebuilds what depends on it); anything else is a
        ``ValueError``, since a car's other settings are built into its kernel layout,
        spaces or streams (make a new env with them)."""
        if attr_name not in SETTABLE:
            raise ValueError(f"set_attr({attr_name!r}): a live car can change only "
                             f"{list(SETTABLE)}; for anything else make a new env with it")
        self.venv.set_reward_weights(value, self._get_indices(indices))

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        """What method ``method_name`` of each car of ``indices`` (default all) returns
        when called with ``method_args`` and ``method_kwargs``."""
        return [getattr(self.venv.cars[i], method_name)(*method_args, **method_kwargs)
                for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        """True for SB3's ``Monitor``, whose contract the adapter fulfils (``info
        ["episode"]`` at each episode's end, unnormalised); False for any other wrapper
        (the cars are not gymnasium envs and are wrapped in nothing)."""
        wrapped = wrapper_class is _monitor.Monitor
        return [wrapped for _ in self._get_indices(indices)]

    def _get_indices(self, indices) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int | np.integer):
            return [int(indices)]
        return list(indices)


def _row(values, i: int):
    """Car ``i``'s entry of a vector env info array: a row (copied), or a plain scalar."""
    v = values[i]
    if isinstance(v, np.ndarray):
        return v.copy()
    return v.item() if isinstance(v, np.generic) else v
