"""Physically plausible ranges of the plant and actuator parameters (SI units).

The parameter dataclasses (:mod:`.params`, :mod:`.actuators`) only reject values that
make no physical sense at all (a negative mass, a NaN): the physics layer may study
extreme values.  This table is the next, stricter level: the range a real road vehicle
and its suspension actuators can have.  It is meant for the environments to enforce
on parameter draws and on pinned values (``reset(options={"params": ...})``), so that a
typo such as a mass in tonnes or a stiffness in kN/m is caught instead of simulated.

Every field of :class:`~.params.QuarterCarParams`, :class:`~.params.HalfCarParams`,
:class:`~.params.FullCarParams`, :class:`~.actuators.MRDamperParams`,
:class:`~.actuators.DCMotorParams`, :class:`~.actuators.SharpParams` and
:class:`~.actuators.IdealForceParams` has one entry, keyed by its name.  A name shared
by two classes means the same quantity in both (``M`` the body mass of a half or a full
car, ``f_max`` the force bound of an MR damper or an ideal actuator), so one range
serves both.  A half car's corner quantities (``mu_f``, ``k_f``, ``kt_f``, ...) are
per axle (two wheels: seed 002, Table III doubles them), a full car's per wheel; the
ranges cover both.

The ranges contain the nominal values and the whole uncertainty boxes of every named
parameter set (tested); ``docs/physics.md`` lists them with their reasons.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

from ..validation import check_finite, check_known_keys


class PlausibleRange(NamedTuple):
    """Closed range ``[low, high]`` in ``unit`` and what it is the range of."""

    low: float
    high: float
    unit: str  #: SI unit ("" for a dimensionless quantity)
    reason: str  #: what the quantity is and where the bounds come from (short)


def _r(low, high, unit, reason):
    return PlausibleRange(float(low), float(high), unit, reason)


_BODY = "a body mass (a light quadricycle to a medium truck)"
_PITCH = ("a body pitch inertia (M k^2, pitch radius of gyration k = 0.3-1.4 m over the "
          "body-mass range)")
_UNSPRUNG = "an unsprung mass per wheel or axle (a light wheel to a truck axle)"
_SPRING = ("a suspension spring per corner or axle (1 kN/m: a 20 kg corner at 1 Hz; "
           "500 kN/m: a truck axle)")
_DAMPER = ("a passive strut damping per corner or axle (0: none besides the actuator; "
           "50 kN s/m: a truck axle)")
_TIRE = ("a tire vertical stiffness per wheel or axle (a small tire, 20 kN/m, to a truck "
         "axle's twin tires, 5 MN/m)")
_TIRE_DAMP = "a tire damping (typically 0.1-1 kN s/m; rolling tires damp little)"
_AXLE = "a CG-to-axle distance (a microcar's 0.2 m to a long truck's 5 m)"
_TRACK = "a half track (track widths 0.6-3 m; 2.55 m is the usual legal vehicle width)"
_ARB = ("an anti-roll bar roll stiffness (0: none; passenger cars 10-100 kN m/rad, "
        "500 kN m/rad: a stiff truck bar)")
_FORCE = "an actuator force bound (0.1 kN to a 20 kN truck damper)"

#: field name -> plausible range; the one definition (docs/physics.md lists it)
PLAUSIBLE_RANGES: dict[str, PlausibleRange] = {
    # plants: QuarterCarParams
    "ms": _r(20, 2000, "kg", "a quarter-car body mass (one corner's share of a body, a "
                             "light vehicle to a loaded truck)"),
    "mu": _r(5, 300, "kg", _UNSPRUNG),
    "ks": _r(1e3, 5e5, "N/m", _SPRING),
    "cs": _r(0, 5e4, "N s/m", _DAMPER),
    "kt": _r(2e4, 5e6, "N/m", _TIRE),
    "ct": _r(0, 1e4, "N s/m", _TIRE_DAMP),
    # HalfCarParams and FullCarParams
    "M": _r(100, 1e4, "kg", _BODY),
    "I": _r(10, 2e4, "kg m^2", _PITCH),
    "I_pitch": _r(10, 2e4, "kg m^2", _PITCH),
    "I_roll": _r(10, 1e4, "kg m^2", "a body roll inertia (M k^2, roll radius of gyration "
                                    "k = 0.3-1 m over the body-mass range)"),
    "lf": _r(0.2, 5, "m", _AXLE),
    "lr": _r(0.2, 5, "m", _AXLE),
    "tf": _r(0.3, 1.5, "m", _TRACK),
    "tr": _r(0.3, 1.5, "m", _TRACK),
    "mu_f": _r(5, 300, "kg", _UNSPRUNG),
    "mu_r": _r(5, 300, "kg", _UNSPRUNG),
    "k_f": _r(1e3, 5e5, "N/m", _SPRING),
    "k_r": _r(1e3, 5e5, "N/m", _SPRING),
    "c_f": _r(0, 5e4, "N s/m", _DAMPER),
    "c_r": _r(0, 5e4, "N s/m", _DAMPER),
    "kt_f": _r(2e4, 5e6, "N/m", _TIRE),
    "kt_r": _r(2e4, 5e6, "N/m", _TIRE),
    "ct_f": _r(0, 1e4, "N s/m", _TIRE_DAMP),
    "ct_r": _r(0, 1e4, "N s/m", _TIRE_DAMP),
    "k_arb_f": _r(0, 5e5, "N m/rad", _ARB),
    "k_arb_r": _r(0, 5e5, "N m/rad", _ARB),
    # actuators: MRDamperParams
    "tau": _r(1e-3, 0.2, "s", "an MR damper's force build-up time constant (a few ms to "
                              "tens of ms; seed 000: 20 ms)"),
    "f_max": _r(100, 2e4, "N", _FORCE),
    "c_min": _r(0, 1e4, "N s/m", "an MR damper's field-off damping"),
    "c_max": _r(100, 5e4, "N s/m", "an MR damper's full-field damping (seed 000's "
                                   "skyhook gain: 9 kN s/m)"),
    # DCMotorParams
    "I_d": _r(0, 50, "kg", "a ball screw's inertance 4 pi^2 J / P_l^2 (seed 001: 2.47 kg)"),
    "Phi": _r(1, 1000, "N/A", "a motor-screw force constant 2 pi K_T / P_l (seed 001: "
                              "47.7 N/A)"),
    "K_mc": _r(0.01, 100, "A/V", "a motor's electrical gain 1/R (R from 10 mOhm to "
                                 "100 Ohm; seed 001: 1.2 Ohm)"),
    "T_mc": _r(1e-5, 0.1, "s", "a motor's electrical time constant L/R (seed 001: "
                               "3.3 ms)"),
    "K_emf": _r(0, 1000, "V s/m", "a back-EMF constant at the strut 2 pi K_E / P_l (seed "
                                  "001: 47.7 V s/m)"),
    "v_max": _r(1, 1000, "V", "a motor supply voltage (12 V to an 800 V traction "
                              "system)"),
    # SharpParams
    "wn": _r(10, 2000, "rad/s", "a series actuator's bandwidth (seed 002: 100 rad/s)"),
    "delta": _r(0.05, 5, "", "a series actuator's damping ratio (seed 002: 0.707)"),
    "e_max": _r(1e-3, 0.5, "m", "a series actuator's stroke"),
    # IdealForceParams: f_max above
}


def _num(v: float) -> str:
    """Short exact text of ``v``: ``%g`` (``100``, ``1e-06``) where it reads back as
    ``v`` and is no longer than ``repr``, else ``repr`` (``2000.0000001``)."""
    s, r = f"{v:g}", repr(float(v))
    return s if float(s) == v and len(s) <= len(r) else r


def _with_unit(text: str, unit: str) -> str:
    return f"{text} {unit}" if unit else text


def check_plausible(values: Mapping[str, float], owner: str = "parameters") -> None:
    """Raise ``ValueError`` unless every value lies in its field's plausible range.

    The message names the owner, the field, the value, the range with its unit and what
    the range is of, e.g. ``"seed000_halfcar_mr: M = 1e-06 kg is outside the plausible
    range [100, 10000] kg of a body mass (...)"``.  A name that is not in
    :data:`PLAUSIBLE_RANGES` and a value that is not a finite real number also raise
    ``ValueError``.
    """
    check_known_keys(owner, values, PLAUSIBLE_RANGES)
    for name, value in values.items():
        v = check_finite(owner, name, value)
        r = PLAUSIBLE_RANGES[name]
        if not r.low <= v <= r.high:
            raise ValueError(
                f"{owner}: {_with_unit(f'{name} = {_num(v)}', r.unit)} is outside the "
                f"plausible range {_with_unit(f'[{_num(r.low)}, {_num(r.high)}]', r.unit)}"
                f" of {r.reason}")


__all__ = ["PLAUSIBLE_RANGES", "PlausibleRange", "check_plausible"]
