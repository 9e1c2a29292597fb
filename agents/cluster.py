"""Scale-out on Ray: the same training runs as ``train.py``, scheduled as Ray tasks on a
local Ray or on a cluster.

The project's own code stays single-process: a trial is ``agents.training.train`` in a
Ray worker, writing the same run directory as a local run; Ray only schedules, retries
and collects.

* :func:`start` connects to the cluster named by ``address`` or ``RAY_ADDRESS``, or
  starts a local Ray bound to 127.0.0.1 with the dashboard off (Ray has no
  authentication of its own: docs/cluster.md).
* :func:`sweep` runs the cross product of env ids, algorithms and seeds, one task per
  run with ``cpus_per_trial`` CPUs.  A run whose ``run.json`` exists is not run again
  (a stopped sweep continues where it stopped).  A task whose worker dies, or which
  raises, is retried up to ``max_retries`` times, and resumes from its last checkpoint.
* :func:`summary` / :func:`summary_markdown`: the final evaluation return of each run
  (the last ``EvalCallback`` evaluation), mean and 95 % t-interval over seeds.

Needs the ``cluster`` extra (``pip install -e '.[cluster]'``).
"""

from __future__ import annotations

import os
import socket
import time

import numpy as np

from .runs import TRIAL_FILE  # (where a trial records each attempt: host, pid, start)

#: what a user without Ray is told
INSTALL_HINT = "the Ray options need the 'cluster' extra: pip install -e '.[cluster]'"
#: Ray's switch for single-machine mode (loopback node address; see :func:`start`)
LOCAL_ONLY_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def require_ray():
    """The ``ray`` module, or an ImportError that says which extra to install."""
    try:
        import ray
    except ImportError as e:
        raise ImportError(INSTALL_HINT) from e
    return ray


def start(address: str | None = None, num_cpus: int | None = None,
          dashboard: bool = False):
    """Connect to Ray: the cluster at ``address`` (or ``$RAY_ADDRESS``), else a new local
    Ray on 127.0.0.1 with ``num_cpus`` CPUs and no dashboard unless ``dashboard``.
    Returns the ``ray`` module; a Ray already started in this process is reused."""
    address = address or os.environ.get("RAY_ADDRESS") or None
    if not address:
        # Ray takes the machine's network address as the node's and binds its servers
        # (GCS, raylet, workers) to every interface; `_node_ip_address="127.0.0.1"` is
        # overridden (ray-project/ray#26293).  With its "no cluster" mode, the one it
        # uses on macOS and Windows, the node is the loopback address and every server
        # binds to 127.0.0.1 (ray-project/ray#19918).  The variable is read when ray is
        # imported, and inherited by the processes the local Ray starts.
        os.environ[LOCAL_ONLY_ENV] = "0"
    ray = require_ray()
    if ray.is_initialized():
        return ray
    if address:
        ray.init(address=address, log_to_driver=False)
    else:
        from ray._private import ray_constants  # (when ray was imported before this call)
        ray_constants.ENABLE_RAY_CLUSTER = False
        # the dashboard (an unauthenticated job-submission API) only when asked for,
        # and then on 127.0.0.1
        ray.init(num_cpus=num_cpus, include_dashboard=dashboard,
                 dashboard_host="127.0.0.1", log_to_driver=False)
    return ray


def run_dir(out: str, env_id: str, algo: str, seed: int) -> str:
    """A run's directory by name: ``<out>/<env id>-<algo>-s<seed>`` (a sweep's runs, and
    ``train.py``'s default under ``runs/``)."""
    return os.path.join(out, f"{env_id}-{algo}-s{seed}")


def record_attempt(path: str) -> None:
    """Append this attempt (host, pid, start time) to the run's ``trial.json``."""
    from .runs import atomic_json, read_json
    os.makedirs(path, exist_ok=True)
    file = os.path.join(path, TRIAL_FILE)
    attempts = read_json(file)["attempts"] if os.path.exists(file) else []
    attempts.append({"host": socket.gethostname(), "pid": os.getpid(), "started": time.time()})
    atomic_json(file, {"attempts": attempts})


