"""One simulated car: the plain simulation object behind every env of the family.

:class:`CarSimulation` is the car's physics: what a car of one configuration (env id
and :class:`~suspension_env.envs.config.EnvConfig`) shares across episodes (signal
names, the compiled kernel's layout and constants) and, per episode, its parameter
draw, discretised plant, state, road stream and clock, with named signal accessors
(:attr:`outputs`, :attr:`state`).  What the policy sees and is paid (observation,
reward terms, termination, episode metrics) is its :attr:`task`
(:class:`~suspension_env.envs.task.Task`).  It imports no gymnasium: the
single env (:class:`~suspension_env.envs.core.SuspensionEnv`) wraps one, the vector env
(:class:`~suspension_env.envs.vector.SuspensionVectorEnv`) steps many in one compiled
call, the SB3 adapter and the renderer read them.  Everything they use is public here
and documented; nothing outside reads a car's private attributes.

A car's numeric state lives in a few arrays (:attr:`x`, :attr:`y`, :attr:`packed`,
:attr:`out`, :attr:`acc`, :attr:`clock`).  A single car owns them; the vector env
allocates them as rows of its batch arrays and hands each car its rows
(:meth:`bind`), so a car reset writes straight into the batch and a batched step
advances every car without copies.

Units: SI throughout (``docs/conventions.md``); the observation is scaled (divided by
:attr:`observation_scale`), everything in ``info`` is physical.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ..physics.actuators import MRDamper
from ..physics.iso2631 import weighting_statespace
from ..physics.loads import LoadDraw, LoadScenario
from ..physics.metrics import static_tire_loads
from ..physics.model import build_linear_model, mechanics
from ..physics.params import PlantParams
from ..physics.road import ISO_LR_COHERENCE, SHAPING_FILTER_N00, Profile, RoadInput
from ..validation import is_real_number
from ._expm import steady_state, transition_power, zoh_transition
from ._kernels import car_run_in, car_step, pack_run_in, pack_step
from .config import EnvConfig, check_speed
from .layout import build_layout, kernel_layout, kernel_record, padded
from .rewards import RewardWeights, road_excitation
from .roads import (
    RoadSpec,
    RoadStream,
    check_covers,
    make_road,
    parse_road,
    parse_roads,
)
from .specs import ENV_SPECS
from .task import OBS_BOUND, Task

if TYPE_CHECKING:
    import control as ct

#: default run-in on a random road, in time constants of the slowest mode of the nominal
#: plant + Wk filter (lightly damped MR cars: ~8 s; Sharp and motor cars: ~2 s).  Two
#: were thought enough (a first-order mode's variance from rest within exp(-4) = 1.8 %
#: of its stationary value), but the MR half and full cars then started with their
#: pitch rate ~5 % r.m.s. low over 4000 starts (4-5 standard errors); after four the
#: start's r.m.s. of every output agrees with the spectral prediction (tested)
RUN_IN_TIME_CONSTANTS = 4.0
#: the run-in's last control steps are simulated at ``physics_dt`` like the episode
#: (and the remainder of the coarse part's division by :data:`RUN_IN_COARSE_STEPS`);
#: the ones before them take one exact ZOH step of :data:`RUN_IN_COARSE_STEPS` control
#: steps each, on the road sampled exactly where those steps read it
#: (``RoadStream.coarse_rows``).  That settles the slow body modes at a few products per
#: coarse step, and the last steps at the physics rate settle the fast ones (wheel hop,
#: tire, actuator lag, the Wk filter) on the full-rate road (0.3 s: with 0.15 s the Sharp
#: and motor cars started with body velocity and strut travel ~4 % r.m.s. high over 6000
#: starts, 4-5 standard errors)
RUN_IN_FINE_STEPS = 30
#: control steps per step of the run-in's coarse part (:data:`RUN_IN_FINE_STEPS`)
RUN_IN_COARSE_STEPS = 5
#: coarse steps of the run-in's road generated at a time (``RoadStream.coarse_rows``):
#: the memory a reset needs stays bounded whatever ``run_in_seconds``
RUN_IN_CHUNK_STEPS = 1024
#: the children of an episode's seed (:meth:`CarSimulation.reseed`): the parameter draw,
#: the road, the sensor noise, the draw of the episode's road and speed (a fourth child,
#: so that the first three streams are those of a car with one road and speed) and a
#: ``LoadDraw``'s loads (a fifth, so that drawing loads changes none of the others)
PARAMS_STREAM, ROAD_STREAM, NOISE_STREAM, DRAW_STREAM, LOAD_STREAM = range(5)
RESET_OPTIONS = ("params", "road", "speed", "load")
#: the car's state arrays, in :meth:`CarSimulation.bind`'s order
BOUND_ARRAYS = ("x", "y", "packed", "out", "acc", "clock", "held")
RELEASE_EVERY = 1024  #: physics steps between releases of the driven road


class CarSimulation:
    """One car of an env id with a configuration (``config``, an
    :class:`~suspension_env.envs.config.EnvConfig`; default: all defaults); what needs
    the car to check (the road against the speed and physics rate, ``semi_active`` on
    an MR car, a tabulated road's extent) raises ``ValueError`` naming what was wrong.

    Fixed by the configuration (available right after construction): ``config``,
    ``env_id``, ``parameter_set``, ``actuator``, ``n_actuators``, ``speed_range``,
    ``road_set``, ``control_dt``, ``physics_dt``, ``substeps``, ``episode_steps``,
    ``working_space``, ``bump_stop``, ``signal_names``, ``state_names``, ``task`` (and
    through it ``reward_term_names``, ``reward_weights``, ``observation_names``,
    ``observation_scale``, ``force_scale``), ``nominal_params``, ``is_semi_active``,
    ``layout``, ``index`` and ``constants`` (the kernel's).

    Per episode (after :meth:`start`): ``speed`` and ``road_label`` (drawn from the
    range and the set, or pinned), ``params``, ``plant``, ``actuator_params``,
    ``command_limit``, ``road``, ``x`` (the augmented state: the linear model's states,
    then the Wk filter's), ``y`` (outputs of the last step, in ``signal_names`` order),
    ``packed`` (the kernel's matrices), ``clock = [physics step k, control steps done,
    physics step of the episode's start]`` (the steps before it are the run-in).
    """

    def __init__(self, env_id: str = "HalfCarMR-v0", config: EnvConfig | None = None):
        if not isinstance(env_id, str) or env_id not in ENV_SPECS:
            raise ValueError(f"unknown env_id {env_id!r}; registered: {sorted(ENV_SPECS)}")
        config = EnvConfig() if config is None else config
        if not isinstance(config, EnvConfig):
            raise TypeError(f"config must be an EnvConfig, got {config!r}")
        #: the configuration (:class:`~suspension_env.envs.config.EnvConfig`)
        self.config = config
        self.env_id = env_id
        spec = ENV_SPECS[env_id]
        self.parameter_set = pset = spec.pset
        self.actuator = pset.actuator
        self.control_dt, self.physics_dt = config.control_dt, config.physics_dt
        self.substeps = config.substeps
        speed = spec.speed if config.speed is None else config.speed
        #: the speeds an episode draws from, ``(low, high)`` [m/s] (equal: one speed)
        self.speed_range = tuple(speed) if isinstance(speed, tuple) else (speed, speed)
        #: the episode's speed [m/s] (before the first reset: the middle of the range)
        self.speed = 0.5 * (self.speed_range[0] + self.speed_range[1])
        #: the roads an episode draws from (:class:`~suspension_env.envs.roads.RoadSpec`)
        self.road_set = tuple(self.check_road(r) for r in parse_roads(
            spec.road if config.road is None else config.road))
        self._road_spec = self.road_set[0]
        #: physics steps of road behind the car kept for drawing it (``render``)
        self.render_rows = self._render_rows(self.speed)
        self.randomize = config.randomize
        self.record_road = config.record_road
        self.sensor_noise = config.sensor_noise
        self.preview = config.preview
        self.episode_steps = config.episode_steps
        self.reward_scaling = config.reward_scaling
        self.reward_scaling_floor = config.reward_scaling_floor
        self.termination_penalty = config.termination_penalty
        #: the factor of this episode's reward (``reward_scaling``; 1 without)
        self.reward_gain = 1.0
        self._run_in_given = config.run_in_steps
        self.working_space = pset.working_space or spec.working_space
        self.bump_stop = 1.5 * self.working_space  #: strut travel that ends an episode [m]
        self.nominal_params = pset.values()
        if not config.semi_active and not isinstance(self.actuator, MRDamper):
            raise ValueError(f"semi_active=False applies to the MR envs, not {env_id}")
        #: MR dampers held to the semi-active constraint; ``semi_active=False`` makes the
        #: MR env's actuator an active force source with the damper's lag (the "ideal
        #: actuator" comparison of seed 000's controllers), still bounded by ``f_max``
        self.is_semi_active = isinstance(self.actuator, MRDamper) and config.semi_active
        observation, load = config.observation, config.load

        model = pset.linear_model()
        self.n_actuators = n = sum(1 for s in model.inputs if s.startswith("zr"))
        self.body_dofs = tuple(d for d in ("z", "pitch", "roll") if d in model.outputs)
        self._loads_in = tuple(model.inputs[2 * n:])
        #: the configuration's loads: a ``LoadDraw`` (drawn per episode), a
        #: ``LoadScenario`` (every episode's) or None; ``_load`` is the episode's
        self._load_config = load if isinstance(load, LoadDraw) else self.check_load(load)
        self._load = None if isinstance(load, LoadDraw) else self._load_config
        self._full_tracks = "roll" in self.body_dofs
        lim = self.actuator.command_limit(pset.actuator_params)
        #: the signals in ``info`` (the linear model's outputs, then ``z_acc_wk``)
        self.signal_names = _wk_names(model.outputs)
        #: the task: observation, reward terms, termination, episode metrics
        #: (:class:`~suspension_env.envs.task.Task`)
        self.task = Task(observation, self.signal_names, model.states,
                         self.body_dofs, n, self.preview, self.sensor_noise,
                         config.reward_weights, self.working_space, self.bump_stop,
                         self._actuator_scales(lim))
        self._init_structure(model)
        lay = self.layout
        # the run-in's transitions [Ad, Br].T (pack_run_in): its coarse and its fine step
        self._run_in_coarse_T = np.zeros((lay.nx + lay.nr, padded(lay.nx)))
        self._run_in_fine_T = np.zeros((lay.nx + lay.nr, padded(lay.nx)))
        # per-episode state: own arrays until bind() hands rows of a batch
        self.bind(np.zeros(self._nx), np.zeros(lay.ny), np.zeros(lay.p_size),
                  np.zeros(lay.o_size), np.zeros(lay.a_size), np.zeros(3, np.int64),
                  np.zeros(n))
        self.params = None  #: parameter values of the episode (None before the first)
        self.plant = pset.plant
        self.actuator_params = pset.actuator_params
        self.command_limit = np.full(n, float(lim))  #: per actuator, physical units
        self.road = None  #: the episode's :class:`~suspension_env.envs.roads.RoadStream`
        #: ``(R, V, max_chunk)`` of :meth:`bind_road` (None: the road stream's own buffers)
        self.road_buffers = None
        self._entropy = None
        self._episode = 0
        self._noise_rng = None
        for road in self.road_set:
            self.check_road_covers(road, self.plant, self.speed_range[1])

    # ------------------------------------------------------------------ the task's
    @property
    def observation_names(self) -> tuple[str, ...]:
        """The observation's entries (:attr:`task`)."""
        return self.task.observation_names

    @property
    def observation_scale(self) -> np.ndarray:
        """The scale each observation entry is divided by (:attr:`task`)."""
        return self.task.observation_scale

    @property
    def force_scale(self) -> float:
        """The force [N] the effort term and force observations scale by (:attr:`task`)."""
        return self.task.force_scale

    @property
    def reward_term_names(self) -> tuple[str, ...]:
        """The reward terms, in ``info["reward_terms"]`` order (:attr:`task`)."""
        return self.task.reward_term_names

    @property
    def reward_weights(self) -> RewardWeights:
        """The reward's weights (:attr:`task`; :meth:`set_reward_weights` changes them)."""
        return self.task.reward_weights

    # ------------------------------------------------------------------ arrays
    @property
    def kernel_layout(self) -> np.ndarray:
        """:attr:`layout` as the compiled kernels take it (``layout.kernel_layout``)."""
        return self._kernel_layout

    @property
    def kernel_record(self) -> np.ndarray:
        """:attr:`layout` as the vector env's parallel step takes it
        (``layout.kernel_record``)."""
        return self._kernel_record

    def bind(self, x: np.ndarray, y: np.ndarray, packed: np.ndarray, out: np.ndarray,
             acc: np.ndarray, clock: np.ndarray, held: np.ndarray) -> None:
        """Use the given arrays (rows of a vector env's batch) for this car's state: the
        augmented state, outputs, packed matrices, step outputs, running sums, int64 clock
        and held commands (:data:`BOUND_ARRAYS`)."""
        self.x, self.y, self.packed, self.out, self.acc, self.clock, self.held = (
            x, y, packed, out, acc, clock, held)

    def bind_road(self, R: np.ndarray, V: np.ndarray, max_chunk: int) -> None:
        """Have the road streams of this car's episodes write their rows into ``R``
        (input rows) and ``V`` (road velocities), ``max_chunk`` rows at most at a time
        (``RoadStream``'s ``buffers``): a vector env's road window of the car, which its
        compiled step reads in place.  The rows must hold :meth:`bound_road_rows`; the
        caller releases the driven road (``road.release``) before it asks for more.  A
        bound car keeps no road behind it for drawing (the road is still the one a
        single env draws: ``RoadStream.coarse_rows``' ``k_serve``) and cannot record the
        whole road (``record_road``: a ``ValueError``).  Binding an episode's car again
        (a copy's rows, equal to these) moves its stream to the new rows."""
        if self.record_road:
            raise ValueError("record_road=True keeps the whole episode's road, which a "
                             "vector env's road window cannot: record a single env")
        self.road_buffers = (R, V, int(max_chunk))
        if self.road is not None:
            self.road.rebind(R, V)

    def bound_road_rows(self, max_chunk: int) -> int:
        """Rows of a road window (:meth:`bind_road`) that serves every read of an
        episode: the run-in's fine part in one read (at most ``RUN_IN_FINE_STEPS +
        RUN_IN_COARSE_STEPS`` control steps), or a chunk after the control step and the
        preview's reach it keeps."""
        S = self.substeps
        return (max_chunk + (RUN_IN_FINE_STEPS + RUN_IN_COARSE_STEPS + self.preview + 1) * S
                + 1)

    def unbound_state(self) -> dict:
        """The car's attributes less the arrays :meth:`bind` sets: what a vector env's
        copy keeps of a car whose state arrays are rows of the batch (the copy holds
        those rows itself and binds the car to them, :meth:`from_unbound_state`)."""
        return {k: v for k, v in self.__dict__.items() if k not in BOUND_ARRAYS}

    @classmethod
    def from_unbound_state(cls, state: dict) -> CarSimulation:
        """A car from :meth:`unbound_state`; it has no state arrays until :meth:`bind`."""
        car = cls.__new__(cls)
        car.__dict__.update(state)
        return car

    @property
    def k(self) -> int:
        """Physics step of the car on its road, counted from the start of the run-in
        (the episode starts at step ``clock[2]``)."""
        return int(self.clock[0])

    @property
    def t(self) -> float:
        """Episode time [s] (0 at the start of the episode, after the run-in)."""
        return float(self.clock[0] - self.clock[2]) * self.physics_dt

    def run_in_steps(self, road: RoadSpec | None = None, speed: float | None = None) -> int:
        """Control steps of the run-in before an episode on the current road and speed
        (or on ``road``, a parsed :class:`~suspension_env.envs.roads.RoadSpec`, at
        ``speed``): ``run_in_seconds`` if given, else on a random (ISO) road at speed
        :data:`RUN_IN_TIME_CONSTANTS` time constants of the slowest mode, else 0.  Any
        length works in bounded memory (the run-in is streamed, :meth:`_run_in`)."""
        if self._run_in_given is not None:
            return self._run_in_given
        speed = self.speed if speed is None else speed
        if (road or self._road_spec).kind != "iso" or speed == 0:
            return 0
        return math.ceil(RUN_IN_TIME_CONSTANTS * self._slowest_tau / self.control_dt - 1e-9)

    @property
    def state(self) -> np.ndarray:
        """The state of ``linear_model()`` (its ``state_names`` order, physical units)."""
        return self.x[:self._nx_plant].copy()

    @property
    def outputs(self) -> dict[str, float]:
        """The outputs of the last step (or reset) by signal name, physical units."""
        return dict(zip(self.signal_names, self.y[:len(self.signal_names)].tolist()))

    @property
    def load_label(self) -> str:
        """The episode's body loads: the ``LoadScenario``'s name (a drawn one lists its
        events), ``"none"`` without loads."""
        return "none" if self._load is None else self._load.name

    @property
    def road_label(self) -> str:
        """The road of the current episode (or of the next, before the first), as a
        label: ``"iso:C"``, ``"bump"``, ``"sine:2"``, ... (``RoadSpec.label``)."""
        return self._road_spec.label

    @property
    def seeded(self) -> bool:
        """Whether the episode streams are seeded (:meth:`reseed`), as :meth:`start`
        needs."""
        return self._entropy is not None

    # ------------------------------------------------------------------ design
    def linear_model(self, params: Mapping[str, float] | None = None) -> ct.StateSpace:
        """Continuous-time ``control.StateSpace`` of plant + actuator for ``params``
        (field-name dict; default nominal), named signals, physical units."""
        return self.parameter_set.statespace(params)

    def action_to_command(self, action: npt.ArrayLike) -> np.ndarray:
        """The env's mapping of actions ``(..., n)`` to physical commands: clipped to
        ``[-1, 1]``, times :attr:`command_limit` (N, V or m by actuator)."""
        a = np.asarray(action, dtype=float)
        return np.clip(a, -1.0, 1.0) * self.command_limit

    def command_to_action(self, command: npt.ArrayLike) -> np.ndarray:
        """Inverse of :meth:`action_to_command` (not clipped: a command beyond the limit
        gives ``|a| > 1``, which the env clips and counts in ``info["action_clipped"]``)."""
        return np.asarray(command, dtype=float) / self.command_limit

    # ------------------------------------------------------------------ episodes
    def reseed(self, entropy: int) -> None:
        """Seed the episode streams: episode ``j`` after this uses the three children
        (parameters, road, noise) of ``SeedSequence(entropy, spawn_key=(j,))``, so that it
        does not depend on how long the earlier episodes were."""
        self._entropy = int(entropy)
        self._episode = 0

    def _stream(self, episode: int, child: int) -> np.random.Generator:
        """The generator of stream ``child`` of episode ``j = episode``: child ``child`` of
        ``SeedSequence(entropy, spawn_key=(j,))``, made directly as
        ``SeedSequence(entropy, spawn_key=(j, child))`` (what ``spawn`` gives it, without
        making the children a reset does not use: ~8 us each)."""
        return np.random.Generator(np.random.PCG64(np.random.SeedSequence(
            self._entropy, spawn_key=(episode, child))))

    def check_reset_options(self, options: Mapping[str, Any] | None) -> dict:
        """Validate ``reset`` options (``params``, ``road``, ``speed``, ``load``) without
        changing anything; returns what :meth:`start` takes."""
        if options is None or (isinstance(options, Mapping) and not options):
            return {"params": {}}  # (nothing to check: the constructor checked the rest)
        if not isinstance(options, Mapping):
            raise TypeError(f"reset options must be a dict, got {options!r}")
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: "
                             f"{list(RESET_OPTIONS)}")
        pinned = options.get("params") or {}
        if not isinstance(pinned, Mapping):
            raise TypeError(f"options['params'] must be a dict, got {pinned!r}")
        pinned = dict(pinned)
        for name, value in pinned.items():
            if not is_real_number(value):
                raise TypeError(f"parameter {name!r} must be a real number, got {value!r}")
        pinned = {k: float(v) for k, v in pinned.items()}
        plant, _ = self.parameter_set.params(pinned)  # unknown names, non-physical values
        self.parameter_set.check_plausible(pinned)  # outside the model's domain
        plan = {"params": pinned}
        if "speed" in options:
            speed = check_speed(options["speed"])
            if isinstance(speed, tuple):
                raise ValueError(f"options['speed'] pins one episode's speed, got {speed!r}")
            plan["speed"] = speed
        if "road" in options:
            plan["road"] = self.check_road(options["road"], plan.get("speed"))
        elif "speed" in options:
            for road in self.road_set:
                self.check_road(road, plan["speed"])
        if "load" in options:
            plan["load"] = self.check_load(options["load"])
        for road in [plan["road"]] if "road" in plan else self.road_set:
            self.check_road_covers(road, plant, plan.get("speed", self.speed_range[1]))
        return plan

    def last_road_step(self, run_in: int) -> int:
        """The last physics step whose road row an episode after a run-in of ``run_in``
        control steps reads: its last step's end, plus the preview's reach there."""
        return (run_in + self.episode_steps + self.preview) * self.substeps

    def check_road_covers(self, road: RoadSpec, plant: PlantParams, speed: float) -> None:
        """Refuse a tabulated road (a ``Tabulated`` track with ``outside="error"``) that
        does not cover every wheel's whole path over an episode of ``plant`` on
        ``road`` (a parsed road) at ``speed``: the run-in, the episode and the preview
        beyond its end, the rear wheels starting ``wheelbase`` behind the front axle's
        ``x = 0`` (:func:`~suspension_env.envs.roads.check_covers`; raises a
        ``ValueError`` naming the table's extent and the distance needed)."""
        if road.kind not in ("input", "profile"):
            return  # (the built-in roads are defined everywhere)
        run_in = self.run_in_steps(road, speed)
        x_end = speed * self.physics_dt * self.last_road_step(run_in)
        why = f"{speed:g} m/s for "
        if run_in:
            why += f"{run_in * self.control_dt:g} s of run-in and "
        why += f"{self.episode_steps * self.control_dt:g} s of episode"
        if self.preview:
            why += (f", plus a preview of {self.preview * self.control_dt * speed:g} m "
                    f"({self.preview} control step{'s' * (self.preview > 1)}) beyond "
                    f"its end")
        check_covers(make_road(road, plant, speed), x_end, why)

    def start(self, plan: dict | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (``plan`` from :meth:`check_reset_options`): draw the
        parameters, build the plant, start the road stream and put the car at the
        static equilibrium for the road heights and loads under it (velocities zero).
        On a random road the car then drives a run-in (:meth:`run_in_steps`, zero
        action) before the episode's clock starts, so that the episode begins in the
        passive car's stationary state on that road rather than at rest (from rest its
        vibration would take a few time constants of the body modes to build up: the
        first 0.3 s of a lightly damped MR car would carry a third of the comfort cost
        of the rest).  Returns ``(observation, info)``."""
        plan = self.check_reset_options(None) if plan is None else plan
        if self._entropy is None:
            raise RuntimeError("reseed() the car before its first episode")
        episode = self._episode  # (counted on once the start can no longer fail)
        values = (self.parameter_set.sample(self._stream(episode, PARAMS_STREAM))
                  if self.randomize else {})
        values.update(plan["params"])
        plant, act = self.parameter_set.params(values)  # (validated: raises before changes)
        # the episode's road and speed: drawn (both, always, so that pinning one does not
        # change the other's draw), then the pinned ones
        lo, hi = self.speed_range
        road_spec, speed = self.road_set[0], lo
        if len(self.road_set) > 1 or hi > lo:  # (a generator costs ~20 us: only if drawn)
            draw = self._stream(episode, DRAW_STREAM)
            road_spec = self.road_set[int(draw.integers(len(self.road_set)))]
            speed = float(draw.uniform(lo, hi))
        road_spec, speed = plan.get("road", road_spec), plan.get("speed", speed)
        self.check_road_covers(road_spec, plant, speed)  # (the episode's plant and length)
        # -- from here on the car changes
        self._episode += 1
        self._noise_rng = (self._stream(episode, NOISE_STREAM)
                           if self.sensor_noise else None)
        self.params = {**self.nominal_params, **values}
        self._road_spec, self.speed = road_spec, speed
        self.reward_gain = (1.0 / max(road_excitation(road_spec.road_class, speed),
                                      self.reward_scaling_floor)
                            if self.reward_scaling == "road" else 1.0)
        self.render_rows = self._render_rows(speed)
        if "load" in plan:  # (pinned for this episode)
            self._load = plan["load"]
        elif isinstance(self._load_config, LoadDraw):
            self._load = self._load_config.draw(self._stream(episode, LOAD_STREAM),
                                                self._loads_in, plant.body_mass)
        else:
            self._load = self._load_config
        run_in = self.run_in_steps()
        S = self.substeps
        coarse = (run_in - min(run_in, RUN_IN_FINE_STEPS)) // RUN_IN_COARSE_STEPS
        every = RUN_IN_COARSE_STEPS * S  # physics steps per coarse step
        k_fine = coarse * every  # where the run-in's fine part starts
        self._build(values, plant, act, every if coarse else 0)
        k0 = run_in * S  # the episode's first physics step
        buffers, max_chunk = ((None, None) if self.road_buffers is None
                              else (self.road_buffers[:2], self.road_buffers[2]))
        self.road = RoadStream(self._road_spec, plant, self.speed, self.physics_dt,
                               self._stream(episode, ROAD_STREAM), self._load,
                               self._loads_in, k_origin=k0,
                               k_last=self.last_road_step(run_in),
                               buffers=buffers, max_chunk=max_chunk)
        self.held[:] = 0.0
        if coarse:
            self._run_in_coarse(k_fine, every, k0)
        else:
            self._equilibrium(self.road.rows(0, 1)[0][0])
        if run_in:
            W, _, i0 = self.road.window(k_fine, k0 + 1)
            pack_run_in(self._AB, self.n_actuators, self._run_in_fine_T)
            car_run_in(self.x, W, i0, S, (k0 - k_fine) // S, self._run_in_fine_T,
                       self._kernel_layout)
        self._outputs_now(self.road.rows(k0, k0 + 1)[0][0])
        self.clock[:] = (k0, 0, k0)
        self.acc[:] = 0.0
        self._release_at = 0
        return self.observe(), {"params": dict(self.params), "t": 0.0, "speed": speed,
                                "road": road_spec.label, "load": self.load_label}

    def _run_in_coarse(self, k_fine: int, every: int, k0: int):
        """The run-in's coarse part at zero action from the static equilibrium for the
        road under the wheels at step 0: one exact ZOH step per ``every`` physics steps
        up to step ``k_fine``, on the road rows of ``RoadStream.coarse_rows`` (the
        episode starts at step ``k0``).

        Streamed: the rows come :data:`RUN_IN_CHUNK_STEPS` coarse steps at a time, so
        the memory a reset needs is bounded whatever ``run_in_seconds`` (in one piece
        the road of a 10^6 s run-in at 1 ms was ~30 GB).  Streaming was chosen over an
        upper bound on the keyword because no length is wrong in itself (a long run-in
        settles a slow mode or a slow load) and streaming costs nothing: only the
        reset's time grows with the run-in.  Each step reads only its own rows, so the
        state after the run-in does not depend on the chunk size (tested)."""
        # (the stream keeps the rows from where ``render`` draws the road behind the
        # car at the episode's start)
        k_keep = max(0, min(k_fine, k0 - self.render_rows))
        # (a car on a vector env's road window draws nothing: its stream serves the rows
        # from where the run-in's fine part reads them, on the same road)
        k_serve = k_keep if self.road_buffers is None else k_fine
        for i, rows in enumerate(self.road.coarse_rows(k_fine, every, RUN_IN_CHUNK_STEPS,
                                                       k_keep, k_serve)):
            if i == 0:  # (the equilibrium for the road under the wheels at step 0)
                self._equilibrium(rows[0])
            car_run_in(self.x, rows, 0, 1, rows.shape[0] - 1, self._run_in_coarse_T,
                       self._kernel_layout)

    def _equilibrium(self, r0):
        """At rest at the static equilibrium for the inputs ``r0`` (road heights under
        the wheels, loads) and no command: the discrete model's steady state
        ``x = Ad x + Br r0`` (velocities zero, tires and springs deflected by the road and
        the loads; the Wk filter at rest); :meth:`start` sets the outputs once the
        car is where the episode starts."""
        self.x[:] = steady_state(self._AB, self.n_actuators, np.ascontiguousarray(r0))

    def _outputs_now(self, r):
        """``y = C x + Dr r`` at zero command (at rest, or after the run-in)."""
        y = self._C @ self.x + self._D[:, self.n_actuators:] @ r
        self.y[:y.size] = y
        self.y[y.size:] = 0.0

    @property
    def n_phys(self) -> int:
        """Physics steps in an episode."""
        return self.episode_steps * self.substeps

    # ------------------------------------------------------------------ step
    def step(self, action: npt.ArrayLike
             ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control step: ``(observation, reward, terminated, truncated, info)``."""
        if (type(action) is np.ndarray and action.dtype == np.float32 and action.ndim == 1
                and action.flags.c_contiguous):
            a = action  # (SB3's float32 actions go in as they are: the kernel widens each
            # entry exactly, as the conversion would, and 0.4 us of it is saved)
        else:
            a = real_array(action, "action")
        n = self.n_actuators
        if a.shape != (n,):
            raise ValueError(f"action must have shape ({n},), got {a.shape}")
        S = self.substeps
        k, steps, k_start = self.clock.tolist()
        W, V, k0 = self.road.window(k, k + S + 1)
        lay = self.layout
        clipped = car_step(self.x, a, W, V, k0, S, self.packed, self._kernel_layout, self.index,
                           self.constants, self.y, self.held, self.out, self.acc)
        if clipped < 0:  # (the kernel checks before it changes anything)
            raise ValueError(f"action contains NaN or inf: {action!r}")
        k += S
        steps += 1
        clock = self.clock
        clock[0] = k  # (two item writes: a quarter of a slice assignment's cost)
        clock[1] = steps
        if k >= self._release_at:  # (release_road's own test, here: it runs every step)
            self.release_road(k)
        out = self.out
        ol = out[:lay.o_obs].tolist()
        reward = ol[lay.o_reward] * self.reward_gain
        code = int(ol[lay.o_code])  # (the kernel's: the physical signals decide)
        why = Task.termination(code)
        if why:  # (what driving on would have cost at least: docs/envs.md)
            reward -= self.termination_penalty * (self.episode_steps - steps)
        if self.preview or self.sensor_noise:
            obs = self.observe()
            np.clip(obs, -OBS_BOUND, OBS_BOUND, out=obs)  # (noise may reach past it)
        else:
            obs = out[lay.o_obs:].astype(np.float32)
            if why == "observation_out_of_range":
                np.clip(obs, -OBS_BOUND, OBS_BOUND, out=obs)
        truncated = why is None and steps >= self.episode_steps
        # (a copy of a template with every key, then the values: ~1 us less than
        # building the ~60-key dict, which resizes it several times)
        info = self._info_template.copy()
        info.update(zip(self.signal_names, self.y[:self._ny].tolist()))
        info["reward_terms"] = dict(zip(self._term_names, ol[lay.o_terms:lay.o_obs]))
        info["action_clipped"] = clipped
        info["t"] = (k - k_start) * self.physics_dt
        info["params"] = dict(self.params)
        info["actuator_force"] = self.y[self._fa_slice].copy()
        if self.is_semi_active:
            info["semi_active_refused"] = ol[lay.o_refused]
            info["semi_active_removed"] = ol[lay.o_removed]
        if why:
            info["termination"] = why
        if why or truncated:
            info["episode_metrics"] = self.episode_metrics()
        return obs, reward, why is not None, truncated, info

    def episode_metrics(self) -> dict:
        """The episode's comfort and safety summary so far
        (:data:`~suspension_env.envs.rewards.METRICS`, from the kernel's running sums),
        with the episode's speed [m/s] and road."""
        return {**self.task.episode_metrics(self.acc, self.layout, self.control_dt),
                "speed": self.speed, "road": self.road_label}

    def observe(self) -> np.ndarray:
        """The observation now (scaled, float32), with preview and sensor noise (a step
        without them gets it from the kernel)."""
        return self._observe(self.y, self.x, self.packed,
                             self._preview_values() if self.preview else None,
                             self._noise_rng)

    def _preview_values(self):
        k_now = self.k
        k = k_now + self.substeps * np.arange(1, self.preview + 1)
        zr, _ = self.road.rows(k_now, int(k[-1]) + 1)  # (loads in the columns after the
        fronts = [0, 1] if self._full_tracks else [0]  # wheels)
        return np.concatenate([zr[k - k_now, i] for i in fronts])

    # ------------------------------------------------------------------ road
    def _render_rows(self, speed: float) -> int:
        """Physics steps of road behind the car kept for drawing it (``render``) at
        ``speed``."""
        plant = self.parameter_set.plant
        span = 3.0 + (getattr(plant, "lf", 0.0) + getattr(plant, "lr", 0.0))
        return int(span / (speed * self.physics_dt)) + 1 if speed > 0 else 1

    def release_road(self, k: int) -> None:
        """Let the road stream drop what lies behind physics step ``k`` (less what
        ``render`` draws), unless the whole road is recorded (``record_road``).  Done
        every :data:`RELEASE_EVERY` physics steps (a release costs ~2 us; the road kept
        grows by at most that many rows in between)."""
        if k >= self._release_at and not self.record_road:
            self.road.release(k - self.render_rows)
            self._release_at = k + RELEASE_EVERY

    def road_signal(self) -> tuple[np.ndarray, np.ndarray]:
        """``(t, zr)``: the episode's road height under each wheel, ``(n_wheels, N)``, at
        the physics rate, for the whole episode (needs ``record_road=True``)."""
        r = self.input_signal()
        return np.arange(r.shape[1]) * self.physics_dt, r[:self.n_actuators].copy()

    def input_signal(self) -> np.ndarray:
        """``(n_wheels + n_loads, N)``: road heights and body loads at the physics rate,
        for the whole episode (needs ``record_road=True``)."""
        if not self.record_road:
            raise RuntimeError("the road is not recorded: make the env with record_road=True "
                               "to keep the whole episode's road for road_signal() / "
                               "input_signal() (by default the driven road is released, so "
                               "that memory stays bounded over long episodes)")
        k0 = int(self.clock[2])
        r, _ = self.road.rows(k0, k0 + self.n_phys + 1)
        return r.T.copy()

    def road_response_rms(self, outputs: str | Sequence[str],
                          params: Mapping[str, float] | None = None,
                          weighting: str | None = None) -> dict[str, float]:
        """Stationary r.m.s. of ``outputs`` of the passive car (zero command) with
        parameters ``params`` (default nominal) on this car's ISO road, predicted from
        the road's spectrum with the env's road model: the shaping-filter spectrum of
        its tracks (:data:`~suspension_env.physics.road.SHAPING_FILTER_N00`), their
        left/right coherence (:data:`~suspension_env.physics.road.ISO_LR_COHERENCE`), the
        wheelbase delay at :attr:`speed` and the sampling at :attr:`physics_dt`
        (:func:`suspension_env.physics.metrics.road_response_rms`).  ``weighting``: an
        ISO 2631-1 weighting of the outputs (``"Wk"`` on ``z_acc`` is ``z_acc_wk``)."""
        from ..physics.metrics import road_response_rms
        spec = self._road_spec
        if spec.kind != "iso" or self.speed == 0:
            raise ValueError(f"a spectral prediction needs an ISO road at speed > 0, not "
                             f"{spec.label!r} at {self.speed} m/s")
        plant, act = self.parameter_set.params(params)
        model = build_linear_model(plant, self.actuator, act)
        return road_response_rms(model, outputs, plant, self.speed, road_class=spec.road_class,
                                 spectrum="shaping_filter", n00=SHAPING_FILTER_N00,
                                 coherence=ISO_LR_COHERENCE, sample_dt=self.physics_dt,
                                 weighting=weighting)

    # ------------------------------------------------------------------ checks
    def check_road(self, road: str | RoadSpec | Profile | Sequence[Profile] | RoadInput,
                   speed: float | None = None) -> RoadSpec:
        """A road argument parsed and checked against this car (physics rate) at
        ``speed`` (default: the slowest of :attr:`speed_range`)."""
        spec = parse_road(road)
        speed = self.speed_range[0] if speed is None else speed
        if speed == 0 and spec.kind in ("bump", "sine", "chirp", "step", "pothole"):
            raise ValueError(f"road {spec.label!r} needs speed > 0 m/s (at speed 0 only "
                             f"'flat', 'iso:*' (then flat) or a given RoadInput make sense)")
        nyquist = 0.5 / self.physics_dt
        if spec.kind == "sine" and spec.frequency >= nyquist:
            raise ValueError(f"road {spec.label!r}: {spec.frequency:g} Hz is not below the "
                             f"Nyquist frequency of the physics rate ({nyquist:g} Hz at "
                             f"physics_dt = {self.physics_dt} s)")
        return spec

    def check_load(self, load: LoadScenario | None) -> LoadScenario | None:
        """``load`` checked against this car: ``None`` or a ``LoadScenario`` acting only on
        the car's load inputs (a ``ValueError`` naming what was wrong otherwise)."""
        if load is None:
            return None
        if not isinstance(load, LoadScenario):
            raise ValueError(f"load must be None or a LoadScenario, got {load!r}")
        missing = [c for c in load.channels if c not in self._loads_in]
        if missing:
            raise ValueError(f"load {load.name!r} acts on {missing}, which {self.env_id} does "
                             f"not have (its load inputs: {list(self._loads_in)})")
        return load

    # ------------------------------------------------------------------ structure
    def _build(self, values, plant, act, coarse_every: int):
        """The episode's plant: linear model with the Wk filter appended, exact ZOH at
        ``physics_dt`` and the kernel's packed matrices, written into :attr:`packed`;
        with ``coarse_every > 0`` also the transition over ``coarse_every`` physics
        steps into ``_run_in_coarse_T`` (the run-in's coarse part, :meth:`start`): the
        physics step's transition to that power (exact ZOH over the longer step with
        the inputs held, as ``expm`` of it would give, at a few products instead of a
        second ``expm``)."""
        model = build_linear_model(plant, self.actuator, act, name=self.parameter_set.name)
        self.plant, self.actuator_params = plant, act
        self._AB = AB = self._discretise(model)  # x_j+1 = [Ad, Bd] [x_j; u; r_j]
        u_lim = self.actuator.command_limit(act)
        self.command_limit = np.full(self.n_actuators, float(u_lim))
        if values.keys() & self._tire_fields:
            mech = mechanics(plant)
            kt, ct = mech.kt, mech.ct
        else:
            kt, ct = self._kt_ct
        pack_step(AB, self._C, self._D, self._vel_rows, self.is_semi_active, u_lim,
                  np.asarray(kt, dtype=float), np.asarray(ct, dtype=float),
                  static_tire_loads(plant),
                  np.asarray(self.task.episode_signal_values(self), dtype=float),
                  self.packed, self._kernel_layout)
        if coarse_every:  # (the run-in reads the state's transition only)
            pack_run_in(transition_power(AB, coarse_every), self.n_actuators,
                        self._run_in_coarse_T)

    def _discretise(self, model) -> np.ndarray:
        """``[Ad, Bd]`` by exact ZOH over ``physics_dt`` (the top rows of Van Loan's
        ``expm([[A dt, B dt], [0, 0]])``, ``_expm.zoh_transition``) of the plant with
        the ISO 2631-1 Wk filter on ``z_acc`` appended
        (output ``z_acc_wk``, then an exact linear output of the discretised model; the
        filter's states follow the plant's).  The augmented matrices are written into
        buffers kept across episodes (the Wk blocks are constant): ``_block`` holds the
        block's top rows ``[A dt, B dt]``; sets ``_C``, ``_D`` of the augmented model."""
        n, m = model.A.shape[0], self._wk_order
        nx = n + m
        i = self._i_zacc
        cz, dz = model.C[i], model.D[i]
        blk, bw_dt, dt = self._block, self._bw_dt, self.physics_dt
        C, D, dw = self._C, self._D, self._dw
        np.multiply(model.A, dt, out=blk[:n, :n])
        np.multiply.outer(bw_dt, cz, out=blk[n:nx, :n])
        np.multiply(model.B, dt, out=blk[:n, nx:])
        np.multiply.outer(bw_dt, dz, out=blk[n:nx, nx:])
        ny = model.C.shape[0]
        C[:ny, :n] = model.C
        np.multiply(cz, dw, out=C[ny, :n])
        D[:ny] = model.D
        np.multiply(dz, dw, out=D[ny])
        return zoh_transition(blk)

    def _init_structure(self, model):
        """What every episode shares: signal names and indices of the plant + Wk model
        (:meth:`_discretise`), its buffers, the kernel's layout and constants."""
        Aw, Bw, Cw, Dw = weighting_statespace("Wk")
        self._wk_order = m = Aw.shape[0]
        nx_p, nu = model.A.shape[0], model.B.shape[1]
        #: the states of ``linear_model()``, in its order (:attr:`state`)
        self.state_names = tuple(model.states)
        idx = {s: i for i, s in enumerate(self.signal_names)}
        n = self.n_actuators
        self._i_zacc = idx["z_acc"]
        self._nx_plant = nx_p
        self._nx = nx = nx_p + m
        nr = nu - n
        self._ny = ny = len(self.signal_names)
        # the buffers of _discretise: Van Loan's block (with the Wk filter's constant
        # part), and the augmented model's C, D
        self._block = np.zeros((nx, nx + nu))
        self._block[nx_p:nx, nx_p:nx] = Aw * self.physics_dt
        self._bw_dt = Bw[:, 0] * self.physics_dt
        self._C = np.zeros((ny, nx))
        self._C[-1, nx_p:] = Cw[0]
        self._D = np.empty((ny, nu))
        self._dw = Dw[0, 0]
        i_fa = [idx[f"Fa{i + 1}"] for i in range(n)]
        # the delivered forces are consecutive outputs (Fa1..Fan): one slice
        if i_fa != list(range(i_fa[0], i_fa[-1] + 1)):
            raise AssertionError("the model's Fa outputs must be consecutive")
        self._fa_slice = slice(i_fa[0], i_fa[-1] + 1)
        self._i_vel = [idx[f"defl{i + 1}_vel"] for i in range(n)]
        self._vel_rows = np.array(self._i_vel, dtype=np.int64)  # (for pack_step)
        if self.is_semi_active:
            i_F = [model.states.index(f"F{i + 1}") for i in range(n)]
            if model.D[self._i_vel][:, :n].any():
                raise AssertionError("strut velocities must not depend on the command")
        else:
            i_F = []
        task = self.task
        #: the compiled kernel's layout (named offsets, :mod:`~suspension_env.envs.layout`)
        #: and its index array (shared by every car of the configuration)
        self.layout, self.index = build_layout(
            nx, n, nr, ny, self.is_semi_active, idx, i_F, task.sources(idx), task.terms,
            task.metrics, len(task.episode_signals))
        self._kernel_layout = kernel_layout(self.layout)  # (what the kernels take)
        self._kernel_record = kernel_record(self.layout)  # (the vector env's)
        self.constants = task.constants(self.layout)
        self._observe = task.observation_from(self.layout, self.index)
        self._term_names = task.reward_term_names  # (the step's: no property on the way)
        #: the keys of a step's ``info`` before its optional ones, in order (:meth:`step`)
        self._info_template = dict.fromkeys(
            (*self.signal_names, "reward_terms", "action_clipped", "t", "params",
             "actuator_force")
            + (("semi_active_refused", "semi_active_removed") if self.is_semi_active
               else ()))
        self._tire_fields = {f for f in self.nominal_params if f.startswith(("kt", "ct"))}
        mech = mechanics(self.parameter_set.plant)
        self._kt_ct = (mech.kt.copy(), mech.ct.copy())
        poles = np.concatenate([np.linalg.eigvals(model.A), np.linalg.eigvals(Aw)])
        self._slowest_tau = float(1.0 / np.min(-poles.real))  #: [s]

    def set_reward_weights(self, weights: RewardWeights | Mapping[str, float]) -> None:
        """Pay the reward with ``weights`` from the next step on (a ``RewardWeights`` or a
        dict of its fields, the rest at their defaults): the kernel's constants are
        rebuilt, and :attr:`config` records the change."""
        self.task.set_reward_weights(weights)
        self.constants = self.task.constants(self.layout)
        self.config = dataclasses.replace(self.config,
                                          reward_weights=self.task.reward_weights)

    def _actuator_scales(self, lim: float) -> dict[str, float]:
        p = self.parameter_set.actuator_params
        kind = self.actuator.kind
        if kind == "motor":
            force = p.Phi * p.K_mc * p.v_max
        elif kind == "sharp":
            force = float(max(self.parameter_set.plant.as_dict().get(k, 0.0)
                              for k in ("ks", "k_f", "k_r"))) * p.e_max
        else:
            force = lim
        return {"force": force, "current": getattr(p, "K_mc", 1.0) * getattr(p, "v_max", 1.0),
                "extension": getattr(p, "e_max", 1.0),
                "extension_rate": getattr(p, "e_max", 1.0) * getattr(p, "wn", 1.0)}


@functools.lru_cache(maxsize=64)
def _wk_names(names: tuple[str, ...]) -> tuple[str, ...]:
    """The model's outputs with the Wk-weighted heave acceleration appended."""
    return (*names, "z_acc_wk")


def real_array(values: npt.ArrayLike, what: str) -> np.ndarray:
    """``values`` as a contiguous float array; complex numbers, ``None`` or strings are a
    ``ValueError`` naming ``what`` (``np.asarray(..., float)`` would drop an imaginary
    part with a warning or fail with numpy's message).  A float array takes the fast
    path: this runs on every step."""
    if type(values) is not np.ndarray or values.dtype.kind != "f":
        if np.asarray(values).dtype.kind not in "biuf":
            raise ValueError(f"{what} must be real numbers, got {values!r}")
    return np.ascontiguousarray(values, dtype=float)
