"""The hyperparameter search behind ``agents/hyperparams/*.yml``: train named candidates
(hyperparameter overrides and env keywords over the YAML block) for a fixed budget on
a few training seeds, score each on validation episodes, and write the record.

``python -m agents.search --env HalfCarMR-v0 --algo ppo --space
agents/hyperparams/search/HalfCarMR-v0-ppo.yml --timesteps 1000000 --seeds 0 1
--jobs 2 --out runs/search --write docs/agents.md``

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
  without ``.yml``) and a Markdown table (``--write`` puts it between the ``<!--
  search:<name> -->`` markers of a file).  The score
  is the mean ``a_w`` over the corners and seeds; pitch, tyre load and working-space
  violations are listed so that a candidate that buys comfort with them shows it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import gymnasium as gym
import numpy as np

import suspension_env  # noqa: F401  (registers the env ids)

#: the validation episodes: road seeds per corner and their length [s]
VAL_SEEDS, VAL_SECONDS = 3, 30.0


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


def validation_means(spec, env_id: str, seeds: int = VAL_SEEDS,
                     seconds: float = VAL_SECONDS) -> dict[str, float]:
    """A policy's (baseline name, run directory or loaded agent) means of
    ``CORNER_METRICS`` over the validation episodes: every corner, ``seeds`` road seeds
    each from ``VALIDATION_SEED_BASE``."""
    from .evaluation import CORNER_METRICS, VALIDATION_SEED_BASE, corner_scores
    rows = corner_scores(spec, env_id, seeds, VALIDATION_SEED_BASE, seconds)
    return {m: float(np.mean([r[m] for r in rows])) for m in CORNER_METRICS}


def validate(run_dir: str, seeds: int = VAL_SEEDS, seconds: float = VAL_SECONDS) -> dict:
    """Score the final and the best model of a run on the validation episodes, record the
    better one (lower mean ``a_w``) as ``selected`` in its ``run.json``; returns the
    selected model's means over corners and seeds."""
    from . import runs
    from .evaluation import VALIDATION_SEED_BASE
    from .policy import load_policy, read_run
    scores = {}
    for which in ("final", "best"):
        if which == "best" and not os.path.exists(os.path.join(run_dir, runs.BEST_DIR,
                                                               runs.WEIGHTS_FILE)):
            continue
        agent = load_policy(run_dir, which=which)
        scores[which] = validation_means(agent, agent.env_id, seeds, seconds)
    selected = min(scores, key=lambda w: scores[w]["a_w"])
    run = read_run(run_dir)
    run["selected"] = selected
    run["validation"] = {"seed_base": VALIDATION_SEED_BASE, "seeds_per_corner": seeds,
                         "seconds": seconds, "scores": scores}
    runs.atomic_json(os.path.join(run_dir, runs.RUN_FILE), run)
    return {"selected": selected, **scores[selected]}


