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
* Each trial is ``agents.training.train`` with the sampled values as overrides, one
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

Needs the ``cluster`` extra.  Tune runs on the Ray of ``agents.cluster.start`` (local on
127.0.0.1 by default, or ``--address``).
"""

from __future__ import annotations

import argparse
import os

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


def _trial(config: dict, job: dict):
    """One trial in a Tune worker: train with the sampled overrides, report after each
    evaluation; resumes from the trial's checkpoint when an attempt died."""
    from ray import tune

    from .cluster import hold_threads, record_attempt
    from .runs import latest_checkpoint
    from .training import run_or_resume
    out = os.path.join(job["out"], tune.get_context().get_trial_id())
    last, _ = latest_checkpoint(out)
    done = last.steps if last is not None else 0

    def report(steps, mean_return):
        if steps > done:  # (a resumed attempt does not report its checkpoint's steps again)
            tune.report({METRIC: mean_return, TIME_ATTR: steps})
    hold_threads(job["cpus"])
    # (the trial's own directory: a killed attempt's run is resumed, or restarted when
    # it died before its first checkpoint)
    run_or_resume({"env_id": job["env_id"], "algo": job["algo"],
                   "timesteps": job["timesteps"], "seed": job["seed"], "out": out,
                   "hyperparams": job["conf"], "overrides": dict(config),
                   "env_kwargs": job["env_kwargs"], "progress_bar": False,
                   "tensorboard": False, "after_eval": report, **job["train_kwargs"]},
                  on_start=record_attempt)


def search(env_id: str, algo: str, space_file: str, samples: int, timesteps: int, out: str,
           name: str | None = None, conf: str | None = None, env_kwargs: dict | None = None,
           seed: int = 0, cpus_per_trial: int = 1, grace: int | None = None,
           max_failures: int = 2, address: str | None = None, num_cpus: int | None = None,
           train_kwargs: dict | None = None):
    """Run the search; returns Tune's ``ResultGrid``."""
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler

    from .cluster import start
    start(address, num_cpus)
    out = os.path.abspath(out)
    name = name or f"{env_id}-{algo}"
    job = {"env_id": env_id, "algo": algo, "timesteps": int(timesteps), "seed": seed,
           "out": os.path.join(out, name), "conf": conf,
           "env_kwargs": dict(env_kwargs or {}), "cpus": cpus_per_trial,
           "train_kwargs": dict(train_kwargs or {})}
    trainable = tune.with_resources(tune.with_parameters(_trial, job=job),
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
        trainable, param_space=param_space(load_space(space_file, env_id)),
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
    from .config import load_hyperparams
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
    ap = argparse.ArgumentParser(prog="python -m agents.tuning",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="HalfCarMR-v0")
    ap.add_argument("--algo", default="ppo")
    ap.add_argument("--space", required=True, help="the search space file (YAML)")
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--timesteps", type=int, required=True, help="steps per trial")
    ap.add_argument("--grace", type=int, default=None, help="ASHA's grace period in steps "
                    "(default timesteps / 8)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="runs/tune")
    ap.add_argument("--name", default=None, help="default <env>-<algo>")
    ap.add_argument("-conf", "--conf-file", default=None)
    ap.add_argument("--cpus-per-trial", type=int, default=1)
    ap.add_argument("--max-failures", type=int, default=2)
    ap.add_argument("--address", default=None)
    ap.add_argument("--eval-freq", type=int, default=50_000)
    ap.add_argument("--write-best", default=None, metavar="FILE")
    return ap


def main(argv=None):
    args = parser().parse_args(argv)
    results = search(args.env, args.algo, args.space, args.samples, args.timesteps,
                     args.out, args.name, args.conf_file, seed=args.seed,
                     cpus_per_trial=args.cpus_per_trial, grace=args.grace,
                     max_failures=args.max_failures, address=args.address,
                     train_kwargs={"eval_freq": args.eval_freq})
    block = best_block(results, args.env, args.algo, args.conf_file)
    best = best_result(results)
    print(f"best of {len(results)} trials ({METRIC} at {best.metrics[TIME_ATTR]} steps): "
          f"{best.metrics[METRIC]:.1f} with {best.config}")
    if args.write_best:
        from baselines.markdown import invocation
        write_best(args.write_best, block, "written by `" + invocation(
            "python -m agents.tuning", argv) + "`")
        print(f"written to {args.write_best}")
    return results


if __name__ == "__main__":
    main()


__all__ = ["DISTRIBUTIONS", "best_block", "best_result", "load_space", "main", "param_space",
           "search", "write_best"]
