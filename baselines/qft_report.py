"""Seed 000's QFT design checks on this project's model (Section 4).

Over the 8 corner plants of the (M, I, tau) box and the design frequencies of
Section 4.2, for the printed and the recomputed decoupler:

* the disturbance-rejection spec of each equivalent SISO loop (Eq. 14), worst case
  ``|1 / (1 + pe_ii g_ii)|`` against ``b_d11 = |1.5 s / (s + 1.2)|`` (Eq. 22) and
  ``b_d22 = |2.5 s / (s + 1.2)|`` (Eq. 23), with ``Pe = P De`` of each corner plant;
  the same for the MIMO sensitivity ``S = (I + P De G)^-1`` (its diagonal, Eq. 12-13);
* the robust stability margin (Eq. 24): worst ``|pe_ii g_ii / (1 + pe_ii g_ii)|`` against
  2.5;
* the RGA of the nominal plant at DC before (Eq. 18) and after decoupling (Eq. 21);
* the closed-loop poles at every corner (largest real part, smallest damping ratio);
* the templates of ``pe_11`` and ``pe_22`` (a 3 x 3 x 3 grid of the box) at some design
  frequencies on a Nichols chart (saved with ``--figure``);
* seed 000's bump test (Section 5.1): r.m.s. heave, pitch and their accelerations of
  skyhook (``C_sky = 9000``) and the QFT controller against passive at every corner,
  beside the paper's Table 3.

Run: ``python -m baselines.qft_report [--figure qft_nichols.png] [--write docs/baselines.md]``
(``--write`` replaces the tables between the ``<!-- qft_report -->`` markers).
"""

from __future__ import annotations

import argparse
import pathlib

import control as ct
import gymnasium as gym
import numpy as np

import suspension_env  # noqa: F401  (registers the ids)

from .markdown import write_between_markers
from .qft import (
    D12_PRINTED,
    D21_PRINTED,
    G11_PRINTED,
    G22_PRINTED,
    decoupled_controller,
    qft_controller,
    recomputed_decoupler,
)

#: Section 4.2's design frequency set [rad/s]
OMEGA = (1.0, 1.5, 2.5, 5.0, 7.5, 10.0, 12.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 150.0, 180.0)
MARK = "<!-- qft_report -->"
ENV_ID = "HalfCarMR-v0"


def b_d(loop: int, w):
    """Eq. (22)-(23): ``|k s / (s + 1.2)|`` with ``k = 1.5`` (loop 1), 2.5 (loop 2)."""
    k = 1.5 if loop == 1 else 2.5
    s = 1j * np.asarray(w, dtype=float)
    return np.abs(k * s / (s + 1.2))


def _plant(env, params):
    m = env.unwrapped.linear_model(params)
    o, i = list(m.output_labels), list(m.input_labels)
    return m[[o.index("z"), o.index("pitch")], [i.index("u1"), i.index("u2")]]


def _fr(sys_, w):
    """Frequency response ``(..., len(w))`` of a ``control`` system."""
    return np.asarray(sys_(1j * np.asarray(w, dtype=float)))


