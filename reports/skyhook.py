"""The skyhook gain search behind ``baselines.semi_active.C_SKY_DEFAULT`` written down:
its table in docs/baselines.md (the search itself: ``baselines.semi_active.skyhook_gain_search``).

``python -m reports.skyhook [--write docs/baselines.md]`` (about 5 s on 2 cores,
24 GiB): the Wk-weighted r.m.s. heave acceleration of skyhook (law "eq27") per gain on
every MR env, ISO class C at 20 m/s, nominal plant, 3 seeds of 10 s, and the best gain
of each env.  ``--write`` replaces the table between the ``<!-- skyhook_search -->``
markers.  It moved from ``python -m baselines.skyhook_search``.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence

from baselines.semi_active import C_SKY_SEED000, skyhook_gain_search
from suspension_env.envs import ENV_SPECS

from .markdown import (
    markdown_table,
    report_arguments,
    report_parser,
    write_report,
)

MARK = "<!-- skyhook_search -->"
PROG = "python -m reports.skyhook"


def mr_env_ids() -> list[str]:
    """The env ids whose actuator is the MR damper (where skyhook applies)."""
    return [i for i, s in ENV_SPECS.items() if s.pset.actuator.kind == "mr"]


def gain_label(c_sky: float) -> str:
    """A gain's row label: 0 is the passive car, seed 000's gain is named."""
    if c_sky == 0:
        return "0 (passive)"
    return f"{c_sky:g}" + (" (seed 000)" if c_sky == C_SKY_SEED000 else "")


def markdown(results: Mapping[str, Mapping[float, float]]) -> str:
    """The table of ``{env id: {gain [N s/m]: a_w [m/s^2]}}`` (gain 0: passive): one row
    per gain, one column per env, and a last row with each env's best gain above 0."""
    ids = list(results)
    gains = list(next(iter(results.values())))
    rows = [[gain_label(c), *(f"{results[i][c]:.4f}" for i in ids)] for c in gains]
    best = {i: min((c for c in gains if c > 0), key=results[i].__getitem__) for i in ids}
    rows.append(["optimum", *(f"{best[i]:g}" for i in ids)])
    return markdown_table(rows, ["c_sky [N s/m]", *ids])


def parser() -> argparse.ArgumentParser:
    """The command line's options."""
    ap = report_parser(PROG, __doc__, MARK)
    return ap


def main(argv: Sequence[str] | None = None) -> str:
    """Run the search on every MR env, print (and with ``--write`` write) its table;
    returns the table's Markdown."""
    args = report_arguments(parser(), argv, MARK)
    text = markdown({i: skyhook_gain_search(i) for i in mr_env_ids()})
    print(text)
    write_report(args.write, MARK, text, PROG, argv)
    return text


if __name__ == "__main__":
    main()


__all__ = ["MARK", "PROG", "gain_label", "main", "markdown", "mr_env_ids", "parser"]
