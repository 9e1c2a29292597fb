"""Learning curves over the grid: a run's checkpoints scored, each by its ``a_w`` change
against passive over the grid's cells, against the env steps and the training wall time
it took; and where a curve first passes a baseline's level.

* ``grid_change`` (``agents.protocol``'s, which model selection on the grid uses too): a
  policy's mean paired ``a_w`` change against passive [%] over (road, speed) cells, each
  cell's change the mean over its episodes (the corner plants and road seeds of
  ``agents.protocol.corner_episodes``, validation or test).
* :func:`checkpoint_curve`: :func:`grid_change` of every (or every n-th) checkpoint of a
  run, with its steps and its wall time (the run's, prorated by steps: its throughput
  on the hardware it trained on, ``run.json``'s ``wall_seconds``).
* :func:`first_below`: the first point of a curve below a level (a baseline's change).

``python -m reports.learning`` draws the curves of several runs (PPO against SAC);
``benchmarks/time_to_bar.py --roads ... --speeds ...`` reports when a run passes the best
sensor-level baseline on the grid.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from .policy import policy_from_checkpoint, read_run
from .protocol import Cell, cell_a_w, corner_episodes, grid_change
from .runs import checkpoint_files, read_checkpoint
from .seeds import TEST_SEED_BASE, VALIDATION_SEED_BASE


def episodes(env_id: str, seeds: int, test: bool = False) -> list[tuple[str, dict, int]]:
    """The corner plants with ``seeds`` road seeds each: the validation seeds, or with
    ``test`` the test seeds (from ``TEST_SEED_BASE``)."""
    return corner_episodes(env_id, seeds, TEST_SEED_BASE if test else VALIDATION_SEED_BASE)


def baseline_levels(env_id: str, cells: Sequence[Cell],
                    runs: Sequence[tuple[str, dict, int]], seconds: float,
                    baselines: Sequence[str]) -> tuple[dict[Cell, np.ndarray], dict[str, float]]:
    """``(passive's cell_a_w, {baseline: its grid_change})`` on the episodes ``runs``:
    the reference a curve is scored against, and the levels it is held to."""
    passive = cell_a_w("passive", env_id, cells, runs, seconds)
    return passive, {b: grid_change(cell_a_w(b, env_id, cells, runs, seconds), passive)
                     for b in baselines}


def checkpoint_curve(run_dir: str, cells: Sequence[Cell], seeds: int = 1,
                     seconds: float = 20.0, every: int = 1, test: bool = False,
                     passive: dict[Cell, np.ndarray] | None = None) -> list[dict]:
    """``[{"steps", "wall_s", "a_w_change_pct"}]`` for every ``every``-th checkpoint of
    ``run_dir`` (and its last), in order of steps; ``passive``: the passive car's
    :func:`cell_a_w` on the same episodes (computed when not given)."""
    if every < 1:
        raise ValueError(f"every must be >= 1, got {every!r}")
    run = read_run(run_dir)
    env_id = run["env_id"]
    runs_ = episodes(env_id, seeds, test)
    if passive is None:
        passive = cell_a_w("passive", env_id, cells, runs_, seconds)
    rate = run["wall_seconds"] / max(run["timesteps"], 1)
    files = sorted(checkpoint_files(run_dir))
    keep = [f for i, f in enumerate(files) if i % every == 0 or i == len(files) - 1]
    out = []
    for steps, path in keep:
        agent = policy_from_checkpoint(run_dir, read_checkpoint(path))
        change = grid_change(cell_a_w(agent, env_id, cells, runs_, seconds), passive)
        out.append({"steps": int(steps), "wall_s": rate * steps, "a_w_change_pct": change})
    return out


def first_below(curve: Sequence[dict], level: float) -> dict | None:
    """The first point of ``curve`` whose change is below ``level`` (None if none)."""
    return next((p for p in curve if p["a_w_change_pct"] < level), None)


def run_label(run_dir: str) -> str:
    """A run's label in a figure: its algorithm and directory name."""
    run = read_run(run_dir)
    return f"{run['algo'].upper()} {os.path.basename(os.path.normpath(run_dir))}"


__all__ = ["baseline_levels", "cell_a_w", "checkpoint_curve", "episodes", "first_below",
           "grid_change", "run_label"]
