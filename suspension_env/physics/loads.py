"""Load disturbances on the body (seed 002): heave force and pitch / roll moments.

Channels are the linear models' load inputs: ``Fs`` [N] (up positive), ``T_pitch``
[N m] (nose-up positive) and ``T_roll`` [N m] (left side up positive).  Seed 002 uses
``T_theta`` nose-down positive: ``T_theta = -T_pitch``.

Inertial loads of a manoeuvre, for a body of mass ``M`` whose CG is ``h`` above the
pitch / roll axis:

* braking at deceleration ``d`` > 0: ``T_pitch = -M d h`` (dive, nose down);
* accelerating at ``a`` > 0: ``T_pitch = +M a h`` (squat);
* cornering with lateral acceleration ``a_y`` toward the left (a left turn): the
  inertial force acts to the right at the CG, rolling the body right side down:
  ``T_roll = +M a_y h``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..validation import (
    check_finite,
    check_integer,
    check_nonnegative,
    check_positive,
    replace_checked,
)
from .model import G_ACC

CHANNELS = ("Fs", "T_pitch", "T_roll")


@dataclass(frozen=True)
class LoadRamp:
    """``magnitude`` on ``channel``, rising linearly from 0 at ``t0`` to full at
    ``t0 + rise`` (``rise = 0``: a step), held until ``t_end`` (then back to 0)."""

    channel: str
    magnitude: float
    t0: float = 0.0
    rise: float = 0.0
    t_end: float = float("inf")

    def __post_init__(self):
        if self.channel not in CHANNELS:
            raise ValueError(f"load channel must be one of {CHANNELS}, got {self.channel!r}")
        object.__setattr__(self, "magnitude", check_finite("LoadRamp", "magnitude",
                                                           self.magnitude))
        object.__setattr__(self, "t0", check_finite("LoadRamp", "t0", self.t0))
        object.__setattr__(self, "rise", check_nonnegative("LoadRamp", "rise", self.rise))
        t_end = float(self.t_end)
        if not t_end > self.t0 + self.rise:
            raise ValueError(f"LoadRamp.t_end must be > t0 + rise, got {self.t_end!r}")
        object.__setattr__(self, "t_end", t_end)

    def __call__(self, t: ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        if self.rise == 0.0:
            shape = (t >= self.t0).astype(float)
        else:
            shape = np.clip((t - self.t0) / self.rise, 0.0, 1.0)
        return self.magnitude * np.where(t < self.t_end, shape, 0.0)


@dataclass(frozen=True)
class LoadScenario:
    """Sum of load ramps/steps; ``evaluate(t, channels)`` gives ``(len(channels), N)``."""

    components: tuple[LoadRamp, ...] = ()
    name: str = "custom"

    def __post_init__(self):
        object.__setattr__(self, "components", tuple(self.components))
        for c in self.components:
            if not isinstance(c, LoadRamp):
                raise ValueError(f"LoadScenario components must be LoadRamp, got {c!r}")

    @property
    def channels(self) -> tuple[str, ...]:
        """The channels the components act on, in :data:`CHANNELS` order."""
        return tuple(sorted({c.channel for c in self.components}, key=CHANNELS.index))

    def evaluate(self, t: ArrayLike, channels: Sequence[str] = CHANNELS) -> np.ndarray:
        """Loads [N, N m] at times ``t`` [s] on ``channels``; a component on a channel the
        plant does not have raises ``ValueError`` (a roll moment on a half car, say)."""
        missing = [c for c in self.channels if c not in channels]
        if missing:
            raise ValueError(f"load scenario {self.name!r} acts on {missing}, which this "
                             f"plant does not have (its load inputs: {list(channels)})")
        t = np.asarray(t, dtype=float)
        out = np.zeros((len(channels),) + t.shape)
        for c in self.components:
            out[list(channels).index(c.channel)] += c(t)
        return out


def step_load(channel: str, magnitude: float, t0: float = 0.0) -> LoadScenario:
    """A step of ``magnitude`` [N or N m] on ``channel`` at ``t0`` [s], held from then on."""
    return LoadScenario((LoadRamp(channel, magnitude, t0),), f"step {channel}")


def braking(mass: float, decel: float, cg_height: float, t0: float = 0.5,
            rise: float = 0.3, duration: float = float("inf")) -> LoadScenario:
    """Dive moment of braking at ``decel`` [m/s^2] (> 0), ``T_pitch = -M d h``."""
    m = check_positive("braking", "mass", mass)
    d = check_positive("braking", "decel", decel)
    h = check_positive("braking", "cg_height", cg_height)
    return LoadScenario((LoadRamp("T_pitch", -m * d * h, t0, rise, t0 + duration),),
                        "braking")


def accelerating(mass: float, accel: float, cg_height: float, t0: float = 0.5,
                 rise: float = 0.3, duration: float = float("inf")) -> LoadScenario:
    """Squat moment of accelerating at ``accel`` [m/s^2] (> 0), ``T_pitch = +M a h``."""
    m = check_positive("accelerating", "mass", mass)
    a = check_positive("accelerating", "accel", accel)
    h = check_positive("accelerating", "cg_height", cg_height)
    return LoadScenario((LoadRamp("T_pitch", m * a * h, t0, rise, t0 + duration),),
                        "accelerating")


def cornering(mass: float, lat_accel: float, cg_height: float, t0: float = 0.5,
              rise: float = 0.5, duration: float = float("inf")) -> LoadScenario:
    """Roll moment of a turn, ``T_roll = +M a_y h`` (``a_y`` > 0: a left turn)."""
    m = check_positive("cornering", "mass", mass)
    a = check_finite("cornering", "lat_accel", lat_accel)
    h = check_positive("cornering", "cg_height", cg_height)
    return LoadScenario((LoadRamp("T_roll", m * a * h, t0, rise, t0 + duration),),
                        "cornering")


def _range(owner: str, name: str, value: Any) -> tuple[float, float]:
    """A ``(low, high)`` range of nonnegative numbers with ``low <= high``."""
    try:
        low, high = value
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a (low, high) pair, got {value!r}") from None
    low = check_nonnegative(owner, f"{name}[0]", low)
    high = check_nonnegative(owner, f"{name}[1]", high)
    if low > high:
        raise ValueError(f"{owner}.{name} must have low <= high, got {value!r}")
    return low, high


#: the kinds of event a :class:`LoadDraw` draws, and the load channel each needs
EVENT_CHANNELS = {"payload": "Fs", "braking": "T_pitch", "cornering": "T_roll"}


@dataclass(frozen=True)
class LoadDraw:
    """Body loads drawn anew for each episode: seed 002's disturbances (Section VI:
    payload steps, braking and cornering) at random times, as a car meets them.

    Each episode gets ``events`` events.  Each is one of the kinds the car has load
    inputs for (:data:`EVENT_CHANNELS`: a quarter car only payloads; a half car payloads
    and braking; a full car all three), drawn with equal odds, and starts at a time
    drawn uniformly from ``start`` [s] after the episode's start (an absolute window, so
    that the draw does not depend on the episode's length: an event after the end is
    never met):

    * a **payload** of ``payload_fraction`` times the body mass ``M`` put on the body:
      a step of ``Fs = -m g``, held to the end of the episode (seed 002's payload step);
    * a **braking** at ``decel`` [m/s^2], ``T_pitch = -M d h`` (:func:`braking`), ramped
      over ``rise`` [s] and held for ``duration`` [s];
    * a **turn** at ``lat_accel`` [m/s^2] to either side with equal odds,
      ``T_roll = +-M a_y h`` (:func:`cornering`), ramped and held the same way.

    Every magnitude and duration is drawn uniformly from its ``(low, high)`` range.
    ``cg_height`` [m] is the CG's height above the pitch and roll axes (seed 002 gives
    none; the project's 0.5 m, as in ``baselines.smith_wang_checks``).  The defaults are
    project choices whose upper ends are seed 002's load steps: 200 kg on a 1600 kg body
    (one eighth; its quarter car's 50 kg is a fifth), braking at 6 m/s^2, a turn at
    4 m/s^2.  ``events=0`` draws no load.  ``event_kinds`` names the kinds drawn (empty:
    every kind the car has); :meth:`step` is seed 002's step of one kind as a draw."""

    events: int = 2
    payload_fraction: tuple[float, float] = (0.0, 0.2)
    decel: tuple[float, float] = (1.0, 6.0)
    lat_accel: tuple[float, float] = (1.0, 4.0)
    duration: tuple[float, float] = (1.0, 5.0)
    rise: float = 0.5
    cg_height: float = 0.5
    start: tuple[float, float] = (0.0, 8.0)
    event_kinds: tuple[str, ...] = ()

    def __post_init__(self):
        owner = "LoadDraw"
        object.__setattr__(self, "events", check_integer(owner, "events", self.events, 0))
        kinds = self.event_kinds
        if isinstance(kinds, str) or not all(k in EVENT_CHANNELS for k in kinds):
            raise ValueError(f"{owner}.event_kinds must be a list of {list(EVENT_CHANNELS)}, "
                             f"got {kinds!r}")
        object.__setattr__(self, "event_kinds", tuple(kinds))
        for name in ("payload_fraction", "decel", "lat_accel", "duration", "start"):
            object.__setattr__(self, name, _range(owner, name, getattr(self, name)))
        if self.payload_fraction[1] >= 1.0:
            raise ValueError(f"{owner}.payload_fraction must stay below the body mass (< 1), "
                             f"got {self.payload_fraction!r}")
        object.__setattr__(self, "rise", check_nonnegative(owner, "rise", self.rise))
        object.__setattr__(self, "cg_height", check_positive(owner, "cg_height",
                                                             self.cg_height))

    @classmethod
    def from_any(cls, value: LoadDraw | Mapping[str, Any] | str) -> LoadDraw:
        """``value`` as a ``LoadDraw``: itself, ``"random"`` (the defaults), or a mapping
        of its fields (the rest at their defaults, checked; ranges as lists too, as JSON
        and YAML give them), the form a run record and a hyperparameter file hold."""
        if isinstance(value, cls):
            return value
        if isinstance(value, str) and value == "random":
            return cls()
        if isinstance(value, Mapping):
            return replace_checked(cls(), **value)
        raise ValueError(f"LoadDraw: expected a LoadDraw, 'random' or a mapping of its "
                         f"fields, got {value!r}")

    @classmethod
    def step(cls, kind: str, t0: float, hold: float) -> LoadDraw:
        """Seed 002's load step of ``kind`` (Section VI; the upper ends of the ranges
        above: a payload of a fifth of the body mass, braking at 6 m/s^2, a turn at
        4 m/s^2, to a side drawn per episode) as a draw of that one event, starting at
        ``t0`` [s] after the episode's start and held for ``hold`` [s] (past the
        episode's end for a step)."""
        if kind not in EVENT_CHANNELS:
            raise ValueError(f"LoadDraw.step: unknown load step {kind!r}; the steps are "
                             f"{list(EVENT_CHANNELS)}")
        top = cls()
        return cls(events=1, event_kinds=(kind,), start=(t0, t0), duration=(hold, hold),
                   **{name: (getattr(top, name)[1],) * 2
                      for name in ("payload_fraction", "decel", "lat_accel")})

    def kinds(self, channels: Sequence[str]) -> tuple[str, ...]:
        """The kinds of event a car with load inputs ``channels`` can have (of
        ``event_kinds``, when it names any)."""
        return tuple(k for k, c in EVENT_CHANNELS.items() if c in channels
                     and (not self.event_kinds or k in self.event_kinds))

    def draw(self, rng: np.random.Generator, channels: Sequence[str],
             body_mass: float) -> LoadScenario:
        """One episode's loads for a car with load inputs ``channels`` and body mass
        ``body_mass`` [kg], from ``rng`` (the same generator state gives the same
        scenario).  Its name lists the events, as
        ``"payload 31 kg at 2.4 s, braking 3.1 m/s^2 at 6.0 s"``."""
        m = check_positive("LoadDraw.draw", "body_mass", body_mass)
        kinds = self.kinds(channels)
        if not kinds:
            wanted = self.event_kinds or tuple(EVENT_CHANNELS)
            raise ValueError(f"LoadDraw: a car with load inputs {list(channels)} has none of "
                             f"{sorted({EVENT_CHANNELS[k] for k in wanted})} (for the "
                             f"events {list(wanted)})")
        ramps, words = [], []
        for _ in range(self.events):
            kind = kinds[int(rng.integers(len(kinds)))]
            t0 = float(rng.uniform(*self.start))
            if kind == "payload":
                mass = float(rng.uniform(*self.payload_fraction)) * m
                ramps.append(LoadRamp("Fs", -mass * G_ACC, t0))
                words.append(f"payload {mass:.0f} kg at {t0:.1f} s")
                continue
            hold = float(rng.uniform(*self.duration))
            if kind == "braking":
                d = float(rng.uniform(*self.decel))
                ramps.append(LoadRamp("T_pitch", -m * d * self.cg_height, t0, self.rise,
                                      t0 + self.rise + hold))
                words.append(f"braking {d:.1f} m/s^2 at {t0:.1f} s")
            else:
                a = float(rng.uniform(*self.lat_accel)) * (1.0 if rng.random() < 0.5 else -1.0)
                ramps.append(LoadRamp("T_roll", m * a * self.cg_height, t0, self.rise,
                                      t0 + self.rise + hold))
                words.append(f"turn {a:+.1f} m/s^2 at {t0:.1f} s")
        return LoadScenario(tuple(ramps), ", ".join(words) or "none")
