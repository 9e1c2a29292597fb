"""Seed 000's QFT design checks written down: the tables and the Nichols chart of
docs/baselines.md (the checks themselves: ``baselines.qft_checks``).

``python -m reports.qft [--figure docs/qft_nichols.png] [--write docs/baselines.md]``
prints the tables (``--write`` replaces them between the ``<!-- qft_report -->``
markers) and draws the templates of ``pe_11`` and ``pe_22`` on a Nichols chart
(``--figure``).  It moved from ``python -m baselines.qft_report``.
"""

from __future__ import annotations

import argparse
import pathlib
from collections.abc import Sequence
from typing import TYPE_CHECKING

import control as ct
import numpy as np

from baselines.qft_checks import (
    BUMP_CONTROLLERS,
    BUMP_SIGNALS,
    DECOUPLERS,
    T_BOUND,
    bump_changes,
    bump_responses,
    design_checks,
    templates,
)

from . import style
from .markdown import (
    markdown_table,
    report_arguments,
    report_parser,
    write_report,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

MARK = "<!-- qft_report -->"
PROG = "python -m reports.qft"
#: the bounds table's headers, per column of ``baselines.qft_checks.BOUND_COLUMNS``
BOUND_HEADERS = {"w": "w [rad/s]", "siso_1": "loop 1 SISO S (Eq. 14)",
                 "mimo_1": "loop 1 MIMO S_11", "b_d11": "b_d11", "siso_2": "loop 2 SISO S",
                 "mimo_2": "loop 2 MIMO S_22", "b_d22": "b_d22", "t_11": "T_11",
                 "t_22": "T_22"}


def _against(x: float, bound: float) -> str:
    return f"{x:.3f}" + ("" if x <= bound else " (over)")


def _matrix(m: np.ndarray) -> str:
    return f"`[[{m[0, 0]:.4f}, {m[0, 1]:.4f}], [{m[1, 0]:.4f}, {m[1, 1]:.4f}]]`"


def bounds_table(checks: dict) -> str:
    """The bounds of one decoupler's checks (``design_checks``), worst case over the
    corners, each ``|S|`` against its ``b_d`` and ``|T|`` against 2.5 (marked ``(over)``
    where it exceeds it)."""
    rows = []
    for w, s1, m1, b1, s2, m2, b2, t1, t2 in checks["bounds"]:
        rows.append({"w": f"{w:g}", "siso_1": _against(s1, b1), "mimo_1": _against(m1, b1),
                     "b_d11": f"{b1:.3f}", "siso_2": _against(s2, b2),
                     "mimo_2": _against(m2, b2), "b_d22": f"{b2:.3f}",
                     "t_11": _against(t1, T_BOUND), "t_22": _against(t2, T_BOUND)})
    return markdown_table(rows, BOUND_HEADERS)


def markdown(checks: Sequence[dict]) -> str:
    """The design checks of each decoupler: the bounds table, the RGA at DC, the
    decoupler's DC gains and the closed-loop poles at the corners."""
    out = []
    for r in checks:
        rg, rd = r["rga"]["plant"], r["rga"]["decoupled"]
        worst = max(p[1] for p in r["poles"])
        zeta = min(p[2] for p in r["poles"])
        out += [f"**{r['decoupler']} decoupler**: worst case over the 8 corners (the spec "
                "holds where each |S| is at most its b_d and |T| at most 2.5)", "",
                bounds_table(r), "",
                f"RGA at DC: plant {_matrix(rg)} (Eq. 18: 0.5833 / 0.4167); decoupled "
                f"{_matrix(rd)} (Eq. 21: the identity).  Decoupler DC gains "
                f"{ct.dcgain(r['d12']):.4f}, {ct.dcgain(r['d21']):.4f}.",
                f"Closed loop at the 8 corners: largest real part of a pole {worst:.3f} "
                f"1/s, smallest damping ratio {zeta:.3f}.", ""]
    return "\n".join(out)


def bump_markdown(resp: dict) -> str:
    """Seed 000's bump test (``bump_responses``): per corner plant the r.m.s. change of
    skyhook and QFT against passive, and the paper's Table 3 (worst case)."""
    columns = {"corner": "corner (M, I, tau)"}
    columns.update({f"{n} {s}": f"{n} {s}" for n in BUMP_CONTROLLERS for s in BUMP_SIGNALS})
    rows = []
    for row in bump_changes(resp):
        p = row["params"]
        rows.append({**row, "corner": "seed 000 Table 3 (worst case)" if p is None
                     else f"{p['M']:g}, {p['I']:g}, {p['tau']:g}"})
    pct = {k: (lambda x: f"{100 * x:+.0f} %") for k in columns if k != "corner"}
    return markdown_table(rows, columns, formats=pct)


def nichols_figure(tpl: dict, decoupler: str = "printed") -> Figure:
    """The templates (``baselines.qft_checks.templates``) of ``pe_11`` and ``pe_22`` on a
    Nichols chart: phase [deg] against magnitude [dB], one marker colour per design
    frequency."""
    plt = style.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, loop in zip(axes, (1, 2)):
        for (lp, w), pe in tpl.items():
            if lp == loop:
                ax.plot(np.degrees(np.unwrap(np.angle(pe))), 20 * np.log10(np.abs(pe)), "o",
                        ms=3, label=f"w = {w:g} rad/s")
        ax.set_xlabel(f"phase of pe_{loop}{loop} [deg]")
        ax.set_ylabel(f"magnitude of pe_{loop}{loop} [dB]")
        ax.set_title(f"templates of pe_{loop}{loop} ({decoupler} decoupler)")
        ax.legend()
    style.caption(fig, "Each marker is one plant of a 3 x 3 x 3 grid of the (M, I, tau) "
                  "box, decoupled (Pe = P De); one colour per design frequency.")
    fig.tight_layout()
    return fig


def parser() -> argparse.ArgumentParser:
    """The command line's options."""
    ap = report_parser(PROG, __doc__, MARK)
    ap.add_argument("--figure", type=pathlib.Path, default=None,
                    help="write the Nichols chart of the templates to this PNG file")
    return ap


def main(argv: Sequence[str] | None = None) -> str:
    """Print (and with ``--write`` write) the tables, draw ``--figure``; returns the
    tables' Markdown."""
    args = report_arguments(parser(), argv, MARK)
    text = markdown([design_checks(d) for d in DECOUPLERS])
    text += ("\n**Seed 000's bump** (Section 5.1), through the MR dampers: r.m.s. change "
             "against passive at each corner plant, and the paper's Table 3 (worst case)"
             "\n\n" + bump_markdown(bump_responses()) + "\n")
    print(text)
    if args.figure is not None:
        style.save(nichols_figure(templates("printed")), args.figure)
        print(f"Nichols chart of the templates: {args.figure}")
    write_report(args.write, MARK, text, PROG, argv)
    return text


if __name__ == "__main__":
    main()


__all__ = ["MARK", "PROG", "bounds_table", "bump_markdown", "main", "markdown",
           "nichols_figure", "parser"]
