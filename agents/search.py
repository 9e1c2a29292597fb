"""The hyperparameter search behind ``agents/hyperparams/*.yml``: train named candidates
(hyperparameter overrides and env keywords over the YAML block) for a fixed budget on
a few training seeds, score each on validation episodes, and write the record.

``python -m agents.search --env HalfCarMR-v0 --algo ppo --space
agents/hyperparams/search/HalfCarMR-v0-ppo.yml --timesteps 1000000 --seeds 0 1
--jobs 2 --out runs/search``

* ``--space``: a YAML file of candidates, ``name: {hyperparams: {...}, env_kwargs:
  {...}}`` (either part may be missing; ``{}`` is the YAML block itself).
* Each (candidate, seed) trains into ``<out>/<name>-s<seed>``; a run whose ``run.json``
  exists is not trained again, so a stopped search continues where it stopped.
* Validation: the corner plants, class C at 20 m/s, ``--val-seeds`` road seeds of
  ``--val-seconds`` per corner from ``VALIDATION_SEED_BASE`` (disjoint from the training,
  evaluation and test seeds).  Both the final model and the evaluation callback's best
  are scored; the one with the lower mean ``a_w`` is the run's ``selected`` model
  (recorded in its ``run.json``, and what ``load_policy`` loads).
* ``--report``: train and validate nothing, rebuild the record and the table from the
  runs' ``run.json`` files (their validation scores).
* ``--jobs``: runs side by side (processes; each trains with one torch thread).
* The record: ``<out>/<name>.json`` (``--name``, by default the candidates file's name
  without ``.yml``) and a Markdown table (``python -m reports.search``, with the same
  arguments and ``--write FILE``, puts it between the ``<!-- search:<name> -->`` markers
  of a file).  The score
  is the mean ``a_w`` over the corners and seeds; pitch, tire load and working-space
  violations are listed so that a candidate that buys comfort with them shows it.
"""

from __future__ import annotations

import argparse
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import gymnasium as gym

import suspension_env  # noqa: F401  (registers the env ids)

from .protocol import VAL_SECONDS, VAL_SEEDS, validate, validation_means
from .runs import RUN_FILE, RunSpec, atomic_json
from .tables import search_markdown
from .training import run_or_resume


def load_space(path: str) -> dict[str, dict]:
    """``{name: {"hyperparams": {...}, "env_kwargs": {...}}}`` from a candidates file."""
    import yaml
    with open(path) as f:
        space = yaml.safe_load(f)
    if not isinstance(space, dict) or not space:
        raise ValueError(f"{path}: expected a mapping of candidate names")
    out = {}
    for name, cand in space.items():
        cand = cand or {}
        unknown = set(cand) - {"hyperparams", "env_kwargs"}
        if not isinstance(cand, dict) or unknown:
            raise ValueError(f"{path}: candidate {name!r} may only have hyperparams and "
                             f"env_kwargs, got {sorted(unknown) or cand!r}")
        out[str(name)] = {"hyperparams": dict(cand.get("hyperparams") or {}),
                          "env_kwargs": dict(cand.get("env_kwargs") or {})}
    return out


def _one(spec: RunSpec, candidate: str, val_seeds: int, val_seconds: float,
         report_only: bool) -> dict:
    """Train (unless done) and validate one (candidate, seed)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    out = spec.out
    # (a finished run of this candidate is read; one of an edited candidate is retrained)
    run = run_or_resume(spec)
    if report_only:  # the recorded validation, if it used the same episodes
        val = run.get("validation", {})
        if (val.get("seeds_per_corner"), val.get("seconds")) != (val_seeds, val_seconds):
            raise ValueError(f"{out}: no validation record for {val_seeds} seeds x "
                             f"{val_seconds} s; run without --report")
        score = {"selected": run["selected"], **val["scores"][run["selected"]]}
    else:
        score = validate(out, val_seeds, val_seconds)
    return {"candidate": candidate, "seed": spec.seed, "timesteps": run["timesteps"],
            "wall_seconds": run["wall_seconds"], **score}


def baseline_scores(env_id: str, names, seeds: int = VAL_SEEDS,
                    seconds: float = VAL_SECONDS) -> dict[str, dict]:
    """The baselines' means on the same validation episodes (the reference lines)."""
    import baselines
    return {name: validation_means(name, env_id, seeds, seconds) for name in names
            if name in baselines.available(env_id)}


