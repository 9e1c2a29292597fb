"""Stable-Baselines3 adapter for the batched vector env (needs the ``train`` extra).

``SB3VecEnv("HalfCarMR-v0", num_envs=N)`` is a ``stable_baselines3`` ``VecEnv`` over
:class:`~suspension_env.envs.vector.SuspensionVectorEnv`: same cars, same physics, with
SB3's conventions: ``reset()`` returns observations only, a finished car is reset in the
same step (:meth:`SuspensionVectorEnv.reset_car`), its last observation is in
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` tells a
time-limit end from a termination.  Like SB3's ``VecMonitor``, the step that ends an
episode reports ``infos[i]["episode"] = {"r": return, "l": length, "t": seconds since
the adapter was made}``, so SB3 logs ``rollout/ep_rew_mean`` without a wrapper; the
episode's comfort and safety summary is in ``infos[i]["episode_metrics"]``.
``copy.deepcopy`` and ``pickle`` give an adapter that steps exactly as the original
(bit for bit, same episode ends) and independently of it.

``get_attr``, ``set_attr`` and ``env_method`` address the cars'
:class:`~suspension_env.envs.car.CarSimulation` objects (falling back to the vector
env for attributes a car does not have, such as ``render_mode``).

Threads: ``torch_threads="auto"`` (the default) sets torch's intra-op threads to one,
unless ``OMP_NUM_THREADS`` says otherwise.  The policies trained on these envs are small
MLPs on small batches, for which torch's second thread buys nothing and, with any other
busy process on a 2-core machine, made PPO on 8 cars 3.5x slower (measured with
``benchmarks/bench_threads.py``).  ``torch_threads=k`` sets ``k`` threads,
``torch_threads=None`` leaves torch as it is.
"""

from __future__ import annotations

import os
import time

import numpy as np

from .._optional import require
from .vector import SuspensionVectorEnv

_vec_env = require("stable_baselines3.common.vec_env")


class SB3VecEnv(_vec_env.VecEnv):
    """``num_envs`` cars of ``env_id`` for Stable-Baselines3; keywords as for the vector
    env (``max_episode_steps``, ``episode_seconds``, ``num_threads``, ...)."""

    def __init__(self, env_id: str = "HalfCarMR-v0", num_envs: int = 1, *,
                 torch_threads="auto", **kwargs):
        if torch_threads == "auto":
            torch_threads = None if "OMP_NUM_THREADS" in os.environ else 1
        elif torch_threads is not None and (isinstance(torch_threads, bool) or
                                            not isinstance(torch_threads, int)
                                            or torch_threads < 1):
            raise ValueError(f"torch_threads must be 'auto', None or a positive integer, "
                             f"got {torch_threads!r}")
        self.venv = SuspensionVectorEnv(env_id, num_envs, **kwargs)
        if torch_threads is not None:
            import torch  # (stable-baselines3's own dependency)
            torch.set_num_threads(torch_threads)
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

    def reset(self):
        seeds = self._seeds
        self._reset_seeds()
        obs, _ = self.venv.reset(seed=seeds if any(s is not None for s in seeds) else None)
        self._returns[:] = 0.0
        self._lengths[:] = 0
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
            info["episode_metrics"] = {k: (v[i].copy() if isinstance(v, np.ndarray)
                                           and v.ndim > 1 else v[i].item())
                                       for k, v in metrics.items() if not k.startswith("_")}
            obs[i], _ = self.venv.reset_car(i)  # SB3 resets in the same step
            self._returns[i] = 0.0
            self._lengths[i] = 0
        return obs, rewards.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv.cars[i], attr_name) if hasattr(self.venv.cars[i], attr_name)
                else getattr(self.venv, attr_name) for i in self._indices(indices)]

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
