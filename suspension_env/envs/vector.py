"""Batched vector environment: N cars (numpy arrays), one compiled call per control step.

``gymnasium.make_vec("HalfCarMR-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds it for every registered id.  Each car has its own parameters, road and random
streams; car ``i`` is set up exactly as a single :class:`~suspension_env.envs.core.
SuspensionEnv` reset with seed ``seed + i`` would be (the same code does it).  A control
step of all cars is one parallel call (``numba.prange`` over the cars) of the single
env's kernel (:mod:`suspension_env.envs._kernels`) on the batch's arrays, so the
trajectories equal N single envs bit for bit.  Autoreset follows
gymnasium 1.x's default ``NEXT_STEP`` mode: the step after a car's episode ends resets
that car (its action is ignored, its reward is 0 and ``terminated`` / ``truncated`` are
False).
"""

from __future__ import annotations

import numba
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._kernels import cars_step
from .core import SuspensionEnv


class SuspensionVectorEnv(VectorEnv):
    """``num_envs`` cars of one registered id; keyword arguments as for the single env."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP,  # noqa: RUF012 (gymnasium API)
                "render_modes": []}
    WINDOW_STEPS = 32  #: control steps of road rows held per car between refills

    def __init__(self, env_id: str = "HalfCarMR-v0", num_envs: int = 1,
                 max_episode_steps: int | None = None, **kwargs):
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if max_episode_steps is not None and (int(max_episode_steps) != max_episode_steps
                                              or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps must be a positive integer, got "
                             f"{max_episode_steps!r}")
        self.num_envs = int(num_envs)
        self.cars = [SuspensionEnv(env_id, **kwargs) for _ in range(self.num_envs)]
        c0 = self.cars[0]
        self.env_id = env_id
        self.max_episode_steps = max_episode_steps
        self.single_action_space = c0.action_space
        self.single_observation_space = c0.observation_space
        self.action_space = batch_space(c0.action_space, self.num_envs)
        self.observation_space = batch_space(c0.observation_space, self.num_envs)
        self.observation_names = c0.observation_names
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._steps = np.zeros(self.num_envs, dtype=int)

    # ---------------------------------------------------------------- reset
    def reset(self, *, seed=None, options=None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or a list of {self.num_envs} seeds, got "
                                 f"{len(seeds)}")
        obs, infos = [], {}
        for i, (car, s) in enumerate(zip(self.cars, seeds)):
            o, info = car.reset(seed=s, options=options)
            obs.append(o)
            infos = self._add_info(infos, info, i)
        c = self.cars
        c0 = c[0]
        self._P = np.stack([x._P for x in c])
        self._X = np.stack([x._x for x in c])
        self._Y = np.zeros((self.num_envs, c0._y.size))
        self._H = np.zeros((self.num_envs, c0._n))
        self._OUT = np.zeros((self.num_envs, c0._out.size))
        self._CLIP = np.zeros(self.num_envs, dtype=np.int64)
        self._k = np.array([x._k for x in c], dtype=np.int64)
        # road windows: rows [base, base + Wlen) of every car's input stream, refilled from
        # the car's own stream when a step would run past them
        S = c0.substeps
        self._Wlen = self.WINDOW_STEPS * S + 1
        r0, v0 = c0._road.rows(0, 1)
        self._W = np.zeros((self.num_envs, self._Wlen, r0.shape[1]))
        self._Wv = np.zeros((self.num_envs, self._Wlen, v0.shape[1]))
        self._base = np.zeros(self.num_envs, dtype=np.int64)
        for i in range(self.num_envs):
            self._refill(i)
        self._autoreset[:] = False
        self._steps[:] = 0
        return np.stack(obs), infos

    def _reset_car(self, i: int):
        car = self.cars[i]
        o, info = car.reset()
        self._P[i], self._X[i], self._k[i] = car._P, car._x, car._k
        self._steps[i] = 0
        self._refill(i)
        return o, info

    def _refill(self, i: int):
        k = int(self._k[i])
        road = self.cars[i]._road
        r, v = road.rows(k, k + self._Wlen)
        self._W[i], self._Wv[i], self._base[i] = r, v, k
        road.release(k)  # the window holds what the steps need: memory stays bounded

    # ---------------------------------------------------------------- step
    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=float)
        c0 = self.cars[0]
        n, S = c0._n, c0.substeps
        if a.shape != (self.num_envs, n):
            raise ValueError(f"actions must have shape ({self.num_envs}, {n}), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("actions contain NaN or inf")
        N = self.num_envs
        obs = np.zeros((N, len(self.observation_names)), dtype=np.float32)
        rewards = np.zeros(N)
        term = np.zeros(N, dtype=bool)
        trunc = np.zeros(N, dtype=bool)
        infos: dict = {}
        for i in np.flatnonzero(self._autoreset):
            o, info = self._reset_car(i)
            obs[i] = o
            infos = self._add_info(infos, info, i)
        act = np.flatnonzero(~self._autoreset)
        self._autoreset[:] = False
        if act.size:
            everyone = act.size == N
            sel = slice(None) if everyone else act
            k = self._k[sel]
            for i in act[k + S + 1 > self._base[sel] + self._Wlen]:
                self._refill(i)
            K0 = self._k - self._base
            cars_step(self._X, a, self._W, self._Wv, K0, S, self._P, c0._L, c0._K, self._Y,
                      self._H, self._OUT, self._CLIP, act, 4 * numba.get_num_threads())
            self._k[sel] = k + S
            self._steps[sel] += 1
            self._finish(act, obs, rewards, term, trunc, infos)
        self._autoreset[:] = term | trunc
        return obs, rewards, term, trunc, infos

    def _finish(self, act, obs, rewards, term, trunc, infos):
        c0 = self.cars[0]
        everyone = act.size == self.num_envs
        Y = self._Y if everyone else self._Y[act]
        OUT = self._OUT if everyone else self._OUT[act]
        nt = len(c0.reward_term_names)
        rewards[act] = OUT[:, 0]
        blow = np.isnan(OUT[:, 1])  # the kernel's flag: some output is not finite
        bump = OUT[:, 1] > c0._bump_stop
        term[act] = blow | bump
        t_out = self._k[act] + c0.substeps > c0._n_phys
        if self.max_episode_steps is not None:
            t_out |= self._steps[act] >= self.max_episode_steps
        trunc[act] = t_out & ~term[act]
        if c0.preview or c0.sensor_noise:  # per car (its road stream, its noise stream)
            o = np.stack([self.cars[i]._observe(Y[q], int(self._k[i]))
                          for q, i in enumerate(act)])
        else:
            o = OUT[:, 2 + nt:]
        if everyone:
            obs[:] = o
        else:
            obs[act] = o
        # infos: arrays over the cars, with gymnasium's "_key" masks
        mask = np.zeros(self.num_envs, dtype=bool)
        mask[act] = True

        def put(key, values, dtype=float):
            if everyone:  # a fresh array of every car: no masking needed
                infos[key] = values
                infos["_" + key] = mask
                return
            arr = np.zeros(self.num_envs, dtype=dtype) if key not in infos else infos[key]
            arr[act] = values
            infos[key] = arr
            infos["_" + key] = mask | infos.get("_" + key, np.zeros(self.num_envs, bool))

        Yc = Y[:, :len(c0.signal_names)].copy()  # (the kernel's buffer is reused)
        for j, name in enumerate(c0.signal_names):
            put(name, Yc[:, j])
        infos["reward_terms"] = {name: _masked(self.num_envs, act, OUT[:, 2 + j])
                                 for j, name in enumerate(c0.reward_term_names)}
        infos["_reward_terms"] = mask.copy()
        put("action_clipped", self._CLIP[act], int)
        put("t", self._k[act] * c0.physics_dt)
        if term[act].any():
            why = np.where(blow, "numerical_blowup", np.where(bump, "bump_stop", ""))
            arr = np.full(self.num_envs, "", dtype=object)
            arr[act] = why
            infos["termination"] = arr
            infos["_termination"] = mask & (arr != "")


def _masked(n, act, values):
    out = np.zeros(n)
    out[act] = values
    return out
