"""The Pareto bar written down: the classical designs' trade-off curves over the grid's
cells, with the learned policies' points, as a figure, a table and ``pareto.json``.

``python -m reports.pareto --env HalfCarMR-v0 --points runs/a runs/b --out
results/pareto [--write docs/agents.md]``: ``--designs`` (default ``lqg mpc_kalman``)
swept over ``--weights`` (the comfort weight against the reward's others at their
defaults, ``agents.pareto``), on the validation episodes (corner plants, ``--seeds``
road seeds of ``--seconds`` each), in every cell of ``--roads`` x ``--speeds`` (default
the benchmark grid's ISO cells).  ``--points``: the policies placed on the curves (run
directories or baseline names).  The figure draws ``a_w`` against pitch (against
travel on a quarter car), one panel per cell; the table says, per policy and cell,
whether a design point dominates it (better on ``a_w`` and pitch and roll at once, no
worse on travel and tire load) and which.  ``--write`` replaces the table between the
``<!-- pareto:<env id> -->`` markers.
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Sequence

from agents import pareto
from agents.runs import atomic_json

from . import style
from .markdown import grid_arguments, markdown_table, report_arguments, report_parser, write_report

PROG = "python -m reports.pareto"


def mark(env_id: str) -> str:
    """The markers of an env's table in a doc."""
    return f"<!-- pareto:{env_id} -->"


def x_metric(points: Sequence[dict]) -> str:
    """The figure's horizontal axis: pitch where the car has it, else travel."""
    return ("pitch_acc_rms" if any(p["pitch_acc_rms"] == p["pitch_acc_rms"] for p in points)
            else "travel_rms")


def figure(curves: Sequence[dict], points: Sequence[dict], env_id: str):
    """One panel per (road, speed) cell: each design's curve over its comfort weights
    (the weight written at each end), each policy's point."""
    plt = style.pyplot()
    cells = list(dict.fromkeys((c["road"], c["speed"]) for c in curves))
    roads = list(dict.fromkeys(r for r, _ in cells))
    speeds = list(dict.fromkeys(s for _, s in cells))
    x = x_metric([*curves, *points])
    fig, axes = plt.subplots(len(roads), len(speeds), squeeze=False,
                             figsize=(max(3.6 * len(speeds), 6.0), 2.9 * len(roads) + 0.9))
    designs = list(dict.fromkeys(c["policy"] for c in curves))
    policies = list(dict.fromkeys(p["policy"] for p in points))
    colours = dict(zip(designs + policies, plt.rcParams["axes.prop_cycle"].by_key()["color"]
                       * 4))
    for i, road in enumerate(roads):
        for j, speed in enumerate(speeds):
            ax = axes[i][j]
            for d in designs:
                pts = [c for c in curves if c["policy"] == d and c["road"] == road
                       and c["speed"] == speed]
                pts.sort(key=lambda c: c["comfort_weight"])
                if not pts:
                    continue
                ax.plot([p[x] for p in pts], [p["a_w"] for p in pts], "o-", ms=3,
                        color=colours[d], label=f"{d} (comfort weight swept)")
                for p in (pts[0], pts[-1]):
                    ax.annotate(f"w={p['comfort_weight']:g}", (p[x], p["a_w"]), fontsize=6,
                                textcoords="offset points", xytext=(3, 3))
            for pol in policies:
                pts = [p for p in points if p["policy"] == pol and p["road"] == road
                       and p["speed"] == speed]
                if pts:
                    ax.plot([p[x] for p in pts], [p["a_w"] for p in pts], "*", ms=9,
                            color=colours[pol], label=pol)
            ax.set_title(f"{road} at {speed:g} m/s", fontsize=9)
            ax.set(xlabel=f"{x} [{style.quantity(x).shown}]",
                   ylabel=f"a_w [{style.quantity('a_w').shown}]")
            if i == 0 and j == 0:
                ax.legend(fontsize=6, loc="best")
    fig.suptitle(f"{env_id}: the designs' trade-off curves and the policies' points "
                 "(validation episodes, corner plants)")
    style.caption(fig, f"a_w: {style.quantity('a_w').label}; {x}: {style.quantity(x).label}. "
                  "Lines: a design per comfort weight (the reward's other weights at their "
                  "defaults); stars: the policies. Lower left is better.")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.4 / fig.get_figheight()))
    return fig


