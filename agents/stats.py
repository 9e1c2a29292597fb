"""Statistics over episode rows and over training seeds: 95 % confidence intervals
(Student t over episodes or seeds; rliable's stratified bootstrap of the interquartile
mean over training seeds x plants, Agarwal et al. 2021), paired changes against a
reference policy on identical episodes, and the bar a learned policy is held to.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence

import numpy as np
from scipy import stats

from .metrics import METRICS, OUTCOME


def t_half_width(values: Sequence[float] | np.ndarray) -> float:
    """The half-width of the 95 % Student-t confidence interval of the mean of
    ``values``; nan for fewer than two."""
    x = np.asarray(values, dtype=float)
    if len(x) < 2:
        return float("nan")
    return float(stats.t.ppf(0.975, len(x) - 1) * np.std(x, ddof=1) / np.sqrt(len(x)))


def summarize(rows: list[dict], reference: str = "passive") -> list[dict]:
    """Per policy, road, speed and plant group (nominal / corners / random): mean and 95 %
    half-width of each metric over its episodes, and the mean paired change against
    ``reference`` in percent (``nan`` when the reference was not run)."""

    def group(label):
        return label.rstrip("0123456789")

    keyed = {}
    for r in rows:
        keyed.setdefault((r["policy"], r["road"], r["speed"], group(r["plant"])), []).append(r)
    ref = {(r["road"], r["speed"], r["plant"], r["seed"]): r for r in rows
           if r["policy"] == reference}
    out = []
    for (pol, road, speed, grp), rs in keyed.items():
        row = {"policy": pol, "road": road, "speed": speed, "plants": grp, "episodes": len(rs)}
        for m in (*METRICS, OUTCOME):
            x = np.array([float(r[m]) for r in rs])
            row[m], row[f"{m}_ci95"] = float(np.mean(x)), t_half_width(x)
            pairs = [(float(r[m]), float(ref[(r["road"], r["speed"], r["plant"], r["seed"])][m]))
                     for r in rs if (r["road"], r["speed"], r["plant"], r["seed"]) in ref]
            ch = [100 * (a / b - 1) for a, b in pairs if b not in (0.0,) and np.isfinite(b)]
            row[f"{m}_vs_{reference}_pct"] = float(np.mean(ch)) if ch else float("nan")
        out.append(row)
    return out


def seed_groups(policies: Iterable[str]) -> dict[str, list[str]]:
    """Policy labels that differ only in a trailing ``-s<training seed>`` (the runs of one
    configuration), as ``{configuration: [labels]}``; groups of two or more only."""
    groups = {}
    for p in dict.fromkeys(policies):
        m = re.fullmatch(r"(.+)-s\d+", p)
        if m:
            groups.setdefault(m.group(1), []).append(p)
    return {k: v for k, v in groups.items() if len(v) > 1}


def configurations(policies: Iterable[str]) -> dict[str, list[str]]:
    """``{configuration: [its runs]}``: the seed groups (:func:`seed_groups`), and each
    policy in none of them on its own (a baseline, a single run), in first-seen order."""
    policies = list(dict.fromkeys(policies))
    groups = seed_groups(policies)
    configs = dict(groups)
    configs.update({p: [p] for p in policies if not any(p in m for m in groups.values())})
    return configs


def aggregate(rows: list[dict], reference: str = "passive", reps: int = 2000,
              seed: int = 0) -> list[dict]:
    """The field's summary of a learned configuration over its training seeds (rliable,
    Agarwal et al. 2021): per configuration (``seed_groups``), road and speed, the
    interquartile mean over (training seed x plant) of the ``a_w`` change against
    ``reference`` in percent (each plant's change averaged over its road seeds) and its
    95 % stratified-bootstrap interval (plants are the strata); the per-seed means
    beside it (:func:`change_against`)."""
    groups = seed_groups([r["policy"] for r in rows])
    out = []
    for config, members in groups.items():
        for road, speed in dict.fromkeys((r["road"], r["speed"]) for r in rows):
            res = change_against(rows, members, reference, road, speed, reps, seed)
            if res is not None:
                out.append({"policy": config, **res})
    return out


def change_against(rows: list[dict], members: Sequence[str], reference: str, road: str,
                   speed: float,
                   reps: int = 2000, seed: int = 0) -> dict | None:
    """The ``a_w`` change of the policies ``members`` (one configuration's training
    seeds, or a single policy) against ``reference`` on identical episodes, in percent:
    each plant's paired change averaged over its road seeds; with two or more members
    the interquartile mean over (member x plant) and its 95 % stratified-bootstrap
    interval (rliable; plants the strata), with one the mean over plants and its 95 %
    t-interval.  ``None`` when ``reference`` or a member was not run on every plant."""
    scores = _plant_scores(rows, members, reference, road, speed)
    plants = scores.shape[1]
    if not plants or not np.isfinite(scores).all():
        return None
    return {"road": road, "speed": speed, "reference": reference,
            "training_seeds": len(members), "plants": plants,
            **_estimate(scores, reps, seed),
            "per_seed_pct": [float(v) for v in scores.mean(axis=1)]}


def _estimate(scores: np.ndarray, reps: int, seed: int) -> dict:
    """The change over a ``(runs, strata)`` score matrix [%]: with two or more runs
    rliable's interquartile mean and its 95 % stratified-bootstrap interval (each column
    a stratum), with one the mean and its 95 % t-interval."""
    if len(scores) > 1:
        from rliable import library as rly
        from rliable import metrics
        point, interval = rly.get_interval_estimates(
            {"x": scores}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps,
            random_state=np.random.RandomState(seed))
        est, lo, hi = (float(point["x"][0]), float(interval["x"][0, 0]),
                       float(interval["x"][1, 0]))
    else:
        est, half = float(np.mean(scores[0])), t_half_width(scores[0])
        lo, hi = est - half, est + half
    return {"a_w_change_pct": est, "ci95_low": lo, "ci95_high": hi,
            "statistic": "IQM" if len(scores) > 1 else "mean"}


def grid_aggregate(rows: list[dict], reference: str = "passive", reps: int = 2000,
                   seed: int = 0) -> list[dict]:
    """Per configuration (:func:`configurations`: the seed groups and every other policy
    on its own, the reference included), the ``a_w`` change against ``reference`` over
    the whole grid of (road, speed) cells the rows hold: every cell's change (each
    plant's paired change averaged over its road seeds, then over the plants and the
    training seeds, the scores :func:`change_against` takes for a cell), their mean over
    the cells (``mean_change_pct``, the mean of the per-cell rows) and the worst cell
    (the largest change, ``worst_cell``); and rliable's interquartile mean over
    (training seed x cell x plant) with its 95 % stratified-bootstrap interval (each
    (cell, plant) a stratum), or for a single run the mean and its t-interval.  A
    configuration not run on every cell and plant of the reference is left out."""
    cells = list(dict.fromkeys((r["road"], r["speed"]) for r in rows
                               if r["policy"] == reference))
    out = []
    for config, members in configurations(r["policy"] for r in rows).items():
        per_cell = [_plant_scores(rows, members, reference, road, speed)
                    for road, speed in cells]
        if not cells or not all(c.size and np.isfinite(c).all() for c in per_cell):
            continue
        changes = [float(np.mean(c)) for c in per_cell]
        worst = int(np.argmax(changes))
        out.append({"policy": config, "reference": reference, "training_seeds": len(members),
                    "cells": [{"road": road, "speed": speed, "a_w_change_pct": ch}
                              for (road, speed), ch in zip(cells, changes)],
                    "mean_change_pct": float(np.mean(changes)),
                    "worst_cell": {"road": cells[worst][0], "speed": cells[worst][1],
                                   "a_w_change_pct": changes[worst]},
                    **_estimate(np.hstack(per_cell), reps, seed)})
    return out


def _plant_scores(rows: list[dict], members: Sequence[str], reference: str, road: str,
                  speed: float) -> np.ndarray:
    """``(members, plants)``: each member's paired ``a_w`` change against ``reference``
    at each plant of the cell, averaged over the plant's road seeds [%]; nan where a
    member has no episode of the plant paired with the reference's."""
    cell = [r for r in rows if r["road"] == road and r["speed"] == speed]
    ref = {(r["plant"], r["seed"]): r["a_w"] for r in cell if r["policy"] == reference}
    plants = list(dict.fromkeys(p for p, _ in ref))
    changes: dict[tuple[str, str], list[float]] = {}
    for r in cell:  # (one pass: every member's paired change, by plant)
        if r["policy"] in members and (r["plant"], r["seed"]) in ref:
            changes.setdefault((r["policy"], r["plant"]), []).append(
                100 * (r["a_w"] / ref[(r["plant"], r["seed"])] - 1))
    scores = np.full((len(members), len(plants)), np.nan)
    for i, pol in enumerate(members):
        for j, plant in enumerate(plants):
            if (pol, plant) in changes:
                scores[i, j] = np.mean(changes[(pol, plant)])
    return scores