def report(decoupler: str = "printed"):
    """The checks for one decoupler, as a dict of tables (lists of rows)."""
    env = gym.make(ENV_ID)
    uw = env.unwrapped
    if decoupler == "printed":
        d12, d21 = ct.tf(*D12_PRINTED), ct.tf(*D21_PRINTED)
    elif decoupler == "recomputed":
        d12, d21 = recomputed_decoupler(uw.linear_model())
    else:
        raise ValueError(f"decoupler must be 'printed' or 'recomputed', got {decoupler!r}")
    g11, g22 = qft_controller(G11_PRINTED), qft_controller(G22_PRINTED)
    w = np.array(OMEGA)
    G = np.zeros((2, 2, w.size), dtype=complex)
    G[0, 0], G[1, 1] = _fr(g11, w), _fr(g22, w)
    De = np.ones((2, 2, w.size), dtype=complex)
    De[0, 1], De[1, 0] = _fr(d12, w), _fr(d21, w)
    corners = uw.corner_params()
    siso = np.zeros((len(corners), 2, w.size))  # |1 / (1 + pe_ii g_ii)|
    mimo = np.zeros((len(corners), 2, w.size))  # |S_ii|, S = (I + P De G)^-1
    comp = np.zeros((len(corners), 2, w.size))  # |pe_ii g_ii / (1 + pe_ii g_ii)|
    for c, params in enumerate(corners):
        P = _fr(_plant(env, params), w)
        for k in range(w.size):
            Pe = P[:, :, k] @ De[:, :, k]
            L = Pe @ G[:, :, k]
            S = np.linalg.inv(np.eye(2) + L)
            for i in range(2):
                li = Pe[i, i] * G[i, i, k]
                siso[c, i, k] = abs(1 / (1 + li))
                comp[c, i, k] = abs(li / (1 + li))
                mimo[c, i, k] = abs(S[i, i])
    rows = []
    for k, wk in enumerate(w):
        rows.append([wk, siso[:, 0, k].max(), mimo[:, 0, k].max(), b_d(1, wk),
                     siso[:, 1, k].max(), mimo[:, 1, k].max(), b_d(2, wk),
                     comp[:, 0, k].max(), comp[:, 1, k].max()])
    # RGA at DC, nominal plant, before and after decoupling
    P0 = np.real(_fr(_plant(env, None), [0.0])[:, :, 0])
    De0 = np.array([[1.0, ct.dcgain(d12)], [ct.dcgain(d21), 1.0]])
    rga = {"plant": P0 * np.linalg.inv(P0).T, "decoupled": (P0 @ De0) * np.linalg.inv(
        P0 @ De0).T}
    K = decoupled_controller(g11, g22, d12, d21)
    poles = []
    for params in corners:
        Pl = uw.linear_model(params)
        loop = ct.interconnect(
            [Pl, K], inputs=["zr1", "zr2"], outputs=["z"], check_unused=False,
            connections=[[f"{K.name}.{s}", f"{Pl.name}.{s}"] for s in K.input_labels]
            + [[f"{Pl.name}.u{i + 1}", f"{K.name}.u{i + 1}"] for i in range(2)])
        p = np.linalg.eigvals(np.asarray(loop.A))
        zeta = -p.real / np.maximum(np.abs(p), 1e-12)
        poles.append([params, float(p.real.max()), float(zeta.min())])
    return {"decoupler": decoupler, "bounds": rows, "rga": rga, "poles": poles,
            "d12": d12, "d21": d21}


def templates(decoupler="printed", omegas=(1.5, 5.0, 20.0), points=3):
    """``{(loop, w): array of pe_ii(jw)}`` over a ``points^3`` grid of the box."""
    env = gym.make(ENV_ID)
    uw = env.unwrapped
    d12, d21 = ((ct.tf(*D12_PRINTED), ct.tf(*D21_PRINTED)) if decoupler == "printed"
                else recomputed_decoupler(uw.linear_model()))
    grid = uw.parameter_set.uncertainty.grid(points)
    out = {}
    for w in omegas:
        De = np.array([[1.0, _fr(d12, [w])[0]], [_fr(d21, [w])[0], 1.0]])
        pe = np.array([_fr(_plant(env, p), [w])[:, :, 0] @ De for p in grid])
        out[1, w], out[2, w] = pe[:, 0, 0], pe[:, 1, 1]
    return out


