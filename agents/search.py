"""The hand search behind ``agents/hyperparams/*.yml``: named candidates (hyperparameter
overrides and env keywords over the YAML block) trained for a fixed budget on a few
training seeds, each scored on validation episodes, and the record with its table.

``python -m agents.search --env HalfCarMR-v0 --algo ppo --space
agents/hyperparams/search/HalfCarMR-v0-ppo.yml --timesteps 1000000 --seeds 0 1
--jobs 2 --out runs/search``

It is the one search (``agents.tuning``, on Ray Tune) with the ``validation_a_w``
objective over a space of named candidates, plus the record:

* ``--space``: a space file (``agents.tuning``'s format) whose block holds
  ``candidates: {name: {hyperparams: {...}, env_kwargs: {...}}}`` (either part may be
  missing; ``{}`` is the YAML block itself), and no distributions.
* Each (candidate, seed) trains into ``<out>/<name>/<candidate>-s<seed>``; a run whose
  ``run.json`` holds the same configuration is not trained again, so a stopped search
  continues where it stopped, and an edited candidate is retrained.
* Validation: the corner plants, ``--val-seeds`` road seeds of ``--val-seconds`` per
  corner from ``VALIDATION_SEED_BASE`` (disjoint from the training, evaluation and test
  seeds), in the cells of ``agents.protocol.validation_cells``: class C at 20 m/s, or
  the grid's road cells for candidates trained over drawn roads or speeds (every
  candidate of a search must be validated on the same cells).  Both the final model and
  the evaluation callback's best are scored; the one with the lower objective (the mean
  ``a_w``; on the grid the mean of the cells' ``a_w`` change against passive) is the
  run's ``selected`` model (recorded in its ``run.json``, and what ``load_policy``
  loads).
* ``--report``: train and validate nothing (and start no Ray), rebuild the record and
  the table from the runs' ``run.json`` files (their validation scores).
* ``--jobs``: trials side by side, on a local Ray of that many CPUs, one per trial
  (``--address``: a cluster's instead).
* The record: ``<out>/<name>.json`` (``--name``, by default the candidates file's name
  without ``.yml``) and a Markdown table (``python -m reports.search``, with the same
  arguments and ``--write FILE``, puts it between the ``<!-- search:<name> -->`` markers
  of a file).  The score is the selection's objective; pitch, tire load and the working
  space are listed so that a candidate that buys comfort with them
  shows it.

Needs the ``cluster`` extra (Ray Tune), but for ``--report``.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

import gymnasium as gym

import suspension_env  # noqa: F401  (registers the env ids)
from suspension_env.command_line import description

from . import tuning
from .config import load_hyperparams, recipe_env_kwargs
from .protocol import (
    VAL_SECONDS,
    Cell,
    recorded_cells,
    validation_cells,
    validation_means,
    validation_objective,
    validation_passive,
    validation_seeds,
)
from .runs import RUN_FILE, RunSpec, atomic_json, read_json
from .tables import search_markdown


def load_candidates(path: str, env_id: str) -> dict[str, dict]:
    """The named candidates of the space file's block for ``env_id``
    (``agents.tuning.load_space``), refusing a block with distributions: a sampled
    space is ``python -m agents.tuning --objective validation_a_w``'s."""
    space = tuning.load_space(path, env_id)
    if space.sampled or not space.candidates:
        raise ValueError(f"{path}: agents.search runs named candidates only (a block with "
                         "'candidates' and no distributions); for a sampled space use "
                         "python -m agents.tuning --objective validation_a_w")
    return space.candidates


def baseline_scores(env_id: str, names: Sequence[str], seeds: int, seconds: float,
                    cells: Sequence[Cell]) -> dict[str, dict]:
    """The baselines' means on the same validation episodes (the reference lines)."""
    import baselines
    passive = validation_passive(env_id, cells, seeds, seconds)
    return {name: validation_means(name, env_id, seeds, seconds, cells, passive)
            for name in names if name in baselines.available(env_id)}


def search_cells(env_id: str, algo: str, conf: str | None,
                 candidates: dict[str, dict]) -> list[Cell]:
    """The validation cells of every candidate (``agents.protocol.validation_cells`` of
    the recipe's env keywords under the candidate's); refused where candidates differ,
    since their scores would not be comparable."""
    _, recipe = recipe_env_kwargs(load_hyperparams(algo, env_id, conf))
    cells = {name: validation_cells({**recipe, **cand.get("env_kwargs", {})})
             for name, cand in candidates.items()}
    kinds = {tuple(c) for c in cells.values()}
    if len(kinds) > 1:
        raise ValueError("the candidates would be validated on different cells (some at "
                         "one road and speed, some over drawn ones): "
                         f"{ {n: len(c) for n, c in cells.items()} } cells; search them "
                         "apart")
    return next(iter(cells.values()))


def _scores(run_dir: str, candidate: str, seed: int, val_seeds: int,
            val_seconds: float, cells: Sequence[Cell]) -> dict:
    """A finished run's row of the record, from its ``run.json``'s validation."""
    run = read_json(os.path.join(run_dir, RUN_FILE))
    val = run.get("validation", {})
    if ((val.get("seeds_per_corner"), val.get("seconds")) != (val_seeds, val_seconds)
            or recorded_cells(val) != list(cells)):
        raise ValueError(f"{run_dir}: no validation record for {val_seeds} seeds x "
                         f"{val_seconds:g} s on {len(cells)} cells; run without --report")
    return {"candidate": candidate, "seed": seed, "timesteps": run["timesteps"],
            "wall_seconds": run["wall_seconds"], "selected": run["selected"],
            **val["scores"][run["selected"]]}


