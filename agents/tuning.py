"""The one hyperparameter search: Ray Tune over the YAML hyperparameters and the env
keywords, on either objective, writing the best configuration back in
rl-baselines3-zoo's YAML format.

``python -m agents.tuning --env HalfCarMR-v0 --algo ppo --space
agents/hyperparams/tune/ppo.yml --samples 16 --timesteps 1000000 --out runs/tune
--write-best runs/tune/HalfCarMR-v0-ppo.yml``

* **The space file** (one format for every search): a block per env id, as the
  hyperparameter files (a ``default`` block inherited by a YAML merge key; the env's
  block is used, else ``default``).  A block may hold
  - hyperparameters of the env's block in ``agents/hyperparams/<algo>.yml``, each a
    distribution: ``{choice: [...]}``, ``{uniform: [low, high]}``,
    ``{loguniform: [low, high]}``, ``{randint: [low, high]}`` (``high`` excluded), or
    ``{grid: [...]}`` (every value, ``--samples`` times);
  - ``env_kwargs``: env keywords, each a distribution the same way;
  - ``candidates``: named points, ``name: {hyperparams: {...}, env_kwargs: {...}}``
    (either part may be missing), every one of which runs (a grid).
  The other keys of the hyperparameter block stay as they are.
* **The objective** (``--objective``):
  - ``eval_return`` (default): the evaluation callback's mean return, reported after
    every evaluation (``eval_return``, at ``timesteps``); ASHA (``--grace`` steps at
    least, reduction factor 3) stops the trials that fall behind; the best is the
    highest last return of the trials that ran the whole budget.
  - ``validation_a_w``: each trial trains its whole budget, then its final and best
    models are scored on the validation episodes (``agents.protocol.validate``: the
    corner plants, ``--val-seeds`` road seeds of ``--val-seconds`` from
    ``VALIDATION_SEED_BASE``, at class C and 20 m/s, or on the grid's road cells for a
    run trained over drawn roads or speeds), the better one is recorded as the run's
    ``selected`` model, and its score (the mean ``a_w`` over the corners; on the grid
    the mean of the cells' ``a_w`` change against passive [%]) is reported with the side
    metrics; the best is the lowest.  ``agents.search`` is this objective over named
    candidates, with the record and the table of the hand searches.
* **The trials**: ``agents.training.run_or_resume``, one run directory per trial under
  ``<out>/<name>/``: ``<candidate>-s<seed>`` for a named candidate (so a finished run
  is read, not trained, when the search runs again, and an edited candidate is
  retrained), else the trial's id; every trial once per ``--seeds`` training seed.  A
  trial that dies is retried (``--max-failures``) and resumes from its own checkpoint.
  A sampled search that is stopped and run again with the same ``--out`` and
  ``--name`` continues (``Tuner.restore``): finished trials are not run again.
* ``--write-best FILE``: the block with the best trial's values, as ``{env id: {...}}``,
  which ``train.py -conf FILE`` and ``rl_zoo3.train -conf FILE`` read (the best trial's
  env keywords, if the space varied them, in its header: ``train.py --env-kwargs``).

Needs the ``cluster`` extra.  Tune runs on the Ray of ``agents.ray_tasks.start`` (local on
127.0.0.1 by default, or ``--address``).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from .config import load_hyperparams
from .protocol import CORNER_METRICS, VAL_SECONDS, validate
from .ray_tasks import hold_threads, record_attempt, start
from .runs import RunSpec, latest_checkpoint
from .training import run_or_resume

if TYPE_CHECKING:
    from ray.tune import Result, ResultGrid

#: the distributions a space file may name, and how many bounds or values each takes
DISTRIBUTIONS = ("choice", "uniform", "loguniform", "randint", "grid")
#: the objectives: the metric Tune optimises, and in which direction
OBJECTIVES = {"eval_return": "max", "validation_a_w": "min"}
EVAL_RETURN, VALIDATION = "eval_return", "validation_a_w"
METRIC, TIME_ATTR = EVAL_RETURN, "timesteps"  # (the default objective's)
#: the keys of a space block that are not hyperparameters
ENV_KWARGS, CANDIDATES = "env_kwargs", "candidates"


@dataclass(frozen=True)
class SearchSpace:
    """An env's block of a space file, checked: the sampled hyperparameters and env
    keywords as ``{key: (distribution, values)}``, and the named candidates as
    ``{name: {"hyperparams": {...}, "env_kwargs": {...}}}``."""

    hyperparams: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    candidates: dict = field(default_factory=dict)

    @property
    def sampled(self) -> bool:
        """Whether the space has distributions (a sampled search, restored when run
        again) besides its named candidates."""
        return bool(self.hyperparams or self.env_kwargs)


def _distributions(path: str, raw: dict, what: str) -> dict:
    out = {}
    for key, spec in raw.items():
        if not (isinstance(spec, dict) and len(spec) == 1 and next(iter(spec)) in
                DISTRIBUTIONS):
            raise ValueError(f"{path}: {what}{key!r} must be one of {list(DISTRIBUTIONS)} "
                             f"with its values, e.g. {{choice: [1, 2]}}; got {spec!r}")
        (dist, values), = spec.items()
        if not isinstance(values, list) or not values or (
                dist in ("uniform", "loguniform", "randint") and len(values) != 2):
            raise ValueError(f"{path}: {what}{key!r}: {dist} needs "
                             + ("[low, high]" if dist in ("uniform", "loguniform", "randint")
                                else "a list of values") + f", got {values!r}")
        out[str(key)] = (dist, values)
    return out


def _candidates(path: str, raw: object) -> dict:
    if not isinstance(raw, dict) or not raw:
        raise ValueError(f"{path}: candidates must map names to {{hyperparams: {{...}}, "
                         f"env_kwargs: {{...}}}}, got {raw!r}")
    out = {}
    for name, cand in raw.items():
        cand = cand or {}
        unknown = set(cand) - {"hyperparams", "env_kwargs"} if isinstance(cand, dict) else ()
        if not isinstance(cand, dict) or unknown:
            raise ValueError(f"{path}: candidate {name!r} may only have hyperparams and "
                             f"env_kwargs, got {sorted(unknown) or cand!r}")
        out[str(name)] = {"hyperparams": dict(cand.get("hyperparams") or {}),
                          "env_kwargs": dict(cand.get("env_kwargs") or {})}
    return out


def load_space(path: str, env_id: str) -> SearchSpace:
    """The env's block of the space file (:class:`SearchSpace`), checked."""
    import yaml
    with open(path) as f:
        blocks = yaml.safe_load(f)
    if not isinstance(blocks, dict) or not (env_id in blocks or "default" in blocks):
        raise ValueError(f"{path}: no block for {env_id} and no default block")
    raw = blocks.get(env_id, blocks.get("default"))
    if not isinstance(raw, dict) or not raw:
        raise ValueError(f"{path}: the block for {env_id} must map hyperparameter names "
                         "to distributions (and may hold env_kwargs and candidates)")
    raw = dict(raw)
    env_kwargs = raw.pop(ENV_KWARGS, None) or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{path}: env_kwargs must map env keywords to distributions, got "
                         f"{env_kwargs!r}")
    candidates = _candidates(path, raw.pop(CANDIDATES)) if CANDIDATES in raw else {}
    return SearchSpace(_distributions(path, raw, ""),
                       _distributions(path, env_kwargs, "env_kwargs "), candidates)


