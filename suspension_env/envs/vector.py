"""Batched numpy vector environment: N cars, one array operation per control step.

``gymnasium.make_vec("HalfCarMR-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds it for every registered id.  Each car has its own parameters, road and random
streams; car ``i`` is set up exactly as a single :class:`~suspension_env.envs.core.
SuspensionEnv` reset with seed ``seed + i`` would be (the same code does it), and the
control step of all cars is one batched product of their stacked step matrices.  MR
cars in which a semi-active rule switches within the step are finished by the single
env's exact segment stepping.  Autoreset follows gymnasium 1.x's default ``NEXT_STEP``
mode: the step after a car's episode ends resets that car (its action is ignored, its
reward is 0 and ``terminated`` / ``truncated`` are False).
"""

from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .core import SuspensionEnv


class SuspensionVectorEnv(VectorEnv):
    """``num_envs`` cars of one registered id; keyword arguments as for the single env."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP,  # noqa: RUF012 (gymnasium API)
                "render_modes": []}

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
        self._E = None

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
        self._E = np.stack([c._E for c in self.cars])
        self._X = np.stack([c._x for c in self.cars])
        self._autoreset[:] = False
        self._steps[:] = 0
        return np.stack(obs), infos

    def _reset_car(self, i: int):
        o, info = self.cars[i].reset()
        self._E[i] = self.cars[i]._E
        self._X[i] = self.cars[i]._x
        self._steps[i] = 0
        return o, info

    # ---------------------------------------------------------------- step
    def step(self, actions):
        a = np.asarray(actions, dtype=float)
        c0 = self.cars[0]
        n, S, nx = c0._n, c0.substeps, c0._nx
        if a.shape != (self.num_envs, n):
            raise ValueError(f"actions must have shape ({self.num_envs}, {n}), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("actions contain NaN or inf")
        N = self.num_envs
        obs = np.empty((N, len(self.observation_names)), dtype=np.float32)
        rewards = np.zeros(N)
        term = np.zeros(N, dtype=bool)
        trunc = np.zeros(N, dtype=bool)
        infos: dict = {}
        reset_now = np.flatnonzero(self._autoreset)
        for i in reset_now:
            o, info = self._reset_car(i)
            obs[i] = o
            infos = self._add_info(infos, info, i)
        active = np.flatnonzero(~self._autoreset)
        self._autoreset[:] = False
        if active.size:
            clipped = np.count_nonzero(np.abs(a[active]) > 1.0, axis=1)
            u = np.clip(a[active], -1.0, 1.0) * np.array([self.cars[i]._u_lim
                                                          for i in active])[:, None]
            rs = [self.cars[i]._inputs(self.cars[i]._k, self.cars[i]._k + S + 1)
                  for i in active]
            R = np.stack([r for r, _ in rs])
            Rv = np.stack([v[S] for _, v in rs])
            Z = np.concatenate([self._X[active], u, R.reshape(active.size, -1)], axis=1)
            out = np.matmul(self._E[active], Z[:, :, None])[:, :, 0]
            Y = out[:, c0._i_y]
            self._X[active] = out[:, :nx]
            if c0._is_mr:
                V = out[:, c0._i_chk_v].reshape(-1, S, n)
                F = out[:, c0._i_chk_F].reshape(-1, S, n)
                ok = ((u[:, None, :] * V <= 0.0).all(axis=(1, 2))
                      & (F * V <= 0.0).all(axis=(1, 2)))
                for j in np.flatnonzero(~ok):  # a rule switches: exact segments
                    car = self.cars[active[j]]  # car._x still holds the state before
                    car._mr_segments(u[j], R[j])
                    car._k += S
                    Y[j] = car._outputs_now(R[j, S])
                    self._X[active[j]] = car._x
                for j in np.flatnonzero(ok):
                    car = self.cars[active[j]]
                    car._x = self._X[active[j]].copy()
                    car._u = u[j]
                    car._k += S
                    if (Y[j, c0._i_fa] * Y[j, c0._i_vel] > 0.0).any():
                        Y[j] = car._outputs_now(R[j, S])
                        self._X[active[j]] = car._x
            else:
                for j, i in enumerate(active):
                    car = self.cars[i]
                    car._x = self._X[i].copy()
                    car._u = u[j]
                    car._k += S
            self._finish(active, Y, Rv, clipped, obs, rewards, term, trunc)
            infos = self._batch_infos(infos, active, Y, clipped)
        done = term | trunc
        self._autoreset[:] = done
        return obs, rewards, term, trunc, infos

    def _finish(self, active, Y, Rv, clipped, obs, rewards, term, trunc):
        c0 = self.cars[0]
        ws = c0.working_space
        w = c0._weights
        defl = Y[:, c0._i_defl]
        excess = np.maximum(np.abs(defl) - ws, 0.0) / ws
        kt = np.array([self.cars[i]._kt_l for i in active])
        ct = np.array([self.cars[i]._ct_l for i in active])
        static = np.array([self.cars[i]._static_l for i in active])
        tire_force = -kt * Y[:, c0._i_tire] + ct * (Rv - Y[:, c0._i_zu_vel])
        terms = {"comfort": Y[:, c0._i_wk] ** 2}
        for name, idx in c0._i_rot_named:
            terms[name] = Y[:, idx] ** 2
        terms["travel"] = np.sum(excess**2, axis=1)
        terms["tire"] = np.sum((tire_force / static) ** 2, axis=1)
        terms["effort"] = np.sum((Y[:, c0._i_fa] / c0._fa_scale) ** 2, axis=1)
        rewards[active] = -sum(w[k] * v for k, v in terms.items())
        self._terms = terms
        blow = ~np.all(np.isfinite(Y), axis=1)
        bump = np.max(np.abs(defl), axis=1) > c0._bump_stop
        term[active] = blow | bump
        self._why = np.where(blow, "numerical_blowup", np.where(bump, "bump_stop", ""))
        self._steps[active] += 1
        for j, i in enumerate(active):
            car = self.cars[i]
            o = Y[j, car._i_obs]
            if car.preview:
                o = np.concatenate([o, car._preview_values()])
            o = o / car.observation_scale
            if car.sensor_noise:
                o = o + car.sensor_noise * car._noise_rng.standard_normal(o.size)
            obs[i] = o
            t_out = car._k + car.substeps > car._n_phys
            if self.max_episode_steps is not None and self._steps[i] >= self.max_episode_steps:
                t_out = True
            trunc[i] = t_out and not term[i]

    def _batch_infos(self, infos, active, Y, clipped):
        c0 = self.cars[0]
        for j, i in enumerate(active):
            info = dict(zip(c0._model.outputs, Y[j].tolist()))
            info["reward_terms"] = {k: float(v[j]) for k, v in self._terms.items()}
            info["action_clipped"] = int(clipped[j])
            info["t"] = self.cars[i]._k * c0.physics_dt
            info["actuator_force"] = Y[j, c0._i_fa]
            info["params"] = dict(self.cars[i].params)
            if self._why[j]:
                info["termination"] = str(self._why[j])
            infos = self._add_info(infos, info, i)
        return infos
