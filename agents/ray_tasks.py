"""Ray as a task pool: connect to a cluster or start a local Ray bound to 127.0.0.1
(Ray has no authentication of its own: docs/cluster.md), run calls as Ray tasks with a
given number of CPUs each, and hold a task's thread pools to its CPUs.

The project's own code stays single-process: the sweep (``agents.cluster``), the
benchmark's ``--ray`` and the Tune search (``agents.tuning``) schedule their units of
work through this module.  Needs the ``cluster`` extra (``pip install -e '.[cluster]'``).
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import TypeVar

from .runs import TRIAL_FILE, atomic_json, read_json

T = TypeVar("T")

#: what a user without Ray is told
INSTALL_HINT = "the Ray options need the 'cluster' extra: pip install -e '.[cluster]'"


#: Ray's switch for single-machine mode (loopback node address; see :func:`start`)
LOCAL_ONLY_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def require_ray() -> ModuleType:
    """The ``ray`` module, or an ImportError that says which extra to install."""
    try:
        import ray
    except ImportError as e:
        raise ImportError(INSTALL_HINT) from e
    return ray


def start(address: str | None = None, num_cpus: int | None = None,
          dashboard: bool = False) -> ModuleType:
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


def record_attempt(path: str) -> None:
    """Append this attempt (host, pid, start time) to the run's ``trial.json``."""
    os.makedirs(path, exist_ok=True)
    file = os.path.join(path, TRIAL_FILE)
    attempts = read_json(file)["attempts"] if os.path.exists(file) else []
    attempts.append({"host": socket.gethostname(), "pid": os.getpid(), "started": time.time()})
    atomic_json(file, {"attempts": attempts})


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


def map_tasks(fn: Callable[..., T], jobs: Sequence[tuple], address: str | None = None,
              num_cpus: int | None = None, cpus_per_task: int = 1,
              max_retries: int = 3) -> list[T]:
    """``[fn(*job) for job in jobs]``, each call a Ray task with ``cpus_per_task`` CPUs
    (retried up to ``max_retries`` times), in the order of ``jobs``."""
    ray = start(address, num_cpus)
    task = ray.remote(_in_worker).options(num_cpus=cpus_per_task, max_retries=max_retries,
                                          retry_exceptions=True)
    return ray.get([task.remote(fn, cpus_per_task, job) for job in jobs])



__all__ = ["INSTALL_HINT", "LOCAL_ONLY_ENV", "hold_threads", "map_tasks", "record_attempt",
           "require_ray", "start"]
