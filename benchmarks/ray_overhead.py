"""The Ray path against the local path for the same small sweep.

The sweep: ``--envs`` x ``--algos`` x ``--seeds``, ``--timesteps`` steps per run, trained
three ways into fresh directories:

* ``local``: one process, the runs one after another (``agents.cluster.trial`` called
  directly, which is ``agents.training.train``), torch held to one thread;
* ``ray x1``: ``agents.cluster.sweep`` on a local Ray with 1 CPU, so the runs are also
  serial, and the difference is Ray's overhead (start-up, a worker per task, imports);
* ``ray xN``: the same on ``--cpus`` CPUs (the machine's by default), trials side by side.

Prints a Markdown table of the wall seconds and their ratio to ``local``, and the
per-trial cost, for the estimates in docs/cluster.md.

Run: ``python benchmarks/ray_overhead.py [--envs QuarterCarMR-v0 HalfCarMR-v0]
[--algos ppo] [--seeds 0 1] [--timesteps 50000] [--cpus 2]``
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

from agents.tables import markdown_table
from suspension_env.command_line import description


def _seconds(code: str) -> float:
    """Run ``code`` in a fresh Python (so each path starts from nothing, Ray included, as
    a user's command does); it prints its own wall seconds last."""
    res = subprocess.run([sys.executable, "-c", "import time; t = time.perf_counter(); "
                          "from agents import cluster, ray_tasks; "
                          "from agents.runs import RunSpec, run_dir; " + code +
                          "; print(time.perf_counter() - t)"],
                         capture_output=True, text=True, check=True)
    return float(res.stdout.strip().splitlines()[-1])


def _specs(args, out: str) -> str:
    """The runs, as the code that makes their ``RunSpec`` list."""
    return (f"[RunSpec(e, a, run_dir({out!r}, e, a, s), s, {args.timesteps}, "
            f"tensorboard=False) for e in {args.envs!r} for a in {args.algos!r} "
            f"for s in {args.seeds!r}]")


def _on_ray(args, out: str, cpus: int) -> float:
    """The sweep on a new local Ray with ``cpus`` CPUs."""
    return _seconds(f"cluster.sweep({_specs(args, out)}, num_cpus={cpus})")


def _local(args, out: str) -> float:
    """The same runs one after another in one process, torch on one thread."""
    return _seconds(f"ray_tasks.hold_threads(1); [cluster.trial(spec) for spec in "
                    f"{_specs(args, out)}]")


def table(times: dict[str, float], runs: int) -> str:
    """``{path: wall seconds}`` of ``runs`` runs, the first path the reference: the wall
    time, its ratio to the reference and the time per run."""
    base = next(iter(times.values()))
    return markdown_table([[name, f"{t:.1f}", f"{t / base:.2f}", f"{t / runs:.1f}"]
                           for name, t in times.items()],
                          ["path", "wall [s]", "vs local", "per run [s]"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--envs", nargs="+", default=["QuarterCarMR-v0", "HalfCarMR-v0"],
                    help="env ids of the sweep (default QuarterCarMR-v0 HalfCarMR-v0)")
    ap.add_argument("--algos", nargs="+", default=["ppo"],
                    help="algorithms of the sweep (default ppo)")
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1],
                    help="training seeds of the sweep (default 0 1)")
    ap.add_argument("--timesteps", type=int, default=50_000,
                    help="training steps per run (default 50000)")
    ap.add_argument("--cpus", type=int, default=os.cpu_count(),
                    help="CPUs of the local Ray (default: all)")
    args = ap.parse_args(argv)
    n = len(args.envs) * len(args.algos) * len(args.seeds)
    root = tempfile.mkdtemp(prefix="ray_overhead_")
    try:
        times = {"local (serial, one process)": _local(args, os.path.join(root, "local")),
                 "ray, 1 CPU (serial)": _on_ray(args, os.path.join(root, "ray1"), 1),
                 f"ray, {args.cpus} CPUs": _on_ray(args, os.path.join(root, f"ray{args.cpus}"),
                                                   args.cpus)}
    finally:
        shutil.rmtree(root, ignore_errors=True)
    base = times["local (serial, one process)"]
    print(f"{n} runs ({' '.join(args.envs)} x {' '.join(args.algos)} x seeds "
          f"{' '.join(map(str, args.seeds))}), {args.timesteps} steps each\n")
    print(table(times, n))
    print(f"\nRay's overhead, serial: {times['ray, 1 CPU (serial)'] - base:+.1f} s for {n} "
          f"runs ({(times['ray, 1 CPU (serial)'] - base) / n:+.1f} s per run)")


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"(measured in {time.perf_counter() - t0:.0f} s)")
