"""The episode metrics as the experiments report them: the env's own summary
(``info["episode_metrics"]``, ``suspension_env.envs.rewards.METRICS``) under the env's
own names, each one number per episode.

A per-corner metric (an array in wheel order: travel, working space, tire load, actuator
force and power) is reported at its worst corner (:func:`worst_corner`, the largest over
the corners); a metric the car does not have (a quarter car's pitch) is nan.  Beside them
``terminated``: the bump stop or the observation bound ended the episode.  The
benchmark's rows, the validation scores and the TensorBoard scalars all go through
:func:`episode_row`, so a metric has one name and one reduction everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from suspension_env.envs.rewards import METRICS as ENV_METRICS

#: an episode row's metrics: every episode metric of the env, by the env's name
METRICS = tuple(m.name for m in ENV_METRICS)
#: each metric's unit (the env's)
UNITS = {m.name: m.unit for m in ENV_METRICS}
#: an episode row's outcome beside the metrics
OUTCOME = "terminated"


@dataclass(frozen=True)
class Column:
    """How a table shows one metric: its header (the unit shown), the factor from the
    env's unit to the one shown, and the digits after the point."""

    header: str
    scale: float = 1.0
    digits: int = 3

    def cell(self, value: float | None) -> str:
        """The value as shown; "-" for a metric the car lacks (nan) or a missing value."""
        if value is None or not math.isfinite(value):
            return "-"
        return f"{self.scale * value:.{self.digits}f}"


#: every metric's column in the tables, the outcome's too: one header per metric name
COLUMNS = {
    "a_w": Column("a_w [m/s^2]"),
    "vdv": Column("VDV [m/s^1.75]"),
    "pitch_acc_rms": Column("pitch acc [rad/s^2]"),
    "roll_acc_rms": Column("roll acc [rad/s^2]"),
    "travel_rms": Column("travel r.m.s. [mm]", 1e3, 1),
    "travel_peak": Column("travel peak [mm]", 1e3, 1),
    "working_space_exceed_fraction": Column("working space exceeded [% of steps]", 100.0, 2),
    "dynamic_tire_load_ratio": Column("dynamic tire load ratio"),
    "actuator_force_rms": Column("actuator force r.m.s. [N]", 1.0, 0),
    "actuator_force_peak": Column("actuator force peak [N]", 1.0, 0),
    "actuator_power_mean": Column("actuator power [W]", 1.0, 1),
    OUTCOME: Column("terminated [share]", 1.0, 2),
}


def header(metric: str) -> str:
    """The table header of ``metric`` (a name of :data:`METRICS` or :data:`OUTCOME`)."""
    return COLUMNS[metric].header


def cell(metric: str, value: float | None) -> str:
    """``value`` of ``metric`` as a table shows it (:class:`Column`)."""
    return COLUMNS[metric].cell(value)


def worst_corner(value: float | np.ndarray) -> float:
    """An episode metric as one number: a per-corner metric (an array, wheel order) at its
    largest corner, a scalar as it is."""
    return float(np.max(value))


def episode_row(episode_metrics: dict) -> dict[str, float]:
    """Every metric of :data:`METRICS` from one episode's ``info["episode_metrics"]``, as
    one number each (nan for a metric the car does not have)."""
    return {k: worst_corner(episode_metrics[k]) if k in episode_metrics else math.nan
            for k in METRICS}


__all__ = ["COLUMNS", "METRICS", "OUTCOME", "UNITS", "Column", "cell", "episode_row",
           "header", "worst_corner"]
