"""Scale-out on Ray: the same training runs as ``train.py``, scheduled as Ray tasks on a
local Ray or on a cluster (``train.py --ray``).

The project's own code stays single-process: a trial is
``agents.training.run_or_resume`` in a Ray worker, writing the same run directory as a
local run; Ray only schedules, retries and collects (``agents.ray_tasks``).

* :func:`sweep` runs a list of runs (``agents.runs.RunSpec``; ``train.py --ray`` makes
  the cross product of env ids, algorithms and seeds), one task per run with
  ``cpus_per_trial`` CPUs.  A run whose ``run.json`` holds the same configuration is
  not run again (a stopped sweep continues where it stopped).  A task whose worker
  dies, or which raises, is retried up to ``max_retries`` times, and resumes from its
  last checkpoint.
* :func:`sweep_summary`: the final evaluation return of each run (the last
  ``EvalCallback`` evaluation), mean and 95 % t-interval over seeds
  (``agents.stats.seed_summary``; ``agents.tables.sweep_markdown`` prints it).

Needs the ``cluster`` extra (``pip install -e '.[cluster]'``).
"""

from __future__ import annotations

from . import runs
from .config import count
from .policy import read_run
from .ray_tasks import map_tasks, record_attempt
from .runs import ON_MISMATCH, RunSpec
from .stats import seed_summary
from .training import run_or_resume


def trial(spec: RunSpec, on_mismatch: str = "retrain") -> dict:
    """One run of a sweep, in a Ray worker (or in this process): trained, resumed from
    an earlier attempt's checkpoint, or read when finished
    (``agents.training.run_or_resume``, which records each attempt in the run's
    ``trial.json``)."""
    return run_or_resume(spec, on_mismatch, on_start=record_attempt)


def sweep(specs: list[RunSpec], cpus_per_trial: int = 1, max_retries: int = 3,
          address: str | None = None, num_cpus: int | None = None,
          on_mismatch: str = "retrain") -> list[dict]:
    """Train every run of ``specs`` as a Ray task; returns their run records in that
    order.  A run of the same configuration already finished in its directory is read,
    not trained (its ``run.json``'s config digest is compared); a run of another
    configuration there is retrained, or refused with ``on_mismatch="refuse"``.  Every
    run's configuration is checked, and its budget against its evaluation interval,
    before anything is trained.  The workers get the runs' paths absolute
    (:meth:`RunSpec.for_worker`: a Ray worker's working directory is its own)."""
    cpus_per_trial = count("cpus_per_trial", cpus_per_trial)
    max_retries = count("max_retries", max_retries, minimum=0)
    if on_mismatch not in ON_MISMATCH:
        raise ValueError(f"on_mismatch must be one of {ON_MISMATCH}, got {on_mismatch!r}")
    todo = []
    for spec in specs:
        plan = spec.plan()
        if plan.timesteps < spec.eval_freq:  # (the summary is the runs' last evaluation)
            raise ValueError(f"{spec.env_id} {spec.algo}: the budget of {plan.timesteps} "
                             f"steps is below the evaluation interval --eval-freq "
                             f"{spec.eval_freq}: no evaluation would run; lower --eval-freq")
        found = runs.state(spec.out, plan.digest).kind
        if found == "other" and on_mismatch == "refuse":
            raise runs.RunDirectoryError(f"{spec.out} holds a run of another configuration "
                                         "(on_mismatch='refuse')")
        if found != "finished":
            todo.append(spec)
    if todo:
        map_tasks(trial, [(spec.for_worker(), on_mismatch) for spec in todo], address, num_cpus,
                  cpus_per_trial, max_retries)
    return [read_run(spec.out) for spec in specs]


def sweep_summary(specs: list[RunSpec]) -> list[dict]:
    """Per (env id, algorithm): the final evaluation returns of its runs over seeds, their
    mean and 95 % t-interval (``agents.stats.seed_summary``)."""
    finals: dict[tuple[str, str], list[float]] = {}
    for spec in specs:
        finals.setdefault((spec.env_id, spec.algo), []).append(
            runs.final_evaluation(spec.out))
    return seed_summary(finals)


__all__ = ["sweep", "sweep_summary", "trial"]
