"""The configuration of an env: one frozen dataclass shared by every entry point.

:class:`EnvConfig` holds every keyword that the single env
(:class:`~suspension_env.envs.core.SuspensionEnv`), the vector env
(:class:`~suspension_env.envs.vector.SuspensionVectorEnv`) and the SB3 adapter
(:class:`~suspension_env.envs.sb3.SB3VecEnv`) take, with its type, default, unit and
valid range.  The entry points take either a config or the same fields as keywords
(``gym.make("HalfCarMR-v0", road="iso:D")`` builds ``EnvConfig(road="iso:D")``);
:class:`EnvOptions` lists the keywords for type checkers, and a test pins it to the
dataclass's fields.

What is checked here needs only the values (types and ranges through
:mod:`suspension_env.validation`; ``control_dt`` a whole multiple of ``physics_dt``;
the episode and run-in lengths whole numbers of control steps, the two lengths
agreeing); what needs the car as well (a road that the speed or the physics rate rules
out, ``semi_active`` on an MR car, a tabulated road's extent) is checked when the car
is built (:class:`~suspension_env.envs.car.CarSimulation`), with the same kind of
message.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, TypedDict

if sys.version_info >= (3, 11):
    from typing import Unpack
else:  # (typing_extensions: a dependency of gymnasium)
    from typing_extensions import Unpack

from ..physics.loads import LoadDraw, LoadScenario
from ..physics.road import Profile, RoadInput
from ..validation import (
    check_bool,
    check_integer,
    check_nonnegative,
    check_optional,
    check_positive,
)
from .rewards import REWARD_SCALINGS, RewardWeights

# (Unpack for the entry points' ``**options: Unpack[EnvOptions]``, from one place)
__all__ = ["MIN_SPEED", "EnvConfig", "EnvOptions", "Unpack", "check_speed"]

#: smallest speed [m/s] other than standing still: the rear wheels read the road
#: ``wheelbase / V`` behind the front ones, and below walking pace that history
#: (``wheelbase / (V physics_dt)`` samples) stops being a sensible cost; use ``speed=0``
#: for a car standing still
MIN_SPEED = 0.1

#: what ``road`` takes (see :attr:`EnvConfig.road`)
RoadArg = str | Sequence[str] | Profile | Sequence[Profile] | RoadInput
#: what ``speed`` takes: a speed, or a ``(low, high)`` range drawn per episode [m/s]
SpeedArg = float | tuple[float, float]

DEFAULT_EPISODE_SECONDS = 10.0  #: when neither ``episode_seconds`` nor ``max_episode_steps``

_OWNER = "EnvConfig"


@dataclass(frozen=True, kw_only=True)
class EnvConfig:
    """Every keyword of the envs (``SuspensionEnv``, ``SuspensionVectorEnv``,
    ``SB3VecEnv``, ``gymnasium.make``); units SI.

    Road and speed:

    - ``road``: ``"iso:A"`` .. ``"iso:H"`` (an ISO 8608 random road of that class),
      ``"bump"``, ``"sine:<Hz>"``, ``"chirp"``, ``"step"``, ``"pothole"``, ``"flat"``, a
      physics-layer ``Profile`` (one track) or ``RoadInput`` (tracks mapped onto the
      wheels); or a set of roads, one drawn per episode (uniformly, from the episode's
      seed): ``"iso:B-D"`` (the classes B, C, D) or a list of road names (``["iso:B",
      "iso:D"]``); ``None``: the id's road (``ENV_SPECS[id].road``, ISO class C).
    - ``speed`` [m/s]: 0 (standing still) or at least :data:`MIN_SPEED`; or a range
      ``(low, high)`` with ``low >= MIN_SPEED``, one speed drawn per episode
      (uniformly); ``None``: the id's (20 m/s).  Both can be pinned for one episode
      with ``reset(options={"road": ..., "speed": ...})``.
    - ``load``: body load disturbances: a ``LoadScenario`` (the same every episode), a
      ``LoadDraw`` (seed 002's payload steps, braking and turns at random times, drawn
      anew for each episode from its own stream; its events in ``info["load"]``), or
      ``None``; as data (``--env-kwargs``, a run record, YAML) ``"random"`` (the
      ``LoadDraw`` defaults) or a mapping of ``LoadDraw``'s fields.  A ``LoadScenario``
      can be pinned for one episode with ``reset(options={"load": ...})``.

    The car:

    - ``randomize``: draw the uncertain parameters of the paper's set every episode
      (``False``: the nominal car).
    - ``semi_active`` (MR ids): ``False`` drops the semi-active constraint (an active,
      lagged force source bounded by ``f_max``, the ideal-actuator comparison).

    Time:

    - ``control_dt`` [s] > 0: the control period; a whole multiple of ``physics_dt``.
    - ``physics_dt`` [s] > 0: the simulation step (exact ZOH), the road's sample period.
    - ``episode_seconds`` [s] or ``max_episode_steps`` [control steps]: the episode
      length (a whole number of control steps; both given must agree); default 10 s.
    - ``run_in_seconds`` [s] >= 0: the zero-action drive before an episode on an ISO
      road (``None``: four time constants of the slowest mode; 0: start at rest).

    What the policy sees and is paid:

    - ``observation``: ``"sensors"``, ``"full_state"`` or a list of signal names, in
      which a preset's name stands for its signals (``["sensors", "speed"]``: the
      sensors and the episode's speed).
    - ``sensor_noise`` >= 0: Gaussian noise of that many signal scales on the
      observation.
    - ``preview`` >= 0 [control steps]: road heights ahead of the front wheel(s).
    - ``reward_weights``: a ``RewardWeights`` or a dict of its fields (the rest at their
      defaults); ``None``: the defaults.
    - ``reward_scaling``: ``"none"``, or ``"road"``: each episode's reward divided by its
      road excitation relative to ISO class C at 20 m/s (``rewards.road_excitation``),
      so that training over drawn roads and speeds weighs every condition alike;
      ``reward_scaling_floor`` > 0 is the smallest excitation it divides by (default
      1/2, class C at 10 m/s: on smoother roads the cost of a policy's own exploration,
      which the road does not scale, would be multiplied up, by 64 at class A and
      5 m/s; docs/envs.md gives the measured choice).
    - ``termination_penalty`` >= 0: charged, on top of the step's reward, per control
      step the episode had left when it is terminated (bump stop, blow-up, observation
      out of range): with a reward that is never positive, ending an episode early is
      otherwise cheaper than driving on.

    Memory:

    - ``record_road``: keep the whole episode's road (``road_signal()``); by default the
      driven road is released.
    """

    road: RoadArg | None = None
    speed: SpeedArg | None = None
    load: LoadScenario | LoadDraw | Mapping[str, Any] | str | None = None
    randomize: bool = True
    semi_active: bool = True
    control_dt: float = 0.01
    physics_dt: float = 0.001
    episode_seconds: float | None = None
    max_episode_steps: int | None = None
    run_in_seconds: float | None = None
    observation: str | Sequence[str] = "sensors"
    sensor_noise: float = 0.0
    preview: int = 0
    reward_weights: RewardWeights | Mapping[str, float] | None = field(
        default_factory=RewardWeights)  #: a RewardWeights after construction
    reward_scaling: str = "none"
    reward_scaling_floor: float = 0.5
    termination_penalty: float = 0.0
    record_road: bool = False

    def __post_init__(self):
        put = object.__setattr__  # (frozen)
        for name in ("randomize", "semi_active", "record_road"):
            put(self, name, check_bool(_OWNER, name, getattr(self, name)))
        put(self, "control_dt", check_positive(_OWNER, "control_dt", self.control_dt))
        put(self, "physics_dt", check_positive(_OWNER, "physics_dt", self.physics_dt))
        put(self, "episode_seconds", check_optional(check_positive, _OWNER, "episode_seconds",
                                                    self.episode_seconds))
        put(self, "max_episode_steps", check_optional(
            check_integer, _OWNER, "max_episode_steps", self.max_episode_steps, 1))
        put(self, "run_in_seconds", check_optional(check_nonnegative, _OWNER,
                                                   "run_in_seconds", self.run_in_seconds))
        put(self, "sensor_noise", check_nonnegative(_OWNER, "sensor_noise", self.sensor_noise))
        put(self, "preview", check_integer(_OWNER, "preview", self.preview, 0))
        put(self, "reward_weights", RewardWeights.from_any(self.reward_weights))
        if self.reward_scaling not in REWARD_SCALINGS:
            raise ValueError(f"{_OWNER}.reward_scaling must be one of {list(REWARD_SCALINGS)}, "
                             f"got {self.reward_scaling!r}")
        put(self, "reward_scaling_floor", check_positive(_OWNER, "reward_scaling_floor",
                                                         self.reward_scaling_floor))
        put(self, "termination_penalty", check_nonnegative(_OWNER, "termination_penalty",
                                                           self.termination_penalty))
        self.substeps  # noqa: B018 (checks control_dt against physics_dt)
        self.episode_steps  # noqa: B018 (checks the two lengths)
        self.run_in_steps  # noqa: B018 (checks run_in_seconds against control_dt)
        if self.speed is not None:
            put(self, "speed", check_speed(self.speed))
        if self.load == "random" or isinstance(self.load, Mapping):  # (the data form)
            put(self, "load", LoadDraw.from_any(self.load))
        if self.load is not None and not isinstance(self.load, LoadScenario | LoadDraw):
            raise ValueError(f"{_OWNER}.load must be None, a LoadScenario, a LoadDraw, "
                             f"'random' or a mapping of LoadDraw's fields, got {self.load!r}")
        obs = self.observation
        if not isinstance(obs, str):
            if not isinstance(obs, Sequence) or not obs or not all(isinstance(s, str)
                                                                   for s in obs):
                raise ValueError(f"{_OWNER}.observation must be a preset name or a list of "
                                 f"signal names, got {obs!r}")
            put(self, "observation", tuple(obs))

    @property
    def substeps(self) -> int:
        """Physics steps per control step (``control_dt / physics_dt``, a whole number)."""
        ratio = self.control_dt / self.physics_dt
        n = round(ratio)
        if n < 1 or abs(ratio - n) > 1e-9 * ratio:
            raise ValueError(f"{_OWNER}.control_dt ({self.control_dt}) must be an integer "
                             f"multiple of physics_dt ({self.physics_dt})")
        return n

    @property
    def episode_steps(self) -> int:
        """The one episode clock: control steps of an episode, from ``episode_seconds``
        or ``max_episode_steps`` (default :data:`DEFAULT_EPISODE_SECONDS`); both given
        and disagreeing is a ``ValueError``."""
        steps = self.max_episode_steps
        if self.episode_seconds is not None:
            n = self.control_steps("episode_seconds", self.episode_seconds)
            if steps is not None and steps != n:
                raise ValueError(f"episode_seconds={self.episode_seconds!r} ({n} steps of "
                                 f"{self.control_dt} s) and max_episode_steps={steps!r} "
                                 "disagree; give one")
            steps = n
        return round(DEFAULT_EPISODE_SECONDS / self.control_dt) if steps is None else steps

    @property
    def run_in_steps(self) -> int | None:
        """``run_in_seconds`` in control steps (a whole number), or ``None`` when not
        given (the car then picks the run-in from its slowest mode)."""
        if self.run_in_seconds is None:
            return None
        return self.control_steps("run_in_seconds", self.run_in_seconds, allow_zero=True)

    def control_steps(self, name: str, seconds: float, allow_zero: bool = False) -> int:
        """``seconds`` as a whole number of control steps (a ``ValueError`` naming
        ``name`` otherwise)."""
        n = round(seconds / self.control_dt)
        if (abs(n * self.control_dt - seconds) > 1e-9 * max(seconds, 1.0)
                or (n < 1 and not allow_zero)):
            raise ValueError(f"{_OWNER}.{name} ({seconds!r}) must be a whole number of control "
                             f"steps (control_dt = {self.control_dt} s)")
        return n

    @classmethod
    def resolve(cls, config: EnvConfig | None, options: Mapping[str, Any]) -> EnvConfig:
        """``config`` (default: all defaults) with the keyword ``options`` replacing its
        fields; an unknown keyword is a ``TypeError`` naming the valid ones."""
        if config is not None and not isinstance(config, cls):
            raise TypeError(f"config must be an EnvConfig, got {config!r}")
        names = cls.field_names()
        unknown = sorted(set(options) - set(names))
        if unknown:
            raise TypeError(f"unknown env keyword(s) {unknown}; valid keywords are "
                            f"{list(names)}")
        if config is None:
            return cls(**options)
        return dataclasses.replace(config, **options) if options else config

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The names of the fields (every keyword the envs take), in declaration order."""
        return tuple(f.name for f in fields(cls))


