"""One environment class for the whole family, configured by :data:`ENV_SPECS`."""

from __future__ import annotations

import functools
import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from scipy.linalg import expm

from ..physics.actuators import MRDamper
from ..physics.iso2631 import weighting_statespace
from ..physics.loads import LoadScenario
from ..physics.metrics import static_tire_loads
from ..physics.model import build_linear_model, mechanics
from ._kernels import car_step, constants, layout, n_out, padded
from .observations import preset_signals, scale_of
from .rewards import RewardWeights
from .roads import RoadStream, parse_road
from .specs import ENV_SPECS

#: observation bound in scaled units: signals are divided by physical scales of their
#: normal range, so only a blow-up gets near it (and a bump-stop hit ends the episode first)
OBS_BOUND = 1000.0


class SuspensionEnv(gym.Env):
    """Vehicle suspension control on a randomised, uncertain linear plant.

    ## Description

    A quarter, half or full car (``suspension_env.physics``) with one actuator per
    corner drives over a road.  The plant is the linear model of force and moment
    balance (``env.unwrapped.linear_model()``), simulated exactly: plant, actuator and
    an ISO 2631-1 Wk filter are discretised together by zero-order hold at
    ``physics_dt`` and stepped ``control_dt / physics_dt`` times per action, with the
    road sampled at the physics rate.  Every episode draws the uncertain parameters
    of the paper's uncertainty set (``randomize=True``).

    | id | plant and actuator | parameter set |
    |---|---|---|
    | ``QuarterCarMR-v0`` | quarter car, MR damper | ``quarter_mr`` (seed 000 front corner) |
    | ``QuarterCarMotor-v0`` | seed 001 quarter car, motor ball screw | ``seed001_quarter_motor`` |
    | ``QuarterCarSharp-v0`` | seed 002 Example 1, Sharp actuator | ``seed002_quarter_sharp`` |
    | ``HalfCarMR-v0`` | seed 000 half car, 2 MR dampers | ``seed000_halfcar_mr`` |
    | ``HalfCarSharp-v0`` | seed 002 bounce/pitch half car | ``seed002_halfcar_sharp`` |
    | ``FullCarSharp-v0`` | seed 002 full car, 4 Sharp actuators | ``seed002_fullcar_sharp`` |
    | ``FullCarMR-v0`` | full car, 4 MR dampers | ``fullcar_mr`` |

    ## Action Space

    ``Box(-1, 1, (n,), float32)``, one entry per actuator (wheel order FL, FR, RL, RR;
    half car front, rear), mapped linearly to the physical command: desired damper force
    ``a * f_max`` [N] (MR), voltage ``a * v_max`` [V] (motor), extension ``a * e_max`` [m]
    (Sharp).  Out-of-range entries are clipped and counted in ``info["action_clipped"]``;
    a NaN or infinite action raises ``ValueError``.  MR dampers are semi-active inside the
    env: at every physics step the command is projected onto what a damper can do
    (``MRDamper.project_command``) and a lagged force that would push is dropped
    (``MRDamper.delivered_force``), so the delivered force never injects power.

    ## Observation Space

    ``Box(-1000, 1000, (m,), float32)``: the signals of ``observation`` divided by the
    physical scales of ``env.unwrapped.observation_scale`` (names in
    ``env.unwrapped.observation_names``).  Presets: ``"sensors"`` (default: body
    accelerations, body vertical velocity above each corner, strut deflections and
    their rates, actuator state) and ``"full_state"``; or a list of the linear model's
    output names.  ``preview = k`` appends the road height ``k`` control steps ahead of
    the front wheel(s) (``preview_1..k``; full cars ``preview_l*``, ``preview_r*``).
    ``sensor_noise = s`` adds Gaussian noise of ``s`` times each signal's scale.

    ## Rewards

    ``-sum_k w_k term_k`` with the terms of :class:`RewardWeights` (comfort: Wk-weighted
    heave acceleration; pitch; roll; travel beyond the working space; dynamic tyre load;
    actuator effort), evaluated at the end of each control step and reported in
    ``info["reward_terms"]``.

    ## Starting State

    The static equilibrium (all deviations zero), at the start of the road.

    ## Episode End

    ``terminated`` when a strut deflection exceeds the bump stop (1.5 x the working
    space: the linear model no longer holds) or the state stops being finite, with
    ``info["termination"]`` saying which; ``truncated`` by the registered time limit
    (1000 steps = 10 s at the default ``control_dt``) or at ``episode_seconds``.

    ## Arguments

    ``road`` (``"iso:C"``, ``"iso:A".."iso:H"``, ``"bump"``, ``"sine:<Hz>"``, ``"chirp"``,
    ``"step"``, ``"pothole"``, ``"flat"`` or a physics-layer ``Profile``/``RoadInput``),
    ``speed`` [m/s], ``load`` (a :class:`~suspension_env.physics.loads.LoadScenario`),
    ``randomize``, ``control_dt`` [s], ``physics_dt`` [s], ``observation``,
    ``sensor_noise``, ``preview``, ``reward_weights`` (dict or :class:`RewardWeights`),
    ``episode_seconds``.  ``reset(options=...)`` takes ``"params"`` (pin parameters by
    field name), ``"road"`` and ``"load"``.

    ## Rendering

    ``render_mode="rgb_array"``: a side view of body, struts and wheels over the road just
    driven (and for full cars a rear view), vertical motion drawn 5x; works with
    gymnasium's ``RecordVideo``; no display needed.

    ## Version History

    * v0: initial release.

    Example::

        import gymnasium as gym
        import suspension_env  # registers the ids
        env = gym.make("HalfCarMR-v0", road="iso:C", speed=20.0)
        obs, info = env.reset(seed=0, options={"params": {"M": 600, "I": 1100}})
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}  # noqa: RUF012 (gym API)

    def __init__(self, env_id: str = "HalfCarMR-v0", *, road=None, speed: float | None = None,
                 load: LoadScenario | None = None, randomize: bool = True,
                 control_dt: float = 0.01, physics_dt: float = 0.001,
                 observation="sensors", sensor_noise: float = 0.0, preview: int = 0,
                 reward_weights=None, episode_seconds: float = 10.0,
                 render_mode: str | None = None):
        if env_id not in ENV_SPECS:
            raise ValueError(f"unknown env_id {env_id!r}; registered: {sorted(ENV_SPECS)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not supported (supported: "
                             f"{self.metadata['render_modes']})")
        self.render_mode = render_mode
        self.spec_row = spec = ENV_SPECS[env_id]
        self.pset = spec.pset
        self.actuator = self.pset.actuator
        self._road_spec = parse_road(spec.road if road is None else road)
        self.speed = _positive("speed", spec.speed if speed is None else speed, allow_zero=True)
        self._check_road_speed(self._road_spec)
        self._load = _check_load(load)
        if not isinstance(randomize, bool):
            raise ValueError(f"randomize must be True or False, got {randomize!r}")
        self.randomize = randomize
        self.control_dt = _positive("control_dt", control_dt)
        self.physics_dt = _positive("physics_dt", physics_dt)
        ratio = self.control_dt / self.physics_dt
        self.substeps = int(round(ratio))
        if self.substeps < 1 or abs(ratio - self.substeps) > 1e-9 * ratio:
            raise ValueError(f"control_dt ({control_dt}) must be an integer multiple of "
                             f"physics_dt ({physics_dt})")
        self.sensor_noise = _positive("sensor_noise", sensor_noise, allow_zero=True)
        if int(preview) != preview or preview < 0:
            raise ValueError(f"preview must be an integer >= 0, got {preview!r}")
        self.preview = int(preview)
        self.reward_weights = RewardWeights.from_any(reward_weights)
        self._weights = self.reward_weights.as_dict()
        self.episode_seconds = _positive("episode_seconds", episode_seconds)
        self.working_space = self.pset.working_space or spec.working_space
        self._bump_stop = 1.5 * self.working_space

        nominal = self.pset.linear_model()
        self._outputs = nominal.outputs
        self._n = sum(1 for s in nominal.inputs if s.startswith("zr"))
        self._body = tuple(d for d in ("z", "pitch", "roll") if d in nominal.outputs)
        self._act_states = tuple(nominal.states[2 * (len(self._body) + self._n):])
        self._loads_in = tuple(nominal.inputs[2 * self._n:])
        self._check_load_channels(self._load)
        self._full_tracks = "roll" in self._body
        self._obs_signals = self._resolve_observation(observation)
        self.observation_names = tuple(self._obs_signals + self._preview_names())
        lim = self.actuator.command_limit(self.pset.actuator_params)
        act_scales = self._actuator_scales(lim)
        self.observation_scale = np.array(
            [scale_of(s, self.working_space, act_scales) for s in self.observation_names])
        self._fa_scale = act_scales["force"]
        self.action_space = spaces.Box(-1.0, 1.0, (self._n,), np.float32)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND,
                                            (len(self.observation_names),), np.float32)
        self._root = None
        self._L = None
        self._nominal_values = self.pset.values()

    # ------------------------------------------------------------------ public API
    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.control_dt

    def linear_model(self, params=None):
        """Continuous-time ``control.StateSpace`` of plant + actuator for ``params``
        (field-name dict; default nominal), with named signals in physical units."""
        return self.pset.statespace(params)

    def render(self):
        """``rgb_array``: side view (and for full cars a rear view), ``(360, W, 3)`` uint8."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode="
                            "'rgb_array' to the constructor")
            return None
        from .render import render
        return render(self)

    def road_signal(self) -> tuple[np.ndarray, np.ndarray]:
        """``(t, zr)``: the episode's road height under each wheel, ``(n_wheels, N)``, at
        the physics rate, for the whole episode (a single env's; the cars of the vector
        env release the road they have driven)."""
        r, _ = self._road.rows(0, self._n_phys + 1)
        t = np.arange(self._n_phys + 1) * self.physics_dt
        return t, r[: self._n_phys + 1, :self._n].T.copy()

    def input_signal(self) -> np.ndarray:
        """``(n_wheels + n_loads, N)``: road heights and body loads at the physics rate."""
        r, _ = self._inputs(0, self._n_phys + 1)
        return r.T.copy()

    def corner_params(self) -> list[dict[str, float]]:
        """The corner plants (vertices) of the parameter set's uncertainty box."""
        return self.pset.corners()

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = set(options) - {"params", "road", "load"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: "
                             "'params', 'road', 'load'")
        if seed is not None or self._root is None:
            self._root = np.random.SeedSequence(int(self.np_random.integers(0, 2**63)))
        # three children per episode: parameter, road and noise streams; episode k does
        # not depend on how many random numbers the earlier ones used
        ss_params, ss_road, ss_noise = self._root.spawn(3)
        # (the noise generator only where there is noise: seeding one costs ~10 us)
        self._noise_rng = (np.random.Generator(np.random.PCG64(ss_noise))
                           if self.sensor_noise else None)
        values = (self.pset.sample(np.random.Generator(np.random.PCG64(ss_params)))
                  if self.randomize else {})
        pinned = options.get("params") or {}
        if not isinstance(pinned, dict):
            raise ValueError(f"options['params'] must be a dict, got {pinned!r}")
        values = {**values, **pinned}
        self.params = {**self._nominal_values, **values}
        if "road" in options:
            spec = parse_road(options["road"])
            self._check_road_speed(spec)
            self._road_spec = spec
        if "load" in options:  # validate before replacing: a bad option changes nothing
            self._check_load_channels(_check_load(options["load"]))
            self._load = options["load"]
        with _OneBlasThread():
            self._build(values)
        self._road = RoadStream(self._road_spec, self._plant, self.speed, self.physics_dt,
                                np.random.Generator(np.random.PCG64(ss_road)), self._load,
                                self._loads_in)
        self._n_phys = int(math.ceil(self.episode_seconds / self.physics_dt - 1e-9))
        self._x = np.zeros(self._Ad.shape[0])
        self._k = 0  # physics step index
        # at rest at the static equilibrium (x = 0, no command): y = D_r r_0, kept (like
        # a step's outputs) in _y for render()
        y = self._D[:, self._n:] @ self._inputs(0, 1)[0][0]
        self._y[:y.size] = y
        return self._observe(y), {"params": dict(self.params), "t": 0.0}

    def _build(self, values):
        """The episode's plant: parameters, linear model with the Wk filter appended,
        exact ZOH at ``physics_dt`` and the kernel's packed matrices (``_P``)."""
        plant, act = self.pset.params(values)
        model = build_linear_model(plant, self.actuator, act, name=self.pset.name)
        self._plant, self._act_params = plant, act
        if self._L is None:
            self._init_structure(model)
        AB = self._discretise(model)  # x_j+1 = [Ad, Bd] [x_j; u; r_j]
        self._Ad, self._Bd = AB[:, :self._nx], AB[:, self._nx:]
        self._u_lim = self.actuator.command_limit(act)
        if values.keys() & self._tyre_fields:
            mech = mechanics(plant)
            kt, ct = mech.kt, mech.ct
        else:
            kt, ct = self._kt_ct
        # the kernel's data (see _kernels): MT = M.T, with for MR dampers
        # [x_j+1; v_j+1] = M [x_j; u_j; r_j; r_j+1], M = [[AB, 0], [Cv AB, Dvr]]
        # (v the strut velocities; the damper command has no direct term in them)
        nx, n, nab = self._nx, self._n, AB.shape[1]
        P = np.zeros(self._P_size)  # (zeros: the padding, see _kernels.padded)
        nz, nm = self._MT_shape
        MT = P[:nz * nm].reshape(nz, nm)
        MT[:nab, :nx] = AB.T
        if self._is_mr:
            Cv, Dv = self._C[self._i_vel], self._D[self._i_vel]
            MT[:nab, nx:nx + n] = AB.T @ Cv.T
            MT[nab:, nx:nx + n] = Dv[:, n:].T
        o = nz * nm
        ny, nyp = self._C.shape[0], self._ny_pad
        P[o:o + nx * nyp].reshape(nx, nyp)[:, :ny] = self._C.T
        o += nx * nyp
        P[o:o + (nab - nx) * nyp].reshape(nab - nx, nyp)[:, :ny] = self._D.T
        o += (nab - nx) * nyp
        P[o] = self._u_lim
        P[o + 1:o + 1 + n] = kt
        P[o + 1 + n:o + 1 + 2 * n] = ct
        P[o + 1 + 2 * n:] = static_tire_loads(plant)
        self._P = P

    def _discretise(self, model) -> np.ndarray:
        """``[Ad, Bd]`` by exact ZOH of the plant with the ISO 2631-1 Wk filter on
        ``z_acc`` appended (output ``z_acc_wk``, then an exact linear output of the
        discretised model; the filter's states follow the plant's).  The augmented
        matrices are written into buffers kept across episodes (the Wk blocks are
        constant); sets ``_C``, ``_D`` of the augmented model."""
        n, m = model.A.shape[0], self._wk_order
        nx = n + m
        dt = self.physics_dt
        i = self._i_zacc
        cz, dz = model.C[i], model.D[i]
        blk, C, D, bw_dt, dw = self._bufs
        np.multiply(model.A, dt, out=blk[:n, :n])
        np.multiply.outer(bw_dt, cz, out=blk[n:nx, :n])
        np.multiply(model.B, dt, out=blk[:n, nx:])
        np.multiply.outer(bw_dt, dz, out=blk[n:nx, nx:])
        ny = model.C.shape[0]
        C[:ny, :n] = model.C
        np.multiply(cz, dw, out=C[ny, :n])
        D[:ny] = model.D
        np.multiply(dz, dw, out=D[ny])
        self._C, self._D = C, D
        return expm(blk)[:nx]

    def _init_structure(self, model):
        """What every episode shares: signal names and indices of the plant + Wk model
        (:meth:`_discretise`), its buffers, the kernel's layout and constants."""
        Aw, Bw, Cw, Dw = weighting_statespace("Wk")
        self._wk_order = m = Aw.shape[0]
        nx_p, nu = model.A.shape[0], model.B.shape[1]
        #: names of the augmented model's signals (the info keys) and states
        self.signal_names = _wk_names(model.outputs, 0)
        self.state_names = _wk_names(model.states, m)
        idx = {s: i for i, s in enumerate(self.signal_names)}
        n = self._n
        self._i_zacc = idx["z_acc"]
        self._nx = nx = nx_p + m
        nr = nu - n
        ny = len(self.signal_names)
        dt = self.physics_dt
        blk = np.zeros((nx + nu, nx + nu))
        blk[nx_p:nx, nx_p:nx] = Aw * dt
        C = np.zeros((ny, nx))
        C[-1, nx_p:] = Cw[0]
        self._bufs = (blk, C, np.empty((ny, nu)), Bw[:, 0] * dt, Dw[0, 0])
        self._i_obs = [idx[s] for s in self._obs_signals]
        self._i_defl = [idx[f"defl{i + 1}"] for i in range(n)]
        self._i_vel = [idx[f"defl{i + 1}_vel"] for i in range(n)]
        self._i_fa = [idx[f"Fa{i + 1}"] for i in range(n)]
        # the delivered forces are consecutive outputs (Fa1..Fan): one slice
        self._fa_slice = slice(self._i_fa[0], self._i_fa[-1] + 1)
        if self._i_fa != list(range(self._i_fa[0], self._i_fa[-1] + 1)):
            raise AssertionError("the model's Fa outputs must be consecutive")
        self._i_tire = [idx[f"tire{i + 1}"] for i in range(n)]
        self._i_zu_vel = [idx[f"zu{i + 1}_vel"] for i in range(n)]
        self._i_wk = idx["z_acc_wk"]
        self._i_rot_named = [(d, idx[f"{d}_acc"]) for d in ("pitch", "roll") if d in self._body]
        self._is_mr = isinstance(self.actuator, MRDamper)
        if self._is_mr:
            self._i_F = np.array([model.states.index(f"F{i + 1}") for i in range(n)])
            if model.D[self._i_vel][:, :n].any():
                raise AssertionError("strut velocities must not depend on the command")
            self._MT_shape = (nx + n + 2 * nr, padded(nx + n))
        else:
            self._i_F = []
            self._MT_shape = (nx + n + nr, padded(nx))
        self._ny_pad = padded(ny)
        self._P_size = (self._MT_shape[0] * self._MT_shape[1] + (nx + n + nr) * self._ny_pad
                        + 1 + 3 * n)
        rot = [d for d, _ in self._i_rot_named]
        self._L = layout(nx, n, nr, ny, self._is_mr, self._i_wk, self._i_F, self._i_vel,
                         self._i_defl, self._i_tire, self._i_zu_vel, self._i_fa,
                         [i for _, i in self._i_rot_named], self._i_obs)
        self._K = constants(self.working_space, self._fa_scale, self._weights, rot,
                            self.observation_scale[:len(self._i_obs)])
        self.reward_term_names = ("comfort", "travel", "tire", "effort", *rot)
        self._out = np.empty(n_out(self._L))
        self._y = np.empty(self._ny_pad)  # (the model's outputs, then padding)
        self._tyre_fields = {f for f in self._nominal_values if f.startswith(("kt", "ct"))}
        mech = mechanics(self.pset.plant)
        self._kt_ct = (mech.kt.copy(), mech.ct.copy())

    def _inputs(self, k0: int, k1: int) -> tuple[np.ndarray, np.ndarray]:
        """Road + load input rows ``r = [zr, w]`` for physics steps ``k0..k1-1`` and the
        road velocities there."""
        return self._road.rows(k0, k1)

    # ------------------------------------------------------------------ step
    def step(self, action):
        a = np.ascontiguousarray(action, dtype=float)
        if a.shape != (self._n,):
            raise ValueError(f"action must have shape ({self._n},), got {a.shape}")
        S, k = self.substeps, self._k
        road = self._road
        if k + S + 1 > road._k_end:
            road._generate(k + S + 1)
        y, out, held = self._y, self._out, np.empty(self._n)
        clipped = car_step(self._x, a, road._R._buf, road._vel._buf, k - road.offset, S,
                           self._P, self._L, self._K, y, held, out)
        if clipped < 0:  # (the kernel checks before it changes anything)
            raise ValueError(f"action contains NaN or inf: {action!r}")
        self._k = k + S
        nt = len(self.reward_term_names)
        ol = out[:2 + nt].tolist()
        reward, max_defl = ol[0], ol[1]
        yl = y[:self._C.shape[0]].tolist()
        terminated, why = False, None
        if max_defl != max_defl:  # the kernel's flag: some output is not finite
            terminated, why = True, "numerical_blowup"
        elif max_defl > self._bump_stop:
            terminated, why = True, "bump_stop"
        truncated = self._k + S > self._n_phys and not terminated
        info = dict(zip(self.signal_names, yl))
        info.update(reward_terms=dict(zip(self.reward_term_names, ol[2:])),
                    action_clipped=clipped, t=self._k * self.physics_dt,
                    params=dict(self.params), actuator_force=y[self._fa_slice].copy())
        if why:
            info["termination"] = why
        if self.preview or self.sensor_noise:
            return self._observe(y), reward, terminated, truncated, info
        return out[2 + nt:].astype(np.float32), reward, terminated, truncated, info

    def _observe(self, y, k_now: int | None = None):
        """The observation from the outputs ``y`` at physics step ``k_now`` (default
        now), with preview and sensor noise (without them the kernel computes it)."""
        vals = y[self._i_obs]
        if self.preview:
            vals = np.concatenate([vals, self._preview_values(k_now)])
        obs = vals / self.observation_scale
        if self.sensor_noise:
            obs = obs + self.sensor_noise * self._noise_rng.standard_normal(obs.size)
        return obs.astype(np.float32)

    def _preview_values(self, k_now: int | None = None):
        k_now = self._k if k_now is None else k_now
        k = k_now + self.substeps * np.arange(1, self.preview + 1)
        zr, _ = self._road.rows(k_now, int(k[-1]) + 1)  # (loads in the columns after the
        fronts = [0, 1] if self._full_tracks else [0]  # wheels)
        return np.concatenate([zr[k - k_now, i] for i in fronts])

    # ------------------------------------------------------------------ helpers
    def _resolve_observation(self, observation) -> list[str]:
        if isinstance(observation, str):
            return preset_signals(observation, self._outputs, self._body, self._n,
                                  self._act_states)
        try:
            names = list(observation)
        except TypeError:
            raise ValueError(f"observation must be a preset name or a list of signal names, "
                             f"got {observation!r}") from None
        bad = [s for s in names if not isinstance(s, str) or (s not in self._outputs
               and s != "z_acc_wk")]
        if bad or not names:
            raise ValueError(f"unknown observation signal(s) {bad}; available: "
                             f"{list(self._outputs) + ['z_acc_wk']}")
        return names

    def _check_road_speed(self, spec):
        if self.speed == 0 and spec.kind in ("bump", "sine", "chirp", "step", "pothole"):
            raise ValueError(f"road {spec.label!r} needs speed > 0 m/s (at speed 0 only "
                             f"'flat', 'iso:*' (then flat) or a given RoadInput make sense)")

    def _check_load_channels(self, load):
        if load is not None:
            missing = [c for c in load.channels if c not in self._loads_in]
            if missing:
                raise ValueError(f"load {load.name!r} acts on {missing}, which "
                                 f"{self.spec_row.env_id} does not have (its load inputs: "
                                 f"{list(self._loads_in)})")

    def _preview_names(self) -> list[str]:
        if not self.preview:
            return []
        if self._full_tracks:
            return ([f"preview_l{k}" for k in range(1, self.preview + 1)]
                    + [f"preview_r{k}" for k in range(1, self.preview + 1)])
        return [f"preview_{k}" for k in range(1, self.preview + 1)]

    def _actuator_scales(self, lim: float) -> dict[str, float]:
        p = self.pset.actuator_params
        kind = self.actuator.kind
        if kind == "motor":
            force = p.Phi * p.K_mc * p.v_max
        elif kind == "sharp":
            force = float(max(self.pset.plant.as_dict().get(k, 0.0)
                              for k in ("ks", "k_f", "k_r"))) * p.e_max
        else:
            force = lim
        return {"force": force, "current": getattr(p, "K_mc", 1.0) * getattr(p, "v_max", 1.0),
                "extension": getattr(p, "e_max", 1.0),
                "extension_rate": getattr(p, "e_max", 1.0) * getattr(p, "wn", 1.0)}