def search(env_id: str, algo: str, space_file: str, timesteps: int, seeds: Sequence[int],
           out: str, jobs: int = 1, conf: str | None = None, val_seeds: int | None = None,
           val_seconds: float = VAL_SECONDS,
           references: Sequence[str] = ("passive", "lqr", "lqg"), name: str = "search",
           report_only: bool = False, address: str | None = None) -> dict:
    """Run the search (``agents.tuning.search``, objective ``validation_a_w``); returns
    (and writes to ``<out>/<name>.json``) its record.  ``report_only``: train nothing and
    validate nothing, rebuild the record from the runs' ``run.json`` files (an error
    where one is missing).  ``val_seeds``: road seeds per corner and cell (default
    ``agents.protocol.validation_seeds`` of the cells)."""
    candidates = load_candidates(space_file, env_id)
    cells = search_cells(env_id, algo, conf, candidates)
    val_seeds = validation_seeds(cells) if val_seeds is None else int(val_seeds)
    spec = RunSpec(env_id, algo, out, int(seeds[0]), int(timesteps), hyperparams=conf,
                   tensorboard=False)
    # (each trial's directory by the search's own rule: its candidate and seed)
    template = tuning.search_template(spec, name)
    dirs = {(c, int(s)): tuning.trial_spec({"candidate": {"name": c, **cand}, "seed": s},
                                           template).out
            for c, cand in candidates.items() for s in seeds}
    if report_only:
        missing = [d for d in dirs.values() if not os.path.exists(os.path.join(d, RUN_FILE))]
        if missing:
            raise FileNotFoundError(f"--report: no finished run in {missing}")
    else:
        results = tuning.search(spec, space_file, 1, name, cpus_per_trial=1,
                                address=address, num_cpus=None if address else jobs,
                                objective=tuning.VALIDATION, seeds=[int(s) for s in seeds],
                                val_seeds=val_seeds, val_seconds=val_seconds)
        if results.errors:
            raise RuntimeError(f"{len(results.errors)} trials failed: {results.errors[0]}")
    rows = [_scores(d, c, s, val_seeds, val_seconds, cells) for (c, s), d in dirs.items()]
    record = {"env_id": env_id, "algo": algo, "timesteps": int(timesteps),
              "seeds": [int(s) for s in seeds], "space": candidates, "runs": rows,
              "references": baseline_scores(env_id, references, val_seeds, val_seconds,
                                            cells),
              "validation": {"corners": len(gym.make(env_id).unwrapped.corner_params()),
                             "seeds_per_corner": val_seeds, "seconds": val_seconds,
                             "cells": [list(c) for c in cells],
                             "objective": validation_objective(cells)},
              "wall_seconds": round(sum(r["wall_seconds"] for r in rows), 1),
              "command": " ".join([os.path.basename(sys.argv[0])] + sys.argv[1:])}
    atomic_json(os.path.join(out, f"{name}.json"), record)
    return record


def record_name(space: str, name: str | None = None) -> str:
    """The record's name: ``name``, else the candidates file's name without ``.yml``
    (``<out>/<name>.json``, and the ``<!-- search:<name> -->`` markers of
    ``python -m reports.search``)."""
    return name or os.path.splitext(os.path.basename(space))[0]


def parser() -> argparse.ArgumentParser:
    """``python -m agents.search``'s argument parser."""
    ap = argparse.ArgumentParser(prog="python -m agents.search", description=description(__doc__))
    ap.add_argument("--env", default="HalfCarMR-v0", help="env id (default HalfCarMR-v0)")
    ap.add_argument("--algo", default="ppo", help="algorithm (default ppo)")
    ap.add_argument("--space", required=True, help="the candidates file (agents.tuning's "
                    "space format, a block of candidates)")
    ap.add_argument("--conf-file", default=None, help="the hyperparameter YAML the candidates "
                    "modify (default agents/hyperparams/<algo>.yml)")
    ap.add_argument("--timesteps", type=int, default=1_000_000,
                    help="training steps per run (default 1000000)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0],
                    help="training seeds of every candidate (default 0)")
    ap.add_argument("--jobs", type=int, default=1,
                    help="trials side by side: a local Ray with this many CPUs (default 1)")
    ap.add_argument("--address", default=None, help="a Ray cluster's address instead of a "
                    "local Ray")
    ap.add_argument("--val-seeds", type=int, default=None,
                    help="validation road seeds per corner plant and cell (default 3 at "
                    "class C and 20 m/s, 1 on the grid's cells)")
    ap.add_argument("--val-seconds", type=float, default=VAL_SECONDS,
                    help=f"validation episode length [s] (default {VAL_SECONDS:g})")
    ap.add_argument("--out", default="runs/search",
                    help="directory of the runs and the record (default runs/search)")
    ap.add_argument("--name", default=None, help="the record's name (default: the stem of "
                    "--space): <out>/<name>.json and the <!-- search:<name> --> markers")
    ap.add_argument("--report", action="store_true", help="train and validate nothing: "
                    "rebuild the record and the table from the runs' run.json files")
    return ap


def main(argv: list[str] | None = None) -> dict:
    """Run the search (or rebuild it, ``--report``) and print its table; returns the
    record (``python -m reports.search`` writes its table into a doc)."""
    args = parser().parse_args(argv)
    if args.jobs < 1:
        raise SystemExit(f"--jobs must be >= 1, got {args.jobs}")
    stem = record_name(args.space, args.name)
    record = search(args.env, args.algo, args.space, args.timesteps, args.seeds, args.out,
                    args.jobs, args.conf_file, args.val_seeds, args.val_seconds,
                    name=stem, report_only=args.report, address=args.address)
    print(search_markdown(record))
    return record


if __name__ == "__main__":
    main()


__all__ = ["baseline_scores", "load_candidates", "main", "parser", "record_name", "search",
           "search_cells"]
