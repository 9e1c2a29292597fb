"""Batched vector environment: N cars, one compiled call per control step.

``gymnasium.make_vec("HalfCarMR-v0", num_envs=N, vectorization_mode="vector_entry_point")``
builds it for every registered id.  Each car is a
:class:`~suspension_env.envs.car.CarSimulation` (the object a single env wraps) with its
own parameters, road and random streams; car ``i`` is set up exactly as a single env
reset with seed ``seed + i`` would be (the same code does it).  The cars' numeric state
lives in rows of the batch arrays (:meth:`CarSimulation.bind`), and a control step of
all cars is one call of the single env's kernel (:mod:`suspension_env.envs._kernels`),
so the trajectories equal N single envs bit for bit.

Threads: below :data:`PARALLEL_MIN_CARS` cars the step runs on the calling thread (no
thread pool is woken, so a learner's threads have the cores to themselves: on 2 cores
numba's pool and torch's fought each other and made PPO on 8 cars ~30x slower);
from there on numba's pool steps blocks of cars in parallel.  ``num_threads`` overrides
(1 is the better choice for large batches too when other processes share the cores).
numba's ``omp`` pool shares OpenMP's thread setting with torch: starting it with
``NUMBA_NUM_THREADS=k`` sets torch's thread count to ``k`` as well.

Autoreset follows gymnasium 1.x's default ``NEXT_STEP`` mode: the step after a car's
episode ends resets that car (its action is ignored, its reward is 0 and
``terminated`` / ``truncated`` are False).  :meth:`reset_car` resets one car at once
(the SB3 adapter's same-step reset).

Copies: ``copy.deepcopy(venv)`` and ``pickle`` give a vector env whose cars are bound
to the copy's own batch rows (:meth:`SuspensionVectorEnv.__setstate__`), so the copy
steps exactly as the original would, bit for bit, and independently of it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numba
import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..validation import check_integer
from ._kernels import cars_step, cars_step_serial
from .car import OBS_BOUND, CarSimulation, real_array
from .config import EnvConfig, EnvOptions, Unpack
from .core import spaces_for
from .layout import TERMINATIONS
from .rewards import RewardWeights

#: from this many cars on, a step uses numba's thread pool.  Measured on 2 cores
#: (``benchmarks/bench_threads.py``): on a quiet machine the pool steps 64-1024 cars
#: 1.3-1.6x faster than one thread, but with another busy process (a learner's threads,
#: a second job) it runs 2-10x slower up to ~1000 cars; at 8 cars the env is ~10 % of a
#: PPO step.  The threshold keeps the small batches that training uses on one thread.
PARALLEL_MIN_CARS = 256


class SuspensionVectorEnv(VectorEnv):
    """``num_envs`` cars of one registered id; the configuration as for the single env (an
    :class:`~suspension_env.envs.config.EnvConfig` or its fields as keywords, the same for
    every car), plus ``num_threads`` (None: by batch size, see the module docstring; 1:
    the calling thread; k: numba's pool with k threads)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP,  # noqa: RUF012 (gymnasium API)
                "render_modes": []}
    #: control steps of road a car's window is refilled with at a time.  The window is
    #: the car's road stream's own buffer (``CarSimulation.bind_road``): the stream
    #: writes its rows there and the compiled step reads them in place, so a refill
    #: copies nothing and a car's road memory is its window (N = 4096 cars held ~0.8 GB
    #: of road buffers before, and the refills cost as much as the kernel; 2 cores)
    ROAD_CHUNK_STEPS = 64

    def __init__(self, env_id: str = "HalfCarMR-v0", num_envs: int = 1,
                 config: EnvConfig | None = None, *, num_threads: int | None = None,
                 render_mode: str | None = None, **options: Unpack[EnvOptions]):
        num_envs = check_integer("SuspensionVectorEnv", "num_envs", num_envs, 1)
        if render_mode is not None:
            raise ValueError(f"the vector env does not render (render_mode={render_mode!r}); "
                             "render a single env")
        self.num_envs = N = num_envs
        if num_threads is None:
            num_threads = numba.get_num_threads() if N >= PARALLEL_MIN_CARS else 1
        num_threads = check_integer("SuspensionVectorEnv", "num_threads", num_threads, 1)
        if num_threads > numba.config.NUMBA_NUM_THREADS:
            raise ValueError(f"SuspensionVectorEnv.num_threads must be an integer in [1, "
                             f"{numba.config.NUMBA_NUM_THREADS}], got {num_threads!r}")
        self.num_threads = num_threads
        #: the configuration of every car (:class:`~suspension_env.envs.config.EnvConfig`)
        self.config = config = EnvConfig.resolve(config, options)
        self.cars = [CarSimulation(env_id, config) for _ in range(N)]
        c0 = self.cars[0]
        self.env_id = env_id
        self.single_action_space, self.single_observation_space = spaces_for(c0)
        self.action_space = batch_space(self.single_action_space, N)
        self.observation_space = batch_space(self.single_observation_space, N)
        self.observation_names = c0.observation_names
        # the cars' state: rows of these (CarSimulation.bind)
        self._X = np.zeros((N, c0.x.size))
        self._Y = np.zeros((N, c0.y.size))
        self._P = np.zeros((N, c0.packed.size))
        self._OUT = np.zeros((N, c0.layout.o_size))
        self._ACC = np.zeros((N, c0.layout.a_size))
        # [physics step, control steps, physics step of the episode's start]
        self._CLOCK = np.zeros((N, 3), dtype=np.int64)
        self._H = np.zeros((N, c0.n_actuators))
        self._CLIP = np.zeros(N, dtype=np.int64)
        # road windows: car i's road stream writes its input rows and road velocities
        # into W[i], Wv[i] (physics steps base[i] .. end[i] - 1 there); a step whose
        # rows, or the preview's after it, would reach past end[i] refills first (so the
        # preview's reads never generate rows between refills)
        self._chunk = self.ROAD_CHUNK_STEPS * c0.substeps
        self._reach = (1 + c0.preview) * c0.substeps + 1
        rows = c0.bound_road_rows(self._chunk)
        self._W = np.zeros((N, rows, c0.layout.nr))
        self._Wv = np.zeros((N, rows, c0.n_actuators))
        self._base = np.zeros(N, dtype=np.int64)
        self._end = np.zeros(N, dtype=np.int64)
        self._bind_cars()
        self._autoreset = np.zeros(N, dtype=bool)
        self._gain = np.ones(N)  #: each car's reward factor this episode (reward_scaling)

    def _bind_cars(self):
        """Make each car's state arrays and road window views of its rows of the batch
        arrays."""
        for i, car in enumerate(self.cars):
            car.bind(self._X[i], self._Y[i], self._P[i], self._OUT[i], self._ACC[i],
                     self._CLOCK[i], self._H[i])
            car.bind_road(self._W[i], self._Wv[i], self._chunk)

    # ---------------------------------------------------------------- copies
    def __getstate__(self):
        """For ``copy.deepcopy`` and ``pickle``: the batch arrays hold the cars' state (a
        car's arrays are views of its rows, :meth:`CarSimulation.bind`).  A copy of a
        view is an array of its own, so the cars' copies are dropped here and
        :meth:`__setstate__` binds each copied car to its rows of the copied batch
        arrays; the copy then steps exactly as the original would."""
        state = self.__dict__.copy()
        state["cars"] = [car.unbound_state() for car in self.cars]
        return state

    def __setstate__(self, state):
        cars = state.pop("cars")
        self.__dict__.update(state)
        self.cars = [CarSimulation.from_unbound_state(c) for c in cars]
        self._bind_cars()

    # ---------------------------------------------------------------- reset
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every car (car ``i`` with seed ``seed + i``, or ``seed[i]`` from a list;
        the same ``options`` for all): the observations ``(num_envs, m)`` and the infos
        as arrays over the cars."""
        N = self.num_envs
        if seed is None:
            seeds = [None] * N
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(N)]
        else:
            seeds = list(seed)
            if len(seeds) != N:
                raise ValueError(f"seed must be an int or a list of {N} seeds, got "
                                 f"{len(seeds)}")
        plan = self.cars[0].check_reset_options(options)  # (the same for every car)
        obs, infos = [], {}
        for i, s in enumerate(seeds):
            o, info = self._start_car(i, s, plan)
            obs.append(o)
            infos = self._add_info(infos, info, i)
        return np.stack(obs), infos

    def reset_car(self, i: int, seed: int | None = None, options: dict[str, Any] | None = None
                  ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset car ``i`` now (its pending autoreset, if any, is done by this); returns
        its ``(observation, info)``."""
        return self._start_car(i, seed, self.cars[i].check_reset_options(options))

    def set_reward_weights(self, weights: RewardWeights | Mapping[str, float],
                           indices: Sequence[int] | None = None) -> None:
        """Pay every car's reward with ``weights`` from the next step on
        (:meth:`CarSimulation.set_reward_weights`).  The cars share the kernel's
        constants (one set per batch), so ``indices`` must name every car, or be None;
        a subset is a ``ValueError``."""
        if indices is not None and sorted(int(i) for i in indices) != list(
                range(self.num_envs)):
            raise ValueError(f"reward_weights are shared by the {self.num_envs} cars of a "
                             f"vector env (one kernel constant set); set them for all "
                             f"(indices=None), not for {list(indices)}")
        for car in self.cars:
            car.set_reward_weights(weights)
        self.config = self.cars[0].config

    def _start_car(self, i, seed, plan):
        car = self.cars[i]
        if seed is not None or not car.seeded:
            # as SuspensionEnv.reset: the episode streams from gymnasium's np_random
            rng, _ = seeding.np_random(seed)
            car.reseed(int(rng.integers(0, 2**63)))
        o, info = car.start(plan)
        self._gain[i] = car.reward_gain
        self._autoreset[i] = False
        self._refill(i)
        return o, info

    def _refill(self, i: int):
        """Car ``i``'s road stream drops the rows before its physics step and writes the
        next chunk into its window (in place: the kernel reads it there)."""
        road = self.cars[i].road
        k = int(self._CLOCK[i, 0])
        road.release(k)
        road.window(k, k + self._reach)
        self._base[i], self._end[i] = road.offset, road.generated_end

    # ---------------------------------------------------------------- step
    def step(self, actions: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control step of every car with ``actions`` ``(num_envs, n)``:
        ``(observations, rewards, terminated, truncated, infos)``, batched; a car whose
        episode ended is reset in this step instead (``NEXT_STEP`` autoreset)."""
        a = real_array(actions, "actions")
        c0 = self.cars[0]
        if c0.road is None:
            raise ResetNeeded("step() needs a reset() first: the vector env has not been reset")
        n, S, N = c0.n_actuators, c0.substeps, self.num_envs
        if a.shape != (N, n):
            raise ValueError(f"actions must have shape ({N}, {n}), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("actions contain NaN or inf")
        obs = np.zeros((N, len(self.observation_names)), dtype=np.float32)
        rewards = np.zeros(N)
        term = np.zeros(N, dtype=bool)
        trunc = np.zeros(N, dtype=bool)
        infos: dict = {}
        pending = self._autoreset.copy()  # this step resets these cars instead
        if pending.any():
            plan = c0.check_reset_options(None)  # (an autoreset takes no options)
        for i in np.flatnonzero(pending):
            o, info = self._start_car(i, None, plan)
            obs[i] = o
            infos = self._add_info(infos, info, i)
        act = np.flatnonzero(~pending)
        if act.size:
            everyone = act.size == N
            sel = slice(None) if everyone else act
            k = self._CLOCK[sel, 0]
            for i in act[k + self._reach > self._end[sel]]:
                self._refill(i)
            K0 = self._CLOCK[:, 0] - self._base
            args = (self._X, a, self._W, self._Wv, K0, S, self._P, c0.kernel_record, c0.index,
                    c0.constants, self._Y, self._H, self._OUT, self._ACC, self._CLIP, act)
            if self.num_threads == 1:
                cars_step_serial(*args)
            else:
                if numba.get_num_threads() != self.num_threads:
                    numba.set_num_threads(self.num_threads)
                cars_step(*args, 4 * self.num_threads)
            self._CLOCK[sel, 0] = k + S
            self._CLOCK[sel, 1] += 1
            self._finish(act, obs, rewards, term, trunc, infos)
        self._autoreset[:] = term | trunc
        return obs, rewards, term, trunc, infos

    def _finish(self, act, obs, rewards, term, trunc, infos):
        c0 = self.cars[0]
        everyone = act.size == self.num_envs
        OUT = self._OUT if everyone else self._OUT[act]
        lay = c0.layout
        code = OUT[:, lay.o_code].astype(np.int64)  # the kernel's termination codes
        ended = code > 0
        rewards[act] = OUT[:, lay.o_reward] * self._gain[act]
        if ended.any() and c0.termination_penalty:  # (as CarSimulation.step)
            left = c0.episode_steps - self._CLOCK[act, 1]
            rewards[act] -= np.where(ended, c0.termination_penalty * left, 0.0)
        if c0.preview or c0.sensor_noise:  # per car (its road stream, its noise stream)
            o = np.stack([self.cars[i].observe() for i in act])
        else:
            o = OUT[:, lay.o_obs:]
        term[act] = ended
        trunc[act] = ~ended & (self._CLOCK[act, 1] >= c0.episode_steps)
        if everyone:
            obs[:] = o
        else:
            obs[act] = o
        if ended.any() or c0.preview or c0.sensor_noise:
            np.clip(obs, -OBS_BOUND, OBS_BOUND, out=obs)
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

        Yc = (self._Y if everyone else self._Y[act])[:, :len(c0.signal_names)].copy()
        for j, name in enumerate(c0.signal_names):
            put(name, Yc[:, j])
        infos["reward_terms"] = {name: _masked(self.num_envs, act, OUT[:, lay.o_terms + j])
                                 for j, name in enumerate(c0.reward_term_names)}
        infos["_reward_terms"] = mask.copy()
        put("action_clipped", self._CLIP[act], int)
        if c0.is_semi_active:
            put("semi_active_refused", OUT[:, lay.o_refused])
            put("semi_active_removed", OUT[:, lay.o_removed])
        put("t", (self._CLOCK[act, 0] - self._CLOCK[act, 2]) * c0.physics_dt)
        if ended.any():
            arr = np.full(self.num_envs, "", dtype=object)
            arr[act] = np.array(("", *TERMINATIONS), dtype=object)[code]
            infos["termination"] = arr
            infos["_termination"] = arr != ""
        done = act[ended | trunc[act]]
        if done.size:  # the episode summaries of the cars whose episode ends now
            for i in done:
                infos = self._add_info(infos, {"episode_metrics":
                                               self.cars[i].episode_metrics()}, i)


def _masked(n, act, values):
    out = np.zeros(n)
    out[act] = values
    return out
