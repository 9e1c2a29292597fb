"""Modal decoupling of seed 002 (Smith and Wang 2002), Sections IV-A and V.

* A *simple* half car (Eq. (31): ``m1/m2 = k1/k2 = c1/c2 = kt1/kt2 = l2/l1``) splits,
  under ``L_h`` (Eq. (32)), into a bounce and a rotation quarter car (Table II).
* A left-right symmetric full car splits, under ``L_f1`` (Eq. (48)), into the
  bounce/pitch half car and the roll/warp half car (Table III); under the simplicity
  condition (51) and ``L_f2`` (Eq. (52)) the roll/warp half car splits into roll and
  warp quarter cars (Table IV).

Sign mapping to this package: seed 002's half car has the body point ``z_s + l_1
z_psi`` at wheel 1, so with wheel 1 at the front ``z_psi`` is our ``pitch`` (nose-up)
and ``l_1 = lf``.  Its full car writes the front point as ``z_s - l_f z_theta``, so
``z_theta = -pitch`` and ``T_theta = -T_pitch`` (Table III lists ``z_psi = -z_theta``).
Roll ``z_phi`` is our roll with wheels 1, 3 on the left.

The printed Eq. (36) has ``+ (k_1 l_1^2 + k_2 l_2^2)((z_a)_rho - (z_u)_rho)``; force
balance gives a minus sign (the spring resists), which is what these mappings use and
what the tests check against the full models.
"""

from __future__ import annotations

import numpy as np

from .model import Mechanics
from .params import FullCarParams, HalfCarParams, QuarterCarParams


def L_h(lf: float, lr: float) -> np.ndarray:
    """Eq. (32): ``[(x)_b, (x)_rho] = L_h [x_front, x_rear]``."""
    return np.array([[lr, lf], [1.0, -1.0]]) / (lf + lr)


def L_f1() -> np.ndarray:
    """Eq. (48): ``[b_f, b_r, rho_f, rho_r] = L_f1 [x_FL, x_FR, x_RL, x_RR]``."""
    return 0.5 * np.array([[1, 1, 0, 0], [0, 0, 1, 1], [1, -1, 0, 0], [0, 0, 1, -1]],
                          dtype=float)


def L_f2(tf: float, tr: float) -> np.ndarray:
    """Eq. (52): ``[warp, roll] = L_f2 [rho_f, rho_r]``."""
    return np.array([[tr, -tf], [1.0, 1.0]]) / (tf + tr)


def is_simple_half_car(p: HalfCarParams, rtol: float = 1e-9) -> bool:
    """Eq. (31): ``mu_f/mu_r = k_f/k_r = c_f/c_r = kt_f/kt_r = lr/lf`` (and for tire damping)."""
    target = p.lr / p.lf
    pairs = [(p.mu_f, p.mu_r), (p.k_f, p.k_r), (p.kt_f, p.kt_r)]
    ok = all(np.isclose(a / b, target, rtol=rtol) for a, b in pairs)
    for a, b in ((p.c_f, p.c_r), (p.ct_f, p.ct_r)):
        ok &= np.isclose(a, target * b, rtol=rtol, atol=0.0)
    return bool(ok)


def half_car_quarter_cars(p: HalfCarParams) -> tuple[QuarterCarParams, QuarterCarParams]:
    """Table II: the bounce and rotation quarter cars of a simple half car.

    The rotation quarter car's "mass" is the pitch inertia [kg m^2] and its "heights"
    are angles [rad]; its stiffnesses are in N m/rad.
    """
    if not is_simple_half_car(p):
        raise ValueError("half car is not simple (seed 002, Eq. (31)): need "
                         "mu_f/mu_r = k_f/k_r = c_f/c_r = kt_f/kt_r = lr/lf; got "
                         f"{p.mu_f / p.mu_r:.6g}, {p.k_f / p.k_r:.6g}, "
                         f"{p.c_f / p.c_r if p.c_r else float('nan'):.6g}, "
                         f"{p.kt_f / p.kt_r:.6g}, {p.lr / p.lf:.6g}")
    l1, l2 = p.lf, p.lr
    bounce = QuarterCarParams(ms=p.M, mu=p.mu_f + p.mu_r, ks=p.k_f + p.k_r, cs=p.c_f + p.c_r,
                              kt=p.kt_f + p.kt_r, ct=p.ct_f + p.ct_r)
    rotation = QuarterCarParams(ms=p.I, mu=p.mu_f * l1**2 + p.mu_r * l2**2,
                                ks=p.k_f * l1**2 + p.k_r * l2**2,
                                cs=p.c_f * l1**2 + p.c_r * l2**2,
                                kt=p.kt_f * l1**2 + p.kt_r * l2**2,
                                ct=p.ct_f * l1**2 + p.ct_r * l2**2)
    return bounce, rotation


