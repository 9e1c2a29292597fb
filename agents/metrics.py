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

import numpy as np

from suspension_env.envs.rewards import METRICS as ENV_METRICS

#: an episode row's metrics: every episode metric of the env, by the env's name
METRICS = tuple(m.name for m in ENV_METRICS)
#: each metric's unit (the env's)
UNITS = {m.name: m.unit for m in ENV_METRICS}
#: an episode row's outcome beside the metrics
OUTCOME = "terminated"


def worst_corner(value: float | np.ndarray) -> float:
    """An episode metric as one number: a per-corner metric (an array, wheel order) at its
    largest corner, a scalar as it is."""
    return float(np.max(value))


def episode_row(episode_metrics: dict) -> dict[str, float]:
    """Every metric of :data:`METRICS` from one episode's ``info["episode_metrics"]``, as
    one number each (nan for a metric the car does not have)."""
    return {k: worst_corner(episode_metrics[k]) if k in episode_metrics else math.nan
            for k in METRICS}


__all__ = ["METRICS", "OUTCOME", "UNITS", "episode_row", "worst_corner"]
