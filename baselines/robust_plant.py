"""Seed 001's uncertain quarter car with the DC-motor ball-screw actuator, as a linear
fractional transformation (LFT), and the generalized plant of its H-infinity and
mu-synthesis designs (seed 001, Sections 2-3).

Signals and units (the env's ``QuarterCarMotor-v0`` conventions, ``docs/conventions.md``):
heights up, ``x_b`` body, ``x_w`` wheel, ``x_g`` road [m]; suspension working space
``SWS = x_b - x_w`` (the env's ``defl1``), dynamic tire deflection ``DTD = x_w - x_g``
(``tire1``), body acceleration ``BA = x_b''`` (``z_acc``) [m/s^2]; motor current ``i``
[A]; voltages [V].

**The mechanics, derived** (Eq. (1)-(2) and (7)).  The ball screw turns the strut
velocity into rotor speed, so the rotor and nut inertia acts as an *inertance*
``I_d = 4 pi^2 (J_r + J_n)/P_l^2`` between body and wheel, and the motor force is
``F_o = Phi i - I_d (x_b'' - x_w'')``.  With the mass matrix
``M = [[m_b + I_d, -I_d], [-I_d, m_w + I_d]]``::

    M [x_b''; x_w''] = [-K_s SWS - C_f SWS' + Phi i;  K_s SWS + C_f SWS' - K_t DTD - Phi i]

which is Eq. (8) solved (its ``1/(m_b (m_w + I_d) + m_w I_d)`` is ``1/det M``).  We do not
transcribe Eq. (15)-(28) and the Appendix matrices; the tests check this module against
the env's ``linear_model()`` instead, at the nominal and at perturbed parameters.

**The uncertainty** (Eq. (9)-(14), (33)-(34)).  Each uncertain parameter is pulled out as
a scalar ``delta`` in ``[-1, 1]`` with the input ``p = delta q`` and output ``q``:

====== ====================== ================================== ====================
delta  parameter              ``q`` (output of the nominal model) ``p`` enters
====== ====================== ================================== ====================
mb     ``m_b (1 + 0.2 d)``    ``x_b''``                          body: ``-0.2 m_b p``
ks     ``K_s (1 + 0.2 d)``    ``K_s SWS``                        body ``-0.2 p``, wheel ``+0.2 p``
kt     ``K_t (1 + 0.1 d)``    ``K_t DTD``                        wheel ``-0.1 p``
cf     ``C_f (1 + 0.2 d)``    ``C_f SWS'``                       body ``-0.2 p``, wheel ``+0.2 p``
Phi    ``Phi (1 + 0.2 d)``    ``Phi i``                          body ``+0.2 p``, wheel ``-0.2 p``
m      motor, Eq. (33)        ``W_m(s) u``                       the motor voltage: ``u + p``
====== ====================== ================================== ====================

The body mass enters through ``M^-1``, so its ``q`` (the body acceleration) depends on
every ``p`` including its own (a feedthrough ``-0.2 m_b (M^-1)_11`` < 1 in magnitude,
so the LFT is well posed).  The paper writes the same uncertainty with ``delta_mb``
repeated twice (``delta_mb I_2``, Eq. (10)); one scalar with ``q = x_b''`` is the smaller
equivalent.  The motor's gain ``K_mc`` (+-10 %) and time constant ``T_mc`` (+-20 %) are
covered, as in the paper, by the complex multiplicative weight ``W_m`` of Eq. (34); the
tests check that ``W_m`` bounds their relative error over the whole box.

**The control input** (Section 2.3).  The paper designs for ``u = V_act = V_bat -
V_bemf`` ("``V_act`` is substituted by ``u``"), so its plant has no back-EMF; the env's
command is the battery voltage, whose back-EMF ``K_emf SWS'`` (``K_emf = 2 pi K_E / P_l``)
acts as a large electrical damper.  ``plant="paper"`` designs on the paper's plant and
the runtime realises ``V_bat = u + K_emf SWS'`` from the measured strut velocity;
``plant="voltage"`` designs on the env's own voltage plant.

**The generalized plant** (Fig. 10, Eq. (36)): exogenous inputs ``[p (6), w, n1, n2]``
with the road ``x_g = W_i w`` and the sensor noises ``W_n n``; performance outputs
``[W_z1 BA, W_z2 SWS, W_z3 DTD, W_uc u]``; measurements
``y = [alpha1 BA + W_n n1, alpha2 SWS + W_n n2]`` (Eq. (26)-(27), Table 1's sensor
gains); control ``u``.  Two weight sets: Section 3's as printed (:data:`PRINTED`, which
says what the printed ``W_z1`` does) and the project's (:data:`PROJECT`, the default:
an ISO 8608 road weight, a BA weight over 4-8 Hz; docs/baselines.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import control as ct
import numpy as np

if TYPE_CHECKING:
    import gymnasium as gym

#: the real parametric uncertainties (Section 2.2, after Eq. (9)): name -> relative range
PARAMETRIC = {"mb": 0.2, "ks": 0.2, "kt": 0.1, "cf": 0.2, "Phi": 0.2}
#: the seed-001 parameter-set field behind each uncertainty
FIELD = {"mb": "ms", "ks": "ks", "kt": "kt", "cf": "cs", "Phi": "Phi"}
#: the uncertainty channels in order: five real scalars, then the complex motor block
UNCERTAINTY_CHANNELS = ("mb", "ks", "kt", "cf", "Phi", "m")
#: Table 1's sensor gains: accelerometer [V s^2/m], displacement meter [V/m]
ALPHA1, ALPHA2 = 0.0204, 10.0
#: Eq. (34)'s motor uncertainty weight (numerator, denominator)
W_M = ((0.381, 36.6466), (1.0, 359.4713))
PLANTS = ("paper", "voltage")


@dataclass(frozen=True)
class Weights:
    """The design weights of Section 3, Fig. 10.  A weight is a constant or a transfer
    function ``(num, den)`` (coefficients in descending powers of ``s``); ``W_n`` is a
    constant on each sensor."""

    W_i: float | tuple = 0.1  #: road: ``x_g = W_i w`` [m per unit of w]
    W_n: float = 1e-3  #: noise weight on each sensor [V]
    W_uc: float | tuple = 0.0012  #: control effort weight [1/V]
    W_z1: tuple = ((5.3e-5, 5.3e-5 * 99.4, 5.3e-5 * 14431.9), (1.0, 3364.8, 720.9))
    W_z2: tuple = ((1.0, 471.6, 7245.1), (1.0, 699.2, 1854.3))
    W_z3: tuple = ((2.0, 247.7, 19411.2), (1.1, 157.7, 293.8))
    ba_gain: float = 1.0  #: a factor on ``W_z1``
    #: every H-infinity step (the ``hinf`` design, each K step of the D-K iteration)
    #: takes the central controller at this multiple of the smallest gamma the bisection
    #: reaches: 1 is the (near-)optimum, as the paper; above 1 the central controller
    #: is the one of least entropy at that gamma (Mustafa and Glover 1990), which tends
    #: to the H2 (least r.m.s.) controller as the factor grows
    gamma_factor: float = 1.0

    def replace(self, **kw: float) -> Weights:
        """These weights with the fields named in ``kw`` changed."""
        return Weights(**{**self.__dict__, **kw})


#: Section 3's weights as printed.  ``W_z1`` does not do what the text says (weight
#: 4-8 Hz): its poles are at 0.214 and 3,364.6 rad/s and its zeros at 120 rad/s
#: (damping 0.41), so between 0.2 and 120 rad/s it is an integrator, ``~2.3e-4 / w``
#: (the body *velocity*, weighted 2.3e-4 s), and at most 1.06e-3: beside ``W_z2`` and
#: ``W_z3`` (3.9 and 66 at DC, 1 and 1.8 at high frequency) it does not shape the design
#: (the same controller results with it times 1 to 100: docs/baselines.md).  We keep it as
#: printed (the designs are then the paper's SWS and DTD trade-off, and the BA cut
#: follows from the damping that trade-off adds); :data:`TEXT_READING` is the reading
#: closest to the text (one misplaced decimal point, ``s^2 + 33.648 s + 720.9``: a pole
#: pair at 26.85 rad/s = 4.27 Hz), reported beside it in docs/baselines.md.
PRINTED = Weights()
TEXT_READING = Weights(W_z1=((5.3e-5, 5.3e-5 * 99.4, 5.3e-5 * 14431.9), (1.0, 33.648, 720.9)))


def iso8608_road_weight(road_class: str = "C", speed: float = 20.0) -> tuple:
    """The road weight ``W_i(s) = 2 pi n0 sqrt(Gd(n0) V) / (s + 2 pi n_lo V)`` [m]: white
    ``w`` of unit one-sided PSD [1/Hz] through it is the ISO 8608 road displacement of
    ``road_class`` at ``speed`` [m/s].

    ISO 8608: ``Gd(n) = Gd(n0) (n/n0)^-2`` [m^3] in spatial frequency ``n`` [cycles/m];
    at speed ``V`` the temporal PSD is ``G(f) = Gd(f/V)/V = Gd(n0) n0^2 V / f^2``
    [m^2/Hz], i.e. the road *velocity* is white, and ``|c / (j 2 pi f)|^2 = G(f)`` gives
    ``c = 2 pi n0 sqrt(Gd(n0) V)``.  The integrator's pole is moved to the usual band's
    lower edge ``n_lo = 0.011 cycles/m`` (1.38 rad/s at 20 m/s): below it ISO 8608
    defines no spectrum, and a weight pole on the imaginary axis would leave the
    generalized plant unstabilisable (the H-infinity solution needs none there)."""
    from suspension_env.physics.road import DEFAULT_BAND, N0, iso8608_gd0
    c = 2 * np.pi * N0 * np.sqrt(iso8608_gd0(road_class) * speed)
    return ((float(c),), (1.0, float(2 * np.pi * DEFAULT_BAND[0] * speed)))


def _project_weights() -> Weights:
    """The project's weights (docs/baselines.md, "The project's weights"): the paper's
    structure (Fig. 10: the same six weights, the same sensors and noises), with the
    road shaped as the road the paper drives on and the BA weight where the text puts
    it."""
    hz = 2 * np.pi  # rad/s per Hz
    # BA: ~k over 4-8 Hz (ISO 2631-1's most sensitive band, the paper's Section 3 and
    # 4.1), 0.4 k below 1.6 Hz (the ratio of ISO 2631-1's Wk at 1-2 Hz to its plateau),
    # and a second-order fall above 8 Hz: at the tire-hop invariant frequency
    # sqrt(K_t/m_w) = 14.6 Hz no strut force changes BA, and a weight there would set
    # the H-infinity norm by a response no controller can change
    k_ba, w1, w2, wl, zeta = 4.0, 1.6 * hz, 4.0 * hz, 8.0 * hz, 0.7
    W_z1 = (tuple(float(x) for x in np.polymul([k_ba / w2, k_ba * w1 / w2], [wl ** 2])),
            tuple(float(x) for x in np.polymul([1 / w2, 1.0], [1.0, 2 * zeta * wl, wl ** 2])))
    # control: 0.1 /V up to 30 Hz, rising tenfold per decade above (to 30 times at
    # 900 Hz): the motor's relative uncertainty W_m grows from 10 % to 38 % with
    # frequency (Eq. (34)) and the controller runs at 1 kHz, so it should not act there
    wu = 30.0 * hz
    W_uc = ((0.1 / wu, 0.1), (1 / (30 * wu), 1.0))
    return Weights(W_i=iso8608_road_weight("C", 20.0), W_n=1e-3, W_uc=W_uc, W_z1=W_z1,
                   W_z2=((10.0,), (1.0,)), W_z3=((450.0,), (1.0,)), gamma_factor=1.5)


#: the project's weights, the default of ``hinf`` and ``mu`` (docs/baselines.md)
PROJECT = _project_weights()
#: the named weight sets ``weights=`` accepts
WEIGHT_SETS = {"printed": PRINTED, "project": PROJECT}


def resolve_weights(weights: str | Weights) -> Weights:
    """``weights`` as a :class:`Weights`: ``"printed"``, ``"project"`` or a ``Weights``."""
    if isinstance(weights, Weights):
        return weights
    if isinstance(weights, str) and weights in WEIGHT_SETS:
        return WEIGHT_SETS[weights]
    raise ValueError(f"weights must be one of {list(WEIGHT_SETS)} or a Weights, got "
                     f"{weights!r}")


@dataclass(frozen=True)
class MotorQuarterCar:
    """The nominal physical parameters the LFT is built from (from the env's parameter
    set: ``parameter_set.plant`` and ``parameter_set.actuator_params``)."""

    mb: float
    mw: float
    ks: float
    kt: float
    cf: float
    Phi: float
    I_d: float
    K_mc: float
    T_mc: float
    K_emf: float
    v_max: float
    extras: dict = field(default_factory=dict, compare=False)

    @classmethod
    def from_env(cls, env: gym.Env) -> MotorQuarterCar:
        """The car an env of the motor quarter car (``QuarterCarMotor-v0``) simulates,
        at its nominal parameters; a clear error for any other env."""
        uw = env.unwrapped
        pset = uw.parameter_set
        if pset.actuator.kind != "motor" or uw.n_actuators != 1:
            raise ValueError(f"seed 001's robust designs need the motor quarter car "
                             f"(QuarterCarMotor-v0), not {uw.env_id}")
        p, a = pset.plant, pset.actuator_params
        return cls(mb=p.ms, mw=p.mu, ks=p.ks, kt=p.kt, cf=p.cs, Phi=a.Phi, I_d=a.I_d,
                   K_mc=a.K_mc, T_mc=a.T_mc, K_emf=a.K_emf, v_max=a.v_max,
                   extras=dict(pset.extras))


def _tf(numden):
    return ct.tf(list(numden[0]), list(numden[1]))


def _as_numden(weight) -> tuple:
    """A weight given as a constant or as ``(num, den)``, as ``(num, den)``."""
    if isinstance(weight, (int, float, np.floating)):
        return ((float(weight),), (1.0,))
    return weight


def uncertain_core(car: MotorQuarterCar, plant: str = "paper") -> ct.StateSpace:
    """The open-loop uncertain car as an LFT, in physical units.

    States ``[x_b, x_w, x_b', x_w', i]``.  Inputs ``[p_mb, p_ks, p_kt, p_cf, p_Phi, p_m,
    x_g, u]``; outputs ``[q_mb, q_ks, q_kt, q_cf, q_Phi, q_m0, BA, SWS, DTD, SWS']``
    where ``q_m0`` is the motor voltage ``u`` itself (``W_m`` is applied in
    :func:`generalized_plant`).  ``plant="paper"``: ``u = V_act``; ``"voltage"``:
    ``u = V_bat`` with the back-EMF ``V_act = V_bat - K_emf SWS'``.
    """
    if plant not in PLANTS:
        raise ValueError(f"plant must be one of {PLANTS}, got {plant!r}")
    d = PARAMETRIC
    M = np.array([[car.mb + car.I_d, -car.I_d], [-car.I_d, car.mw + car.I_d]])
    Mi = np.linalg.inv(M)
    # generalized coordinates X = [xb, xw, vb, vw, i]; inputs U = [p(6), xg, u]
    nx, nu = 5, 8
    # force vector F = Fx X + Fu U (body row, wheel row)
    Fx = np.zeros((2, nx))
    Fu = np.zeros((2, nu))
    sws = np.array([1.0, -1.0, 0, 0, 0])
    swsd = np.array([0, 0, 1.0, -1.0, 0])
    Fx[0] += -car.ks * sws - car.cf * swsd
    Fx[1] += car.ks * sws + car.cf * swsd
    Fx[1] += -car.kt * np.array([0, 1.0, 0, 0, 0])
    Fu[1, 6] += car.kt  # + K_t x_g
    Fx[0, 4] += car.Phi
    Fx[1, 4] -= car.Phi
    Fu[0, 0] = -d["mb"] * car.mb
    Fu[:, 1] = [-d["ks"], d["ks"]]
    Fu[1, 2] = -d["kt"]
    Fu[:, 3] = [-d["cf"], d["cf"]]
    Fu[:, 4] = [d["Phi"], -d["Phi"]]
    acc_x, acc_u = Mi @ Fx, Mi @ Fu
    A = np.zeros((nx, nx))
    B = np.zeros((nx, nu))
    A[0, 2] = A[1, 3] = 1.0
    A[2:4], B[2:4] = acc_x, acc_u
    # motor: T i' + i = K_mc V_act, V_act = u + p_m (- K_emf SWS' on the voltage plant)
    A[4, 4] = -1.0 / car.T_mc
    B[4, 5] = B[4, 7] = car.K_mc / car.T_mc
    if plant == "voltage":
        A[4] += -car.K_mc / car.T_mc * car.K_emf * swsd
    dtd_x, dtd_u = np.array([0, 1.0, 0, 0, 0]), np.eye(nu)[6] * -1.0
    rows_x = [acc_x[0], car.ks * sws, car.kt * dtd_x, car.cf * swsd, car.Phi * np.eye(nx)[4],
              np.zeros(nx), acc_x[0], sws, dtd_x, swsd]
    rows_u = [acc_u[0], np.zeros(nu), car.kt * dtd_u, np.zeros(nu), np.zeros(nu),
              np.eye(nu)[7], acc_u[0], np.zeros(nu), dtd_u, np.zeros(nu)]
    C, D = np.array(rows_x), np.array(rows_u)
    return ct.ss(A, B, C, D, states=["xb", "xw", "xb_vel", "xw_vel", "i"],
                 inputs=[f"p_{c}" for c in UNCERTAINTY_CHANNELS] + ["xg", "u"],
                 outputs=[f"q_{c}" for c in UNCERTAINTY_CHANNELS[:5]]
                 + ["q_m0", "BA", "SWS", "DTD", "SWS_vel"], name=f"seed001_lft_{plant}")


def close_uncertainty(core: ct.StateSpace, deltas: Sequence[float]) -> ct.StateSpace:
    """``F_u(core, diag(deltas))`` for the five real deltas (the motor channel open):
    the car at ``m_b (1 + 0.2 delta_mb)``, ... as a ``StateSpace`` with inputs
    ``[x_g, u]`` and outputs ``[BA, SWS, DTD, SWS']``."""
    deltas = np.asarray(deltas, dtype=float)
    A, B, C, D = (np.asarray(m) for m in (core.A, core.B, core.C, core.D))
    Dl = np.diag(deltas)
    # p = Dl q, q = Cq x + Dqp p + Dqu w  ->  p = (I - Dl Dqp)^-1 Dl (Cq x + Dqu w)
    Cq, Dqp, Dqw = C[:5], D[:5, :5], D[:5, 6:]
    S = np.linalg.solve(np.eye(5) - Dl @ Dqp, Dl)
    Ax = A + B[:, :5] @ S @ Cq
    Bx = B[:, 6:] + B[:, :5] @ S @ Dqw
    Co, Do = C[6:], D[6:]
    Cx = Co + Do[:, :5] @ S @ Cq
    Dx = Do[:, 6:] + Do[:, :5] @ S @ Dqw
    return ct.ss(Ax, Bx, Cx, Dx, inputs=["xg", "u"], outputs=["BA", "SWS", "DTD", "SWS_vel"])


def generalized_plant(car: MotorQuarterCar, weights: Weights = PROJECT,
                      plant: str = "paper", uncertain: bool = True) -> ct.StateSpace:
    """Fig. 10's generalized plant ``P``.

    Inputs ``[p (6, with uncertain=True), w, n1, n2, u]``, outputs ``[q (6), e_BA, e_SWS,
    e_DTD, e_u, y1, y2]``; ``q_m = W_m u`` (Eq. (33)).  ``uncertain=False`` drops the
    uncertainty channels (the nominal design of the H-infinity controller).
    """
    core = uncertain_core(car, plant)
    Wz1 = _tf(weights.W_z1) * weights.ba_gain
    Wz2, Wz3, Wm = _tf(weights.W_z2), _tf(weights.W_z3), _tf(W_M)
    Wz1, Wz2, Wz3, Wm = (ct.ss(w) for w in (Wz1, Wz2, Wz3, Wm))
    Wi, Wuc = (ct.ss(_tf(_as_numden(w))) for w in (weights.W_i, weights.W_uc))
    pnames = [f"p_{c}" for c in UNCERTAINTY_CHANNELS]
    blocks = [
        core,
        ct.ss(Wm, inputs="q_m0", outputs="q_m", name="Wm"),
        ct.ss(Wz1, inputs="BA", outputs="e_BA", name="Wz1"),
        ct.ss(Wz2, inputs="SWS", outputs="e_SWS", name="Wz2"),
        ct.ss(Wz3, inputs="DTD", outputs="e_DTD", name="Wz3"),
        ct.ss(Wuc, inputs="u", outputs="e_u", name="Wuc"),
        ct.ss(Wi, inputs="w", outputs="xg", name="Wi"),
        ct.ss([], [], [], [[ALPHA1, 0, weights.W_n, 0], [0, ALPHA2, 0, weights.W_n]],
              inputs=["BA", "SWS", "n1", "n2"], outputs=["y1", "y2"], name="sensors"),
    ]
    qnames = [f"q_{c}" for c in UNCERTAINTY_CHANNELS]
    ins = (pnames if uncertain else []) + ["w", "n1", "n2", "u"]
    outs = (qnames if uncertain else []) + ["e_BA", "e_SWS", "e_DTD", "e_u", "y1", "y2"]
    P = ct.interconnect(blocks, inplist=ins, outlist=outs, inputs=ins, outputs=outs,
                        check_unused=False)
    return ct.ss(P.A, P.B, P.C, P.D, inputs=ins, outputs=outs, name=f"seed001_P_{plant}")


__all__ = [
    "ALPHA1",
    "ALPHA2",
    "FIELD",
    "PARAMETRIC",
    "PLANTS",
    "PRINTED",
    "PROJECT",
    "TEXT_READING",
    "UNCERTAINTY_CHANNELS",
    "WEIGHT_SETS",
    "W_M",
    "MotorQuarterCar",
    "Weights",
    "close_uncertainty",
    "generalized_plant",
    "iso8608_road_weight",
    "resolve_weights",
    "uncertain_core",
]
