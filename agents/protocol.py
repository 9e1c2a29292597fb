"""The evaluation protocol: identical episodes for baselines and agents on the batched
vector env, one ``predict`` interface, and the episodes' metrics.

* :func:`benchmark`: every policy on the same (road, speed, plant, seed) grid, one row
  of metrics per episode (``agents.benchmark`` is its command line).  The test episodes'
  road seeds and random plants come from ``agents.seeds.TEST_SEED_BASE``.
* :func:`corner_scores`: a policy at the corner plants of its env (the closing table of
  ``train.py``), on the test seeds or on the validation seeds.
* :func:`validate`: model selection, the final or the best model of a run, whichever
  scores better on the validation episodes: the lower mean ``a_w`` at class C and
  20 m/s for a run trained there, the lower mean ``a_w`` change against passive over the
  grid's road cells for one trained over drawn roads or speeds
  (:func:`validation_cells`).

Metrics per episode: the env's own ``info["episode_metrics"]`` under the env's names,
one number each (``agents.metrics``), and ``terminated``.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

import suspension_env  # noqa: F401  (registers the env ids)
from suspension_env.envs.config import check_speed
from suspension_env.envs.roads import parse_roads
from suspension_env.physics.loads import CHANNELS, EVENT_CHANNELS, LoadDraw

from . import runs
from .config import count
from .metrics import OUTCOME, episode_row
from .policy import AgentPolicy, load_policy, read_run, run_name
from .seeds import TEST_SEED_BASE, VALIDATION_SEED_BASE

if TYPE_CHECKING:
    from baselines.base import Policy

#: a policy as the protocol takes it: a baseline's name, a run directory, or a loaded agent
PolicySpec = str | AgentPolicy
#: an episode: (plant label, plant parameters, road seed)
Episode = tuple[str, dict, int]

#: the closing table's episodes: class C at 20 m/s, 20 s after the run-in, 2 road seeds
ROAD, SPEED, SECONDS, SEEDS = "iso:C", 20.0, 20.0, 2


#: the per-corner means ``corner_scores`` reports (benchmark metric names)
CORNER_METRICS = ("a_w", "pitch_acc_rms", "roll_acc_rms", "dynamic_tire_load_ratio",
                  "working_space_exceed_fraction", "travel_rms")



#: the validation episodes of model selection: road seeds per corner and their length [s]
VAL_SEEDS, VAL_SECONDS = 3, 30.0
#: road seeds per corner and cell when a run is selected on the grid's road cells
#: (:func:`validation_cells`)
GRID_VAL_SEEDS = 1
#: the selection score on several cells: the mean of the cells' ``a_w`` change against
#: passive [%] (:func:`grid_change`)
GRID_OBJECTIVE = "a_w_change_pct"

#: a cell's road may carry one of seed 002's load steps: ``"flat+braking"`` is the
#: braking step (``LoadDraw.step``) on a flat road
LOAD_STEP_MARK = "+"
#: when a cell's load step starts [s] after the episode's start (held to its end)
LOAD_STEP_T0 = 1.0
#: the env keywords a cell sets: a policy's own (an agent's training keywords) never
#: replace them, so that every policy meets the same episodes
CELL_KEYS = ("road", "speed", "load", "episode_seconds", "max_episode_steps", "randomize")
#: the benchmark's default grid: every (road, speed) of these, plus :func:`default_cells`
GRID_ROADS, GRID_SPEEDS = ("iso:B", "iso:C", "iso:D"), (10.0, 20.0, 30.0)
#: the speed [m/s] of the default grid's bump and load-step cells (the ids' own)
EXTRA_CELL_SPEED = 20.0
#: a (road, speed) cell of the grid
Cell = tuple[str, float]


def load_channels(env_id: str) -> tuple[str, ...]:
    """The body-load inputs of ``env_id``'s model (``Fs``, ``T_pitch``, ``T_roll``)."""
    return tuple(i for i in gym.make(env_id).unwrapped.linear_model().input_labels
                 if i in CHANNELS)