def param_space(space: SearchSpace, seeds: Sequence[int] = (0,)) -> dict:
    """Ray Tune's search space: ``{"hyperparams": ..., "env_kwargs": ..., "candidate":
    ..., "seed": ...}`` (a grid over the candidates and the seeds)."""
    from ray import tune
    make = {"choice": tune.choice, "grid": tune.grid_search,
            "uniform": lambda v: tune.uniform(*v), "loguniform": lambda v: tune.loguniform(*v),
            "randint": lambda v: tune.randint(*v)}
    out = {"hyperparams": {k: make[d](v) for k, (d, v) in space.hyperparams.items()},
           "env_kwargs": {k: make[d](v) for k, (d, v) in space.env_kwargs.items()},
           "seed": tune.grid_search([int(s) for s in seeds]) if len(seeds) > 1
           else int(seeds[0])}
    if space.candidates:
        out["candidate"] = tune.grid_search([{"name": n, **c}
                                             for n, c in space.candidates.items()])
    return out


def search_template(spec: RunSpec, name: str | None = None) -> RunSpec:
    """The run every trial of the search ``name`` (default ``<env>-<algo>``) starts from:
    ``spec`` with its directory ``<spec.out>/<name>``, under which :func:`trial_spec`
    puts each trial's, and no TensorBoard logs; its paths absolute
    (:meth:`RunSpec.for_worker`: a Ray worker's working directory is its own)."""
    name = name or f"{spec.env_id}-{spec.algo}"
    spec = spec.for_worker()
    return replace(spec, out=os.path.join(spec.out, name), tensorboard=False)


