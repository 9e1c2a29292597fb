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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..validation import check_finite, check_nonnegative, check_positive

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
