"""Seed 002's disturbance-response-decoupling controllers (Smith and Wang, IEEE TCST
2002): every controller ``K = K1 U2`` leaves the road responses of the passive car
unchanged (Theorem 2), and ``K1`` shapes the responses to body loads.

Status (issue 10 goes on): the quarter car of Section III-A, Example 1, on
``QuarterCarSharp-v0``; the half and full cars come next.

**U2 from the model.**  The body's equation of motion contains the strut deflections,
their rates and the actuator extensions, but neither the road nor the wheel::

    m_s z_s'' = F_s - c_s D' - k_s (D - e)        (Eq. (12), (14), D = z_s - z_u)

so with the measurements ``y = [z_s'', D]`` the combination
``U2 y = m_s z_s'' / (c_s s + k_s) + D = (F_s + k_s e) / (c_s s + k_s)`` does not see
the road (Eq. (19), ``U2 = [m_s / (c_s s + k_s), 1]``), and ``U2 P22 = k_s gamma(s) /
(c_s s + k_s)`` (Table I) does not depend on the masses.  :func:`quarter_car_u2` reads
``m_s``, ``c_s``, ``k_s`` off ``linear_model()``'s body-acceleration row (it must be a
combination of ``defl1``, ``defl1_vel``, the extension ``e1`` and the load ``Fs`` only;
anything else is an error), so the filter follows the env's model.  A controller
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

import control as ct
import numpy as np
import scipy.linalg as sl

from .base import LinearPolicy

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


def quarter_car_strut(env) -> dict:
    """``m_s``, ``c_s``, ``k_s`` read off ``linear_model()``'s body-acceleration row:
    ``z_acc = (Fs - c_s defl1_vel - k_s defl1 + k_s e1) / m_s``."""
    uw = env.unwrapped
    G = uw.linear_model()
    outs, ins = list(G.output_labels), list(G.input_labels)
    C, D = np.asarray(G.C, dtype=float), np.asarray(G.D, dtype=float)
    basis = np.vstack([C[outs.index(n)] for n in ("defl1", "defl1_vel", "e1")])
    row = C[outs.index("z_acc")]
    coef, *_ = np.linalg.lstsq(basis.T, row, rcond=None)
    d_row = D[outs.index("z_acc")]
    inv_ms = d_row[ins.index("Fs")]
    others = np.delete(d_row, ins.index("Fs"))  # the road and the command: must be 0
    residual = np.abs(basis.T @ coef - row).max() + np.abs(others).max()
    if residual > 1e-9 * np.abs(row).max() or inv_ms <= 0:
        raise ValueError("the body acceleration is not a combination of the strut "
                         "deflection, its rate, the actuator extension and the load: "
                         f"U2 does not apply to {uw.env_id}")
    ms = 1.0 / inv_ms
    ks, cs = -coef[0] * ms, -coef[1] * ms
    if not np.isclose(coef[2] * ms, ks, rtol=1e-9):
        raise ValueError(f"{uw.env_id}: the actuator does not act through the strut spring")
    return {"ms": ms, "cs": cs, "ks": ks}


def quarter_car_u2(env) -> ct.StateSpace:
    """``U2 = [m_s / (c_s s + k_s), 1]`` on ``[z_acc, defl1]`` (Eq. (19)), output ``v``."""
    p = quarter_car_strut(env)
    f = ct.ss(ct.tf([p["ms"]], [p["cs"], p["ks"]]))
    return ct.ss(f.A, np.hstack([f.B, np.zeros((f.nstates, 1))]), f.C,
                 np.hstack([f.D, [[1.0]]]), inputs=["z_acc", "defl1"], outputs=["v"],
                 name="U2")


def u2_p22(env, u2: ct.StateSpace) -> ct.StateSpace:
    """``U2 P22``: from the command ``u1`` to ``v = U2 y`` on the nominal model."""
    G = env.unwrapped.linear_model()
    return ct.interconnect([G, u2], inplist=["u1"], outlist=["v"], inputs=["u1"],
                           outputs=["v"], check_unused=False)


def loop_shaping(plant, weight, factor: float = LOOP_SHAPING_FACTOR):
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


def k1_controller(env, design: str = "hinf", recompute: bool = False, order: int = 3):
    """``K1`` of Example 1 (input ``v``, output ``u1``)."""
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {DESIGNS}, got {design!r}")
    if design == "q1":
        if recompute:
            raise ValueError("recompute applies to design='hinf' only")
        pset = env.unwrapped.parameter_set
        q1 = (pset.plant.ks + pset.plant.kt) / pset.plant.kt  # Eq. (20)'s static choice
        G = u2_p22(env, quarter_car_u2(env))
        K1 = -q1 * ct.feedback(ct.ss([], [], [], [[1.0]]), q1 * G, sign=1)
        return ct.ss(K1.A, K1.B, K1.C, K1.D, inputs=["v"], outputs=["u1"]), q1
    if recompute:
        K, margin = loop_shaping(u2_p22(env, quarter_car_u2(env)), ct.tf(*W1_EXAMPLE1))
        K = ct.balred(ct.minreal(K, verbose=False), order)
        return ct.ss(K.A, K.B, K.C, K.D, inputs=["v"], outputs=["u1"]), margin
    K = ct.ss(_zpk(*K1_PRINTED))
    return ct.ss(K.A, K.B, K.C, K.D, inputs=["v"], outputs=["u1"]), None


class SmithWang(LinearPolicy):
    name = "smith_wang"
    description = ("seed 002's disturbance-response-decoupling controller K = K1 U2: road "
                   "responses as the passive car's, K1 shaping the load responses")

    def __init__(self, env, design: str = "hinf", recompute: bool = False):
        uw = env.unwrapped
        if uw.env_id != "QuarterCarSharp-v0":
            raise ValueError(f"smith_wang is built for QuarterCarSharp-v0 so far, not "
                             f"{uw.env_id} (the half and full cars come next)")
        self.design = design
        self.U2 = quarter_car_u2(env)
        self.K1, self.parameter = k1_controller(env, design, recompute)
        K = ct.interconnect([self.U2, self.K1], inplist=["z_acc", "defl1"], outlist=["u1"],
                            inputs=["z_acc", "defl1"], outputs=["u1"])
        super().__init__(env, ct.ss(K.A, K.B, K.C, K.D, inputs=["z_acc", "defl1"],
                                    outputs=["u1"], name="smith_wang"))


__all__ = ["DESIGNS", "K1_PRINTED", "LOOP_SHAPING_FACTOR", "W1_EXAMPLE1", "SmithWang",
           "k1_controller", "loop_shaping", "quarter_car_strut", "quarter_car_u2", "u2_p22"]