def markdown(check: Sequence[dict]) -> str:
    """The table of :func:`agents.pareto.pareto_check`: per policy and cell, whether the
    bar is met and the dominating design points."""
    rows = [[c["policy"], c["road"], f"{c['speed']:g}", "yes" if c["met"] else "no",
             ", ".join(c["dominated_by"]) or "-", f"{c['better_at_once']}"] for c in check]
    return markdown_table(rows, ["policy", "road", "speed [m/s]", "no design dominates it",
                                 "dominated by (design, comfort weight)",
                                 "designs better on a_w and pitch (and roll) alone"])


def parser() -> argparse.ArgumentParser:
    """The command line's options."""
    ap = report_parser(PROG, __doc__, "<!-- pareto:<env id> -->")
    ap.add_argument("--env", default="HalfCarMR-v0", help="env id (default HalfCarMR-v0)")
    ap.add_argument("--points", nargs="*", default=[],
                    help="policies placed on the curves: run directories or baselines")
    ap.add_argument("--designs", nargs="+", default=list(pareto.DESIGNS),
                    help=f"the designs swept (default {' '.join(pareto.DESIGNS)})")
    ap.add_argument("--weights", nargs="+", type=float, default=list(pareto.COMFORT_WEIGHTS),
                    help="comfort weights of the sweep (default "
                    f"{' '.join(f'{w:g}' for w in pareto.COMFORT_WEIGHTS)})")
    grid_arguments(ap, seeds=2)
    ap.add_argument("--figure", default=None, metavar="PNG",
                    help="where the figure goes (default <out>/pareto-<env id>.png)")
    ap.add_argument("--replot", default=None, metavar="JSON",
                    help="run nothing: redraw the figure and the table from a pareto.json "
                    "(its curves and points)")
    ap.add_argument("--out", default="results/pareto",
                    help="directory of pareto.json and pareto-<env>.png "
                    "(default results/pareto)")
    return ap


def main(argv: Sequence[str] | None = None) -> dict:
    """Sweep, place the points, write the files (and with ``--write`` the table); returns
    ``{"curves", "points", "check", "markdown", "figure"}``."""
    ap = parser()
    args = ap.parse_args(argv)
    args = report_arguments(ap, argv, mark(args.env))
    cells = [(r, float(s)) for r in args.roads for s in args.speeds]
    os.makedirs(args.out, exist_ok=True)
    if args.replot:
        with open(args.replot) as f:
            saved = json.load(f)
        if saved["env_id"] != args.env:
            raise SystemExit(f"--replot {args.replot} is of {saved['env_id']}, not {args.env}")
        curves, points = saved["curves"], saved["points"]
    else:
        curves = [p for d in args.designs
                  for p in pareto.design_points(args.env, d, cells, args.weights, args.seeds,
                                                args.seconds)]
        points = [p for spec in args.points
                  for p in pareto.policy_points(spec, args.env, cells, args.seeds,
                                                args.seconds)]
    check = pareto.pareto_check(points, curves)
    atomic_json(os.path.join(args.out, "pareto.json"),
                {"env_id": args.env, "curves": curves, "points": points, "check": check})
    path = style.save(figure(curves, points, args.env),
                      args.figure or os.path.join(args.out, f"pareto-{args.env}.png"))
    text = markdown(check) if check else ""
    if text:
        print(text)
    print(json.dumps({"figure": path, "points": len(points), "curve points": len(curves)}))
    write_report(args.write, mark(args.env), text, PROG, argv)
    return {"curves": curves, "points": points, "check": check, "markdown": text,
            "figure": path}


if __name__ == "__main__":
    main()


__all__ = ["PROG", "figure", "main", "mark", "markdown", "parser", "x_metric"]
