"""Actuator models: ideal force, MR damper (semi-active), DC-motor ball screw, Sharp.

One actuator object per kind (one per corner of the car, all corners share the
parameters).  Each exposes

* ``stacked_blocks(params, spring_stiffness)``: the continuous-time linear element of
  every corner, ``xa' = Aa xa + Ba u + Ea v``, ``Fa = Ca xa + Da u`` plus an inertance
  ``b`` [kg] between body and wheel, where ``v = D'`` is the strut extension rate and
  ``Fa`` the force pushing body and wheel apart (up on the body);
* ``command_limit(params)``: the physical bound of the command ``u`` so that an action
  ``a in [-1, 1]`` maps to ``u = a * command_limit`` (``from_action``);
* for the MR damper, the nonlinear semi-active maps (``project_command``,
  ``delivered_force``) and damping-coefficient utilities.

Parameters are frozen dataclasses validated on construction.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..validation import check_finite, validate_fields
from . import _linalg
from .params import _Params

# --------------------------------------------------------------------------- params


@dataclass(frozen=True)
class IdealForceParams(_Params):
    """An ideal force generator ``Fa = u`` with ``|u| <= f_max``."""

    f_max: float = 3000.0  #: force bound [N]

    def __post_init__(self):
        validate_fields(self, positive=("f_max",))


@dataclass(frozen=True)
class MRDamperParams(_Params):
    """Magnetorheological damper (seed 000, Section 2.1, Eq. (1): ``tau F' + F = u``).

    ``f_max`` bounds the force of the force-lag form; ``c_min``/``c_max`` bound the
    controllable damping coefficient of the damping-coefficient form.  The passive
    (field-off) viscous part of the strut is the plant's own ``c``.
    """

    tau: float = 0.02  #: time constant of the field/force build-up [s]
    f_max: float = 3000.0  #: force bound [N]
    c_min: float = 0.0  #: minimum controllable damping [N s/m]
    c_max: float = 9000.0  #: maximum controllable damping [N s/m]

    def __post_init__(self):
        validate_fields(self, positive=("tau", "f_max", "c_max"), nonnegative=("c_min",))
        if self.c_min > self.c_max:
            raise ValueError(f"MRDamperParams.c_min must be <= c_max, got c_min={self.c_min!r}"
                             f" > c_max={self.c_max!r}")


@dataclass(frozen=True)
class DCMotorParams(_Params):
    """DC motor driving a ball screw (seed 001, Section 2.2-2.3).

    ``Fa = Phi i - I_d D''`` (Eq. (7)); electrical lag ``i = K_mc/(T_mc s + 1) V_act``
    (Eq. (32)) with ``V_act = V - K_emf D'`` (Eq. (30)-(31)); ``|V| <= v_max``.
    """

    I_d: float  #: equivalent inertance of rotor + nut, ``4 pi^2 (J_r + J_n)/P_l^2`` [kg]
    Phi: float  #: motor force constant ``2 pi K_T / P_l`` [N/A]
    K_mc: float  #: electrical gain ``1/R`` [A/V]
    T_mc: float  #: electrical time constant ``L/R`` [s]
    K_emf: float  #: back-EMF constant at the strut, ``2 pi K_E / P_l`` [V s/m]
    v_max: float = 48.0  #: voltage bound [V] (not given in seed 001; a 48 V supply)

    def __post_init__(self):
        validate_fields(self, positive=("Phi", "K_mc", "T_mc", "v_max"),
                        nonnegative=("I_d", "K_emf"))

    @classmethod
    def from_hardware(cls, J_r: float, J_n: float, P_l: float, K_T: float, K_E: float,
                      R: float, L: float, v_max: float = 48.0) -> DCMotorParams:
        """Build from motor and screw data (SI units: ``J`` in kg m^2, ``P_l`` in m).

        Seed 001 Eq. (7): ``Phi = 2 pi K_T / P_l``, ``I_d = 4 pi^2 (J_r + J_n) / P_l^2``;
        Eq. (30): back-EMF ``2 pi K_E / P_l * v``; Eq. (32): ``K_mc = 1/R``, ``T_mc = L/R``.
        """
        owner = "DCMotorParams.from_hardware"
        for name, val in (("J_r", J_r), ("J_n", J_n)):
            if check_finite(owner, name, val) < 0:
                raise ValueError(f"{owner}.{name} must be >= 0, got {val!r}")
        for name, val in (("P_l", P_l), ("K_T", K_T), ("R", R), ("L", L)):
            if check_finite(owner, name, val) <= 0:
                raise ValueError(f"{owner}.{name} must be > 0, got {val!r}")
        if check_finite(owner, "K_E", K_E) < 0:
            raise ValueError(f"{owner}.K_E must be >= 0, got {K_E!r}")
        return cls(I_d=4 * math.pi**2 * (J_r + J_n) / P_l**2, Phi=2 * math.pi * K_T / P_l,
                   K_mc=1.0 / R, T_mc=L / R, K_emf=2 * math.pi * K_E / P_l, v_max=v_max)


#: seed 001's motor and screw (Table 1: J_r = 0.15 kg cm^2, J_n = 0.1 kg cm^2,
#: P_l = 0.02 m, K_T = K_E = 0.1518, R = 1.2 ohm, L = 0.004 H), the default of
#: :class:`DCMotorBallScrew` (here, not in ``parameter_sets``: parameter sets use
#: actuators, not the other way round)
SEED001_MOTOR = DCMotorParams.from_hardware(J_r=0.15e-4, J_n=0.1e-4, P_l=0.02, K_T=0.1518,
                                            K_E=0.1518, R=1.2, L=0.004, v_max=48.0)


@dataclass(frozen=True)
class SharpParams(_Params):
    """Sharp series actuator (seed 002, Eq. (10)-(11)): extension
    ``e = gamma(s) u``, ``gamma = wn^2 / (s^2 + 2 delta wn s + wn^2)``, in series with the
    strut spring; ``|u| <= e_max``."""

    wn: float = 100.0  #: actuator bandwidth [rad/s]
    delta: float = 0.7071  #: actuator damping ratio [-]
    e_max: float = 0.1  #: extension command bound [m] (not given in seed 002)

    def __post_init__(self):
        validate_fields(self, positive=("wn", "delta", "e_max"))


# --------------------------------------------------------------------------- actuators


@dataclass(frozen=True)
class StackedBlocks:
    """The corners' linear elements stacked block-diagonally (``n`` corners)."""

    Aa: np.ndarray  #: (na, na)
    Ba: np.ndarray  #: (na, n)
    Ea: np.ndarray  #: (na, n)
    Ca: np.ndarray  #: (n, na)
    Da: np.ndarray  #: (n,)
    inertance: np.ndarray  #: (n,)
    state_names: tuple[str, ...]  #: corner-major: states of corner 1, then corner 2, ...


class Actuator:
    """Base class; subclasses define ``kind``, ``params_type``, ``stacked_blocks`` and
    ``command_limit``."""

    kind: str = ""
    params_type: type = _Params
    #: physical unit of the command ``u``
    command_unit: str = ""

    def default_params(self) -> _Params:
        """The actuator's default parameters (``params_type()`` with its defaults)."""
        return self.params_type()

    def check_params(self, params: _Params) -> None:
        """Raise ``ValueError`` unless ``params`` is an instance of ``params_type``."""
        if not isinstance(params, self.params_type):
            raise ValueError(f"{type(self).__name__} needs {self.params_type.__name__}, "
                             f"got {type(params).__name__}")

    def command_limit(self, params: _Params) -> float:
        """Bound of the physical command ``|u|``, in :attr:`command_unit`."""
        raise NotImplementedError

    def stacked_blocks(self, params: _Params,
                       spring_stiffness: np.ndarray | Sequence[float]) -> StackedBlocks:
        """The linear element of all ``n`` corners at once, stacked block-diagonally.

        ``spring_stiffness`` is the array of the corners' strut springs [N/m] (a Sharp
        actuator acts through its corner's spring).  The corners share the actuator
        parameters.
        """
        raise NotImplementedError

    def from_action(self, action: ArrayLike, params: _Params) -> np.ndarray:
        """Map a normalised action in ``[-1, 1]`` to the physical command (linear)."""
        return np.asarray(action, dtype=float) * self.command_limit(params)

    def clip_command(self, u: ArrayLike, params: _Params) -> tuple[np.ndarray, int]:
        """Clip physical commands to ``+- command_limit``; returns ``(clipped, n_clipped)``.

        NaN or infinite commands raise ``ValueError`` (they must never reach a state).
        """
        u = np.asarray(u, dtype=float)
        if not np.all(np.isfinite(u)):
            raise ValueError(f"{type(self).__name__}: command contains NaN or inf: {u!r}")
        lim = self.command_limit(params)
        out = np.clip(u, -lim, lim)
        return out, int(np.count_nonzero(out != u))

    def __repr__(self):
        return f"{type(self).__name__}()"

    def __eq__(self, other):
        return type(self) is type(other) and self.__dict__ == other.__dict__

    def __hash__(self):
        return hash((type(self), tuple(sorted(self.__dict__.items()))))


class IdealForce(Actuator):
    """Ideal force actuator: ``Fa = u`` [N], no dynamics, ``|u| <= f_max``."""

    kind = "ideal"
    params_type = IdealForceParams
    command_unit = "N"

    def command_limit(self, params: IdealForceParams) -> float:
        """The force bound ``f_max`` [N]."""
        return params.f_max

    def stacked_blocks(self, params: IdealForceParams,
                       spring_stiffness: np.ndarray | Sequence[float]) -> StackedBlocks:
        """No states: ``Fa = u`` at every corner (``Da = 1``, no inertance)."""
        n = len(spring_stiffness)
        z = np.zeros((0, n))
        return StackedBlocks(np.zeros((0, 0)), z, z, z.T, np.ones(n), np.zeros(n), ())


def _names(templates, n):
    return _names_cached(tuple(templates), n)


@functools.lru_cache(maxsize=64)
def _names_cached(templates, n):
    return tuple(t.format(i=i + 1) for i in range(n) for t in templates)


def _diag_blocks(n, a, b, e, c, inertance, template):
    eye = _linalg.eye(n)
    return StackedBlocks(a * eye, b * eye, e * eye, c * eye, np.zeros(n),
                         np.full(n, float(inertance)), _names((template,), n))


class MRDamper(Actuator):
    """Semi-active MR damper with a force lag (seed 000, Eq. (1)).

    The command ``u`` is a desired force [N]; the state ``F`` obeys ``tau F' + F = P(u)``
    where ``P`` projects the command onto what a damper can do at the current strut
    velocity ``v``::

        P(u) = clip(u, -f_max, f_max)  if u * v <= 0   (force opposes the motion)
             = 0                       otherwise

    and the delivered force is ``Fd = F`` if ``F v <= 0`` else ``0`` (the lagged force
    is dropped, not reversed, when the motion reverses within the lag).

    *Guarantees* (tested): ``Fd * v <= 0`` at every evaluation (the damper never injects
    power), ``|Fd| <= f_max``; ``Fd`` equals the linear model's lag state whenever the
    projection is inactive.  It does *not* guarantee ``|Fd| >= c_min |v|``.  The linear
    model for design is the force lag ``tau F' + F = u`` (:meth:`stacked_blocks`).

    Seed 000's own switching law, Eq. (27) (``U = u`` if ``v > 0`` else ``0``), gates on the
    sign of ``v`` only and passes either sign of ``u``; it is available as
    :meth:`seed000_eq27` but does not by itself guarantee dissipation.

    *Damping-coefficient utilities* (static methods, for controllers that command a
    coefficient instead of a force; the plant and the envs do not use them): a
    coefficient ``c_cmd in [c_min, c_max]`` (:meth:`coefficient_from_action`,
    :meth:`coefficient_for_force`), lagged by ``tau c' + c = c_cmd``
    (:meth:`coefficient_step`, exact), gives the force ``Fd = -c v``
    (:meth:`coefficient_force`).  The lagged coefficient is a convex combination of
    values in ``[c_min, c_max]``, so ``Fd v = -c v^2 <= 0`` and
    ``c_min |v| <= |Fd| <= c_max |v|`` hold at every instant, not only at samples.
    """

    kind = "mr"
    params_type = MRDamperParams
    command_unit = "N"

    def command_limit(self, params: MRDamperParams) -> float:
        """The force bound ``f_max`` [N] of the desired-force command."""
        return params.f_max

    def stacked_blocks(self, params: MRDamperParams,
                       spring_stiffness: np.ndarray | Sequence[float]) -> StackedBlocks:
        """The linear design model: one force-lag state ``F`` [N] per corner,
        ``tau F' + F = u``, ``Fa = F`` (seed 000, Eq. (1))."""
        t = params.tau
        return _diag_blocks(len(spring_stiffness), -1.0 / t, 1.0 / t, 0.0, 1.0, 0.0, "F{i}")

    # -- force-lag model -------------------------------------------------------------
    @staticmethod
    def project_command(u: ArrayLike, v: ArrayLike, params: MRDamperParams) -> np.ndarray:
        """Project desired forces ``u`` [N] onto the dissipative, bounded set at strut
        velocity ``v`` [m/s]."""
        u = np.clip(np.asarray(u, dtype=float), -params.f_max, params.f_max)
        return np.where(u * np.asarray(v, dtype=float) <= 0.0, u, 0.0)

    @staticmethod
    def delivered_force(F: ArrayLike, v: ArrayLike) -> np.ndarray:
        """Force [N] the damper delivers from its lag state ``F`` [N] at strut velocity
        ``v`` [m/s]."""
        F = np.asarray(F, dtype=float)
        return np.where(F * np.asarray(v, dtype=float) <= 0.0, F, 0.0)

    @staticmethod
    def seed000_eq27(u: ArrayLike, v: ArrayLike) -> np.ndarray:
        """Seed 000 Eq. (27) as printed: pass ``u`` where ``v > 0``, else 0."""
        return np.where(np.asarray(v, dtype=float) > 0.0, np.asarray(u, dtype=float), 0.0)

    # -- damping-coefficient utilities -------------------------------------------------
    @staticmethod
    def coefficient_from_action(action: ArrayLike, params: MRDamperParams) -> np.ndarray:
        """Map ``a in [-1, 1]`` linearly onto ``[c_min, c_max]`` [N s/m]."""
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        return params.c_min + 0.5 * (a + 1.0) * (params.c_max - params.c_min)

    @staticmethod
    def coefficient_for_force(F_desired: ArrayLike, v: ArrayLike,
                              params: MRDamperParams) -> np.ndarray:
        """Coefficient whose force ``-c v`` comes closest to a desired force ``F*``:
        ``c_min`` where ``F*`` would have to push (``F* v >= 0``), else
        ``clip(-F*/v, c_min, c_max)``.

        At velocity ``v`` a damper can only deliver ``-c v`` with ``c in [c_min, c_max]``;
        ``|-c v - F*|`` is minimised over that interval by clipping the unconstrained
        solution ``-F*/v``, which is below ``c_min`` whenever ``F*`` has the sign of ``v``
        (the "clipped" semi-active realisation of an active force, e.g. Karnopp, Crosby
        and Harwood, ASME J. Eng. Ind. 96(2), 1974)."""
        F_desired = np.asarray(F_desired, dtype=float)
        v = np.asarray(v, dtype=float)
        dissipative = F_desired * v < 0.0
        safe_v = np.where(dissipative, v, 1.0)
        with np.errstate(over="ignore", divide="ignore"):
            c = np.clip(-F_desired / safe_v, params.c_min, params.c_max)
        return np.where(dissipative, c, params.c_min)

    @staticmethod
    def coefficient_step(c: ArrayLike, c_cmd: ArrayLike, dt: float,
                         params: MRDamperParams) -> np.ndarray:
        """Exact step of ``tau c' + c = c_cmd`` over ``dt`` [s] with ``c_cmd`` held (clipped
        to ``[c_min, c_max]``); returns the new coefficient [N s/m]."""
        a = math.exp(-dt / params.tau)
        c_cmd = np.clip(np.asarray(c_cmd, dtype=float), params.c_min, params.c_max)
        return c_cmd + (np.asarray(c, dtype=float) - c_cmd) * a

    @staticmethod
    def coefficient_force(c: ArrayLike, v: ArrayLike) -> np.ndarray:
        """Delivered force [N] of the coefficient form, ``-c v`` (``c`` [N s/m], ``v`` [m/s])."""
        return -np.asarray(c, dtype=float) * np.asarray(v, dtype=float)


class DCMotorBallScrew(Actuator):
    """DC motor + ball screw (seed 001): command is the motor voltage ``V`` [V].

    ``Fa = Phi i - I_d D''`` (Eq. (7)); the ``I_d`` term is an inertance between body and
    wheel.  ``T_mc i' + i = K_mc (V - K_emf D')``; with ``back_emf=False`` the command is
    ``V_act`` itself, as in the seed ("``V_act`` is substituted by ``u``", Section 2.3).
    """

    kind = "motor"
    params_type = DCMotorParams
    command_unit = "V"

    def __init__(self, back_emf: bool = True):
        if not isinstance(back_emf, bool):
            raise ValueError(f"DCMotorBallScrew back_emf must be bool, got {back_emf!r}")
        self.back_emf = back_emf

    def __repr__(self):
        return f"DCMotorBallScrew(back_emf={self.back_emf})"

    def default_params(self) -> DCMotorParams:
        """Seed 001's motor and screw (Table 1), :data:`SEED001_MOTOR`."""
        return SEED001_MOTOR

    def command_limit(self, params: DCMotorParams) -> float:
        """The voltage bound ``v_max`` [V]."""
        return params.v_max

    def stacked_blocks(self, params: DCMotorParams,
                       spring_stiffness: np.ndarray | Sequence[float]) -> StackedBlocks:
        """One current state ``i`` [A] per corner, ``T_mc i' + i = K_mc (V - K_emf D')``
        (seed 001, Eq. (30)-(32); no ``K_emf`` term with ``back_emf=False``), ``Fa = Phi i``
        and the inertance ``I_d`` [kg] (Eq. (7))."""
        T, K = params.T_mc, params.K_mc
        e = -K * params.K_emf / T if self.back_emf else 0.0
        return _diag_blocks(len(spring_stiffness), -1.0 / T, K / T, e, params.Phi,
                            params.I_d, "i{i}")


class SharpActuator(Actuator):
    """Sharp series actuator (seed 002, Section III): command is the extension ``u`` [m].

    The strut is the damper ``c`` in parallel with (actuator in series with the spring
    ``k``).  With ``e = z_body_point - z_a`` the actuator extension (Eq. (10)), the strut
    force on the body is ``-(c D' + k (D - e))``, i.e. the actuator adds ``Fa = k e``.
    """

    kind = "sharp"
    params_type = SharpParams
    command_unit = "m"

    def command_limit(self, params: SharpParams) -> float:
        """The extension command bound ``e_max`` [m]."""
        return params.e_max

    def stacked_blocks(self, params: SharpParams,
                       spring_stiffness: np.ndarray | Sequence[float]) -> StackedBlocks:
        """Two states ``e``, ``e_vel`` [m, m/s] per corner, ``e = gamma(s) u`` (seed 002,
        Eq. (10)-(11)), ``Fa = k e`` with ``k`` the corner's strut spring [N/m]."""
        k = np.asarray(spring_stiffness, dtype=float)
        n = k.size
        w, d = params.wn, params.delta
        Aa = np.zeros((2 * n, 2 * n))
        ev, od = np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)
        Aa[ev, od] = 1.0
        Aa[od, ev] = -w * w
        Aa[od, od] = -2.0 * d * w
        Ba = np.zeros((2 * n, n))
        Ba[od, np.arange(n)] = w * w
        Ca = np.zeros((n, 2 * n))
        Ca[np.arange(n), ev] = k
        return StackedBlocks(Aa, Ba, np.zeros((2 * n, n)), Ca, np.zeros(n), np.zeros(n),
                             _names(("e{i}", "e{i}_vel"), n))


ACTUATORS = {"ideal": IdealForce, "mr": MRDamper, "motor": DCMotorBallScrew,
             "sharp": SharpActuator}


def make_actuator(kind: str, **options: bool) -> Actuator:
    """Actuator by kind name (``"ideal"``, ``"mr"``, ``"motor"``, ``"sharp"``); ``options``
    go to its constructor (``back_emf`` of ``"motor"``)."""
    if kind not in ACTUATORS:
        raise ValueError(f"unknown actuator kind {kind!r}; valid kinds are {sorted(ACTUATORS)}")
    return ACTUATORS[kind](**options)


__all__ = ["ACTUATORS", "Actuator", "DCMotorBallScrew", "DCMotorParams", "IdealForce",
           "IdealForceParams", "MRDamper", "MRDamperParams", "SharpActuator",
           "SharpParams", "StackedBlocks", "make_actuator"]
