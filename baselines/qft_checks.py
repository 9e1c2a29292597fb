"""Seed 000's QFT design checks on this project's model (Section 4), as data.

Over the 8 corner plants of the (M, I, tau) box and the design frequencies of
Section 4.2, for the printed and the recomputed decoupler (:func:`design_checks`):

* the disturbance-rejection spec of each equivalent SISO loop (Eq. 14), worst case
  ``|1 / (1 + pe_ii g_ii)|`` against ``b_d11 = |1.5 s / (s + 1.2)|`` (Eq. 22) and
  ``b_d22 = |2.5 s / (s + 1.2)|`` (Eq. 23), with ``Pe = P De`` of each corner plant;
  the same for the MIMO sensitivity ``S = (I + P De G)^-1`` (its diagonal, Eq. 12-13);
* the robust stability margin (Eq. 24): worst ``|pe_ii g_ii / (1 + pe_ii g_ii)|`` against
  2.5;
* the RGA of the nominal plant at DC before (Eq. 18) and after decoupling (Eq. 21);
* the closed-loop poles at every corner (largest real part, smallest damping ratio);
* the templates of ``pe_11`` and ``pe_22`` over a grid of the box at some design
  frequencies (:func:`templates`, for a Nichols chart);
* seed 000's bump test (Section 5.1): r.m.s. heave, pitch and their accelerations of
  skyhook (``C_sky = 9000``) and the QFT controller against passive at every corner
  (:func:`bump_responses`, :func:`bump_changes`), beside the paper's Table 3.

The tables and the Nichols chart in docs/baselines.md: ``python -m reports.qft``.
"""

from __future__ import annotations

from collections.abc import Sequence

import control as ct
import gymnasium as gym
import numpy as np

import suspension_env  # noqa: F401  (registers the ids)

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
ENV_ID = "HalfCarMR-v0"
#: Eq. (24)'s bound on ``|T_ii|``
T_BOUND = 2.5
#: the columns of a row of ``design_checks()["bounds"]``, worst case over the corners
BOUND_COLUMNS = ("w", "siso_1", "mimo_1", "b_d11", "siso_2", "mimo_2", "b_d22", "t_11",
                 "t_22")
DECOUPLERS = ("printed", "recomputed")


def b_d(loop: int, w: float | np.ndarray) -> np.ndarray:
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


def _decoupler(uw, decoupler: str):
    if decoupler == "printed":
        return ct.tf(*D12_PRINTED), ct.tf(*D21_PRINTED)
    if decoupler == "recomputed":
        return recomputed_decoupler(uw.linear_model())
    raise ValueError(f"decoupler must be one of {DECOUPLERS}, got {decoupler!r}")


def design_checks(decoupler: str = "printed") -> dict:
    """The checks for one decoupler (``"printed"`` or ``"recomputed"``): ``bounds``, one
    row per design frequency in :data:`BOUND_COLUMNS` order (worst case over the
    corners); ``rga`` (``plant`` and ``decoupled``, 2 x 2 at DC); ``poles`` per corner
    ``[params, largest real part, smallest damping ratio]``; the decoupler ``d12``,
    ``d21`` (transfer functions)."""
    env = gym.make(ENV_ID)
    uw = env.unwrapped
    d12, d21 = _decoupler(uw, decoupler)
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
        rows.append([float(wk), siso[:, 0, k].max(), mimo[:, 0, k].max(), float(b_d(1, wk)),
                     siso[:, 1, k].max(), mimo[:, 1, k].max(), float(b_d(2, wk)),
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


def templates(decoupler: str = "printed", omegas: Sequence[float] = (1.5, 5.0, 20.0),
              points: int = 3) -> dict[tuple[int, float], np.ndarray]:
    """``{(loop, w): array of pe_ii(jw)}`` over a ``points^3`` grid of the box: the
    plant templates a Nichols chart shows."""
    env = gym.make(ENV_ID)
    uw = env.unwrapped
    d12, d21 = _decoupler(uw, decoupler)
    grid = uw.parameter_set.uncertainty.grid(points)
    out = {}
    for w in omegas:
        De = np.array([[1.0, _fr(d12, [w])[0]], [_fr(d21, [w])[0], 1.0]])
        pe = np.array([_fr(_plant(env, p), [w])[:, :, 0] @ De for p in grid])
        out[1, w], out[2, w] = pe[:, 0, 0], pe[:, 1, 1]
    return out


#: seed 000 Table 3, worst-case r.m.s. on the bump (units not stated in the paper): heave
#: and pitch displacement, heave and pitch acceleration
TABLE3 = {"passive": (0.0202, 0.0114, 0.0081, 0.0051), "skyhook": (0.0193, 0.0109, 0.009, 0.0045),
          "qft": (0.0085, 0.006, 0.0042, 0.003)}
BUMP_SIGNALS = ("z", "pitch", "z_acc", "pitch_acc")
#: the controllers of the bump test beside passive
BUMP_CONTROLLERS = ("skyhook", "qft")


def bump_responses(seconds: float = 6.0) -> dict[tuple[str, int], np.ndarray]:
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


def bump_changes(resp: dict[tuple[str, int], np.ndarray]) -> list[dict]:
    """The bump test as relative r.m.s. changes against passive: per corner its
    ``params`` and ``"<controller> <signal>"`` (``-0.4``: 40 % below passive), then the
    paper's Table 3 (worst case; ``params`` None)."""
    corners = gym.make(ENV_ID).unwrapped.corner_params()
    rows = []
    for c, params in enumerate(corners):
        row = {"params": params}
        for name in BUMP_CONTROLLERS:
            for j, s in enumerate(BUMP_SIGNALS):
                row[f"{name} {s}"] = float(resp[name, c][j] / resp["passive", c][j] - 1)
        rows.append(row)
    paper = {"params": None}
    for name in BUMP_CONTROLLERS:
        for j, s in enumerate(BUMP_SIGNALS):
            paper[f"{name} {s}"] = TABLE3[name][j] / TABLE3["passive"][j] - 1
    return [*rows, paper]


__all__ = ["BOUND_COLUMNS", "BUMP_CONTROLLERS", "BUMP_SIGNALS", "DECOUPLERS", "ENV_ID",
           "OMEGA", "TABLE3", "T_BOUND", "b_d", "bump_changes", "bump_responses",
           "design_checks", "templates"]
