"""Seed 001's robust designs written down: the tables and the two figures of
docs/baselines.md (the analysis itself: ``baselines.mu_checks``).

``python -m reports.mu [--figure-dir docs] [--write docs/baselines.md]
[--simulate SECONDS] [--synthesize] [--dk-variants]`` prints the tables (``--write``
replaces them between the ``<!-- mu_report -->`` markers), saves the figures
``seed001_mu.png`` and ``seed001_response.png`` into ``--figure-dir`` and, with
``--synthesize``, reruns the D-K iterations and rewrites the committed controllers
(``baselines/data/seed001_mu.npz``) first.  It moved from
``python -m baselines.mu_report``.
"""

from __future__ import annotations

import argparse
import pathlib
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

from baselines.mu_checks import (
    ENV_ID,
    corner_episodes,
    dk_variants,
    dtd_tradeoff,
    frequency_responses,
    mu_curves,
    report_policies,
    rms_table,
    robustness,
    simulated_and_predicted,
    simulation_cases,
    switch_on_transient,
    synthesize_cache,
    target_checks,
    weight_scan,
)
from baselines.robust import CONTROL_DT
from baselines.robust_plant import PROJECT

from . import style
from .markdown import (
    markdown_table,
    report_arguments,
    report_parser,
    write_report,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

MARK = "<!-- mu_report -->"
PROG = "python -m reports.mu"


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def _mm(x: float, digits: int = 2) -> str:
    return f"{1e3 * x:.{digits}f} mm"


#: per check of ``baselines.mu_checks.target_checks``: (the figure in words, the target
#: as text, the value as text), each a function of the check's row
TARGET_TEXT: dict[str, tuple[Callable[[dict], str], ...]] = {
    "ba_cut": (lambda r: "BA cut, nominal", lambda r: f">= {100 * r['target']:.0f} %",
               lambda r: _pct(r["value"])),
    "sws": (lambda r: "SWS r.m.s., nominal", lambda r: f"<= {_mm(r['target'], 1)}",
            lambda r: _mm(r["value"])),
    "dtd_ratio": (lambda r: "DTD / DTD_Cp, nominal", lambda r: f"<= {r['target']:.2f}",
                  lambda r: f"{r['value']:.3f}"),
    "corner_ba_cut": (lambda r: f"BA cut, worst of {r['corners']} corners (each against "
                      "its own C_p car)", lambda r: f">= {100 * r['target']:.0f} %",
                      lambda r: _pct(r["value"])),
    "corner_sws": (lambda r: "SWS r.m.s., largest at a corner",
                   lambda r: f"<= {_mm(r['target'], 1)}", lambda r: _mm(r["value"])),
    "unstable_corners": (lambda r: "unstable corners (continuous loop)", lambda r: "0",
                         lambda r: f"{r['value']}"),
    "sampled_radius": (lambda r: f"sampled loop at {r['dt'] * 1e3:g} ms, largest spectral "
                       "radius over the corners", lambda r: "< 1",
                       lambda r: f"{r['value']:.5f}"),
    "rs_mixed": (lambda r: "robust stability: mixed-mu upper bound, peak over "
                 f"{r['frequencies']} frequencies", lambda r: "< 1",
                 lambda r: f"{r['value']:.3f}"),
    "rp_mixed": (lambda r: "robust performance: mixed-mu upper bound, peak",
                 lambda r: "(reported)", lambda r: f"{r['value']:.3f}"),
    "corner_dtd_ratio": (lambda r: "DTD / DTD_Cp, largest at a corner (own C_p car)",
                         lambda r: "(reported)", lambda r: f"{r['value']:.3f}"),
    "simulated": (lambda r: "simulated against spectral r.m.s., largest of BA, SWS, DTD",
                  lambda r: f"<= {100 * r['target']:.0f} %", lambda r: _pct(r["value"])),
}


def targets_table(checks: Sequence[dict]) -> str:
    """The project weights' figures against their targets (``target_checks``)."""
    rows = []
    for r in checks:
        figure, target, value = TARGET_TEXT[r["check"]]
        rows.append({"controller": r["controller"], "figure": figure(r),
                     "target": target(r), "here": value(r),
                     "met": "-" if r["met"] is None else ("yes" if r["met"] else "**no**")})
    return markdown_table(rows)


def _change(x: float, ref: float) -> str:
    return f"{100 * (x / ref - 1):+.1f} %"


def markdown(env: gym.Env, simulate_seconds: float = 0.0, variants: bool = False
             ) -> tuple[str, dict]:
    """The report's tables (``env``: ``QuarterCarMotor-v0`` at the baselines'
    ``control_dt``) and ``{"curves", "policies"}`` for the figures;
    ``simulate_seconds > 0`` adds the simulations, ``variants`` the D-K iteration with
    other settings (``dk_variants``)."""
    pols = report_policies(env)
    curves = {name: mu_curves(p, mixed=True) for name, p in pols.items()}
    simulated = simulated_and_predicted(env, pols, simulate_seconds) if simulate_seconds > 0 \
        else {}
    project = {k: v for k, v in simulated.items() if "project" in k}
    parts = ["**The project weights against their targets** (the paper's plant; the paper's "
             "road: class C at 20 m/s, ISO 8608 spectrum over 0.011-2.83 cycles/m; against "
             "the paper's passive car `C_p`)",
             targets_table(target_checks(env, pols, curves, project))]
    rms = rms_table(env, pols)
    ref = rms["passive (C_p, the paper's)"]

    def cut(name: str) -> str:
        return _pct(1 - rms[name]["z_acc"] / ref["z_acc"])

    def peaks(name: str) -> str:
        c = curves[name]
        return (f"{c['rs_mixed'].max():.3f} / {c['rp_mixed'].max():.3f} (complex "
                f"{c['rs'].max():.3f} / {c['rp'].max():.3f})")

    paper = [[f"{m}: BA cut against the C_p car", p, cut(f"{m} (paper, printed)"),
              cut(f"{m} (paper, project)")] for m, p in (("hinf", "44.46 %"),
                                                         ("mu", "39.81 %"))]
    paper += [[f"{m}: RS / RP mu peak, mixed", p, peaks(f"{m} (paper, printed)"),
               peaks(f"{m} (paper, project)")] for m, p in (("hinf", "both above 1"),
                                                            ("mu", "0.33 / 0.97"))]
    parts += ["**Against the paper** (Fig. 14-16; the paper's plant): the paper's figures, "
              "and ours with the printed and with the project weights",
              markdown_table(paper, ["figure", "paper", "printed weights",
                                     "project weights"])]
    parts += ["**R.m.s. on the paper's road** (class C, 20 m/s; ISO 8608 spectrum, "
              "0.011-2.83 cycles/m), nominal plant, against the paper's passive car "
              "(Fig. 14: BA -39.81 % with mu, -44.46 % with H-infinity; SWS up to +37.5 %, "
              "within 17.7 mm)",
              markdown_table([[name, f"{r['z_acc']:.3f}", _change(r["z_acc"], ref["z_acc"]),
                               f"{1e3 * r['defl1']:.2f}", _change(r["defl1"], ref["defl1"]),
                               f"{1e3 * r['tire1']:.2f}", _change(r["tire1"], ref["tire1"])]
                              for name, r in rms.items()],
                             ["car", "BA [m/s^2]", "BA vs C_p", "SWS [mm]", "SWS vs C_p",
                              "DTD [mm]", "DTD vs C_p"])]
    rob = []
    for r in robustness(env, pols, curves):
        lower = "< 0.1" if r["lower"] is None else f"{r['lower']:.3f}"
        rob.append([r["controller"], r["order"], f"{r['gamma']:.3f}",
                    f"{r['rs']:.3f} / {r['rs_mixed']:.3f} / {lower}",
                    f"{r['rp']:.3f} / {r['rp_mixed']:.3f}", f"{r['np']:.3f}",
                    f"{r['unstable']} / {r['corners']}",
                    f"{r['radius_10ms']:.4f} / {r['radius_control_dt']:.5f}",
                    ", ".join(f"({g:.3f}, {m:.3f})" for g, m in r["history"]) or "-"])
    parts += ["**Robustness**: mu upper bounds (dkpy, all blocks complex) and the corner "
              "plants (all 128 corners of the 7-parameter box, from `linear_controller()` "
              "and `linear_model(corner)`); the paper: mu controller RS 0.33, RP 0.97; "
              "H-infinity controller both above 1",
              markdown_table(rob, ["controller", "order", "gamma",
                                   "RS: complex / mixed / lower bound", "RP: complex / mixed",
                                   "NP peak", "unstable corners",
                                   f"sampled loop at 10 ms / {CONTROL_DT * 1e3:g} ms",
                                   "D-K history (gamma, mu)"]),
              "(gamma: the H-infinity steps' gamma, for the project weights "
              f"{PROJECT.gamma_factor:g} times the smallest reached; complex: dkpy's bound, "
              "every block complex; mixed: the five parameters real, `baselines.mixed_mu`; "
              "both are maxima over the 61-point frequency grid, and real mu can peak "
              "sharply between grid points, so a grid maximum may fall below the lower "
              "bound; lower bound: `1/k` for the smallest scaling `k` of the five real "
              "ranges at which a vertex loop is unstable, motor nominal; sampled loop: the "
              "spectral radius of the loop the env runs, the model held over each control "
              "period and the controller discretised by Tustin; above 1 is unstable)"]
    parts += ["**The trade-off the project weights sit on**: the nominal H-infinity design "
              "with the project's tire-deflection weight `W_z3` times a gain (the other "
              "weights as they are), against the paper's passive car",
              markdown_table(dtd_tradeoff(env),
                             {"gain": "W_z3 gain", "W_z3": "W_z3 [1/m]", "gamma": "gamma",
                              "ba_cut": "BA cut", "sws": "SWS [mm]",
                              "dtd_ratio": "DTD / DTD_Cp"},
                             formats={"gain": "g", "W_z3": "g", "gamma": ".3f",
                                      "ba_cut": _pct, "sws": lambda x: f"{1e3 * x:.2f}",
                                      "dtd_ratio": ".3f"})]
    if simulate_seconds > 0:
        cases = simulation_cases(pols)
        parts += [f"**Simulated in `{ENV_ID}`** (nominal plant, class C at 20 m/s, 2 x "
                  f"{simulate_seconds:g} s, shaping-filter road; the prediction beside it "
                  "uses the same road spectrum)",
                  markdown_table([[label, f"{sim['z_acc']:.3f} / {pred['z_acc']:.3f}",
                                   f"{1e3 * sim['defl1']:.2f} / {1e3 * pred['defl1']:.2f}",
                                   f"{1e3 * sim['tire1']:.2f} / {1e3 * pred['tire1']:.2f}",
                                   _pct(sim["clipped"])]
                                  for label, (sim, pred) in simulated.items()],
                                 ["controller", "BA sim / predicted",
                                  "SWS sim / predicted [mm]", "DTD sim / predicted [mm]",
                                  "voltage clipped"])]
        transient = []
        for label, base, opts in cases:
            tr = switch_on_transient(base, **opts)
            transient.append([label, f"{1e3 * tr['first']:.2f} ({1e3 * tr['first_max']:.1f})",
                              f"{1e3 * tr['rest']:.2f}", f"{tr['ended']} / 8"])
        parts += ["**The switch-on transient**: SWS r.m.s. over the first 10 s of an episode "
                  "(the controller switched on after the passive run-in) and over the next "
                  "20 s, means over 8 episodes (nominal plant, class C, 20 m/s)",
                  markdown_table(transient, ["controller", "first 10 s [mm] (worst episode)",
                                             "next 20 s [mm]",
                                             "episodes the bump stop ended"])]
        corners = []
        for label, base, opts in cases[1:]:
            ce = corner_episodes(base, **opts)
            corners.append([label, f"{ce['ended']} / {ce['corners']}", _pct(ce["clipped"])])
        parts += ["**At the 128 corners in the env** (10 s each, class C at 20 m/s, the 48 V "
                  "supply): episodes the bump stop ended, and the largest share of steps "
                  "with the voltage clipped",
                  markdown_table(corners, ["controller", "ended by the bump stop",
                                           "voltage clipped (worst corner)"])]
    scan = []
    for r in weight_scan(env):
        cells = ([f"{100 * r['z_acc']:+.1f} %", f"{100 * r['defl1']:+.1f} %",
                  f"{1e3 * r['sws']:.1f}", f"{100 * r['tire1']:+.1f} %"] if "z_acc" in r
                 else ["unstable", "-", "-", "-"])
        scan.append([r["reading"], f"{r['gain']:g}", f"{r['gamma']:.3f}", *cells,
                     r["unstable"]])
    parts += ["**The printed BA weight**: the nominal H-infinity design (paper's plant, "
              "printed weights) with `W_z1` times a gain, as printed and in the text's "
              "reading (pole pair at 4.27 Hz); r.m.s. change against the paper's passive "
              "car, and the corners (of 128) where the loop is unstable",
              markdown_table(scan, ["W_z1", "gain", "gamma", "BA", "SWS", "SWS [mm]", "DTD",
                                    "unstable corners"])]
    if variants:
        parts += ["**Other D-K settings** (paper's plant, printed weights): the last "
                  "iteration's mu peak (complex) and the lowest on the way, and the r.m.s. "
                  "change against the paper's passive car",
                  markdown_table([[r["fit_order"], r["n_iterations"], r["order"],
                                   f"{r['mu']:.3f} / {r['mu_min']:.3f}",
                                   f"{100 * r['ba']:+.1f} %", f"{1e3 * r['sws']:.2f}"]
                                  for r in dk_variants(env)],
                                 ["fit order", "iterations", "controller order",
                                  "mu (last / lowest)", "BA", "SWS [mm]"])]
    return "\n\n".join(parts) + "\n", {"curves": curves, "policies": pols}


def mu_figure(curves: dict[str, dict]) -> Figure:
    """Fig. 15-16: the robust-stability and robust-performance mu upper bounds of each
    controller over frequency, every block complex (solid) and the five parameters real
    (dashed), with the line mu = 1 (robust below it)."""
    plt = style.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, key, title in zip(axes, ("rs", "rp"), ("robust stability", "robust performance")):
        for name, c in curves.items():
            line, = ax.semilogx(c["omega"], c[key], label=f"{name}, complex")
            if f"{key}_mixed" in c:
                ax.semilogx(c["omega"], c[f"{key}_mixed"], "--", color=line.get_color(),
                            label=f"{name}, mixed")
        ax.axhline(1.0, label="mu = 1", **style.LEVEL)
        ax.set(title=f"{title}: mu upper bounds", xlabel="angular frequency omega [rad/s]",
               ylabel=f"{title} mu upper bound [1]")
        ax.set_yscale("log")
    axes[1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    return fig


#: Fig. 12's panels: (output, its gain from the road height x_g and the unit)
RESPONSE_PANELS = (("BA", "body acceleration / road height |BA / x_g| [1/s^2]"),
                   ("SWS", "suspension travel / road height |SWS / x_g| [m/m]"),
                   ("DTD", "tire deflection / road height |DTD / x_g| [m/m]"))


def response_figure(fr: dict) -> Figure:
    """Fig. 12: ``|BA/x_g|``, ``|SWS/x_g|``, ``|DTD/x_g|`` of the paper's passive car and
    each controller's nominal loop (``frequency_responses``), the body's most
    sensitive band shaded."""
    plt = style.pyplot()
    lo, hi = (2 * np.pi * f for f in style.WK_BAND_HZ)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for i, (ax, (_, label)) in enumerate(zip(axes, RESPONSE_PANELS)):
        for name, mag in fr.items():
            if name != "omega":
                ax.loglog(fr["omega"], mag[i], label=name)
        ax.axvspan(lo, hi, color="0.6", label=f"{style.WK_BAND_HZ[0]:g}-"
                   f"{style.WK_BAND_HZ[1]:g} Hz (Wk's most sensitive band)", **style.BAND)
        ax.set(xlabel="angular frequency omega [rad/s]", ylabel=label)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def figures(env: gym.Env, curves: dict[str, dict], policies: dict,
            directory: pathlib.Path) -> list[str]:
    """Write ``seed001_mu.png`` and ``seed001_response.png`` (the paper-plant
    controllers) into ``directory``; returns their paths."""
    fr = frequency_responses(env, {k: v for k, v in policies.items() if "paper" in k})
    return [style.save(mu_figure(curves), directory / "seed001_mu.png"),
            style.save(response_figure(fr), directory / "seed001_response.png")]


def parser() -> argparse.ArgumentParser:
    """The command line's options."""
    ap = report_parser(PROG, __doc__, MARK)
    ap.add_argument("--figure-dir", type=pathlib.Path, default=None,
                    help="write seed001_mu.png and seed001_response.png into this folder")
    ap.add_argument("--simulate", type=float, default=0.0, metavar="SECONDS",
                    help="also simulate the controllers in the env, episodes of SECONDS "
                    "(default 0: no simulations)")
    ap.add_argument("--synthesize", action="store_true",
                    help="first rerun the D-K iterations and rewrite the committed "
                    "controllers (baselines/data/seed001_mu.npz)")
    ap.add_argument("--dk-variants", action="store_true",
                    help="also rerun the D-K iteration with other settings (3 minutes)")
    return ap


def main(argv: Sequence[str] | None = None) -> str:
    """Print (and with ``--write`` write) the tables, draw the figures; returns the
    tables' Markdown."""
    args = report_arguments(parser(), argv, MARK)
    if args.synthesize:
        synthesize_cache()
    env = gym.make(ENV_ID, control_dt=CONTROL_DT)
    text, parts = markdown(env, args.simulate, args.dk_variants)
    print(text)
    if args.figure_dir is not None:
        figures(env, parts["curves"], parts["policies"], args.figure_dir)
    write_report(args.write, MARK, text, PROG, argv)
    return text


if __name__ == "__main__":
    main()


__all__ = ["MARK", "PROG", "RESPONSE_PANELS", "TARGET_TEXT", "figures", "main", "markdown",
           "mu_figure", "parser", "response_figure", "targets_table"]
