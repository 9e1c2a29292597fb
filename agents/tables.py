"""Markdown tables of the experiments' results, through the one table helper
(:func:`markdown_table`, on pandas' ``to_markdown``; the docs' reports use it too): the
benchmark's summary, the bar, the aggregate over training seeds, the sweep's and the
search's records, and the closing table of ``train.py`` at the corner plants.  They
format what ``agents.protocol`` and ``agents.stats`` computed.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .metrics import OUTCOME, cell, header
from .policy import load_policy
from .protocol import GRID_OBJECTIVE, ROAD, SECONDS, SEEDS, SPEED, corner_scores, recorded_cells

#: how a cell's value becomes its text: a format spec for ``format`` (``".3f"``) or a
#: function of the value
Format = str | Callable[[Any], str]


def _pandas():
    try:
        import pandas as pd
        import tabulate  # noqa: F401  (DataFrame.to_markdown needs it)
    except ImportError as exc:
        raise ImportError(f"agents.tables.markdown_table needs pandas and tabulate "
                          f"({exc.name} is missing): pip install 'suspension_env[train]'"
                          ) from exc
    return pd


def _cell(value: Any, fmt: Format | None, missing: str) -> str:
    if value is None:
        return missing
    if isinstance(value, str):
        text = value
    elif callable(fmt):
        text = fmt(value)
    elif fmt is not None:
        text = format(value, fmt)
    else:
        text = str(value)
    return text.replace("|", "\\|")


def markdown_table(rows: Sequence[Mapping[str, Any]] | Sequence[Sequence[Any]],
                   columns: Sequence[str] | Mapping[str, str] | None = None,
                   formats: Mapping[str, Format] | None = None, missing: str = "-") -> str:
    """A Markdown (GitHub pipe) table of ``rows``, without a trailing newline.

    Args:
        rows: dicts (their keys pick the columns) or sequences (one value per column, in
            ``columns`` order).
        columns: for dict rows, the keys in order (a list) or ``{key: header}`` (the
            header shown; default: every key of the first row, as headers); for sequence
            rows, the headers (required).
        formats: per column (its key, or its header for sequence rows), how a value that
            is not a string becomes text: a format spec (``".3f"``, ``"+.1f"``) or a
            function.  Strings are shown as they are, other values by ``str``.
        missing: the text of a ``None`` value or of a key a dict row lacks.

    Raises:
        ValueError: a sequence row of the wrong length, no columns for sequence rows, or
            a ``formats`` key that names no column.
    """
    pd = _pandas()
    dict_rows = bool(rows) and isinstance(rows[0], Mapping)
    if columns is None:
        if not rows:
            raise ValueError("markdown_table: no rows and no columns")
        if not dict_rows:
            raise ValueError("markdown_table: sequence rows need their headers (columns=)")
        columns = list(rows[0])
    if isinstance(columns, Mapping):
        keys, headers = list(columns), list(columns.values())
    else:
        keys = headers = list(columns)
    formats = dict(formats or {})
    unknown = sorted(set(formats) - set(keys))
    if unknown:
        raise ValueError(f"markdown_table: formats for {unknown}, which are not columns "
                         f"(the columns: {keys})")
    cells = []
    for i, row in enumerate(rows):
        if isinstance(row, Mapping):
            values = [row.get(k) for k in keys]
        else:
            values = list(row)
            if len(values) != len(keys):
                raise ValueError(f"markdown_table: row {i} has {len(values)} values for "
                                 f"{len(keys)} columns {headers}")
        cells.append([_cell(v, formats.get(k), missing) for k, v in zip(keys, values)])
    frame = pd.DataFrame(cells, columns=[h.replace("|", "\\|") for h in headers])
    return frame.to_markdown(index=False, tablefmt="github", disable_numparse=True)


def aggregate_markdown(agg: list[dict]) -> str:
    """The benchmark's ``aggregate.md``: each configuration's a_w change over its
    training seeds (``agents.stats.aggregate``), with its interval."""
    rows = [[r["policy"], r["road"], f"{r['speed']:g}",
             f"{r['training_seeds']} x {r['plants']}",
             f"{r['a_w_change_pct']:+.1f} % vs {r['reference']}",
             f"{r['ci95_low']:+.1f} to {r['ci95_high']:+.1f} %",
             ", ".join(f"{x:+.1f}" for x in r["per_seed_pct"]) + " %"] for r in agg]
    return markdown_table(rows, ["configuration", "road", "speed [m/s]",
                                 "training seeds x plants", "a_w vs the reference, IQM",
                                 "95 % CI (stratified bootstrap)", "per training seed"]) + "\n"


def grid_markdown(grid: list[dict]) -> str:
    """The benchmark's ``grid.md``: per configuration, its ``a_w`` change over the grid
    of (road, speed) cells (``agents.stats.grid_aggregate``): the mean over the cells,
    the IQM (or a single run's mean) with its interval, and the worst cell."""
    rows = [[g["policy"], f"{len(g['cells'])}", f"{g['mean_change_pct']:+.1f} %",
             f"{g['a_w_change_pct']:+.1f} % ({g['statistic']}, {g['ci95_low']:+.1f} to "
             f"{g['ci95_high']:+.1f})",
             f"{g['worst_cell']['road']} at {g['worst_cell']['speed']:g} m/s: "
             f"{g['worst_cell']['a_w_change_pct']:+.1f} %"] for g in grid]
    return markdown_table(rows, ["policy", "cells", f"mean over the cells, a_w vs "
                                 f"{grid[0]['reference']}" if grid else "mean over the cells",
                                 "over (training seed x cell x plant), 95 % CI",
                                 "worst cell"]) + "\n"


def grid_bar_markdown(checks: list[dict]) -> str:
    """The benchmark's ``grid_bar.md`` (``agents.stats.grid_bar``): per configuration and
    cell, its ``a_w`` against the best sensor-level baseline there, the side conditions,
    whether it meets the bar, and its gap to the best privileged baseline."""
    rows = [[c["policy"], c["road"], f"{c['speed']:g}", c["best_baseline"],
             f"{c['vs_best_pct']:+.1f} %",
             ", ".join(c["side_metrics_worse"]) or "within 10 %",
             "yes" if c["met"] else "no",
             f"{c['best_privileged']}: {c['vs_privileged_pct']:+.1f} %"
             if "best_privileged" in c else "-"] for c in checks]
    return markdown_table(rows, ["configuration", "road", "speed [m/s]",
                                 "best sensor-level baseline", "a_w vs it",
                                 "side conditions", "meets the bar",
                                 "gap to the best privileged baseline"]) + "\n"


def bar_markdown(checks: list[dict]) -> str:
    """One line per agent, road and speed: at how many plants it meets the bar."""
    keyed: dict[tuple, list[dict]] = {}
    for c in checks:
        keyed.setdefault((c["policy"], c["road"], c["speed"]), []).append(c)
    rows = []
    for (pol, road, speed), cs in keyed.items():
        n = len(cs)
        beats = sum(c["beats_all"] for c in cs)
        side = sum(not c["side_metrics_worse"] for c in cs)
        both = sum(c["beats_all"] and not c["side_metrics_worse"] for c in cs)
        worst = sorted({k for c in cs for k in c["side_metrics_worse"]})
        rows.append([pol, road, f"{speed:g}",
                     ", ".join(sorted({c["best_baseline"] for c in cs})),
                     f"{min(c['vs_best_pct'] for c in cs):+.1f} to "
                     f"{max(c['vs_best_pct'] for c in cs):+.1f} %", f"{beats} of {n}",
                     f"{side} of {n}" + (f" ({', '.join(worst)})" if worst else ""),
                     f"{both} of {n}"])
    return markdown_table(rows, ["agent", "road", "speed [m/s]", "best baseline per plant",
                                 "a_w vs best baseline, per plant", "beats every baseline",
                                 "side metrics within 10 %", "meets the bar"]) + "\n"


def benchmark_markdown(summary: list[dict], reference: str = "passive") -> str:
    """The benchmark's ``summary.md``: a_w and the side metrics per policy, road, speed
    and plant group."""
    side = ("pitch_acc_rms", "travel_peak", "working_space_exceed_fraction",
            "dynamic_tire_load_ratio", OUTCOME)
    rows = [[r["policy"], r["road"], f"{r['speed']:g}", r["plants"], r["episodes"],
             f"{r['a_w']:.3f} +- {r['a_w_ci95']:.3f}",
             f"{r[f'a_w_vs_{reference}_pct']:+.1f} %", *(cell(k, r[k]) for k in side)]
            for r in summary]
    return markdown_table(rows, ["policy", "road", "speed [m/s]", "plants", "episodes",
                                 header("a_w"), f"vs {reference}",
                                 *(header(k) for k in side)]) + "\n"


def sweep_markdown(rows: list[dict]) -> str:
    """The sweep's closing table (``agents.stats.seed_summary``'s rows)."""
    cells = [[r["env_id"], r["algo"], r["seeds"], f"{r['final_eval_mean']:.1f}",
              f"+- {r['ci95_half_width']:.1f}", ", ".join(f"{x:.1f}" for x in r["per_seed"])]
             for r in rows]
    return markdown_table(cells, ["env", "algorithm", "seeds", "final evaluation return",
                                  "95 % CI", "per seed"]) + "\n"


def search_markdown(record: dict) -> str:
    """The record as a table: one row per candidate (means over its seeds), the reference
    baselines first.  "vs passive" is the selection's own: the mean ``a_w`` against
    passive's, or on several cells the mean of the cells' changes (``GRID_OBJECTIVE``)."""
    refs = record["references"]
    passive = refs.get("passive", {}).get("a_w")
    validation = record["validation"]
    on_grid = validation.get("objective") == GRID_OBJECTIVE

    def change(s: dict) -> float | None:
        if on_grid:
            return s[GRID_OBJECTIVE]
        return 100 * (s["a_w"] / passive - 1) if passive else None

    def vs(values: list[float | None]) -> str:
        return "" if None in values else f"{np.mean(values):+.1f} %"

    side_metrics = ("pitch_acc_rms", "dynamic_tire_load_ratio",
                    "working_space_exceed_fraction", "travel_rms")

    def mean(scores: list[dict], key: str) -> str:
        """The mean of a metric over ``scores``; "-" where a record lacks it (validated
        before the metric was recorded under this name)."""
        values = [s[key] for s in scores if key in s]
        return cell(key, float(np.mean(values))) if len(values) == len(scores) else "-"

    def side(scores: list[dict]) -> list[str]:
        return [mean(scores, k) for k in side_metrics]

    def spread(runs: list[dict]) -> str:
        if len(runs) < 2:
            return ""
        if on_grid:
            values = [r[GRID_OBJECTIVE] for r in runs]
            return f"{min(values):+.1f} to {max(values):+.1f} %"
        return f"{min(r['a_w'] for r in runs):.3f}-{max(r['a_w'] for r in runs):.3f}"
    rows = [[f"*{name}*", "baseline", f"{s['a_w']:.3f}", vs([change(s)]), "", *side([s]), ""]
            for name, s in refs.items()]
    for name, cand in record["space"].items():
        runs = [r for r in record["runs"] if r["candidate"] == name]
        changes = ", ".join([f"{k}={v}" for k, v in cand["hyperparams"].items()]
                            + [f"{k}={v}" for k, v in cand["env_kwargs"].items()]) or "-"
        rows.append([name, changes, f"{np.mean([r['a_w'] for r in runs]):.3f}",
                     vs([change(r) for r in runs]), spread(runs), *side(runs),
                     f"{np.mean([r['wall_seconds'] for r in runs]):.0f}"])
    cells = recorded_cells(validation)
    where = (f"{cells[0][0].replace('iso:', 'class ')} at {cells[0][1]:g} m/s"
             if len(cells) == 1 else
             f"the {len(cells)} cells of {cell_span(cells)}, a_w vs passive the mean of "
             "the cells' changes")
    head = (f"{record['algo'].upper()} on {record['env_id']}, {record['timesteps']} steps "
            f"per run, training seeds {record['seeds']}, validation: "
            f"{validation['corners']} corners x {validation['seeds_per_corner']} road "
            f"seeds x {validation['seconds']:g} s, {where}; "
            f"{record['wall_seconds'] / 60:.0f} min of training in all.")
    return head + "\n\n" + markdown_table(
        rows, ["candidate", "changes", header("a_w"), "vs passive", "spread over seeds",
               *(header(k) for k in side_metrics), "wall per run [s]"]) + "\n"


def cell_span(cells: Sequence[tuple[str, float]]) -> str:
    """``"iso:B, iso:C, iso:D x 10, 20, 30 m/s"``: the roads and speeds of ``cells``."""
    roads = list(dict.fromkeys(r for r, _ in cells))
    speeds = list(dict.fromkeys(v for _, v in cells))
    return f"{', '.join(roads)} x {', '.join(f'{v:g}' for v in speeds)} m/s"


def corner_table(run_dir: str, baselines_: tuple = ("passive", "skyhook"),
                 seeds: int = SEEDS) -> str:
    """Markdown: the agent of ``run_dir`` against ``baselines_`` at every corner."""
    import baselines

    env_id = load_policy(run_dir).env_id
    names = [b for b in baselines_ if b in baselines.available(env_id)]
    scores = {name: corner_scores(name, env_id, seeds) for name in names}
    scores["agent"] = corner_scores(run_dir, env_id, seeds)
    rows, wins = [], 0
    for i, row in enumerate(scores["agent"]):
        best = min(scores[n][i]["a_w"] for n in names)
        wins += row["a_w"] < best
        rows.append([", ".join(f"{k}={v:g}" for k, v in row["corner"].items()),
                     *(f"{scores[n][i]['a_w']:.3f}" for n in names), f"{row['a_w']:.3f}",
                     f"{100 * (row['a_w'] / best - 1):+.1f} %"])
    table = markdown_table(rows, ["corner", *(f"{n} a_w" for n in names), "agent a_w",
                                  "agent vs best baseline"])
    return (f"{env_id}, {ROAD} at {SPEED:g} m/s, {seeds} test seeds x {SECONDS:g} s per "
            f"corner (Wk-weighted r.m.s. body acceleration [m/s^2])\n\n{table}\n\n"
            f"The agent beats the best of {', '.join(names)} at {wins} of "
            f"{len(scores['agent'])} corners.")


__all__ = ["Format", "aggregate_markdown", "bar_markdown", "benchmark_markdown",
           "cell_span", "corner_table", "grid_bar_markdown", "grid_markdown", "markdown_table",
           "search_markdown", "sweep_markdown"]