@functools.lru_cache(maxsize=64)
def _wk_names(names: tuple[str, ...], m: int) -> tuple[str, ...]:
    """``names`` with the Wk filter's ``m`` states (or, ``m = 0``, its output) appended."""
    return names + (tuple(f"wk{j + 1}" for j in range(m)) if m else ("z_acc_wk",))


class _OneBlasThread:
    """Context: BLAS/LAPACK on one thread.  A parameter draw is a few dozen products and
    one ``expm`` of ~25 x 25 matrices; with numpy's and scipy's OpenBLAS pools starting
    worker threads on a 2-core machine, ``reset()`` took ~1.5x as long (measured with
    ``benchmarks/bench_envs.py``).  The libraries are found once by threadpoolctl; the
    context then costs two ctypes calls per library, and restores what it found."""

    _libs = None

    def __enter__(self):
        if _OneBlasThread._libs is None:
            from threadpoolctl import ThreadpoolController
            _OneBlasThread._libs = [c for c in ThreadpoolController().lib_controllers
                                    if c.user_api == "blas"]
        self._saved = [(c, c.get_num_threads()) for c in self._libs]
        for c, k in self._saved:
            if k != 1:
                c.set_num_threads(1)
        return self

    def __exit__(self, *exc):
        for c, k in self._saved:
            if k != 1:
                c.set_num_threads(k)
        return False


def _positive(name, value, allow_zero=False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        need = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {need}, got {value!r}")
    return v


def _check_load(load):
    if load is not None and not isinstance(load, LoadScenario):
        raise ValueError(f"load must be None or a LoadScenario, got {load!r}")
    return load