#: the bar a learned policy is held to: its side metrics may be at most this factor worse
#: than those of the baseline with the lowest a_w at the same plant
BAR_SIDE_FACTOR = 1.10


BAR_SIDE_METRICS = ("pitch_acc_rms", "roll_acc_rms", "working_space_exceed_fraction",
                    "dynamic_tire_load_ratio")


def bar_check(rows: list[dict], agents: Sequence[str], baselines_: Sequence[str],
              ) -> list[dict]:
    """Per agent, road, speed and plant: does it beat every baseline on mean ``a_w``
    (over the road seeds), with each of ``BAR_SIDE_METRICS`` no more than
    ``BAR_SIDE_FACTOR`` times the best (lowest-``a_w``) baseline's?"""
    mean = {}
    for r in rows:
        mean.setdefault((r["policy"], r["road"], r["speed"], r["plant"]), []).append(r)
    out = []
    for agent in agents:
        for (pol, road, speed, plant), rs in mean.items():
            if pol != agent:
                continue
            m = {k: np.mean([float(r[k]) for r in rs]) for k in ("a_w",) + BAR_SIDE_METRICS}
            base = {b: {k: np.mean([float(r[k]) for r in mean[(b, road, speed, plant)]])
                        for k in ("a_w",) + BAR_SIDE_METRICS}
                    for b in baselines_ if (b, road, speed, plant) in mean}
            best = min(base, key=lambda b: base[b]["a_w"])
            # (a small absolute slack: the working-space share is often 0 for both)
            worse = [k for k in BAR_SIDE_METRICS if np.isfinite(m[k])
                     and m[k] > BAR_SIDE_FACTOR * base[best][k] + 1e-9]
            out.append({"policy": agent, "road": road, "speed": speed, "plant": plant,
                        "a_w": m["a_w"], "best_baseline": best,
                        "best_baseline_a_w": base[best]["a_w"],
                        "vs_best_pct": 100 * (m["a_w"] / base[best]["a_w"] - 1),
                        "beats_all": bool(m["a_w"] < base[best]["a_w"]),
                        "side_metrics_worse": worse})
    return out


