"""Hyperparameter search with Ray Tune over the YAML hyperparameters, with an early-stopping
scheduler (ASHA) on the evaluation return, writing the best configuration back in
rl-baselines3-zoo's YAML format.

``python -m agents.tuning --env HalfCarMR-v0 --algo ppo --space
agents/hyperparams/tune/ppo.yml --samples 16 --timesteps 1000000 --out runs/tune
--write-best runs/tune/HalfCarMR-v0-ppo.yml``

* ``--space``: a YAML file with a block per env id, as the hyperparameter files (a
  ``default`` block inherited by a YAML merge key; the env's block is used, else
  ``default``).  A block has one entry per hyperparameter of the env's block in
  ``agents/hyperparams/<algo>.yml`` to search, each a distribution:
  ``{choice: [...]}``, ``{uniform: [low, high]}``, ``{loguniform: [low, high]}``,
  ``{randint: [low, high]}`` (``high`` excluded), or ``{grid: [...]}`` (every value,
  ``--samples`` times).  The other keys of the block stay as they are.
* Each trial is ``agents.training.run_or_resume`` with the sampled values as overrides, one
  run directory per trial under ``--out`` (the files of a local run). It reports the
  evaluation callback's mean return after every evaluation (``eval_return``, at
  ``timesteps``), and ASHA (``--grace`` steps at least, reduction factor 3) stops the
  trials that fall behind.
* A trial that dies is retried (``--max-failures``) and resumes from its own
  checkpoint. A search that is stopped and run again with the same ``--out`` and
  ``--name`` continues (``Tuner.restore``): finished trials are not run again.
* ``--write-best FILE``: the block with the best trial's values (the highest last
  ``eval_return`` of the trials that ran the whole budget), as ``{env id: {...}}``,
  which ``train.py -conf FILE`` and ``rl_zoo3.train -conf FILE`` read.

Needs the ``cluster`` extra.  Tune runs on the Ray of ``agents.ray_tasks.start`` (local on
127.0.0.1 by default, or ``--address``).
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import replace

from .config import load_hyperparams
from .ray_tasks import hold_threads, record_attempt, start
from .runs import RunSpec, latest_checkpoint
from .training import run_or_resume

#: the distributions a space file may name, and how many bounds or values each takes
DISTRIBUTIONS = ("choice", "uniform", "loguniform", "randint", "grid")
METRIC, TIME_ATTR = "eval_return", "timesteps"


def load_space(path: str, env_id: str) -> dict:
    """The env's block of the space file as ``{key: (distribution, values)}``, checked."""
    import yaml
    with open(path) as f:
        blocks = yaml.safe_load(f)
    if not isinstance(blocks, dict) or not (env_id in blocks or "default" in blocks):
        raise ValueError(f"{path}: no block for {env_id} and no default block")
    raw = blocks.get(env_id, blocks.get("default"))
    if not isinstance(raw, dict) or not raw:
        raise ValueError(f"{path}: the block for {env_id} must map hyperparameter names "
                         "to distributions")
    space = {}
    for key, spec in raw.items():
        if not (isinstance(spec, dict) and len(spec) == 1 and next(iter(spec)) in
                DISTRIBUTIONS):
            raise ValueError(f"{path}: {key!r} must be one of {list(DISTRIBUTIONS)} with its "
                             f"values, e.g. {{choice: [1, 2]}}; got {spec!r}")
        (dist, values), = spec.items()
        if not isinstance(values, list) or not values or (
                dist in ("uniform", "loguniform", "randint") and len(values) != 2):
            raise ValueError(f"{path}: {key!r}: {dist} needs "
                             + ("[low, high]" if dist in ("uniform", "loguniform", "randint")
                                else "a list of values") + f", got {values!r}")
        space[str(key)] = (dist, values)
    return space


def param_space(space: dict) -> dict:
    """Ray Tune's search space for :func:`load_space`'s result."""
    from ray import tune
    make = {"choice": tune.choice, "grid": tune.grid_search,
            "uniform": lambda v: tune.uniform(*v), "loguniform": lambda v: tune.loguniform(*v),
            "randint": lambda v: tune.randint(*v)}
    return {key: make[dist](values) for key, (dist, values) in space.items()}


def _trial(config: dict, spec: RunSpec, cpus: int) -> None:
    """One trial in a Tune worker: ``spec`` with the sampled overrides, in the trial's
    own directory under ``spec.out``, reporting after each evaluation; a killed
    attempt's run is resumed from its checkpoint (``agents.training.run_or_resume``)."""
    from ray import tune
    out = os.path.join(spec.out, tune.get_context().get_trial_id())
    last, _ = latest_checkpoint(out)
    done = last.steps if last is not None else 0

    def report(steps: int, mean_return: float) -> None:
        if steps > done:  # (a resumed attempt does not report its checkpoint's steps again)
            tune.report({METRIC: mean_return, TIME_ATTR: steps})
    hold_threads(cpus)
    run_or_resume(replace(spec, out=out, overrides=dict(config)), on_start=record_attempt,
                  after_eval=report)