def search(env_id: str, algo: str, space: dict, timesteps: int, seeds, out: str,
           jobs: int = 1, conf: str | None = None, val_seeds: int = VAL_SEEDS,
           val_seconds: float = VAL_SECONDS, references=("passive", "lqr", "lqg"),
           name: str = "search", report_only: bool = False) -> dict:
    """Run the search; returns (and writes to ``<out>/<name>.json``) its record.
    ``report_only``: train nothing and validate nothing, rebuild the record from the
    runs' ``run.json`` files (an error where one is missing)."""
    os.makedirs(out, exist_ok=True)
    trials = [(RunSpec(env_id, algo, os.path.join(out, f"{cand_name}-s{s}"), int(s),
                       int(timesteps), hyperparams=conf, overrides=cand["hyperparams"],
                       env_kwargs=cand["env_kwargs"], tensorboard=False), cand_name)
              for cand_name, cand in space.items() for s in seeds]
    if report_only:
        missing = [spec.out for spec, _ in trials
                   if not os.path.exists(os.path.join(spec.out, RUN_FILE))]
        if missing:
            raise FileNotFoundError(f"--report: no finished run in {missing}")
    columns = [list(c) for c in zip(*trials, strict=True)]
    n = len(trials)
    extra = ([val_seeds] * n, [val_seconds] * n, [report_only] * n)
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            results = list(pool.map(_one, *columns, *extra))
    else:
        results = list(map(_one, *columns, *extra))
    record = {"env_id": env_id, "algo": algo, "timesteps": int(timesteps),
              "seeds": [int(s) for s in seeds], "space": space, "runs": results,
              "references": baseline_scores(env_id, references, val_seeds, val_seconds),
              "validation": {"corners": len(gym.make(env_id).unwrapped.corner_params()),
                             "seeds_per_corner": val_seeds, "seconds": val_seconds},
              "wall_seconds": round(sum(r["wall_seconds"] for r in results), 1),
              "command": " ".join([os.path.basename(sys.argv[0])] + sys.argv[1:])}
    atomic_json(os.path.join(out, f"{name}.json"), record)
    return record


def record_name(space: str, name: str | None = None) -> str:
    """The record's name: ``name``, else the candidates file's name without ``.yml``
    (``<out>/<name>.json``, and the ``<!-- search:<name> -->`` markers of
    ``python -m reports.search``)."""
    return name or os.path.splitext(os.path.basename(space))[0]


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m agents.search", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="HalfCarMR-v0", help="env id (default HalfCarMR-v0)")
    ap.add_argument("--algo", default="ppo", help="algorithm (default ppo)")
    ap.add_argument("--space", required=True, help="the candidates YAML")
    ap.add_argument("--conf-file", default=None, help="the hyperparameter YAML the candidates "
                    "modify (default agents/hyperparams/<algo>.yml)")
    ap.add_argument("--timesteps", type=int, default=1_000_000,
                    help="training steps per run (default 1000000)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0],
                    help="training seeds of every candidate (default 0)")
    ap.add_argument("--jobs", type=int, default=1,
                    help="runs side by side, each a process on one torch thread (default 1)")
    ap.add_argument("--val-seeds", type=int, default=VAL_SEEDS,
                    help=f"validation road seeds per corner plant (default {VAL_SEEDS})")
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
    record = search(args.env, args.algo, load_space(args.space), args.timesteps, args.seeds,
                    args.out, args.jobs, args.conf_file, args.val_seeds, args.val_seconds,
                    name=stem, report_only=args.report)
    print(search_markdown(record))
    return record


if __name__ == "__main__":
    main()


__all__ = ["baseline_scores", "load_space", "main", "parser", "record_name", "search"]