#: seed 002's load steps the default grid leaves out.  A turn's roll moment on a flat
#: road rolls the left-right symmetric car about its roll axis without heaving it, so
#: the passive car's heave ``a_w`` there is zero and a change against it undefined (a
#: controller that heaves the body in a turn shows as worse by "infinitely many" %).
#: The step stays available as ``--cells flat+cornering@20``, where the benchmark's
#: per-policy tables show its roll.
GRID_LEFT_OUT = ("cornering",)


def default_cells(env_id: str) -> list[Cell]:
    """The cells beyond roads x speeds in the default grid: seed 000's bump and each of
    seed 002's load steps that ``env_id`` has the load input for (but
    :data:`GRID_LEFT_OUT`), on a flat road, all at :data:`EXTRA_CELL_SPEED`."""
    kinds = [k for k in LoadDraw().kinds(load_channels(env_id)) if k not in GRID_LEFT_OUT]
    return [("bump", EXTRA_CELL_SPEED)] + [(f"flat{LOAD_STEP_MARK}{k}", EXTRA_CELL_SPEED)
                                           for k in kinds]


def parse_cell(text: str) -> Cell:
    """``"ROAD@SPEED"`` (``"bump@20"``, ``"flat+braking@20"``) as a cell."""
    road, sep, speed = text.rpartition("@")
    try:
        value = float(speed)
    except ValueError:
        value = None
    if not sep or not road or value is None:
        raise ValueError(f"a cell is ROAD@SPEED (e.g. bump@20 or flat+braking@20), got "
                         f"{text!r}")
    return road, value


def cell_keywords(road: str, speed: float, seconds: float) -> dict:
    """The env keywords of a cell, its episodes ``seconds`` long on the plant the reset
    pins: its road, its speed and, for ``"ROAD+KIND"``, seed 002's load step of that kind
    (``LoadDraw.step``, from :data:`LOAD_STEP_T0` to the end)."""
    base, mark, kind = road.partition(LOAD_STEP_MARK)
    load = LoadDraw.step(kind, LOAD_STEP_T0, seconds) if mark else None
    return {"road": base, "speed": speed, "episode_seconds": seconds, "randomize": False,
            "load": load}


def check_cells(env_id: str, cells: Sequence[Cell]) -> None:
    """Refuse, before any episode runs, a cell whose load step the car has no input for
    (or which is no load step), naming it."""
    channels = load_channels(env_id)
    for road, _ in cells:
        base, mark, kind = road.partition(LOAD_STEP_MARK)
        if not mark:
            continue
        if not base or kind not in EVENT_CHANNELS:
            raise ValueError(f"cell road {road!r}: ROAD+KIND needs a road and one of seed "
                             f"002's load steps {list(EVENT_CHANNELS)}")
        if EVENT_CHANNELS[kind] not in channels:
            raise ValueError(f"cell road {road!r}: {env_id} has no {EVENT_CHANNELS[kind]} "
                             f"input (its load inputs: {list(channels)})")


def resolve_policy(spec: PolicySpec, env_id: str,
                   ) -> tuple[str, Callable[[gym.Env], Policy], dict]:
    """``(label, make(env), env_kwargs)`` for a baseline name, a run directory or a
    loaded ``AgentPolicy``."""
    import baselines

    if isinstance(spec, AgentPolicy) or (isinstance(spec, str) and os.path.isdir(spec)):
        agent = spec if isinstance(spec, AgentPolicy) else load_policy(spec)
        if agent.env_id != env_id:
            raise ValueError(f"{spec} was trained on {agent.env_id}, not {env_id}")
        return agent.name, (lambda env: agent), agent.env_kwargs
    if spec not in baselines.available(env_id):
        raise ValueError(f"{spec!r} is neither a run directory nor a baseline for {env_id} "
                         f"(baselines there: {baselines.available(env_id)})")
    return spec, (lambda env: baselines.make(spec, env)), baselines.env_kwargs(spec, env_id)


