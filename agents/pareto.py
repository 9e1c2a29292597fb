"""Trade-off curves of the classical designs, and where a learned policy sits on them.

A design of ``baselines.lqr`` and ``baselines.mpc`` weighs the env's reward terms in its
cost (``baselines.lqr.reward_cost``: Wk-weighted heave acceleration, pitch and roll
accelerations, tire load, travel and effort).  Sweeping the comfort weight against the
others, at their defaults, traces the design's trade-off between ``a_w`` and pitch (and
roll), travel and tire load: one point per weight.

* :func:`design_points`: a design's points over comfort weights, per (road, speed) cell,
  on the validation episodes (the corner plants, road seeds from
  ``VALIDATION_SEED_BASE``, as model selection's), each the means over the episodes.
* :func:`policy_points`: any policy's (an agent's run, a baseline) point per cell on the
  same episodes.
* :func:`dominating`: the points of a curve that beat a policy's point on ``a_w`` and on
  pitch and roll at once (:data:`AT_ONCE`), with travel and tire load no worse
  (:data:`NO_WORSE`): the Pareto bar is met in a cell where there are none.

``python -m reports.pareto`` runs a sweep, writes ``pareto.json``, the table and the
figure.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

import suspension_env  # noqa: F401  (registers the env ids)

from .protocol import Cell, PolicySpec, corner_episodes, resolve_policy, run_block
from .seeds import VALIDATION_SEED_BASE

#: the comfort weights of a sweep (the reward's other weights at their defaults)
COMFORT_WEIGHTS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
#: the designs swept by default: those that read what a production car measures
#: (``mpc``, ``lqr`` read the full state and the road: ``--designs`` takes them too)
DESIGNS = ("lqg", "mpc_kalman")
#: a curve's point dominates a policy's when it is better on all of these at once ...
AT_ONCE = ("a_w", "pitch_acc_rms", "roll_acc_rms")
#: ... and no worse on these
NO_WORSE = ("travel_rms", "dynamic_tire_load_ratio")
#: the metrics of a point: means over its episodes (nan where the car lacks one), and
#: the fraction of its episodes that ended at the bump stop
POINT_METRICS = AT_ONCE + NO_WORSE + ("working_space_exceed_fraction",)


def validation_episodes(env_id: str, seeds: int) -> list[tuple[str, dict, int]]:
    """The corner plants, ``seeds`` road seeds each from ``VALIDATION_SEED_BASE`` (those of
    ``agents.protocol.corner_scores`` on the validation seeds)."""
    return corner_episodes(env_id, seeds, VALIDATION_SEED_BASE)


def _point(rows: list[dict]) -> dict:
    out = {m: float(np.mean([r[m] for r in rows])) for m in POINT_METRICS}
    out["terminated"] = float(np.mean([bool(r["terminated"]) for r in rows]))
    return out


def design_points(env_id: str, design: str, cells: Sequence[Cell],
                  weights: Sequence[float] = COMFORT_WEIGHTS, seeds: int = 2,
                  seconds: float = 20.0) -> list[dict]:
    """One point per (comfort weight, cell) of baseline ``design`` designed with reward
    weights ``comfort=w`` (the rest at their defaults), for the cell's road and speed."""
    import baselines
    resolve_policy(design, env_id)  # (an unknown design is refused before it runs)
    if not weights or any(not (isinstance(w, int | float) and math.isfinite(w) and w > 0)
                          for w in weights):
        raise ValueError(f"comfort weights must be positive numbers, got {list(weights)}")
    episodes = validation_episodes(env_id, seeds)
    out = []
    for w in weights:
        kw = {**baselines.env_kwargs(design, env_id), "reward_weights": {"comfort": float(w)}}
        for road, speed in cells:
            rows = run_block(lambda env: baselines.make(design, env), kw, env_id, road,
                             float(speed), episodes, seconds)
            out.append({"policy": design, "comfort_weight": float(w), "road": road,
                        "speed": float(speed), **_point(rows)})
    return out


def policy_points(spec: PolicySpec, env_id: str, cells: Sequence[Cell], seeds: int = 2,
                  seconds: float = 20.0) -> list[dict]:
    """A policy's (a run directory, a loaded agent, a baseline's name) point per cell, on
    the episodes of :func:`design_points`."""
    label, make, kw = resolve_policy(spec, env_id)
    episodes = validation_episodes(env_id, seeds)
    return [{"policy": label, "comfort_weight": None, "road": road, "speed": float(speed),
             **_point(run_block(make, kw, env_id, road, float(speed), episodes, seconds))}
            for road, speed in cells]


def _better(a: float, b: float, strictly: bool) -> bool:
    """``a`` better (lower) than ``b``; a metric the car lacks (nan in both) counts as
    neither better nor worse."""
    if math.isnan(a) and math.isnan(b):
        return True
    return a < b if strictly else a <= b


def dominating(point: dict, curve: Sequence[dict]) -> list[dict]:
    """The points of ``curve`` in ``point``'s cell that are better than it on every metric
    of :data:`AT_ONCE` (the car has) and no worse on :data:`NO_WORSE`."""
    same = [c for c in curve if c["road"] == point["road"] and c["speed"] == point["speed"]]
    return [c for c in same
            if all(_better(c[m], point[m], True) for m in AT_ONCE)
            and all(_better(c[m], point[m], False) for m in NO_WORSE)]


def better_at_once(point: dict, curve: Sequence[dict]) -> list[dict]:
    """The points of ``curve`` in ``point``'s cell better than it on every metric of
    :data:`AT_ONCE`, whatever their travel and tire load."""
    return [c for c in curve if c["road"] == point["road"] and c["speed"] == point["speed"]
            and all(_better(c[m], point[m], True) for m in AT_ONCE)]


def pareto_check(points: Sequence[dict], curves: Sequence[dict]) -> list[dict]:
    """Per policy point: its cell, whether the bar is met (no curve point dominates it),
    the dominating designs as ``"<design> w=<comfort weight>"``, and how many curve
    points beat it on :data:`AT_ONCE` alone (with more travel or tire load where they do
    not dominate it)."""
    out = []
    for p in points:
        dom = dominating(p, curves)
        out.append({"policy": p["policy"], "road": p["road"], "speed": p["speed"],
                    "met": not dom,
                    "dominated_by": [f"{c['policy']} w={c['comfort_weight']:g}" for c in dom],
                    "better_at_once": len(better_at_once(p, curves))})
    return out


__all__ = ["AT_ONCE", "COMFORT_WEIGHTS", "DESIGNS", "NO_WORSE", "POINT_METRICS",
           "better_at_once", "design_points", "dominating", "pareto_check", "policy_points",
           "validation_episodes"]