def trial_spec(config: dict, template: RunSpec, trial_id: str = "trial") -> RunSpec:
    """The run a trial's ``config`` (:func:`param_space`'s point) makes: the template
    with the sampled and the candidate's overrides and env keywords, the seed, and its
    directory under ``template.out``."""
    cand = config.get("candidate") or {}
    seed = int(config.get("seed", template.seed))
    overrides = {**template.overrides, **cand.get("hyperparams", {}),
                 **config.get("hyperparams", {})}
    env_kwargs = {**template.env_kwargs, **cand.get("env_kwargs", {}),
                  **config.get("env_kwargs", {})}
    leaf = f"{cand['name']}-s{seed}" if cand and not (
        config.get("hyperparams") or config.get("env_kwargs")) else trial_id
    return replace(template, out=os.path.join(template.out, leaf), seed=seed,
                   overrides=overrides, env_kwargs=env_kwargs)


def _trial(config: dict, spec: RunSpec, cpus: int, objective: str, val_seeds: int | None,
           val_seconds: float) -> None:
    """One trial in a Tune worker: its run (``trial_spec``), resumed from its checkpoint
    when an attempt died (``agents.training.run_or_resume``); reports the evaluation
    return after each evaluation, or the validation scores at the end."""
    from ray import tune
    run = trial_spec(config, spec, tune.get_context().get_trial_id())
    last, _ = latest_checkpoint(run.out)
    done = last.steps if last is not None else 0

    def report(steps: int, mean_return: float) -> None:
        if steps > done:  # (a resumed attempt does not report its checkpoint's steps again)
            tune.report({EVAL_RETURN: mean_return, TIME_ATTR: steps})
    hold_threads(cpus)
    record = run_or_resume(run, on_start=record_attempt,
                           after_eval=report if objective == EVAL_RETURN else None)
    if objective == VALIDATION:
        scores = validate(run.out, val_seeds, val_seconds)
        tune.report({VALIDATION: scores["score"], TIME_ATTR: record["timesteps"],
                     **{f"validation_{k}": scores[k] for k in CORNER_METRICS}})