def bounce_pitch_half_car(p: FullCarParams) -> HalfCarParams:
    """Table III, first column: the bounce/pitch half car of a symmetric full car.

    Its wheel heights are the axle means ``(x_L + x_R)/2``; anti-roll bars do not act
    on this motion.
    """
    return HalfCarParams(M=p.M, I=p.I_pitch, lf=p.lf, lr=p.lr, mu_f=2 * p.mu_f,
                         mu_r=2 * p.mu_r, k_f=2 * p.k_f, k_r=2 * p.k_r, c_f=2 * p.c_f,
                         c_r=2 * p.c_r, kt_f=2 * p.kt_f, kt_r=2 * p.kt_r, ct_f=2 * p.ct_f,
                         ct_r=2 * p.ct_r)


def roll_warp_half_car(p: FullCarParams) -> Mechanics:
    """Table III, second column: the roll/warp half car (body DOF: roll only).

    Corner 1 is the front roll component ``(x)_rho_f = (x_FL - x_FR)/2`` at the body
    point ``tf * roll``; corner 2 is ``-(x)_rho_r`` at ``-tr * roll`` (the sign flips of
    Table III).  An anti-roll bar of roll stiffness ``k_arb`` adds ``4 k_arb/(2t)^2`` to
    the corner's strut stiffness (beyond Table III, which has none); it sits in
    ``k_coupling``, not in ``k``, because a Sharp actuator is in series with the coil
    spring only.
    """
    kv_f = p.k_arb_f / (2 * p.tf) ** 2
    kv_r = p.k_arb_r / (2 * p.tr) ** 2
    return Mechanics(("roll",), np.array([p.I_roll]), np.array([[p.tf], [-p.tr]]),
                     np.array([2 * p.mu_f, 2 * p.mu_r]),
                     np.array([2 * p.k_f, 2 * p.k_r]),
                     np.array([2 * p.c_f, 2 * p.c_r]), np.array([2 * p.kt_f, 2 * p.kt_r]),
                     np.array([2 * p.ct_f, 2 * p.ct_r]), np.diag([4 * kv_f, 4 * kv_r]))


def roll_warp_quarter_cars(p: FullCarParams) -> tuple[QuarterCarParams, Mechanics]:
    """Table IV: roll quarter car and warp "quarter car" (no sprung mass).

    Needs Eq. (51): ``k_f/k_r = c_f/c_r = kt_f/kt_r = mu_f/mu_r = tr/tf`` and no anti-roll
    bars.  The warp system is returned as a wheel-only :class:`Mechanics` (the body is
    rigid in torsion, so warp has no sprung-mass equation; seed 002, Section V-B2).
    """
    target = p.tr / p.tf
    ratios = [p.k_f / p.k_r, p.kt_f / p.kt_r, p.mu_f / p.mu_r]
    ok = all(np.isclose(r, target) for r in ratios) and np.isclose(p.c_f, target * p.c_r)
    ok &= np.isclose(p.ct_f, target * p.ct_r)
    if not ok or p.k_arb_f or p.k_arb_r:
        raise ValueError("roll/warp split needs seed 002 Eq. (51) (k_f/k_r = c_f/c_r = "
                         "kt_f/kt_r = mu_f/mu_r = tr/tf) and no anti-roll bars")
    tf, tr = p.tf, p.tr
    roll = QuarterCarParams(ms=p.I_roll, mu=2 * (p.mu_f * tf**2 + p.mu_r * tr**2),
                            ks=2 * (p.k_f * tf**2 + p.k_r * tr**2),
                            cs=2 * (p.c_f * tf**2 + p.c_r * tr**2),
                            kt=2 * (p.kt_f * tf**2 + p.kt_r * tr**2),
                            ct=2 * (p.ct_f * tf**2 + p.ct_r * tr**2))
    warp = Mechanics((), np.zeros(0), np.zeros((1, 0)), np.array([2 * (p.mu_f + p.mu_r)]),
                     np.array([2 * (p.k_f + p.k_r)]), np.array([2 * (p.c_f + p.c_r)]),
                     np.array([2 * (p.kt_f + p.kt_r)]), np.array([2 * (p.ct_f + p.ct_r)]),
                     np.zeros((1, 1)))
    return roll, warp
