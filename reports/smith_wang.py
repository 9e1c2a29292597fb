"""Seed 002's checks written down: the tables and the load-step figure of
docs/baselines.md (the checks themselves: ``baselines.smith_wang_checks``).

``python -m reports.smith_wang [--figure docs/seed002_load_steps.png]
[--write docs/baselines.md]`` prints the tables (``--write`` replaces them between the
``<!-- smith_wang_report -->`` markers) and draws the linear closed loops' load steps
(``--figure``).  It moved from ``python -m baselines.smith_wang_report``.
"""

from __future__ import annotations

import argparse
import pathlib
from collections.abc import Sequence
from typing import TYPE_CHECKING

from baselines.smith_wang_checks import (
    CG_HEIGHT,
    COMPLIANCES,
    SCENARIOS,
    compliance_table,
    invariance_off_nominal,
    load_step_responses,
    load_step_table,
    road_invariance_in_the_env,
    warp_road_step,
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

MARK = "<!-- smith_wang_report -->"
PROG = "python -m reports.smith_wang"
#: the unit of a load step's response on the figure's axes (a 1 N or 1 N m step,
#: responses in m or rad shown per kN or kN m), with the factor from SI
STEP_UNITS = {"Fs": ("mm/kN", 1e6), "T_pitch": ("mrad/(kN m)", 1e6),
              "T_roll": ("mrad/(kN m)", 1e6)}


def _signed_milli(x: float) -> str:
    return f"{1e3 * x:+.2f}"


def markdown() -> str:
    """The tables: load steps in the env, static compliances, a road step under one
    wheel, the road invariance in the env and off the nominal plant."""
    steps = [r for env_id in SCENARIOS for r in load_step_table(env_id)]
    comp = [r for env_id in COMPLIANCES for r in compliance_table(env_id)]
    ws = warp_road_step()
    warp = [{"controller": label, "peak": ws[label].max(), "end": ws[label][-1]}
            for label in ("passive", "smith_wang")]
    invariance = []
    for env_id in SCENARIOS:
        d = road_invariance_in_the_env(env_id)
        invariance.append({"env": env_id, **{c: d.get(c) for c in ("z", "pitch", "roll")}})
    off = [{"env": env_id, "deviation": invariance_off_nominal(env_id)}
           for env_id in SCENARIOS]

    def pct(digits: int):
        return lambda x: f"{100 * x:.{digits}f} %"

    def milli(x: float) -> str:
        return f"{1e3 * x:.2f}"

    parts = [
        "**Load steps in the env** (standing still on a flat road, nominal plant, the load "
        "from 0.5 s: the payload as a step, the braking and cornering moments as 0.3 s and "
        f"0.5 s ramps, cg height {CG_HEIGHT} m; peak and steady state of the body "
        "coordinate the load moves, mm or mrad)",
        markdown_table(steps, {"env": "env", "load": "load", "coord": "coordinate",
                               "controller": "controller", "peak": "peak",
                               "steady": "steady state"},
                       formats={"peak": _signed_milli, "steady": _signed_milli}),
        "**Static compliances** (load to body motion at DC, from the linear closed loops; "
        "the paper: heave 1.36e-5 -> 1.32e-6, pitch 8.64e-6 -> 8.39e-7, roll 2.4e-5 -> "
        "2.33e-6 with the printed controllers; quarter car (k_s + k_t)/(k_s k_t) = 9e-5 "
        "passive, 0 with q1)",
        markdown_table(comp, {"env": "env", "response": "response",
                              "controller": "controller", "gain": "compliance"},
                       formats={"gain": ".3g"}),
        "**A road step under one wheel** (Fig. 17: full car, 1 cm at the front left): peak "
        "of the wheel's motion and its value after 1 s, mm (the warp part is treated "
        "differently under control, the bounce, pitch and roll parts are passive)",
        markdown_table(warp, {"controller": "controller", "peak": "peak", "end": "at 1 s"},
                       formats={"peak": milli, "end": milli}),
        "**Road invariance in the env** (the same ISO class C road at 20 m/s for passive "
        "and smith_wang, 20 s, sampled controller at 10 ms): r.m.s. of the difference over "
        "the passive r.m.s.",
        markdown_table(invariance, {"env": "env", "z": "heave", "pitch": "pitch",
                                    "roll": "roll"},
                       formats={c: pct(2) for c in ("z", "pitch", "roll")}),
        "**Off the nominal plant** (the corners of the project's +-20 % mass and inertia "
        "box, the controller designed at the nominal plant): the largest deviation of a "
        "road-to-body response from the passive car's at the same corner, relative to its "
        "largest value",
        markdown_table(off, {"env": "env", "deviation": "deviation"},
                       formats={"deviation": pct(1)}),
    ]
    return "\n\n".join(parts) + "\n"


def figure(cases: Sequence[dict], warp: dict) -> Figure:
    """Load step responses like the paper's Fig. 5-6 (quarter car), 13 (half car) and 16
    (full car) from the linear closed loops (``load_step_responses``: passive beneath,
    smith_wang dashed), and the wheel's response to a road step under it (Fig. 17,
    ``warp_road_step``)."""
    plt = style.pyplot()
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.8))
    flat = list(axes.flat)
    for ax, case in zip(flat, cases):
        inp, out = case["input"], case["output"]
        unit, factor = STEP_UNITS[inp]
        for label, y in case["responses"].items():
            kw = style.REFERENCE if label == "passive" else {"linestyle": "--"}
            ax.plot(case["t"], factor * y, label=label, **kw)
        ax.set(title=f"{case['env']}: {inp} -> {out} (unit step)",
               xlabel=style.axis_label("t"),
               ylabel=f"{style.quantity(out).label} {out} per {inp} [{unit}]")
        ax.legend()
    ax = flat[len(cases)]
    q = style.quantity("zu1")
    ax.plot(warp["t"], q.factor * warp["passive"], label="passive", **style.REFERENCE)
    ax.plot(warp["t"], q.factor * warp["smith_wang"], "--", label="smith_wang")
    ax.set(title="FullCarSharp-v0: 1 cm road step at zr1 (Fig. 17)",
           xlabel=style.axis_label("t"), ylabel=style.axis_label("zu1"))
    ax.legend()
    for ax in flat[len(cases) + 1:]:
        fig.delaxes(ax)
    style.caption(fig, "Linear closed loops at the nominal plant, no road: the response "
                  "of the body coordinate to a unit step of a body load (a force F_s, a "
                  "pitch or roll moment T), scaled to a 1 kN (1 kN m) step; the last panel "
                  "is the front-left wheel after a 1 cm road step under it.")
    fig.tight_layout()
    return fig


def parser() -> argparse.ArgumentParser:
    """The command line's options."""
    ap = report_parser(PROG, __doc__, MARK)
    ap.add_argument("--figure", type=pathlib.Path, default=None,
                    help="write the load-step figure to this PNG file")
    return ap


def main(argv: Sequence[str] | None = None) -> str:
    """Print (and with ``--write`` write) the tables, draw ``--figure``; returns the
    tables' Markdown."""
    args = report_arguments(parser(), argv, MARK)
    text = markdown()
    print(text)
    if args.figure is not None:
        style.save(figure(load_step_responses(), warp_road_step()), args.figure)
    write_report(args.write, MARK, text, PROG, argv)
    return text


if __name__ == "__main__":
    main()


__all__ = ["MARK", "PROG", "STEP_UNITS", "figure", "main", "markdown", "parser"]