#: the grid bar's side conditions (the per-cell bar of a generalist): the working space
#: exceeded, the share of episodes ended at the bump stop, and the tire load, each at
#: most ``BAR_SIDE_FACTOR`` times the best sensor-level baseline's in the cell (pitch and
#: roll are held to the Pareto bar instead, ``agents.pareto``)
GRID_BAR_SIDE_METRICS = ("working_space_exceed_fraction", OUTCOME, "dynamic_tire_load_ratio")


def grid_bar(rows: list[dict], agents: Sequence[str], sensor_level: Sequence[str],
             privileged: Sequence[str] = ()) -> list[dict]:
    """Per configuration of ``agents`` (seed groups pooled, :func:`configurations`) and
    (road, speed) cell: its mean ``a_w`` over the cell's episodes (plants x road seeds x
    training seeds) against the best of ``sensor_level`` there (the lowest mean
    ``a_w``), whether it beats it with each of :data:`GRID_BAR_SIDE_METRICS` no more
    than ``BAR_SIDE_FACTOR`` times that baseline's, and its gap to the best of
    ``privileged`` (the full-state and road-reading designs) in percent."""
    by_policy_cell: dict[tuple, list[dict]] = {}  # (one pass over the rows)
    for r in rows:
        by_policy_cell.setdefault((r["policy"], r["road"], r["speed"]), []).append(r)

    def means(pols, road, speed):
        rs = [r for p in pols for r in by_policy_cell.get((p, road, speed), [])]
        if not rs:
            return None
        return {k: float(np.mean([float(r[k]) for r in rs]))
                for k in ("a_w",) + GRID_BAR_SIDE_METRICS}
    cells = list(dict.fromkeys((r["road"], r["speed"]) for r in rows))
    configs = configurations([r["policy"] for r in rows if r["policy"] in agents])
    out = []
    for config, members in configs.items():
        for road, speed in cells:
            m = means(members, road, speed)
            base = {b: v for b in sensor_level if (v := means({b}, road, speed))}
            if m is None or not base:
                continue
            best = min(base, key=lambda b: base[b]["a_w"])
            worse = [k for k in GRID_BAR_SIDE_METRICS if np.isfinite(m[k])
                     and m[k] > BAR_SIDE_FACTOR * base[best][k] + 1e-9]
            beats = bool(m["a_w"] < base[best]["a_w"])
            row = {"policy": config, "road": road, "speed": speed, "a_w": m["a_w"],
                   "best_baseline": best, "best_baseline_a_w": base[best]["a_w"],
                   "vs_best_pct": 100 * (m["a_w"] / base[best]["a_w"] - 1),
                   "beats_best": beats, "side_metrics_worse": worse,
                   "met": beats and not worse, **{k: m[k] for k in GRID_BAR_SIDE_METRICS},
                   "best_baseline_side": {k: base[best][k] for k in GRID_BAR_SIDE_METRICS}}
            priv = {b: v for b in privileged if (v := means({b}, road, speed))}
            if priv:
                top = min(priv, key=lambda b: priv[b]["a_w"])
                row.update(best_privileged=top, best_privileged_a_w=priv[top]["a_w"],
                           vs_privileged_pct=100 * (m["a_w"] / priv[top]["a_w"] - 1))
            out.append(row)
    return out


def seed_summary(final_returns: dict[tuple[str, str], list[float]]) -> list[dict]:
    """Per (env id, algorithm): the final evaluation returns of its training seeds, their
    mean and 95 % t-interval half-width (nan for a single seed)."""
    return [{"env_id": env_id, "algo": algo, "seeds": len(values),
             "final_eval_mean": float(np.mean(values)),
             "ci95_half_width": t_half_width(values),
             "per_seed": [float(x) for x in values]}
            for (env_id, algo), values in final_returns.items()]


__all__ = ["BAR_SIDE_FACTOR", "BAR_SIDE_METRICS", "GRID_BAR_SIDE_METRICS", "aggregate",
           "bar_check", "change_against", "configurations", "grid_aggregate", "grid_bar",
           "seed_groups", "seed_summary", "summarize", "t_half_width"]