def check_speed(speed: Any) -> float | tuple[float, float]:
    """A speed [m/s], 0 or at least :data:`MIN_SPEED`; or a range ``(low, high)`` of
    speeds of at least :data:`MIN_SPEED`, ``low <= high``."""
    if isinstance(speed, Sequence) and not isinstance(speed, str):
        if len(speed) != 2:
            raise ValueError(f"{_OWNER}.speed must be a speed or a range (low, high) [m/s], "
                             f"got {speed!r}")
        lo, hi = (check_nonnegative(_OWNER, "speed", v) for v in speed)
        if not MIN_SPEED <= lo <= hi:
            raise ValueError(f"{_OWNER}.speed: a range (low, high) needs {MIN_SPEED} m/s <= "
                             f"low <= high, got {speed!r}")
        return (lo, hi)
    v = check_nonnegative(_OWNER, "speed", speed)
    if 0 < v < MIN_SPEED:
        raise ValueError(f"{_OWNER}.speed must be 0 (standing still) or >= {MIN_SPEED} m/s, "
                         f"got {speed!r}")
    return v


class EnvOptions(TypedDict, total=False):
    """The fields of :class:`EnvConfig` as keywords (for ``**options:
    Unpack[EnvOptions]``; see there for each); pinned to the dataclass by a test."""

    road: RoadArg | None
    speed: SpeedArg | None
    load: LoadScenario | LoadDraw | Mapping[str, Any] | str | None
    randomize: bool
    semi_active: bool
    control_dt: float
    physics_dt: float
    episode_seconds: float | None
    max_episode_steps: int | None
    run_in_seconds: float | None
    observation: str | Sequence[str]
    sensor_noise: float
    preview: int
    reward_weights: RewardWeights | Mapping[str, float] | None
    reward_scaling: str
    reward_scaling_floor: float
    termination_penalty: float
    record_road: bool