def _one(job: dict) -> dict:
    """Train (unless done) and validate one (candidate, seed)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from .training import run_or_resume
    out = job["out"]
    # (a finished run of this candidate is read; one of an edited candidate is retrained)
    run = run_or_resume({"env_id": job["env_id"], "algo": job["algo"],
                         "timesteps": job["timesteps"], "seed": job["seed"], "out": out,
                         "hyperparams": job["conf"], "overrides": job["hyperparams"],
                         "env_kwargs": job["env_kwargs"], "progress_bar": False,
                         "tensorboard": False})
    if job.get("report_only"):  # the recorded validation, if it used the same episodes
        val = run.get("validation", {})
        if (val.get("seeds_per_corner"), val.get("seconds")) != (job["val_seeds"],
                                                               job["val_seconds"]):
            raise ValueError(f"{out}: no validation record for {job['val_seeds']} seeds x "
                             f"{job['val_seconds']} s; run without --report")
        score = {"selected": run["selected"], **val["scores"][run["selected"]]}
    else:
        score = validate(out, job["val_seeds"], job["val_seconds"])
    return {"candidate": job["name"], "seed": job["seed"], "timesteps": run["timesteps"],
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
    todo = [{"name": cand_name, "seed": int(s), "env_id": env_id, "algo": algo,
             "timesteps": int(timesteps), "conf": conf,
             "out": os.path.join(out, f"{cand_name}-s{s}"), "val_seeds": val_seeds,
             "val_seconds": val_seconds, "report_only": report_only, **cand}
            for cand_name, cand in space.items() for s in seeds]
    if report_only:
        missing = [j["out"] for j in todo if not os.path.exists(os.path.join(j["out"],
                                                                             "run.json"))]
        if missing:
            raise FileNotFoundError(f"--report: no finished run in {missing}")
    if jobs > 1:
        with ProcessPoolExecutor(jobs) as pool:
            results = list(pool.map(_one, todo))
    else:
        results = [_one(job) for job in todo]
    record = {"env_id": env_id, "algo": algo, "timesteps": int(timesteps),
              "seeds": [int(s) for s in seeds], "space": space, "runs": results,
              "references": baseline_scores(env_id, references, val_seeds, val_seconds),
              "validation": {"corners": len(gym.make(env_id).unwrapped.corner_params()),
                             "seeds_per_corner": val_seeds, "seconds": val_seconds},
              "wall_seconds": round(sum(r["wall_seconds"] for r in results), 1),
              "command": " ".join([os.path.basename(sys.argv[0])] + sys.argv[1:])}
    with open(os.path.join(out, f"{name}.json"), "w") as f:
        json.dump(record, f, indent=2, default=str)
    return record


def markdown(record: dict) -> str:
    """The record as a table: one row per candidate (means over its seeds), the reference
    baselines first."""
    refs = record["references"]
    passive = refs.get("passive", {}).get("a_w")

    def vs(a_w):
        return f"{100 * (a_w / passive - 1):+.1f} %" if passive else ""

    def travel(scores):  # [mm]; runs validated before travel_rms was recorded have none
        values = [s["travel_rms"] for s in scores if "travel_rms" in s]
        return f"{1e3 * np.mean(values):.1f}" if len(values) == len(scores) else "-"
    lines = [f"{record['algo'].upper()} on {record['env_id']}, {record['timesteps']} steps "
             f"per run, training seeds {record['seeds']}, validation: "
             f"{record['validation']['corners']} corners x "
             f"{record['validation']['seeds_per_corner']} road seeds x "
             f"{record['validation']['seconds']:g} s, class C at 20 m/s; "
             f"{record['wall_seconds'] / 60:.0f} min of training in all.", "",
             "| candidate | changes | a_w [m/s^2] | vs passive | spread over seeds | "
             "pitch acc [rad/s^2] | tyre load ratio | ws violations | travel r.m.s. [mm] | "
             "wall per run [s] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in refs.items():
        lines.append(f"| *{name}* | baseline | {s['a_w']:.3f} | {vs(s['a_w'])} | | "
                     f"{s['pitch_acc_rms']:.3f} | {s['tyre_load_ratio']:.3f} | "
                     f"{s['ws_violations']:.2f} | {travel([s])} | |")
    for name, cand in record["space"].items():
        runs = [r for r in record["runs"] if r["candidate"] == name]
        a_w = [r["a_w"] for r in runs]
        changes = ", ".join([f"{k}={v}" for k, v in cand["hyperparams"].items()]
                            + [f"{k}={v}" for k, v in cand["env_kwargs"].items()]) or "-"
        spread = f"{min(a_w):.3f}-{max(a_w):.3f}" if len(a_w) > 1 else ""
        lines.append(f"| {name} | {changes} | {np.mean(a_w):.3f} | {vs(np.mean(a_w))} | "
                     f"{spread} | {np.mean([r['pitch_acc_rms'] for r in runs]):.3f} | "
                     f"{np.mean([r['tyre_load_ratio'] for r in runs]):.3f} | "
                     f"{np.mean([r['ws_violations'] for r in runs]):.2f} | {travel(runs)} | "
                     f"{np.mean([r['wall_seconds'] for r in runs]):.0f} |")
    return "\n".join(lines) + "\n"


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m agents.search", description=__doc__.split(
        "\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="HalfCarMR-v0")
    ap.add_argument("--algo", default="ppo")
    ap.add_argument("--space", required=True, help="the candidates YAML")
    ap.add_argument("--conf-file", default=None, help="the hyperparameter YAML the candidates "
                    "modify (default agents/hyperparams/<algo>.yml)")
    ap.add_argument("--timesteps", type=int, default=1_000_000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--val-seeds", type=int, default=VAL_SEEDS)
    ap.add_argument("--val-seconds", type=float, default=VAL_SECONDS)
    ap.add_argument("--out", default="runs/search")
    ap.add_argument("--name", default=None, help="the record's name (default: the stem of "
                    "--space): <out>/<name>.json and the <!-- search:<name> --> markers")
    ap.add_argument("--report", action="store_true", help="train and validate nothing: "
                    "rebuild the record and the table from the runs' run.json files")
    ap.add_argument("--write", default=None, help="put the table between the "
                    "<!-- search:<name> --> markers of this file")
    return ap


def main(argv=None) -> dict:
    args = parser().parse_args(argv)
    if args.jobs < 1:
        raise SystemExit(f"--jobs must be >= 1, got {args.jobs}")
    stem = args.name or os.path.splitext(os.path.basename(args.space))[0]
    record = search(args.env, args.algo, load_space(args.space), args.timesteps, args.seeds,
                    args.out, args.jobs, args.conf_file, args.val_seeds, args.val_seconds,
                    name=stem, report_only=args.report)
    table = markdown(record)
    print(table)
    if args.write:
        from baselines.markdown import invocation, write_between_markers
        write_between_markers(args.write, f"<!-- search:{stem} -->", table,
                              invocation("python -m agents.search", argv))
    return record


if __name__ == "__main__":
    main()


__all__ = ["VAL_SECONDS", "VAL_SEEDS", "load_space", "main", "markdown", "search",
           "validate", "validation_means"]