def policy_label(spec: PolicySpec) -> str:
    """The row label of a ``--policies`` entry: a baseline's name, a run's name
    (``run.json``'s ``name``, else its path: ``agents.policy.run_name``)."""
    if isinstance(spec, AgentPolicy):
        return spec.name
    if isinstance(spec, str) and os.path.isdir(spec):
        return run_name(spec)
    return spec


def unique_labels(policies: Sequence[PolicySpec]) -> list[str]:
    """The policies' labels, refusing duplicates: two entries with one label would be
    merged into one row, with a falsely narrow interval."""
    labels = [policy_label(p) for p in policies]
    repeated = sorted({x for x in labels if labels.count(x) > 1})
    if repeated:
        raise ValueError(f"--policies: {repeated} named more than once (a run's label is "
                         "its run.json 'name', else its path); give each policy once")
    return labels


def plant_set(env_id: str, plants: Sequence[str]) -> list[tuple[str, dict]]:
    """``[(label, params)]`` for the ``--plants`` entries."""
    uw = gym.make(env_id).unwrapped
    out = []
    for p in plants:
        if p == "nominal":
            out.append(("nominal", dict(uw.nominal_params)))
        elif p == "corners":
            out += [(f"corner{k}", c) for k, c in enumerate(uw.corner_params())]
        elif p.startswith("random:"):
            n = p.split(":", 1)[1]
            if not n.isdigit() or int(n) < 1:
                raise ValueError(f"random:N needs a positive integer N, got {p!r}")
            rng = np.random.default_rng(TEST_SEED_BASE)
            out += [(f"random{k}", uw.parameter_set.sample(rng)) for k in range(int(n))]
        else:
            raise ValueError(f"unknown plant set {p!r}; use nominal, corners or random:N")
    return out


def run_block(make_policy: Callable[[gym.Env], Policy], env_kwargs: dict, env_id: str,
              road: str, speed: float, episodes: Sequence[Episode], seconds: float,
              batch: int = 64) -> list[dict]:
    """Run ``episodes`` (``[(plant label, params, seed)]``) on one road and speed; one
    row of metrics per episode."""
    from suspension_env.envs.vector import SuspensionVectorEnv
    rows = []
    for start in range(0, len(episodes), batch):
        chunk = episodes[start:start + batch]
        kw = {**{k: v for k, v in env_kwargs.items() if k not in CELL_KEYS},
              **cell_keywords(road, speed, seconds)}
        venv = SuspensionVectorEnv(env_id, len(chunk), **kw)
        obs = np.stack([venv.reset_car(i, seed=s, options={"params": p})[0]
                        for i, (_, p, s) in enumerate(chunk)])
        policy = make_policy(gym_single(env_id, kw))
        policy.reset()
        alive = np.ones(len(chunk), dtype=bool)
        metrics, terminated = [None] * len(chunk), np.zeros(len(chunk), dtype=bool)
        state = None
        episode_start = np.ones(len(chunk), dtype=bool)
        while alive.any():
            action, state = policy.predict(obs, state=state, episode_start=episode_start,
                                           deterministic=True)
            episode_start[:] = False
            obs, _, term, trunc, info = venv.step(np.asarray(action).reshape(len(chunk), -1))
            for i in np.flatnonzero((term | trunc) & alive):
                metrics[i] = {k: v[i] for k, v in info["episode_metrics"].items()
                              if not k.startswith("_")}
                terminated[i] = bool(term[i])
                alive[i] = False
        venv.close()
        for i, (label, _, s) in enumerate(chunk):
            m = metrics[i]
            rows.append({"plant": label, "seed": s, "road": road, "speed": speed,
                         **episode_row(m), OUTCOME: bool(terminated[i])})
    return rows


def gym_single(env_id: str, kw: dict) -> gym.Env:
    """A single env with the block's keywords, for a baseline's design."""
    return gym.make(env_id, **kw)


def policy_block(spec: PolicySpec, env_id: str, road: str, speed: float,
                 episodes: Sequence[Episode], seconds: float, batch: int = 64) -> list[dict]:
    """The rows of one policy on one road and speed: the unit of work the benchmark
    splits into (a Ray task each with ``--ray``)."""
    label, make_policy, kw = resolve_policy(spec, env_id)
    with _one_torch_thread():
        return [{"policy": label, **r}
                for r in run_block(make_policy, kw, env_id, road, float(speed), episodes,
                                   seconds, batch)]