def nichols_figure(path, decoupler="printed"):
    """The templates on a Nichols chart (phase [deg] against magnitude [dB])."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    tpl = templates(decoupler)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, loop in zip(axes, (1, 2)):
        for (lp, w), pe in tpl.items():
            if lp == loop:
                ax.plot(np.degrees(np.unwrap(np.angle(pe))), 20 * np.log10(np.abs(pe)), "o",
                        ms=3, label=f"{w:g} rad/s")
        ax.set_xlabel("phase [deg]")
        ax.set_ylabel("magnitude [dB]")
        ax.set_title(f"templates of pe_{loop}{loop} ({decoupler} decoupler)")
        ax.grid(True)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: seed 000 Table 3, worst-case r.m.s. on the bump (units not stated in the paper): heave
#: and pitch displacement, heave and pitch acceleration
TABLE3 = {"passive": (0.0202, 0.0114, 0.0081, 0.0051), "skyhook": (0.0193, 0.0109, 0.009, 0.0045),
          "qft": (0.0085, 0.006, 0.0042, 0.003)}
BUMP_SIGNALS = ("z", "pitch", "z_acc", "pitch_acc")


def bump_responses(seconds: float = 6.0):
    """``{(name, corner index): r.m.s. of BUMP_SIGNALS}`` on seed 000's bump (Section 5.1:
    30 mm, 0.8 m long, at 0.833 m/s) through the MR dampers, for passive, seed 000's
    skyhook (``C_sky = 9000``, Eq. 27) and the QFT controller (printed design)."""
    import baselines
    out = {}
    for name, opts in (("passive", {}), ("skyhook", {"c_sky": 9000.0, "law": "eq27"}),
                       ("qft", {})):
        env = gym.make(ENV_ID, road="bump", speed=0.833, episode_seconds=seconds,
                       **baselines.env_kwargs(name, ENV_ID))
        policy = baselines.make(name, env, **opts)
        for c, params in enumerate(env.unwrapped.corner_params()):
            run = baselines.rollout(policy, env, seed=0, options={"params": params},
                                    record=BUMP_SIGNALS)
            out[name, c] = np.array([np.sqrt(np.mean(run[k] ** 2)) for k in BUMP_SIGNALS])
    return out


def bump_markdown(resp) -> str:
    env = gym.make(ENV_ID)
    corners = env.unwrapped.corner_params()
    lines = ["| corner (M, I, tau) | " + " | ".join(
        f"{n} {s}" for n in ("skyhook", "qft") for s in ("z", "pitch", "z_acc", "pitch_acc"))
        + " |", "|---" * 9 + "|"]

    def cut(name, c):
        return [100 * (resp[name, c][j] / resp["passive", c][j] - 1) for j in range(4)]
    for c, p in enumerate(corners):
        cells = cut("skyhook", c) + cut("qft", c)
        lines.append(f"| {p['M']:g}, {p['I']:g}, {p['tau']:g} | "
                     + " | ".join(f"{x:+.0f} %" for x in cells) + " |")
    paper = [100 * (TABLE3[n][j] / TABLE3["passive"][j] - 1) for n in ("skyhook", "qft")
             for j in range(4)]
    lines.append("| seed 000 Table 3 (worst case) | "
                 + " | ".join(f"{x:+.0f} %" for x in paper) + " |")
    return "\n".join(lines)


def markdown(reports) -> str:
    out = []
    for r in reports:
        out.append(f"**{r['decoupler']} decoupler**: worst case over the 8 corners "
                   "(the spec holds where each |S| is at most its b_d and |T| at most 2.5)")
        out.append("")
        out.append("| w [rad/s] | loop 1 SISO S (Eq. 14) | loop 1 MIMO S_11 | b_d11 | "
                   "loop 2 SISO S | loop 2 MIMO S_22 | b_d22 | T_11 | T_22 |")
        out.append("|---|---|---|---|---|---|---|---|---|")
        for row in r["bounds"]:
            w, s1, m1, b1, s2, m2, b2, t1, t2 = row
            def f(x, lim):
                return f"{x:.3f}" + ("" if x <= lim else " (over)")
            out.append(f"| {w:g} | {f(s1, b1)} | {f(m1, b1)} | {b1:.3f} | {f(s2, b2)} | "
                       f"{f(m2, b2)} | {b2:.3f} | {f(t1, 2.5)} | {f(t2, 2.5)} |")
        rg, rd = r["rga"]["plant"], r["rga"]["decoupled"]
        out.append("")
        out.append(f"RGA at DC: plant `[[{rg[0, 0]:.4f}, {rg[0, 1]:.4f}], [{rg[1, 0]:.4f}, "
                   f"{rg[1, 1]:.4f}]]` (Eq. 18: 0.5833 / 0.4167); decoupled "
                   f"`[[{rd[0, 0]:.4f}, {rd[0, 1]:.4f}], [{rd[1, 0]:.4f}, {rd[1, 1]:.4f}]]` "
                   "(Eq. 21: the identity).  Decoupler DC gains "
                   f"{ct.dcgain(r['d12']):.4f}, {ct.dcgain(r['d21']):.4f}.")
        worst = max(p[1] for p in r["poles"])
        zeta = min(p[2] for p in r["poles"])
        out.append(f"Closed loop at the 8 corners: largest real part of a pole {worst:.3f} "
                   f"1/s, smallest damping ratio {zeta:.3f}.")
        out.append("")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", type=pathlib.Path, default=None)
    ap.add_argument("--write", type=pathlib.Path, default=None)
    args = ap.parse_args(argv)
    text = markdown([report("printed"), report("recomputed")])
    text += ("\n**Seed 000's bump** (Section 5.1), through the MR dampers: r.m.s. change "
             "against passive at each corner plant, and the paper's Table 3 (worst case)"
             "\n\n" + bump_markdown(bump_responses()) + "\n")
    print(text)
    if args.figure is not None:
        nichols_figure(args.figure)
        print(f"Nichols chart of the templates: {args.figure}")
    if args.write is not None:
        write_between_markers(args.write, MARK, text, "python -m baselines.qft_report")


if __name__ == "__main__":
    main()