def search(spec: RunSpec, space_file: str, samples: int, name: str | None = None,
           cpus_per_trial: int = 1, grace: int | None = None, max_failures: int = 2,
           address: str | None = None, num_cpus: int | None = None):
    """Run the search; returns Tune's ``ResultGrid``.  ``spec``: the run every trial
    makes (env id, algorithm, seed, budget, hyperparameter file, env keywords,
    evaluation interval), each with its sampled overrides, in its own directory under
    ``<spec.out>/<name>/`` (``name`` default ``<env>-<algo>``)."""
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler

    timesteps = spec.plan().timesteps  # (checks the configuration before Ray starts)
    start(address, num_cpus)
    out = os.path.abspath(spec.out)
    name = name or f"{spec.env_id}-{spec.algo}"
    template = replace(spec, out=os.path.join(out, name), tensorboard=False)
    trainable = tune.with_resources(tune.with_parameters(_trial, spec=template,
                                                         cpus=cpus_per_trial),
                                    {"cpu": cpus_per_trial})
    path = os.path.join(out, name)
    if tune.Tuner.can_restore(path):
        return tune.Tuner.restore(path, trainable, resume_errored=True).fit()
    # (max_t past the budget: at max_t ASHA stops a trial at once, which would kill one
    # whose last evaluation lands on the budget before it saves its model and run.json;
    # the trials end themselves at `timesteps`)
    scheduler = ASHAScheduler(time_attr=TIME_ATTR, max_t=2 * int(timesteps),
                              grace_period=int(grace or max(timesteps // 8, 1)),
                              reduction_factor=3)
    tuner = tune.Tuner(
        trainable, param_space=param_space(load_space(space_file, spec.env_id)),
        tune_config=tune.TuneConfig(metric=METRIC, mode="max", scheduler=scheduler,
                                    num_samples=samples),
        run_config=tune.RunConfig(name=name, storage_path=out, verbose=0,
                                  failure_config=tune.FailureConfig(max_failures=max_failures)))
    return tuner.fit()


def best_result(results):
    """The best trial: the highest last ``eval_return`` among the trials that ran the
    longest (ASHA's survivors; a trial stopped early is scored on fewer steps, so its
    return is not comparable)."""
    done = [r for r in results if r.metrics and METRIC in r.metrics]
    if not done:
        raise RuntimeError("no trial reported an evaluation")
    longest = max(r.metrics[TIME_ATTR] for r in done)
    return max((r for r in done if r.metrics[TIME_ATTR] == longest),
               key=lambda r: r.metrics[METRIC])


def best_block(results, env_id: str, algo: str, conf: str | None = None) -> dict:
    """The YAML block with the best trial's values (``{env id: {...}}``)."""
    best = best_result(results)
    block = dict(load_hyperparams(algo, env_id, conf))
    block.update(best.config)
    return {env_id: block}


def write_best(path: str, block: dict, note: str) -> None:
    import yaml
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        f.write(f"# {note}\n")
        yaml.safe_dump(block, f, sort_keys=False)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m agents.tuning", description="Hyperparameter search with Ray Tune "
        "and ASHA on the evaluation return, writing the best configuration in rl-zoo's "
        "YAML format (the space file's format: the module's docstring).")
    ap.add_argument("--env", default="HalfCarMR-v0", help="env id (default HalfCarMR-v0)")
    ap.add_argument("--algo", default="ppo", help="algorithm (default ppo)")
    ap.add_argument("--space", required=True, help="the search space file (YAML)")
    ap.add_argument("--samples", type=int, default=8,
                    help="trials sampled from the space (default 8)")
    ap.add_argument("--timesteps", type=int, required=True, help="steps per trial")
    ap.add_argument("--grace", type=int, default=None, help="ASHA's grace period in steps "
                    "(default timesteps / 8)")
    ap.add_argument("--seed", type=int, default=0, help="every trial's training seed "
                    "(default 0)")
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
    ap.add_argument("--write-best", default=None, metavar="FILE",
                    help="write the best trial's block to FILE (rl-zoo's YAML format)")
    return ap


def main(argv: list[str] | None = None):
    """``python -m agents.tuning``: returns Tune's ``ResultGrid``."""
    args = parser().parse_args(argv)
    spec = RunSpec(args.env, args.algo, args.out, args.seed, args.timesteps,
                   hyperparams=args.conf_file, eval_freq=args.eval_freq)
    results = search(spec, args.space, args.samples, args.name,
                     cpus_per_trial=args.cpus_per_trial, grace=args.grace,
                     max_failures=args.max_failures, address=args.address)
    block = best_block(results, args.env, args.algo, args.conf_file)
    best = best_result(results)
    print(f"best of {len(results)} trials ({METRIC} at {best.metrics[TIME_ATTR]} steps): "
          f"{best.metrics[METRIC]:.1f} with {best.config}")
    if args.write_best:
        command = " ".join(["python -m agents.tuning", *(sys.argv[1:] if argv is None
                                                          else argv)])
        write_best(args.write_best, block, f"written by `{command}`")
        print(f"written to {args.write_best}")
    return results


if __name__ == "__main__":
    main()


__all__ = ["DISTRIBUTIONS", "best_block", "best_result", "load_space", "main", "param_space",
           "search", "write_best"]