@contextlib.contextmanager
def _one_torch_thread():
    """A block's policy network on one torch thread (restored after): a batched matmul's
    rounding depends on how it is split over threads, and a Ray task runs on one
    (``agents.ray_tasks.hold_threads``), so the local and the Ray benchmark give the same
    numbers to the last digit."""
    try:
        import torch
    except ImportError:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def benchmark(env_id: str, policies: Sequence[PolicySpec], plants: Sequence[str] = ("nominal",),
              roads: Sequence[str] = ("iso:C",), speeds: Sequence[float] = (20.0,),
              seeds: int = 5, seconds: float = 60.0, batch: int = 64, ray: bool = False,
              address: str | None = None, cells: Sequence[Cell] = ()) -> list[dict]:
    """All episode rows: every policy on the same (road, speed, plant, seed) grid, the
    cells being every (road, speed) of ``roads`` x ``speeds`` and then ``cells``.  With
    ``ray``, each (policy, road, speed) block is a Ray task (``agents.ray_tasks``), on the
    cluster at ``address`` or a local Ray; the rows are the same, in the same order."""
    seeds, batch = count("--seeds", seeds), count("--batch", batch)
    if not float(seconds) > 0:
        raise ValueError(f"--seconds must be > 0, got {seconds!r}")
    unique_labels(policies)
    plist = plant_set(env_id, plants)
    episodes = [(label, params, TEST_SEED_BASE + k)
                for label, params in plist for k in range(seeds)]
    if ray:  # (a run directory as an absolute path: a worker's working directory is its own)
        policies = [os.path.abspath(p) if isinstance(p, str) and os.path.isdir(p) else p
                    for p in policies]
    grid = list(dict.fromkeys([(road, float(speed)) for road in roads for speed in speeds]
                              + [(road, float(speed)) for road, speed in cells]))
    check_cells(env_id, grid)
    for spec in policies:  # (a wrong name or env id is refused before any episode runs)
        if not isinstance(spec, AgentPolicy) and not (isinstance(spec, str)
                                                      and os.path.isdir(spec)):
            resolve_policy(spec, env_id)
    if float(seconds) <= LOAD_STEP_T0 and any(LOAD_STEP_MARK in road for road, _ in grid):
        raise ValueError(f"--seconds {seconds:g}: the episodes end before the load steps "
                         f"start ({LOAD_STEP_T0:g} s)")
    jobs = [(spec, env_id, road, speed, episodes, seconds, batch)
            for spec in policies for road, speed in grid]
    if ray:
        from .ray_tasks import map_tasks
        blocks = map_tasks(policy_block, jobs, address=address)
    else:
        blocks = [policy_block(*job) for job in jobs]
    return [r for rows in blocks for r in rows]



def corner_episodes(env_id: str, seeds: int, seed_base: int) -> list[Episode]:
    """The corner plants of ``env_id``, ``seeds`` road seeds each: corner ``k``'s from
    ``seed_base + 1000 k`` (the test or the validation seeds, ``agents.seeds``)."""
    corners = gym.make(env_id).unwrapped.corner_params()
    return [(f"corner{k}", c, seed_base + 1000 * k + s)
            for k, c in enumerate(corners) for s in range(seeds)]


def corner_scores(spec: PolicySpec, env_id: str, seeds: int = SEEDS,
                  seed_base: int = TEST_SEED_BASE, seconds: float = SECONDS) -> list[dict]:
    """The means of ``CORNER_METRICS`` over ``seeds`` road seeds at each corner plant for
    a baseline name, a run directory or a loaded policy (the same seeds and plants for
    every policy), run by the benchmark's batched episodes.  ``seed_base``: the test
    seeds by default, ``VALIDATION_SEED_BASE`` for model selection."""
    _, make, kw = resolve_policy(spec, env_id)
    episodes = corner_episodes(env_id, seeds, seed_base)
    corners = [params for _, params, _ in episodes[::seeds]]
    rows = run_block(make, kw, env_id, ROAD, SPEED, episodes, seconds)
    return [{"corner": c, **{m: float(np.mean([r[m] for r in rows[k * seeds:(k + 1) * seeds]]))
                             for m in CORNER_METRICS}}
            for k, c in enumerate(corners)]



