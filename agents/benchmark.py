"""The benchmark's command line: baselines and agents on identical episodes
(``agents.protocol``), their statistics (``agents.stats``) and tables (``agents.tables``).

``python -m agents.benchmark --env HalfCarMR-v0 --policies passive skyhook lqg runs/x
--out results/`` runs the default grid: the corner plants and 8 random plants, x ISO
classes B, C, D x 10, 20, 30 m/s, plus seed 000's bump and seed 002's load steps at
20 m/s, 3 road seeds per plant, 30 s episodes.

* ``--policies``: baseline names (``baselines.available``) and run directories
  (``agents.load_policy``); each runs with its own env keywords
  (``baselines.env_kwargs``, or the agent's training keywords) on the same episodes.
* ``--plants``: ``nominal``, ``corners`` (the uncertainty box's vertices), ``random:N``
  (``N`` draws from the parameter set with a generator seeded ``TEST_SEED_BASE``, apart
  from the training envs' own draws).
* ``--roads``, ``--speeds``: every combination; ``--cells ROAD@SPEED ...``: cells beyond
  them (default ``agents.protocol.default_cells``: ``bump@20`` and ``flat+payload@20``,
  ``flat+braking@20`` where the car has those load inputs; ``flat+cornering@20`` only
  when asked for, since the turn does not heave the passive car, ``GRID_LEFT_OUT``). A
  road ``ROAD+KIND`` carries seed 002's load step of that kind from 1 s on
  (``agents.protocol.cell_keywords``); every policy meets the cell's road, speed and
  loads, whatever its own env keywords (``agents.protocol.CELL_KEYS``).
  ``--seeds``: road seeds per plant,
  ``TEST_SEED_BASE + k`` (``agents.seeds``: above every training, evaluation and
  validation seed); ``--seconds``: episode length after the run-in.
* Each (road, speed) block runs all its (plant, seed) episodes as one vector env of
  that many cars, with one batched ``predict`` per step (``--batch`` caps the cars).

Metrics per episode: ``agents.protocol``.

Outputs in ``--out``: ``episodes.csv`` (one row per policy and episode), ``summary.csv``
and ``summary.json`` (per policy, road, speed and plant group: mean, 95 % confidence
half-width over the episodes (Student t), and the mean of the paired per-episode change
against ``passive`` in percent) and ``summary.md`` (the a_w table); with agents and
baselines both run, ``bar.json`` (per agent and plant: does it beat every baseline,
``agents.stats.bar_check``); with several training seeds of one configuration (labels
``<name>-s<seed>``), ``aggregate.json`` and ``aggregate.md`` (rliable's interquartile
mean over training seeds and plants, with stratified-bootstrap intervals,
``agents.stats.aggregate``); over more than one (road, speed) cell with ``passive`` run,
``grid.json`` and ``grid.md`` (per configuration the change over every cell, their mean,
the worst cell, and the IQM over training seed x cell x plant,
``agents.stats.grid_aggregate``); over more than one cell with agents and baselines,
``grid_bar.json`` and ``grid_bar.md`` (per configuration and cell: the bar against the
best baseline that reads no more than the agent, and the gap to the best privileged
one, ``baselines.is_privileged``; ``agents.stats.grid_bar``).  ``python -m
reports.benchmark`` takes the same arguments and writes the printed tables between
markers of a doc (``--write FILE [--mark NAME]``).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import time

from .protocol import GRID_ROADS, GRID_SPEEDS, benchmark, default_cells, parse_cell, policy_label
from .runs import atomic_json, atomic_write, check_writable
from .stats import aggregate, bar_check, grid_aggregate, grid_bar, seed_groups, summarize
from .tables import (
    aggregate_markdown,
    bar_markdown,
    benchmark_markdown,
    grid_bar_markdown,
    grid_markdown,
)

#: the default grid's plants, road seeds per plant and episode length [s] (its roads and
#: speeds: ``agents.protocol.GRID_ROADS``, ``GRID_SPEEDS`` and ``default_cells``)
GRID_PLANTS, GRID_SEEDS, GRID_SECONDS = ("corners", "random:8"), 3, 30.0


def write(rows: list[dict], summary: list[dict], out: str, agg: list[dict] | None = None,
          grid: list[dict] | None = None) -> None:
    """The benchmark's files in ``out``, each written whole (``agents.runs.atomic_write``)."""
    def put(name: str, text: str) -> None:
        atomic_write(os.path.join(out, name), lambda f: f.write(text.encode()))

    for name, table in (("episodes.csv", rows), ("summary.csv", summary)):
        buf = io.StringIO(newline="")
        w = csv.DictWriter(buf, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
        put(name, buf.getvalue())
    put("summary.json", json.dumps(summary, indent=1))
    put("summary.md", benchmark_markdown(summary))
    if agg:
        put("aggregate.json", json.dumps(agg, indent=1))
        put("aggregate.md", aggregate_markdown(agg))
    if grid:
        put("grid.json", json.dumps(grid, indent=1))
        put("grid.md", grid_markdown(grid))


def parser() -> argparse.ArgumentParser:
    """``python -m agents.benchmark``'s argument parser."""
    ap = argparse.ArgumentParser(
        prog="python -m agents.benchmark", description="Baselines and trained agents on "
        "identical episodes (every policy on the same plants, roads, speeds and road "
        "seeds), with 95 % intervals and paired changes against passive; the files are "
        "described in the module's docstring (docs/agents.md, the benchmark).")
    ap.add_argument("--env", default="HalfCarMR-v0", help="env id (default HalfCarMR-v0)")
    ap.add_argument("--policies", nargs="+", default=["passive", "skyhook"],
                    help="baseline names (baselines.available) and run directories "
                    "(default: passive skyhook)")
    ap.add_argument("--plants", nargs="+", default=list(GRID_PLANTS),
                    help="nominal, corners (the uncertainty box's vertices) and/or "
                    "random:N (N draws from the parameter set; default: corners random:8)")
    ap.add_argument("--roads", nargs="+", default=list(GRID_ROADS),
                    help="road profiles, e.g. iso:B iso:C iso:D bump; a road may carry "
                    "one of seed 002's load steps, ROAD+payload, ROAD+braking or "
                    "ROAD+cornering (default iso:B iso:C iso:D)")
    ap.add_argument("--speeds", nargs="+", type=float, default=list(GRID_SPEEDS),
                    help="vehicle speeds [m/s] (default 10 20 30)")
    ap.add_argument("--cells", nargs="*", default=None, metavar="ROAD@SPEED",
                    help="cells beyond --roads x --speeds, e.g. bump@20 flat+braking@20 "
                    "(default: the bump and each load step the car has inputs for, on a "
                    "flat road, at 20 m/s; --cells with none: no more cells)")
    ap.add_argument("--seeds", type=int, default=GRID_SEEDS,
                    help=f"road seeds per plant (default {GRID_SEEDS}; docs/agents.md, "
                    "episode length)")
    ap.add_argument("--seconds", type=float, default=GRID_SECONDS,
                    help=f"episode length after the run-in (default {GRID_SECONDS:g} s)")
    ap.add_argument("--batch", type=int, default=64,
                    help="at most this many cars per vector env (default 64)")
    ap.add_argument("--out", default="results",
                    help="directory of the result files (default results)")
    ap.add_argument("--ray", action="store_true", help="run each (policy, road, speed) "
                    "block as a Ray task (the 'cluster' extra; docs/cluster.md): the same "
                    "files as without it")
    ap.add_argument("--address", default=None, help="with --ray: the cluster's address "
                    "(default $RAY_ADDRESS, else a local Ray on 127.0.0.1)")
    return ap


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark and write its files; returns what it computed: the episode
    ``rows``, the ``summary``, the ``aggregate`` over training seeds, the ``bar``
    and ``grid_bar`` checks (empty without agents and baselines both), the ``grid``
    aggregate, and the printed ``markdown`` and its grid tables alone (``grid_markdown``;
    ``python -m reports.benchmark`` writes them into a doc)."""
    args = parser().parse_args(argv)
    t0, cpu0 = time.perf_counter(), time.process_time()
    if args.address and not args.ray:
        raise SystemExit("--address needs --ray")
    check_writable(args.out)  # (before the episodes run, not after)
    agent_labels = {policy_label(p) for p in args.policies if os.path.isdir(p)}
    try:
        extra_cells = (default_cells(args.env) if args.cells is None
                       else [parse_cell(c) for c in args.cells])
    except ValueError as e:
        raise SystemExit(f"--cells: {e}") from None
    rows = benchmark(args.env, args.policies, args.plants, args.roads, args.speeds,
                     args.seeds, args.seconds, args.batch, ray=args.ray,
                     address=args.address, cells=extra_cells)
    summary = summarize(rows)
    agg = aggregate(rows) if seed_groups([r["policy"] for r in rows]) else []
    # (over a grid of roads and speeds, each policy's change over all its cells)
    cells = {(r["road"], r["speed"]) for r in rows}
    grid = (grid_aggregate(rows) if len(cells) > 1
            and any(r["policy"] == "passive" for r in rows) else [])
    write(rows, summary, args.out, agg, grid)
    text = benchmark_markdown(summary)
    agents = [p for p in dict.fromkeys(r["policy"] for r in rows) if p in agent_labels]
    bases = [p for p in dict.fromkeys(r["policy"] for r in rows) if p not in agent_labels]
    checks, cell_checks = [], []
    if agents and bases:
        checks = bar_check(rows, agents, bases)
        atomic_json(os.path.join(args.out, "bar.json"), checks)
        text += ("\nThe bar (beat every baseline run here on mean a_w at each plant, "
                 "pitch, roll, the working space exceeded and tire load no more than 10 % "
                 "worse than the best baseline's there):\n\n" + bar_markdown(checks))
    if agents and bases and len(cells) > 1:
        import baselines
        privileged = [b for b in bases if baselines.is_privileged(b, args.env)]
        sensor = [b for b in bases if b not in privileged]
        cell_checks = grid_bar(rows, agents, sensor, privileged)
        atomic_json(os.path.join(args.out, "grid_bar.json"), cell_checks)
        atomic_write(os.path.join(args.out, "grid_bar.md"),
                     lambda f: f.write(grid_bar_markdown(cell_checks).encode()))
    grid_text = ""  # (the grid's tables alone: what a doc shows of a whole grid)
    if grid:
        grid_text += ("Over the grid of roads and speeds (each cell's change averaged over "
                      "its plants, road seeds and training seeds):\n\n" + grid_markdown(grid))
    if cell_checks:
        grid_text += ("\nThe grid bar, per cell (beat the best baseline that reads no more "
                      "than the agent, on mean a_w over the cell's plants, road seeds and "
                      "training seeds, with the working space exceeded, the bump-stop "
                      "endings and the tire load no more than 10 % worse than its; and the "
                      "gap to the best privileged baseline):\n\n"
                      + grid_bar_markdown(cell_checks))
    if agg:
        text += ("\nOver training seeds (rliable's interquartile mean and 95 % stratified "
                 "bootstrap interval):\n\n" + aggregate_markdown(agg))
    if grid_text:
        text += "\n" + grid_text
    print(text)
    # (CPU seconds beside the wall time: the run is single-threaded, so they are what it
    # takes on a free core even when other jobs share the machine)
    print(f"{len(rows)} episodes in {time.perf_counter() - t0:.0f} s wall, "
          f"{time.process_time() - cpu0:.0f} s CPU; written to {args.out}")
    return {"rows": rows, "summary": summary, "aggregate": agg, "bar": checks,
            "grid_bar": cell_checks, "grid": grid, "markdown": text,
            "grid_markdown": grid_text}


if __name__ == "__main__":
    main()



__all__ = ["main", "parser", "write"]
