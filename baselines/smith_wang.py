"""Seed 002's disturbance-response-decoupling controllers (Smith and Wang, IEEE TCST
2002): every controller ``K = K1 U2`` leaves the road responses of the passive car
unchanged (Theorem 2), and ``K1`` shapes the responses to body loads.

The quarter car of Section III-A, Example 1 (``QuarterCarSharp-v0``), the bounce/pitch
half car of Section VI-A (``HalfCarSharp-v0``) and the full car of Section VI
(``FullCarSharp-v0``); their checks are in ``baselines.smith_wang_checks`` (written up by
``python -m reports.smith_wang``).

**U2 from the model.**  The body's equation of motion contains the strut deflections,
their rates and the actuator extensions, but neither the road nor the wheel::

    m_s z_s'' = F_s - c_s D' - k_s (D - e)        (Eq. (12), (14), D = z_s - z_u)

so with the measurements ``y = [z_s'', D]`` the combination
``U2 y = m_s z_s'' / (c_s s + k_s) + D = (F_s + k_s e) / (c_s s + k_s)`` does not see
the road (Eq. (19), ``U2 = [m_s / (c_s s + k_s), 1]``), and ``U2 P22 = k_s gamma(s) /
(c_s s + k_s)`` (Table I) does not depend on the masses.  :func:`strut_model` reads the
body's mass matrix, the strut geometry and each strut's ``c`` and ``k`` off
``linear_model()``'s body-acceleration rows (each must be a combination of the strut
deflections, their rates, the extensions and the loads only; anything else is an
error), and :func:`u2_filter` builds ``U2`` from them, for the half car too (Eq. (29):
``v_i = D_i + (G^-T M_b q_b'')_i / (c_i s + k_i)``), so the filter follows the env's
model.  A controller
``u = K1(s) U2 y`` then leaves the road-to-body and road-to-wheel responses exactly
passive (tested over frequency to 1e-9 relative).

**K1, Example 1.**  ``design="q1"``: ``K1 = -(1 - Q1 U2 P22)^-1 Q1`` (Eq. (20)) with the
constant ``Q1 = (k_s + k_t)/k_t`` that zeroes the static load response.
``design="hinf"`` (default): the H-infinity loop-shaping controller as printed (third
order after balanced truncation); ``recompute=True`` designs it here by the
Glover-McFarlane procedure on ``W1 U2 P22``, ``W1 = 10 (s + 80)/(s + 8)``
(:func:`loop_shaping`: python-control has no loop-shaping synthesis and slycot does not
wrap SLICOT's ``SB10ID``, so the two Riccati equations are solved with SciPy), with
``gamma`` 1.1 times its optimum (the factor MATLAB's ``ncfsyn`` uses by default), and
reduces it to third order by balanced truncation.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import control as ct
import numpy as np
import scipy.linalg as sl

from .base import LinearPolicy

if TYPE_CHECKING:
    import gymnasium as gym

#: Example 1's H-infinity loop-shaping controller as printed:
#: ``K1 = -23.87 (s + 25.37)(s + 72.55 +- 75.70j) / ((s + 8.10)(s + 92.22 +- 108.18j))``
K1_PRINTED = (-23.87, [-25.37, -72.55 + 75.70j, -72.55 - 75.70j],
              [-8.10, -92.22 + 108.18j, -92.22 - 108.18j])
#: Example 1's loop-shaping weight ``W1 = 10 (s + 80)/(s + 8)``
W1_EXAMPLE1 = ([10.0, 800.0], [1.0, 8.0])
#: ``gamma`` over its optimum in :func:`loop_shaping` (``ncfsyn``'s default)
LOOP_SHAPING_FACTOR = 1.1
DESIGNS = ("hinf", "q1")


def _zpk(gain, zeros, poles):
    num = np.real_if_close(gain * np.poly(zeros))
    den = np.real_if_close(np.poly(poles))
    return ct.tf(np.real(num), np.real(den))


#: per env: the body-acceleration signals, the body coordinates and the body loads
BODY = {"QuarterCarSharp-v0": (("z_acc",), ("z",), ("Fs",)),
        "HalfCarSharp-v0": (("z_acc", "pitch_acc"), ("z", "pitch"), ("Fs", "T_pitch")),
        "FullCarSharp-v0": (("z_acc", "pitch_acc", "roll_acc"), ("z", "pitch", "roll"),
                            ("Fs", "T_pitch", "T_roll"))}
#: Eq. (67): the warp controller ``K_warp = (-0.1036 s + 1) / (s/300 + 1)`` on the warp
#: strut deflection
K_WARP = ([-0.1036, 1.0], [1.0 / 300.0, 1.0])


def strut_model(env: gym.Env) -> dict:
    """The body and strut parameters read off ``linear_model()``.

    The body's equations of motion are ``M_b q_b'' = loads - G' (c D' + k (D - e))``
    with ``D = G q_b - z_u`` the strut deflections (Eq. (12)-(14), (25)-(26)), so each
    body acceleration is a combination of ``defl<i>``, ``defl<i>_vel``, the extensions
    ``e<i>`` and the loads only.  Returns ``M_b``, ``G`` (strut i's deflection per body
    coordinate, from the ``defl<i>`` output rows), ``c``, ``k`` (per strut) and the
    signal names; a model that does not have this form is an error."""
    uw = env.unwrapped
    if uw.env_id not in BODY:
        raise ValueError(f"U2 is built for {sorted(BODY)} so far, not {uw.env_id}")
    acc, coords, loads = BODY[uw.env_id]
    n = uw.n_actuators
    G_ = uw.linear_model()
    outs, ins, states = list(G_.output_labels), list(G_.input_labels), list(G_.state_labels)
    C, D = np.asarray(G_.C, dtype=float), np.asarray(G_.D, dtype=float)
    defl = [f"defl{i + 1}" for i in range(n)]
    names = defl + [f"defl{i + 1}_vel" for i in range(n)] + [f"e{i + 1}" for i in range(n)]
    basis = np.vstack([C[outs.index(m)] for m in names])
    rows = np.vstack([C[outs.index(a)] for a in acc])
    coef = np.linalg.lstsq(basis.T, rows.T, rcond=None)[0].T
    d_rows = np.vstack([D[outs.index(a)] for a in acc])
    il = [ins.index(f) for f in loads]
    others = np.delete(d_rows, il, axis=1)  # the road and the commands: must be 0
    residual = np.abs(coef @ basis - rows).max() + np.abs(others).max()
    if residual > 1e-9 * np.abs(rows).max():
        raise ValueError(f"{uw.env_id}: the body accelerations are not combinations of the "
                         f"strut deflections, their rates, the extensions and the loads")
    Mb = np.linalg.inv(d_rows[:, il])
    G = np.vstack([[C[outs.index(d), states.index(q)] for q in coords] for d in defl])
    GtK, GtC, GtKe = -Mb @ coef[:, :n], -Mb @ coef[:, n:2 * n], Mb @ coef[:, 2 * n:]
    # column j of G' diag(k) is k_j times strut j's geometry row G[j]
    norm = np.einsum("ij,ij->i", G, G)
    k = np.einsum("ij,ji->i", G, GtK) / norm
    c = np.einsum("ij,ji->i", G, GtC) / norm
    scale = np.abs(GtK).max()
    if (np.abs(GtK - G.T * k).max() > 1e-9 * scale
            or np.abs(GtC - G.T * c).max() > 1e-9 * np.abs(GtC).max()
            or np.abs(GtKe - GtK).max() > 1e-9 * scale):
        raise ValueError(f"{uw.env_id}: the struts are not independent spring-damper-"
                         f"actuator units")
    return {"Mb": Mb, "G": G, "c": c, "k": k, "acc": acc, "defl": tuple(defl)}


def u2_filter(env: gym.Env) -> ct.StateSpace:
    """``U2`` on ``[body accelerations, strut deflections]``, outputs ``v1..vn``:
    ``v_i = D_i + (G^-T M_b q_b'')_i / (c_i s + k_i) = ((G^-T loads)_i + k_i e_i) /
    (c_i s + k_i)``, which the road does not reach (Eq. (19) for the quarter car, Eq.
    (29) for the half car, where ``G`` is square)."""
    p = strut_model(env)
    n = len(p["c"])
    if p["G"].shape != (n, n):
        raise ValueError("u2_filter needs as many struts as body coordinates")
    T = np.linalg.solve(p["G"].T, p["Mb"])  # G^-T M_b: (n struts x body coordinates)
    blocks = []
    for i in range(n):
        lag = ct.tf([1.0], [p["c"][i], p["k"][i]])
        num = [[[T[i, j] * lag.num[0][0][0]] for j in range(n)] + [[1.0 if m == i else 0.0]
                                                                   for m in range(n)]]
        den = [[list(lag.den[0][0]) for _ in range(n)] + [[1.0] for _ in range(n)]]
        blocks.append(ct.ss(ct.tf(num, den)))
    A = sl.block_diag(*[b.A for b in blocks])
    B = np.vstack([b.B for b in blocks])
    C = sl.block_diag(*[b.C for b in blocks])
    D = np.vstack([b.D for b in blocks])
    return ct.ss(A, B, C, D, inputs=list(p["acc"]) + list(p["defl"]),
                 outputs=[f"v{i + 1}" for i in range(n)], name="U2")


def u2_p22(env: gym.Env, u2: ct.StateSpace) -> ct.StateSpace:
    """``U2 P22``: from the commands ``u<i>`` to ``v = U2 y`` on the nominal model."""
    G = env.unwrapped.linear_model()
    n = env.unwrapped.n_actuators
    ins = [f"u{i + 1}" for i in range(n)]
    return ct.interconnect([G, u2], inplist=ins, outlist=list(u2.output_labels),
                           inputs=ins, outputs=list(u2.output_labels), check_unused=False)


def loop_shaping(plant: ct.StateSpace | ct.TransferFunction,
                 weight: ct.StateSpace | ct.TransferFunction,
                 factor: float = LOOP_SHAPING_FACTOR) -> tuple[ct.StateSpace, float]:
    """Glover-McFarlane H-infinity loop shaping (positive feedback ``u = K y``) of the
    SISO ``plant`` with the pre-compensator ``weight``: ``(K, margin)`` with
    ``K = weight Ks``, ``Ks`` the central controller for the shaped plant
    ``Gs = plant weight`` at ``gamma = factor gamma_min`` (Skogestad and Postlethwaite,
    Multivariable Feedback Control, Eq. (9.83)), and ``margin = 1/gamma_min``, the
    normalised-coprime-factor stability margin.  ``Gs`` must be strictly proper."""
    Gs = ct.ss(ct.series(ct.ss(weight), ct.ss(plant)))
    A, B, C, D = (np.asarray(m, dtype=float) for m in (Gs.A, Gs.B, Gs.C, Gs.D))
    if np.any(D):
        raise ValueError("loop_shaping needs a strictly proper shaped plant")
    X = sl.solve_continuous_are(A, B, C.T @ C, np.eye(B.shape[1]))
    Z = sl.solve_continuous_are(A.T, C.T, B @ B.T, np.eye(C.shape[0]))
    gamma_min = float(np.sqrt(1.0 + np.max(np.linalg.eigvals(X @ Z).real)))
    g = factor * gamma_min
    Lt_inv = np.linalg.inv(((1.0 - g * g) * np.eye(A.shape[0]) + X @ Z).T)
    Ks = ct.ss(A - B @ B.T @ X + g * g * Lt_inv @ Z @ C.T @ C, g * g * Lt_inv @ Z @ C.T,
               B.T @ X, np.zeros((B.shape[1], C.shape[0])))
    return ct.series(Ks, ct.ss(weight)), 1.0 / gamma_min


#: Section VI-A, Eq. (59): the bounce/pitch channel controller ``K_c`` (also the roll
#: controller, Eq. (62)): ``-24.81 (s + 27.94)(s + 72.56 +- 73.47j) / ((s + 8.06)
#: (s + 101.45 +- 114.65j))``
KC_PRINTED = (-24.81, [-27.94, -72.56 + 73.47j, -72.56 - 73.47j],
              [-8.06, -101.45 + 114.65j, -101.45 - 114.65j])
#: the printed channel controller per env (Example 1's ``K1``; ``K_bp = diag(K_c, K_c)``)
PRINTED = {"QuarterCarSharp-v0": K1_PRINTED, "HalfCarSharp-v0": KC_PRINTED}


def _channel(env, Gi, design, recompute, order):
    """The SISO controller of one channel (``v<i> -> u<i>``, whose ``U2 P22`` is ``Gi``;
    ``None`` for the printed design, which needs none) and its parameter (Q1, or the
    loop-shaping margin, or None)."""
    if design == "q1":
        pset = env.unwrapped.parameter_set
        q1 = (pset.plant.ks + pset.plant.kt) / pset.plant.kt  # Eq. (20)'s static choice
        return -q1 * ct.feedback(ct.ss([], [], [], [[1.0]]), q1 * Gi, sign=1), q1
    if recompute:
        K, margin = loop_shaping(Gi, ct.tf(*W1_EXAMPLE1))
        return ct.balred(ct.minreal(K, verbose=False), order), margin
    return ct.ss(_zpk(*PRINTED[env.unwrapped.env_id])), None


def k1_controller(env: gym.Env, design: str = "hinf", recompute: bool = False,
                  order: int = 3) -> tuple[ct.StateSpace, list[float | None]]:
    """``K1`` (inputs ``v<i>``, outputs ``u<i>``): diagonal, one SISO controller per
    channel, as ``U2 P22`` is diagonal (Eq. (30), Table I).  Returns ``(K1,
    parameters)`` with each channel's Q1 or loop-shaping margin."""
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {DESIGNS}, got {design!r}")
    if design == "q1" and recompute:
        raise ValueError("recompute applies to design='hinf' only")
    uw = env.unwrapped
    if design == "q1" and uw.env_id != "QuarterCarSharp-v0":
        raise ValueError("design='q1' is Example 1's quarter-car design")
    n = uw.n_actuators
    G = u2_p22(env, u2_filter(env)) if design == "q1" or recompute else None
    chans = [_channel(env, None if G is None else G[i, i], design, recompute, order)
             for i in range(n)]
    A = sl.block_diag(*[np.asarray(ct.ss(k).A) for k, _ in chans])
    B = sl.block_diag(*[np.asarray(ct.ss(k).B) for k, _ in chans])
    C = sl.block_diag(*[np.asarray(ct.ss(k).C) for k, _ in chans])
    D = sl.block_diag(*[np.asarray(ct.ss(k).D) for k, _ in chans])
    K1 = ct.ss(A, B, C, D, inputs=[f"v{i + 1}" for i in range(n)],
               outputs=[f"u{i + 1}" for i in range(n)])
    return K1, [p for _, p in chans]


def full_car_transformations(p: Mapping[str, np.ndarray | tuple[str, ...]],
                             ) -> tuple[np.ndarray, np.ndarray]:
    """``L_f1`` (Eq. (48)) and ``L_f2`` (Eq. (52)) for the car of :func:`strut_model`,
    after checking the left-right symmetry and the roll/warp simplicity (Eq. (51)) that
    the decoupling needs (wheels 1..4 = FL, FR, RL, RR)."""
    G, c, k = p["G"], p["c"], p["k"]
    tf, tr = G[0, 2], G[2, 2]
    sym = np.allclose(G[1], G[0] * [1, 1, -1]) and np.allclose(G[3], G[2] * [1, 1, -1])
    simple = (np.isclose(c[0], c[1]) and np.isclose(c[2], c[3]) and np.isclose(k[0], k[1])
              and np.isclose(k[2], k[3]) and np.isclose(k[0] / k[2], tr / tf)
              and np.isclose(c[0] / c[2], tr / tf))
    if not (sym and simple and tf > 0 and tr > 0):
        raise ValueError("the full-car design needs a left-right symmetric car that is simple "
                         "in roll/warp (seed 002, Eq. (51))")
    L1 = 0.5 * np.array([[1, 1, 0, 0], [0, 0, 1, 1], [1, -1, 0, 0], [0, 0, 1, -1.0]])
    L2 = np.array([[tr, -tf], [1.0, 1.0]]) / (tf + tr)
    return L1, L2


def full_car_controller(env: gym.Env, recompute: bool = False,
                        ) -> tuple[ct.StateSpace, list[float | None]]:
    """Section VI-D's controller on ``[z_acc, pitch_acc, roll_acc, defl1..4]`` ->
    ``u1..u4``: the deflections transformed by ``L_f1`` and ``L_f2`` into front/rear
    bounce, warp and roll; the bounce/pitch half car's ``U2`` (Eq. (56)) and the roll
    quarter car's (Eq. (60)), built from the model; ``K = diag(K_c, K_c, K_warp,
    K_c)`` (Eq. (58), (62), (67)); and back by ``L_f2^-1``, ``L_f1^-1`` (the blocks
    ``f1..f5``).  ``recompute=True`` replaces ``K_c`` by the loop-shaping design with
    ``W = 10 (s + 80)/(s + 8)`` on each channel (Eq. (57), (61))."""
    p = strut_model(env)
    L1, L2 = full_car_transformations(p)
    Mb, G, c, k = p["Mb"], p["G"], p["c"], p["k"]
    tf, tr = G[0, 2], G[2, 2]
    # bounce/pitch half car (axles: sums of the two struts, deflections their means)
    Gbp = (L1 @ G)[:2, :2]
    cax, kax = np.array([c[0] + c[1], c[2] + c[3]]), np.array([k[0] + k[1], k[2] + k[3]])
    Tbp = np.linalg.solve(Gbp.T, Mb[:2, :2])
    # roll quarter car, in roll-angle units: D_roll = (D_rho_f + D_rho_r)/(tf + tr)
    c_roll = 2 * (c[0] * tf**2 + c[2] * tr**2)
    k_roll = 2 * (k[0] * tf**2 + k[2] * tr**2)
    s = ct.tf("s")
    lag = [1 / (cax[0] * s + kax[0]), 1 / (cax[1] * s + kax[1]), 1 / (c_roll * s + k_roll)]
    # v = F_acc(s) acc + F_defl defl, rows [v_bf, v_br, D_warp, v_roll]
    Ld = np.vstack([L1[:2], L2 @ L1[2:]])  # deflections -> [D_bf, D_br, D_warp, D_roll]
    rows = []
    for i in range(4):
        acc = [0 * s] * 3
        if i < 2:
            acc = [Tbp[i, 0] * lag[i], Tbp[i, 1] * lag[i], 0 * s]
        elif i == 3:
            acc = [0 * s, 0 * s, Mb[2, 2] * lag[2]]
        rows.append(acc + [Ld[i, j] + 0 * s for j in range(4)])
    num = [[list(np.atleast_1d(np.squeeze(e.num[0][0]))) for e in r] for r in rows]
    den = [[list(np.atleast_1d(np.squeeze(e.den[0][0]))) for e in r] for r in rows]
    F = ct.minreal(ct.ss(ct.tf(num, den)), verbose=False)
    if recompute:
        Gc = ct.tf([kax[0] / cax[0]], [1, kax[0] / cax[0]])  # U2 P22 without gamma
        act = env.unwrapped.parameter_set.actuator_params
        gam = ct.tf([act.wn**2], [1, 2 * act.delta * act.wn, act.wn**2])
        Kc, margin = loop_shaping(ct.ss(Gc * gam), ct.tf(*W1_EXAMPLE1))
        Kc = ct.balred(ct.minreal(Kc, verbose=False), 3)
        params = [margin]
    else:
        Kc, params = ct.ss(_zpk(*KC_PRINTED)), [None]
    Kw = ct.ss(ct.tf(*K_WARP))
    Kd = [ct.ss(Kc), ct.ss(Kc), Kw, ct.ss(Kc)]
    Kdiag = ct.ss(sl.block_diag(*[np.asarray(x.A) for x in Kd]),
                  sl.block_diag(*[np.asarray(x.B) for x in Kd]),
                  sl.block_diag(*[np.asarray(x.C) for x in Kd]),
                  sl.block_diag(*[np.asarray(x.D) for x in Kd]))
    # [u_bf, u_br, u_warp, u_roll] -> [u_bf, u_br, u_rho_f, u_rho_r] -> u1..u4
    back = np.linalg.inv(L1) @ sl.block_diag(np.eye(2), np.linalg.inv(L2))
    K = ct.series(F, Kdiag, ct.ss([], [], [], back))
    ins = list(p["acc"]) + list(p["defl"])
    return ct.ss(K.A, K.B, K.C, K.D, inputs=ins, outputs=[f"u{i + 1}" for i in range(4)],
                 name="smith_wang"), params


class SmithWang(LinearPolicy):
    """Seed 002's disturbance-response-decoupling controller ``K = K1 U2`` on the Sharp
    cars (Theorem 2): the road responses stay the passive car's and ``K1`` shapes the
    responses to body loads (Example 1, Section VI-A; Section VI-D's controller on the
    full car).  It observes the body accelerations and the strut deflections
    ``defl<i>``."""

    name = "smith_wang"
    description = ("seed 002's disturbance-response-decoupling controller K = K1 U2: road "
                   "responses as the passive car's, K1 shaping the load responses")

    def __init__(self, env: gym.Env, design: str = "hinf", recompute: bool = False):
        self.design = design
        if env.unwrapped.env_id == "FullCarSharp-v0":
            if design != "hinf":
                raise ValueError(f"the full car has Section VI's design only, not {design!r}")
            K, self.parameters = full_car_controller(env, recompute)
            self.U2 = self.K1 = None
            super().__init__(env, K)
            return
        self.U2 = u2_filter(env)
        self.K1, self.parameters = k1_controller(env, design, recompute)
        n = env.unwrapped.n_actuators
        ins, outs = list(self.U2.input_labels), [f"u{i + 1}" for i in range(n)]
        K = ct.interconnect([self.U2, self.K1], inplist=ins, outlist=outs, inputs=ins,
                            outputs=outs)
        super().__init__(env, ct.ss(K.A, K.B, K.C, K.D, inputs=ins, outputs=outs,
                                    name="smith_wang"))


__all__ = ["BODY", "DESIGNS", "K1_PRINTED", "KC_PRINTED", "K_WARP", "LOOP_SHAPING_FACTOR",
           "PRINTED", "W1_EXAMPLE1", "SmithWang", "full_car_controller",
           "full_car_transformations", "k1_controller", "loop_shaping", "strut_model",
           "u2_filter", "u2_p22"]