def validation_cells(env_kwargs: dict) -> list[Cell]:
    """The cells a run is selected on: class C at 20 m/s (:data:`ROAD`, :data:`SPEED`)
    for a run trained at one road and speed, and the grid's road cells
    (:data:`GRID_ROADS` x :data:`GRID_SPEEDS`) for one trained over drawn roads or speeds
    (an ISO class range such as ``"iso:A-D"``, a list of roads, or a speed range): a
    generalist selected on one condition is selected for that condition only."""
    road, speed = env_kwargs.get("road"), env_kwargs.get("speed")
    drawn = ((road is not None and len(parse_roads(road)) > 1)
             or (speed is not None and isinstance(check_speed(speed), tuple)))
    if drawn:
        return [(r, float(v)) for r in GRID_ROADS for v in GRID_SPEEDS]
    return [(ROAD, SPEED)]


def recorded_cells(validation: dict) -> list[Cell]:
    """The cells a validation record (``run.json``'s or a search's ``validation``) was
    scored on; a record written before selection on the grid names none, and was scored
    at class C and 20 m/s."""
    return [(road, float(speed)) for road, speed in validation.get("cells", [])] or [
        (ROAD, SPEED)]


def validation_objective(cells: Sequence[Cell]) -> str:
    """What model selection minimises on ``cells``: the mean ``a_w`` on one cell; on
    several, :data:`GRID_OBJECTIVE`, the mean over the cells of each cell's ``a_w``
    change against passive (:func:`grid_change`: the raw ``a_w`` of a class D road at
    30 m/s is 9 times that of class B at 10 m/s, and would outweigh the rest)."""
    return "a_w" if len(cells) == 1 else GRID_OBJECTIVE


def validation_seeds(cells: Sequence[Cell]) -> int:
    """The default road seeds per corner and cell: :data:`VAL_SEEDS` on one cell,
    :data:`GRID_VAL_SEEDS` on several (the grid's nine cells give a corner nine
    episodes)."""
    return VAL_SEEDS if len(cells) == 1 else GRID_VAL_SEEDS


def cell_a_w(spec: PolicySpec, env_id: str, cells: Sequence[Cell],
             episodes: Sequence[Episode], seconds: float) -> dict[Cell, np.ndarray]:
    """Per cell, the policy's ``a_w`` of every one of ``episodes`` [m/s^2]."""
    return {cell: np.array([r["a_w"] for r in rows])
            for cell, rows in _cell_rows(spec, env_id, cells, episodes, seconds).items()}


def grid_change(a_w: dict[Cell, np.ndarray], passive: dict[Cell, np.ndarray]) -> float:
    """The mean over the cells of each cell's mean paired ``a_w`` change against passive
    [%] (the episodes of each cell paired in order)."""
    return float(np.mean([np.mean(100 * (a_w[c] / passive[c] - 1)) for c in passive]))


def _cell_rows(spec: PolicySpec, env_id: str, cells: Sequence[Cell],
               episodes: Sequence[Episode], seconds: float) -> dict[Cell, list[dict]]:
    _, make, kw = resolve_policy(spec, env_id)
    return {(road, float(speed)): run_block(make, kw, env_id, road, float(speed), episodes,
                                            seconds) for road, speed in cells}


def validation_passive(env_id: str, cells: Sequence[Cell], seeds: int,
                       seconds: float) -> dict[Cell, np.ndarray] | None:
    """Passive's :func:`cell_a_w` on the validation episodes of ``cells`` (what
    :data:`GRID_OBJECTIVE` is taken against), computed once for the several policies
    scored on them; None on one cell, where the objective is the plain ``a_w``."""
    if len(cells) == 1:
        return None
    return cell_a_w("passive", env_id, cells,
                    corner_episodes(env_id, seeds, VALIDATION_SEED_BASE), seconds)