def search(spec: RunSpec, space_file: str, samples: int, name: str | None = None,
           cpus_per_trial: int = 1, grace: int | None = None, max_failures: int = 2,
           address: str | None = None, num_cpus: int | None = None,
           objective: str = EVAL_RETURN, seeds: Sequence[int] | None = None,
           val_seeds: int | None = None, val_seconds: float = VAL_SECONDS) -> ResultGrid:
    """Run the search; returns Tune's ``ResultGrid``.  ``spec``: the run every trial
    makes (env id, algorithm, budget, hyperparameter file, env keywords, evaluation
    interval), each with its point of the space, in its own directory under
    ``<spec.out>/<name>/`` (``name`` default ``<env>-<algo>``); ``seeds``: the training
    seeds every point runs with (default ``spec.seed``)."""
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler, FIFOScheduler

    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {list(OBJECTIVES)}, got {objective!r}")
    space = load_space(space_file, spec.env_id)
    timesteps = spec.plan().timesteps  # (checks the configuration before Ray starts)
    start(address, num_cpus)
    template = search_template(spec, name)
    out, name = os.path.split(template.out)
    os.makedirs(out, exist_ok=True)
    trainable = tune.with_resources(
        tune.with_parameters(_trial, spec=template, cpus=cpus_per_trial, objective=objective,
                             val_seeds=val_seeds, val_seconds=val_seconds),
        {"cpu": cpus_per_trial})
    # a sampled search keeps Tune's state beside its runs and is restored when run
    # again; a search of named candidates starts afresh each time (its trials' runs are
    # named by candidate and seed: the finished ones are read from their directories,
    # and an edited candidate is retrained)
    storage = out if space.sampled else tempfile.mkdtemp(prefix=f".tune-{name}-", dir=out)
    path = os.path.join(storage, name)
    try:
        if space.sampled and tune.Tuner.can_restore(path):
            return tune.Tuner.restore(path, trainable, resume_errored=True).fit()
        if objective == EVAL_RETURN:
            # (max_t past the budget: at max_t ASHA stops a trial at once, which would
            # kill one whose last evaluation lands on the budget before it saves its
            # model and run.json; the trials end themselves at `timesteps`)
            scheduler = ASHAScheduler(time_attr=TIME_ATTR, max_t=2 * int(timesteps),
                                      grace_period=int(grace or max(timesteps // 8, 1)),
                                      reduction_factor=3)
        else:  # (one report per trial, at its end: nothing to stop early on)
            scheduler = FIFOScheduler()
        tuner = tune.Tuner(
            trainable, param_space=param_space(space, seeds or [spec.seed]),
            tune_config=tune.TuneConfig(metric=objective, mode=OBJECTIVES[objective],
                                        scheduler=scheduler, num_samples=samples),
            run_config=tune.RunConfig(
                name=name, storage_path=storage, verbose=0,
                failure_config=tune.FailureConfig(max_failures=max_failures)))
        return tuner.fit()
    finally:
        if not space.sampled:
            shutil.rmtree(storage, ignore_errors=True)


def best_result(results: ResultGrid, objective: str = EVAL_RETURN) -> Result:
    """The best trial: for the evaluation return, the highest last return among the
    trials that ran the longest (ASHA's survivors; a trial stopped early is scored on
    fewer steps, so its return is not comparable); for the validation a_w, the lowest."""
    done = [r for r in results if r.metrics and objective in r.metrics]
    if not done:
        raise RuntimeError(f"no trial reported {objective}")
    if objective == VALIDATION:
        return min(done, key=lambda r: r.metrics[objective])
    longest = max(r.metrics[TIME_ATTR] for r in done)
    return max((r for r in done if r.metrics[TIME_ATTR] == longest),
               key=lambda r: r.metrics[objective])


def best_block(results: ResultGrid, env_id: str, algo: str, conf: str | None = None,
               objective: str = EVAL_RETURN) -> dict:
    """The YAML block with the best trial's hyperparameters (``{env id: {...}}``)."""
    best = best_result(results, objective)
    block = dict(load_hyperparams(algo, env_id, conf))
    block.update(trial_spec(best.config, RunSpec(env_id, algo, ".")).overrides)
    return {env_id: block}


def write_best(path: str, block: dict, note: str) -> None:
    """The best block as a hyperparameter file (rl-zoo's format), headed by ``note``."""
    import yaml
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        f.write("".join(f"# {line}\n" for line in note.splitlines()))
        yaml.safe_dump(block, f, sort_keys=False)


def parser() -> argparse.ArgumentParser:
    """``python -m agents.tuning``'s argument parser."""
    ap = argparse.ArgumentParser(
        prog="python -m agents.tuning", description="Hyperparameter search with Ray Tune "
        "on the evaluation return (ASHA) or the validation a_w at the corner plants, "
        "writing the best configuration in rl-zoo's YAML format (the space file's "
        "format: the module's docstring).")
    ap.add_argument("--env", default="HalfCarMR-v0", help="env id (default HalfCarMR-v0)")
    ap.add_argument("--algo", default="ppo", help="algorithm (default ppo)")
    ap.add_argument("--space", required=True, help="the search space file (YAML)")
    ap.add_argument("--objective", choices=list(OBJECTIVES), default=EVAL_RETURN,
                    help="what the search optimises (default eval_return)")
    ap.add_argument("--samples", type=int, default=8,
                    help="trials sampled from the space (default 8)")
    ap.add_argument("--timesteps", type=int, required=True, help="steps per trial")
    ap.add_argument("--grace", type=int, default=None, help="ASHA's grace period in steps "
                    "(default timesteps / 8)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0],
                    help="every trial's training seeds (default 0)")
    ap.add_argument("--out", default="runs/tune", help="the search's directory (default "
                    "runs/tune): trials under <out>/<name>/")
    ap.add_argument("--name", default=None, help="the search's name (default <env>-<algo>)")
    ap.add_argument("-conf", "--conf-file", default=None, help="the hyperparameter YAML "
                    "the space modifies (default agents/hyperparams/<algo>.yml)")
    ap.add_argument("--cpus-per-trial", type=int, default=1,
                    help="CPUs (and torch threads) per trial (default 1)")
    ap.add_argument("--max-failures", type=int, default=2,
                    help="retries of a trial that dies (default 2)")
    ap.add_argument("--address", default=None, help="the Ray cluster's address (default "
                    "$RAY_ADDRESS, else a local Ray on 127.0.0.1)")
    ap.add_argument("--eval-freq", type=int, default=50_000,
                    help="training steps between evaluations, the reports ASHA acts on "
                    "(default 50000)")
    ap.add_argument("--val-seeds", type=int, default=None,
                    help="validation road seeds per corner and cell (default 3 at class C "
                    "and 20 m/s, 1 on the grid's cells: agents.protocol.validation_seeds)")
    ap.add_argument("--val-seconds", type=float, default=VAL_SECONDS,
                    help=f"validation episode length [s] (default {VAL_SECONDS:g})")
    ap.add_argument("--write-best", default=None, metavar="FILE",
                    help="write the best trial's block to FILE (rl-zoo's YAML format)")
    return ap


def main(argv: list[str] | None = None) -> ResultGrid:
    """``python -m agents.tuning``: returns Tune's ``ResultGrid``."""
    args = parser().parse_args(argv)
    spec = RunSpec(args.env, args.algo, args.out, args.seeds[0], args.timesteps,
                   hyperparams=args.conf_file, eval_freq=args.eval_freq)
    results = search(spec, args.space, args.samples, args.name,
                     cpus_per_trial=args.cpus_per_trial, grace=args.grace,
                     max_failures=args.max_failures, address=args.address,
                     objective=args.objective, seeds=args.seeds, val_seeds=args.val_seeds,
                     val_seconds=args.val_seconds)
    block = best_block(results, args.env, args.algo, args.conf_file, args.objective)
    best = best_result(results, args.objective)
    run = trial_spec(best.config, spec)
    print(f"best of {len(results)} trials ({args.objective} at {best.metrics[TIME_ATTR]} "
          f"steps): {best.metrics[args.objective]:.4g} with {run.overrides}"
          + (f" and env keywords {run.env_kwargs}" if run.env_kwargs else ""))
    if args.write_best:
        command = " ".join(["python -m agents.tuning", *(sys.argv[1:] if argv is None
                                                          else argv)])
        note = f"written by `{command}`" + (
            f"\nthe best trial's env keywords: {run.env_kwargs} (train.py --env-kwargs)"
            if run.env_kwargs else "")
        write_best(args.write_best, block, note)
        print(f"written to {args.write_best}")
    return results


if __name__ == "__main__":
    main()


__all__ = ["CANDIDATES", "DISTRIBUTIONS", "ENV_KWARGS", "EVAL_RETURN", "METRIC", "OBJECTIVES",
           "TIME_ATTR", "VALIDATION", "SearchSpace", "best_block", "best_result", "load_space",
           "main", "param_space", "search", "search_template", "trial_spec", "write_best"]
