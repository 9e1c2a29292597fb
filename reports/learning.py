"""Learning curves on the grid, written down: runs' checkpoints (PPO against SAC) scored
by their ``a_w`` change against passive over the grid's cells, against env steps and
against training wall time, with the baselines' levels, as a figure, a table and
``learning.json``.

``python -m reports.learning --runs runs/ppo-s0 runs/sac-s0 --baselines skyhook lqg
--out results/learning [--write docs/agents.md]``: every ``--every``-th checkpoint of
each run (``agents.curves.checkpoint_curve``) on the validation episodes (corner plants,
``--seeds`` road seeds of ``--seconds``) in every cell of ``--roads`` x ``--speeds``; the
runs must be of one env.  The table gives, per run, its last checkpoint's change and the
first checkpoint (steps, wall time) below the best of ``--baselines``.  ``--write``
replaces it between the ``<!-- learning:<env id> -->`` markers.
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Sequence

from agents import curves
from agents.policy import read_run
from agents.runs import atomic_json

from . import style
from .markdown import grid_arguments, markdown_table, report_arguments, report_parser, write_report

PROG = "python -m reports.learning"


def mark(env_id: str) -> str:
    """The markers of an env's table in a doc."""
    return f"<!-- learning:{env_id} -->"


def figure(result: dict):
    """Two panels: each run's curve against env steps and against training wall time,
    the baselines' levels as horizontal lines."""
    plt = style.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10.0, 3.8), sharey=True)
    algos = sorted({c["algo"] for c in result["runs"].values()})
    colours = dict(zip(algos, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    shown = set()
    for run in result["runs"].values():
        pts = run["curve"]
        legend = run["algo"].upper() if run["algo"] not in shown else None
        shown.add(run["algo"])
        for ax, key, factor in ((axes[0], "steps", 1e-6), (axes[1], "wall_s", 1 / 60)):
            ax.plot([p[key] * factor for p in pts], [p["a_w_change_pct"] for p in pts],
                    "-", lw=1.2, color=colours[run["algo"]],
                    label=legend if ax is axes[0] else None)
    for k, (name, level) in enumerate(result["baselines"].items()):
        for ax in axes:
            ax.axhline(level, ls=(0, (4, 2 + k)), lw=0.9, color="0.35",
                       label=f"{name} (designed per cell)" if ax is axes[0] else None)
    axes[0].set(xlabel="env steps [millions]",
                ylabel="a_w vs passive, mean over the cells [%]")
    axes[1].set(xlabel=f"training wall time on {result['hardware']} [min]")
    axes[0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"{result['env_id']}: learning curves over the grid (validation "
                 "episodes, corner plants)")
    style.caption(fig, "Each line a training seed; lower is better. The wall time is the "
                  "run's own, prorated by steps.")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.4 / fig.get_figheight()))
    return fig


def markdown(result: dict) -> str:
    """Per run: its algorithm, steps, last change, and the first checkpoint below the
    best baseline (steps, minutes)."""
    best_name = min(result["baselines"], key=result["baselines"].get)
    best = result["baselines"][best_name]
    rows = []
    for label, run in result["runs"].items():
        last = run["curve"][-1]
        first = curves.first_below(run["curve"], best)
        rows.append([label, run["algo"].upper(), f"{last['steps']}",
                     f"{last['a_w_change_pct']:+.1f} %",
                     f"{first['steps']} ({first['wall_s'] / 60:.1f} min)" if first else
                     "not reached"])
    return markdown_table(rows, ["run", "algorithm", "steps", "a_w vs passive, last",
                                 f"first below {best_name} ({best:+.1f} %)"])


def parser() -> argparse.ArgumentParser:
    """The command line's options."""
    ap = report_parser(PROG, __doc__, "<!-- learning:<env id> -->")
    ap.add_argument("--runs", nargs="+", required=True, help="run directories of one env")
    ap.add_argument("--baselines", nargs="*", default=["lqg"],
                    help="baselines whose levels are drawn (default lqg)")
    grid_arguments(ap, seeds=1)
    ap.add_argument("--every", type=int, default=1, help="score every n-th checkpoint")
    ap.add_argument("--hardware", default="2 cores, 24 GiB",
                    help="the hardware the runs trained on, for the axis (default "
                    "'2 cores, 24 GiB')")
    ap.add_argument("--figure", default=None, metavar="PNG",
                    help="where the figure goes (default <out>/learning-<env id>.png)")
    ap.add_argument("--out", default="results/learning",
                    help="directory of learning.json and learning-<env>.png")
    return ap


def main(argv: Sequence[str] | None = None) -> dict:
    """Score the runs' checkpoints and the baselines, write the files (and with
    ``--write`` the table); returns the result, its ``markdown`` and ``figure``."""
    ap = parser()
    args = ap.parse_args(argv)
    envs = {read_run(r)["env_id"] for r in args.runs}
    if len(envs) != 1:
        raise SystemExit(f"--runs must be runs of one env, got {sorted(envs)}")
    env_id = envs.pop()
    args = report_arguments(ap, argv, mark(env_id))
    cells = [(r, float(s)) for r in args.roads for s in args.speeds]
    episodes = curves.episodes(env_id, args.seeds)
    passive, baselines = curves.baseline_levels(env_id, cells, episodes, args.seconds,
                                                args.baselines)
    runs = {curves.run_label(r): {"algo": read_run(r)["algo"], "path": r,
                                  "curve": curves.checkpoint_curve(
                                      r, cells, args.seeds, args.seconds, args.every,
                                      passive=passive)}
            for r in args.runs}
    result = {"env_id": env_id, "cells": cells, "seeds": args.seeds,
              "seconds": args.seconds, "hardware": args.hardware, "baselines": baselines,
              "runs": runs}
    os.makedirs(args.out, exist_ok=True)
    atomic_json(os.path.join(args.out, "learning.json"), result)
    path = style.save(figure(result), args.figure
                      or os.path.join(args.out, f"learning-{env_id}.png"))
    text = markdown(result) if baselines else ""
    print(text or json.dumps({r: c["curve"][-1] for r, c in runs.items()}))
    write_report(args.write, mark(env_id), text, PROG, argv)
    return {**result, "markdown": text, "figure": path}


if __name__ == "__main__":
    main()


__all__ = ["PROG", "figure", "main", "mark", "markdown", "parser"]