def validation_means(spec: PolicySpec, env_id: str, seeds: int = VAL_SEEDS,
                     seconds: float = VAL_SECONDS, cells: Sequence[Cell] = ((ROAD, SPEED),),
                     passive: dict[Cell, np.ndarray] | None = None) -> dict[str, float]:
    """A policy's (baseline name, run directory or loaded agent) means of
    ``CORNER_METRICS`` over the validation episodes of ``cells``: every corner, ``seeds``
    road seeds each from ``VALIDATION_SEED_BASE``, in every cell.  On several cells also
    :data:`GRID_OBJECTIVE` against ``passive`` (its :func:`cell_a_w` on the same
    episodes; computed when not given)."""
    episodes = corner_episodes(env_id, seeds, VALIDATION_SEED_BASE)
    per_cell = _cell_rows(spec, env_id, cells, episodes, seconds)
    rows = [r for cell_rows in per_cell.values() for r in cell_rows]
    means = {m: float(np.mean([r[m] for r in rows])) for m in CORNER_METRICS}
    if len(per_cell) > 1:
        if passive is None:
            passive = validation_passive(env_id, cells, seeds, seconds)
        means[GRID_OBJECTIVE] = grid_change(
            {c: np.array([r["a_w"] for r in rs]) for c, rs in per_cell.items()}, passive)
    return means


def validate(run_dir: str, seeds: int | None = None, seconds: float = VAL_SECONDS) -> dict:
    """Score the final and the best model of a run on the validation episodes of its
    :func:`validation_cells`, record the better one (the lower
    :func:`validation_objective`) as ``selected`` in its ``run.json``; returns the
    selected model's means, its ``objective`` and its ``score``.  ``seeds``: road seeds
    per corner and cell (default :func:`validation_seeds`)."""
    run = read_run(run_dir)
    env_id = run["env_id"]
    cells = validation_cells(run.get("env_kwargs") or {})
    seeds = validation_seeds(cells) if seeds is None else count("seeds", seeds)
    objective = validation_objective(cells)
    passive = validation_passive(env_id, cells, seeds, seconds)
    scores = {}
    for which in ("final", "best"):
        if which == "best" and not os.path.exists(os.path.join(run_dir, runs.BEST_DIR,
                                                               runs.WEIGHTS_FILE)):
            continue
        agent = load_policy(run_dir, which=which)
        scores[which] = validation_means(agent, env_id, seeds, seconds, cells, passive)
    selected = min(scores, key=lambda w: scores[w][objective])
    run["selected"] = selected
    run["validation"] = {"seed_base": VALIDATION_SEED_BASE, "seeds_per_corner": seeds,
                         "seconds": seconds, "cells": [list(c) for c in cells],
                         "objective": objective, "scores": scores}
    runs.atomic_json(os.path.join(run_dir, runs.RUN_FILE), run)
    return {"selected": selected, "objective": objective,
            "score": scores[selected][objective], **scores[selected]}


__all__ = ["CELL_KEYS", "CORNER_METRICS", "EXTRA_CELL_SPEED", "GRID_LEFT_OUT", "GRID_OBJECTIVE",
           "GRID_ROADS", "GRID_SPEEDS", "GRID_VAL_SEEDS", "LOAD_STEP_MARK", "LOAD_STEP_T0",
           "ROAD", "SECONDS", "SEEDS", "SPEED", "VAL_SECONDS", "VAL_SEEDS", "Cell", "benchmark",
           "cell_a_w", "cell_keywords", "check_cells", "corner_episodes", "corner_scores",
           "default_cells", "grid_change", "gym_single", "load_channels", "parse_cell",
           "plant_set", "policy_block", "policy_label", "recorded_cells", "resolve_policy",
           "run_block",
           "unique_labels", "validate", "validation_cells", "validation_means",
           "validation_objective", "validation_passive", "validation_seeds"]
