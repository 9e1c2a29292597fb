"""Every baseline against the passive car on every env it applies to.

ISO class C at 20 m/s, the nominal plant, ``--seeds`` episodes of 10 s (after the
run-in), the same road draws for every baseline: from each episode's
``info["episode_metrics"]`` the Wk-weighted r.m.s. heave acceleration ``a_w``, the
r.m.s. pitch acceleration, the r.m.s. strut travel (worst corner) and the r.m.s. dynamic
tire load ratio (worst wheel), means over the seeds, and each relative to passive.

Run: ``python benchmarks/baselines_table.py [--seeds 3] [--write docs/baselines.md]``
(``--write`` replaces the table between the ``<!-- baselines_table -->`` markers).
"""

from __future__ import annotations

import argparse
import pathlib

import gymnasium as gym
import numpy as np

import baselines
import suspension_env  # noqa: F401  (registers the ids)
from agents.metrics import OUTCOME, cell, episode_row, header
from agents.tables import markdown_table
from reports.markdown import invocation, write_between_markers
from suspension_env.command_line import description
from suspension_env.envs import ENV_SPECS

MARK = "<!-- baselines_table -->"


#: the table's metrics (from ``agents.metrics.episode_row``: per-corner ones at the worst
#: corner), each followed by its change against passive
TABLE_METRICS = ("a_w", "pitch_acc_rms", "travel_rms", "dynamic_tire_load_ratio")
#: the table's headers
HEADERS = ["env", "baseline", *(h for k in TABLE_METRICS for h in (header(k), "vs passive"))]


def evaluate(name: str, env_id: str, seeds: int) -> dict[str, float]:
    """The means over ``seeds`` episodes of :data:`TABLE_METRICS`, and the share of
    episodes the bump stop or the observation bound ended (``terminated``)."""
    env = gym.make(env_id, road="iso:C", speed=20.0, randomize=False,
                   **baselines.env_kwargs(name, env_id))
    policy = baselines.make(name, env)
    rows = []
    for s in range(seeds):
        run = baselines.rollout(policy, env, seed=s)
        row = episode_row(run["metrics"])
        rows.append({**{k: row[k] for k in TABLE_METRICS},
                     OUTCOME: float("termination" in run["info"])})
    return {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}


def markdown(results: dict[str, dict[str, dict[str, float]]]) -> str:
    """The table of ``{env_id: {baseline: evaluate(...)}}`` (each env's ``passive`` the
    reference of its rows): each metric's mean and its change against passive, "-" for a
    metric the env lacks."""
    rows = []
    for env_id, res in results.items():
        ref = res["passive"]
        for name, r in res.items():
            def cells(key, r=r, ref=ref):
                if not np.isfinite(r[key]):
                    return ["-", "-"]
                return [cell(key, r[key]), f"{100 * (r[key] / ref[key] - 1):+.0f} %"]
            note = " (ended early)" if r[OUTCOME] else ""
            rows.append([env_id, f"{name}{note}", *(c for k in TABLE_METRICS for c in cells(k))])
    return markdown_table(rows, HEADERS)


def table(seeds: int) -> str:
    """Every baseline of every env evaluated over ``seeds`` road seeds, as the table."""
    return markdown({env_id: {name: evaluate(name, env_id, seeds)
                              for name in baselines.available(env_id)}
                     for env_id in ENV_SPECS})


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seeds", type=int, default=3,
                    help="road seeds per baseline and env (default 3)")
    ap.add_argument("--write", type=pathlib.Path, default=None,
                    help="a Markdown file whose table between the markers is replaced")
    args = ap.parse_args(argv)
    text = table(args.seeds)
    print(text)
    if args.write is not None:
        write_between_markers(args.write, MARK, text,
                              invocation("python benchmarks/baselines_table.py", argv))


if __name__ == "__main__":
    main()