def train_job(job: dict) -> dict:
    """``agents.training.train``'s keywords for a sweep's job."""
    return {"env_id": job["env_id"], "algo": job["algo"], "timesteps": job.get("timesteps"),
            "seed": job["seed"], "out": job["out"], "hyperparams": job.get("conf"),
            "overrides": job.get("hyperparams"), "env_kwargs": job.get("env_kwargs"),
            "progress_bar": False, "tensorboard": job.get("tensorboard", True),
            "command": local_command(job), **job.get("train_kwargs", {})}


def trial(job: dict) -> dict:
    """One run of a sweep, in a Ray worker (or in this process): the run of this
    configuration, trained, resumed from an earlier attempt's checkpoint or read when
    finished (``agents.training.run_or_resume``); another configuration's run in its
    directory is retrained or refused by ``job["on_mismatch"]``."""
    from .training import run_or_resume
    return run_or_resume(train_job(job), job.get("on_mismatch", "retrain"),
                         on_start=record_attempt)


def local_command(job: dict) -> str:
    """The ``train.py`` command that makes the same run locally (the run record's
    ``command``; a Ray worker's own command line says nothing)."""
    import shlex
    args = ["train.py", "--env", job["env_id"], "--algo", job["algo"], "--seed",
            str(job["seed"]), "--out", job["out"]]
    if job.get("timesteps") is not None:
        args += ["--timesteps", str(job["timesteps"])]
    if job.get("conf"):
        args += ["--conf-file", job["conf"]]
    if job.get("hyperparams"):
        args += ["--hyperparams", *[f"{k}:{v!r}" for k, v in job["hyperparams"].items()]]
    if job.get("env_kwargs"):
        args += ["--env-kwargs", *[f"{k}:{v!r}" for k, v in job["env_kwargs"].items()]]
    for key, value in job.get("train_kwargs", {}).items():
        args += [f"--{key.replace('_', '-')}", str(value)]
    return " ".join(shlex.quote(a) for a in args)


def sweep(envs, algos, seeds, out: str, timesteps: int | None = None,
          conf: str | None = None, hyperparams: dict | None = None,
          env_kwargs: dict | None = None, cpus_per_trial: int = 1, max_retries: int = 3,
          address: str | None = None, num_cpus: int | None = None,
          train_kwargs: dict | None = None, tensorboard: bool = True,
          on_mismatch: str = "retrain") -> list[dict]:
    """Train every (env id, algorithm, seed) as a Ray task; returns their run records in
    that order.  A run of the same configuration already finished under ``out`` is read,
    not trained (its ``run.json``'s config digest is compared); a run of another
    configuration there is retrained, or refused with ``on_mismatch="refuse"``.  Every
    job's configuration is checked, and its budget against the evaluation interval,
    before anything is trained."""
    from .config import count
    from .training import ON_MISMATCH, plan_run
    cpus_per_trial = count("cpus_per_trial", cpus_per_trial)
    max_retries = count("max_retries", max_retries, minimum=0)
    if on_mismatch not in ON_MISMATCH:
        raise ValueError(f"on_mismatch must be one of {ON_MISMATCH}, got {on_mismatch!r}")
    out = os.path.abspath(out)  # (a Ray worker's working directory is its own)
    jobs = [{"env_id": e, "algo": a, "seed": int(s), "out": run_dir(out, e, a, int(s)),
             "timesteps": timesteps, "conf": conf, "hyperparams": dict(hyperparams or {}),
             "env_kwargs": dict(env_kwargs or {}),
             "train_kwargs": dict(train_kwargs or {}), "tensorboard": tensorboard,
             "on_mismatch": on_mismatch}
            for e in envs for a in algos for s in seeds]
    from . import runs
    from .policy import read_run
    todo = []
    eval_freq = (train_kwargs or {}).get("eval_freq", 50_000)
    for j in jobs:
        plan = plan_run(j["env_id"], j["algo"], timesteps, j["seed"],
                        j["train_kwargs"].get("n_envs"), conf, j["env_kwargs"],
                        j["hyperparams"])
        if plan.timesteps < eval_freq:  # (the summary is the runs' last evaluation)
            raise ValueError(f"{j['env_id']} {j['algo']}: the budget of {plan.timesteps} "
                             f"steps is below the evaluation interval --eval-freq "
                             f"{eval_freq}: no evaluation would run; lower --eval-freq")
        found = runs.state(j["out"], plan.digest).kind
        if found == "other" and on_mismatch == "refuse":
            raise runs.RunDirectoryError(f"{j['out']} holds a run of another configuration "
                                         "(on_mismatch='refuse')")
        if found != "finished":
            todo.append(j)
    if todo:
        map_tasks(trial, [(j,) for j in todo], address, num_cpus, cpus_per_trial, max_retries)
    return [read_run(j["out"]) for j in jobs]


