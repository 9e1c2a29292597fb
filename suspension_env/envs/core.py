"""One environment class for the whole family, configured by :data:`ENV_SPECS`."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.error import ResetNeeded

from ..physics.actuators import Actuator
from ..physics.parameter_sets import ParameterSet
from .car import OBS_BOUND, CarSimulation
from .config import EnvConfig, EnvOptions, Unpack
from .render import RENDER_MODES, check_render_mode, render_frame
from .rewards import RewardWeights

if TYPE_CHECKING:
    import control as ct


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
    their rates, actuator state) and ``"full_state"`` (exactly the states of
    ``linear_model()``, in its order, scaled); or a list of the linear model's output
    (or state) names.  ``preview = k`` appends the road height ``k`` control steps ahead of
    the front wheel(s) (``preview_1..k``; full cars ``preview_l*``, ``preview_r*``).
    ``sensor_noise = s`` adds Gaussian noise of ``s`` times each signal's scale.

    ## Rewards

    ``-sum_k w_k term_k`` with the terms of :class:`RewardWeights` (comfort: Wk-weighted
    heave acceleration; pitch; roll; travel beyond the working space; dynamic tire load;
    actuator effort; travel inside the working space, weight 0 by default), evaluated at
    the end of each control step and reported in
    ``info["reward_terms"]``.

    ## Starting State

    At rest at the static equilibrium for the road heights and loads under the wheels:
    velocities zero, springs and tires deflected as the discrete model's steady state
    for those constant inputs (no jolt when the road starts off zero).  On a random
    (ISO) road the car then drives a run-in at zero action (``run_in_seconds``, default
    four time constants of the slowest mode, ~7.8 s for the MR cars) before the episode's
    clock starts, so the episode begins in the passive car's stationary state and its
    first steps carry no start transient; ``run_in_seconds=0`` starts at rest.

    ## Episode End

    ``terminated`` when a strut deflection exceeds the bump stop (1.5 x the working
    space: the linear model no longer holds), the state stops being finite, or an
    observation leaves the Box (it is clipped into it), with ``info["termination"]``
    saying which (``"bump_stop"``, ``"numerical_blowup"``, ``"observation_out_of_range"``);
    ``truncated`` at the episode length: ``episode_seconds`` or ``max_episode_steps``
    (control steps); default 10 s; both given and disagreeing is an error.
    ``env.spec.max_episode_steps`` is that length (gymnasium's ``TimeAwareObservation``
    and rl-zoo's wrappers read it there).  Through ``gymnasium.make`` give the length as
    ``episode_seconds``: gymnasium keeps a ``max_episode_steps`` given to ``make`` for
    its own ``TimeLimit`` around the env, which can end an episode earlier than the
    env's length (that last step then has no ``episode_metrics``), never later.  The
    last step's ``info`` carries ``episode_metrics`` (a_w, VDV, r.m.s. pitch/roll
    acceleration, travel, the working space exceeded, dynamic tire load, actuator force).
    ``step()`` before ``reset()`` or after the episode ended raises
    ``gymnasium.error.ResetNeeded``.

    ## Arguments

    ``SuspensionEnv(env_id, config=None, *, render_mode=None, **options)``: the
    configuration is one :class:`~suspension_env.envs.config.EnvConfig` (every keyword
    with its type, default, unit and valid range: ``road``, ``speed``, ``load``,
    ``randomize``, ``semi_active``, ``control_dt``, ``physics_dt``, ``episode_seconds``,
    ``max_episode_steps``, ``run_in_seconds``, ``observation``, ``sensor_noise``,
    ``preview``, ``reward_weights``, ``record_road``), given as ``config`` or as
    keywords (which replace fields of ``config``); the vector env and the SB3 adapter
    take the same.  An unknown keyword is a ``TypeError``, a bad value a
    ``ValueError`` naming the field.  ``reset(options=...)`` takes ``"params"`` (pin
    parameters by field name, within their plausible ranges,
    ``suspension_env.physics.plausibility``), ``"road"``, ``"speed"`` and ``"load"``
    (for the episode; a ``road`` set such as ``"iso:B-D"`` and a ``speed`` range
    ``(low, high)`` are drawn per episode otherwise, reported in the reset's ``info``);
    a reset that raises leaves the env as it was.

    ## For controllers

    Public before any reset: ``n_actuators``, ``command_limit`` (per actuator, physical
    units), ``action_to_command(a)``, ``command_to_action(u)``, ``signal_names``,
    ``state_names`` (of ``linear_model()``), ``reward_term_names``,
    ``observation_names``, ``observation_scale``, ``nominal_params``, ``working_space``,
    ``is_semi_active``, ``force_scale``; during an episode ``state`` (the linear model's
    state vector) and ``params``.  ``sim`` is the plain car-simulation object
    (:class:`~suspension_env.envs.car.CarSimulation`) behind it.

    ## Rendering

    ``render_mode="rgb_array"``: a 640 x 360 frame (960 x 360 for full cars) drawn with
    numpy alone: the episode time, speed and road as text; per actuator its force
    (against ``force_scale``) and its strut travel (against the working space and the
    bump stop) as bars with their values; a side view of body, struts and wheels over
    the road behind the car and ahead of it (read ahead from the episode's road stream,
    which leaves the episode unchanged), the previewed stretch marked when
    ``preview > 0``; for full cars the section at the front axle seen from behind; a 1 m
    scale bar, vertical motion drawn 5x.  Works with gymnasium's ``RecordVideo``; no
    display needed.  ``gymnasium.make(id, render_mode="human")`` shows those frames in a
    pygame window (gymnasium's ``HumanRendering``; ``pip install
    "suspension_env[render]"``); an env built directly takes ``"rgb_array"`` only: wrap
    it, ``HumanRendering(SuspensionEnv(..., render_mode="rgb_array"))``.

    ## Version History

    * v0: initial release.

    Example::

        import gymnasium as gym
        import suspension_env  # registers the ids
        env = gym.make("HalfCarMR-v0", road="iso:C", speed=20.0)
        obs, info = env.reset(seed=0, options={"params": {"M": 600, "I": 1100}})
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 100}  # noqa: RUF012 (gym API)

    def __init__(self, env_id: str = "HalfCarMR-v0", config: EnvConfig | None = None, *,
                 render_mode: str | None = None, **options: Unpack[EnvOptions]):
        check_render_mode(render_mode)
        self.render_mode = render_mode
        #: the car simulation (plain object, no gymnasium) behind this env
        self.sim = sim = CarSimulation(env_id, EnvConfig.resolve(config, options))
        self._spec: EnvSpec | None = None
        self.action_space, self.observation_space = spaces_for(sim)
        self._needs_reset = True

    # ------------------------------------------------------------------ public API
    @property
    def dt(self) -> float:
        """Control period [s]."""
        return self.sim.control_dt

    def linear_model(self, params: Mapping[str, float] | None = None) -> ct.StateSpace:
        """Continuous-time ``control.StateSpace`` of plant + actuator for ``params``
        (field-name dict; default nominal), with named signals in physical units."""
        return self.sim.linear_model(params)

    def action_to_command(self, action: npt.ArrayLike) -> np.ndarray:
        """The env's own action -> command map, vectorised over ``(..., n)``: clipped to
        ``[-1, 1]`` and scaled by ``command_limit``."""
        return self.sim.action_to_command(action)

    def command_to_action(self, command: npt.ArrayLike) -> np.ndarray:
        """Physical commands ``(..., n)`` to actions (not clipped; see
        :meth:`CarSimulation.command_to_action`)."""
        return self.sim.command_to_action(command)

    @property
    def spec(self) -> EnvSpec | None:
        """gymnasium's spec of the env (set by ``gymnasium.make``; ``None`` for an env
        built directly), with ``max_episode_steps`` the env's episode length.

        Why a property: gymnasium keeps the episode length in the spec, and
        ``TimeAwareObservation``, sb3-contrib's ``TimeFeatureWrapper`` and rl-zoo read it
        there, but ``gymnasium.make`` sets the unwrapped env's spec with
        ``max_episode_steps=None`` (that field belongs to gymnasium's ``TimeLimit``).  The
        ids are registered without a ``TimeLimit``, since their length depends on the
        keywords (``episode_seconds``, ``control_dt``); the env's own clock ends the
        episode, and the spec reports its length."""
        return self._spec

    @spec.setter
    def spec(self, spec: EnvSpec | None) -> None:
        if spec is not None:
            if spec.max_episode_steps not in (None, self.sim.episode_steps):
                raise ValueError(
                    f"spec.max_episode_steps={spec.max_episode_steps} disagrees with the env's "
                    f"episode length ({self.sim.episode_steps} control steps); give the "
                    "length as episode_seconds or max_episode_steps to the env")
            spec = dataclasses.replace(spec, max_episode_steps=self.sim.episode_steps)
        self._spec = spec

    def render(self) -> np.ndarray | None:
        """``rgb_array``: the frame described under Rendering, ``(360, 640 or 960, 3)``
        uint8 (``None``, with a warning, without a render mode)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode="
                            "'rgb_array' to the constructor")
            return None
        if self.sim.road is None:
            raise ResetNeeded("call reset() before render()")
        return render_frame(self.sim)

    def road_signal(self) -> tuple[np.ndarray, np.ndarray]:
        """``(t, zr)``: the episode's road under each wheel at the physics rate, for the
        whole episode; needs ``record_road=True`` (by default the driven road is
        released, so that memory stays bounded)."""
        return self.sim.road_signal()

    def input_signal(self) -> np.ndarray:
        """``(n_wheels + n_loads, N)``: road heights and body loads at the physics rate
        (needs ``record_road=True``)."""
        return self.sim.input_signal()

    def corner_params(self) -> list[dict[str, float]]:
        """The corner plants (vertices) of the parameter set's uncertainty box."""
        return self.sim.parameter_set.corners()

    def road_response_rms(self, outputs: str | Sequence[str],
                          params: Mapping[str, float] | None = None,
                          weighting: str | None = None) -> dict[str, float]:
        """Stationary r.m.s. of ``outputs`` of ``linear_model(params)`` (the passive car:
        zero command) on this env's ISO road, predicted from its spectrum with the env's
        road model (the shaping-filter spectrum of its tracks, its left/right coherence
        ``ISO_LR_COHERENCE``, the wheelbase delay at its speed)."""
        return self.sim.road_response_rms(outputs, params, weighting)


    # ------------------------------------------------------------------ the car, read-only
    # (each reads the CarSimulation behind the env, see there)
    @property
    def config(self) -> EnvConfig:
        """The configuration (every keyword, :class:`~suspension_env.envs.config.EnvConfig`)."""
        return self.sim.config

    @property
    def env_id(self) -> str:
        """The registered id."""
        return self.sim.env_id

    @property
    def parameter_set(self) -> ParameterSet:
        """The paper's parameter set: nominal values, uncertainty box, plant."""
        return self.sim.parameter_set

    @property
    def actuator(self) -> Actuator:
        """The actuator model (``MRDamper``, ``DCMotorBallScrew``, ``SharpActuator``)."""
        return self.sim.actuator

    @property
    def n_actuators(self) -> int:
        """Actuators (one per corner): the length of an action."""
        return self.sim.n_actuators

    @property
    def speed(self) -> float:
        """Forward speed of the episode [m/s]."""
        return self.sim.speed

    @property
    def randomize(self) -> bool:
        """Whether each episode draws the uncertain parameters."""
        return self.sim.randomize

    @property
    def control_dt(self) -> float:
        """Control period [s]."""
        return self.sim.control_dt

    @property
    def physics_dt(self) -> float:
        """Simulation step [s]."""
        return self.sim.physics_dt

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return self.sim.substeps

    @property
    def sensor_noise(self) -> float:
        """Observation noise, in signal scales."""
        return self.sim.sensor_noise

    @property
    def preview(self) -> int:
        """Road preview [control steps ahead]."""
        return self.sim.preview

    @property
    def reward_weights(self) -> RewardWeights:
        """The reward's weights."""
        return self.sim.reward_weights

    @property
    def working_space(self) -> float:
        """Strut travel limit +- [m] (the ``travel`` term's threshold)."""
        return self.sim.working_space

    @property
    def bump_stop(self) -> float:
        """Strut travel that ends an episode [m]."""
        return self.sim.bump_stop

    @property
    def signal_names(self) -> tuple[str, ...]:
        """The signals in ``info``: ``linear_model()``'s outputs, ``z_acc_wk``."""
        return self.sim.signal_names

    @property
    def state_names(self) -> tuple[str, ...]:
        """The states of ``linear_model()``, in its order."""
        return self.sim.state_names

    @property
    def reward_term_names(self) -> tuple[str, ...]:
        """The reward terms, in ``info['reward_terms']`` order."""
        return self.sim.reward_term_names

    @property
    def observation_names(self) -> tuple[str, ...]:
        """The observation's entries."""
        return self.sim.observation_names

    @property
    def observation_scale(self) -> np.ndarray:
        """The physical scale each observation entry is divided by."""
        return self.sim.observation_scale

    @property
    def nominal_params(self) -> dict[str, float]:
        """The parameter set's nominal values by field name."""
        return self.sim.nominal_params

    @property
    def is_semi_active(self) -> bool:
        """Whether the actuators are MR dampers held to the semi-active rule."""
        return self.sim.is_semi_active

    @property
    def force_scale(self) -> float:
        """The force [N] the effort term and the force observations scale by."""
        return self.sim.force_scale

    @property
    def command_limit(self) -> np.ndarray:
        """Per actuator, the command bound in physical units (N, V or m)."""
        return self.sim.command_limit

    @property
    def episode_steps(self) -> int:
        """Control steps of an episode."""
        return self.sim.episode_steps

    @property
    def params(self) -> dict[str, float] | None:
        """The episode's parameter values (``None`` before a reset)."""
        return self.sim.params

    @property
    def state(self) -> np.ndarray:
        """The state of ``linear_model()`` now (``state_names`` order, SI)."""
        return self.sim.state

    @property
    def outputs(self) -> dict[str, float]:
        """The outputs of the last step (or reset) by signal name."""
        return self.sim.outputs

    @property
    def record_road(self) -> bool:
        """Whether the whole episode's road is kept (``road_signal()``)."""
        return self.sim.record_road

    @property
    def body_dofs(self) -> tuple[str, ...]:
        """The body's degrees of freedom (``z``, ``pitch``, ``roll``)."""
        return self.sim.body_dofs

    # ------------------------------------------------------------------ episodes
    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (seeded by ``seed``; ``options``: ``params``, ``road``,
        ``speed``, ``load``, see Arguments): returns the first observation and ``info``
        (``params``, ``t``, ``speed`` [m/s], ``road``, ``load``: the episode's body
        loads, a drawn ``LoadDraw``'s events listed, ``"none"`` without)."""
        sim = self.sim
        plan = sim.check_reset_options(options)  # raises before anything changes
        super().reset(seed=seed)
        if seed is not None or not sim.seeded:
            sim.reseed(int(self.np_random.integers(0, 2**63)))
        obs, info = sim.start(plan)
        self._needs_reset = False
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One control step with ``action`` (one entry per actuator in ``[-1, 1]``):
        ``(observation, reward, terminated, truncated, info)``."""
        if self._needs_reset:
            raise ResetNeeded("step() needs a reset() first: " + (
                "the env has not been reset" if self.sim.road is None
                else "the episode has ended (terminated or truncated)"))
        out = self.sim.step(action)
        self._needs_reset = out[2] or out[3]
        return out


def spaces_for(sim: CarSimulation) -> tuple[spaces.Box, spaces.Box]:
    """The action and observation spaces of a car (one per env; the vector env batches
    them)."""
    return (spaces.Box(-1.0, 1.0, (sim.n_actuators,), np.float32),
            spaces.Box(-OBS_BOUND, OBS_BOUND, (len(sim.observation_names),), np.float32))