def hold_threads(cpus: int) -> None:
    """Hold this worker's thread pools (torch, OpenMP, BLAS) to ``cpus``: a task takes
    the CPUs Ray gave it, not the machine's."""
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ[var] = str(cpus)
    try:
        import torch
        torch.set_num_threads(cpus)
    except ImportError:
        pass


def _in_worker(fn, cpus: int, args):
    hold_threads(cpus)
    return fn(*args)


def map_tasks(fn, jobs, address: str | None = None, num_cpus: int | None = None,
              cpus_per_task: int = 1, max_retries: int = 3) -> list:
    """``[fn(*job) for job in jobs]``, each call a Ray task with ``cpus_per_task`` CPUs
    (retried up to ``max_retries`` times), in the order of ``jobs``."""
    ray = start(address, num_cpus)
    task = ray.remote(_in_worker).options(num_cpus=cpus_per_task, max_retries=max_retries,
                                          retry_exceptions=True)
    return ray.get([task.remote(fn, cpus_per_task, job) for job in jobs])


def final_evaluation(path: str) -> float:
    """The mean return of the run's last evaluation (``eval/evaluations.npz``); nan for a
    run that made none (a budget below its evaluation interval)."""
    from .runs import EVAL_DIR, EVAL_FILE
    file = os.path.join(path, EVAL_DIR, EVAL_FILE)
    if not os.path.exists(file):
        return float("nan")
    with np.load(file, allow_pickle=False) as data:
        return float(np.mean(data["results"][-1])) if len(data["results"]) else float("nan")


def summary(runs: list[dict], out: str) -> list[dict]:
    """Per (env id, algorithm): the final evaluation return over seeds, its mean and the
    95 % t-interval half-width (0 for a single seed)."""
    from scipy import stats
    groups: dict[tuple, list[float]] = {}
    for r in runs:
        path = run_dir(out, r["env_id"], r["algo"], r["seed"])
        groups.setdefault((r["env_id"], r["algo"]), []).append(final_evaluation(path))
    rows = []
    for (env_id, algo), values in groups.items():
        v = np.asarray(values)
        half = (float(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / np.sqrt(len(v)))
                if len(v) > 1 else 0.0)
        rows.append({"env_id": env_id, "algo": algo, "seeds": len(v),
                     "final_eval_mean": float(v.mean()), "ci95_half_width": half,
                     "per_seed": [float(x) for x in v]})
    return rows


def summary_markdown(rows: list[dict]) -> str:
    lines = ["| env | algorithm | seeds | final evaluation return | 95 % CI | per seed |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['env_id']} | {r['algo']} | {r['seeds']} | "
                     f"{r['final_eval_mean']:.1f} | +- {r['ci95_half_width']:.1f} | "
                     + ", ".join(f"{x:.1f}" for x in r["per_seed"]) + " |")
    return "\n".join(lines) + "\n"


__all__ = ["INSTALL_HINT", "TRIAL_FILE", "final_evaluation", "hold_threads", "map_tasks",
           "record_attempt", "require_ray", "run_dir", "start", "summary", "summary_markdown",
           "sweep", "train_job", "trial"]
