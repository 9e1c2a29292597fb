"""Plant parameters as frozen, validated dataclasses (SI units throughout).

Sign convention for the whole package (see ``docs/conventions.md``):

* heave ``z`` [m] positive **up**; every vertical position is measured from the static
  equilibrium under gravity (so gravity does not appear in the linear models; see
  :func:`suspension_env.physics.model.static_equilibrium` for the absolute deflections);
* pitch [rad] positive **nose-up**: the front body point is ``z + lf * pitch``, the rear
  one ``z - lr * pitch`` (seed 000's appendix matrix (A1) uses this form);
* roll [rad] positive **left side up**: the left body point is ``z + t * roll``;
* wheel order front-left, front-right, rear-left, rear-right (half car: front, rear);
* strut deflection ``defl = body point - wheel`` (positive = extension), tire deflection
  ``tire = wheel - road`` (negative = tire compressed further);
* an actuator force ``Fa`` is positive when it pushes body and wheel apart (up on the
  body, down on the wheel).

Field names are unique within each class, so that a parameter set can pin any of them
by name (``{"M": 600, "I": 1100}``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TypeVar

from ..validation import replace_checked, validate_fields

_P = TypeVar("_P", bound="_Params")


class _Params:
    """Mixin: ``replace`` with name checking and ``as_dict``."""

    def replace(self: _P, **changes: float) -> _P:
        """Copy with some fields changed; unknown names raise ``ValueError``."""
        return replace_checked(self, **changes)

    def as_dict(self) -> dict[str, float]:
        """Every field by name."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class QuarterCarParams(_Params):
    """Two-mass quarter car: body ``ms`` on strut (``ks``, ``cs``) on wheel ``mu`` on tire
    (``kt``, optional ``ct``).

    Equations (deviation from static equilibrium, ``D = zs - zu``, ``Fa`` actuator)::

        ms zs'' = -ks D - cs D' + Fa + Fs
        mu zu'' =  ks D + cs D' - Fa + kt (zr - zu) + ct (zr' - zu')
    """

    ms: float  #: sprung (body) mass [kg]
    mu: float  #: unsprung (wheel) mass [kg]
    ks: float  #: suspension spring stiffness [N/m]
    cs: float  #: suspension (passive) damping [N s/m]
    kt: float  #: tire vertical stiffness [N/m]
    ct: float = 0.0  #: tire damping [N s/m]

    def __post_init__(self):
        validate_fields(self, positive=("ms", "mu", "ks", "kt"), nonnegative=("cs", "ct"))

    @property
    def body_mass(self) -> float:
        """The sprung (body) mass [kg], ``ms``."""
        return self.ms


@dataclass(frozen=True)
class HalfCarParams(_Params):
    """Pitch-plane half car: rigid body (heave, pitch) on a front and a rear corner.

    The centre of gravity is ``lf`` behind the front axle and ``lr`` ahead of the rear
    one (wheelbase ``lf + lr``).  Each corner has its own unsprung mass, strut spring and
    damper, tire spring and optional tire damper.
    """

    M: float  #: body mass [kg]
    I: float  #: body pitch moment of inertia about the CG [kg m^2]
    lf: float  #: CG to front axle [m]
    lr: float  #: CG to rear axle [m]
    mu_f: float  #: front unsprung mass [kg]
    mu_r: float  #: rear unsprung mass [kg]
    k_f: float  #: front suspension stiffness [N/m]
    k_r: float  #: rear suspension stiffness [N/m]
    c_f: float  #: front suspension damping [N s/m]
    c_r: float  #: rear suspension damping [N s/m]
    kt_f: float  #: front tire stiffness [N/m]
    kt_r: float  #: rear tire stiffness [N/m]
    ct_f: float = 0.0  #: front tire damping [N s/m]
    ct_r: float = 0.0  #: rear tire damping [N s/m]

    def __post_init__(self):
        validate_fields(self, positive=("M", "I", "lf", "lr", "mu_f", "mu_r", "k_f", "k_r",
                                        "kt_f", "kt_r"),
                        nonnegative=("c_f", "c_r", "ct_f", "ct_r"))

    @property
    def body_mass(self) -> float:
        """The sprung (body) mass [kg], ``M``."""
        return self.M

    @property
    def wheelbase(self) -> float:
        """Distance between the axles, ``lf + lr`` [m]."""
        return self.lf + self.lr


@dataclass(frozen=True)
class FullCarParams(_Params):
    """Seven-DOF full car: rigid body (heave, pitch, roll) on four corners.

    ``tf`` and ``tr`` are **half** track widths (CG plane to the wheel centre), as in
    seed 002 (``t_f = t_r = 0.75 m`` for a 1.5 m track).  Left and right corners of one
    axle share parameters (the car is left-right symmetric in its parameters; the
    geometry about the CG need not be symmetric front to rear).  Optional anti-roll bars
    are given by their roll stiffness ``k_arb_f``, ``k_arb_r`` [N m/rad] about the body's
    roll axis; a bar adds the force ``-/+ k_arb (D_left - D_right) / (2 t)^2`` at the
    left/right strut.
    """

    M: float  #: body mass [kg]
    I_pitch: float  #: pitch inertia about the CG [kg m^2]
    I_roll: float  #: roll inertia about the CG [kg m^2]
    lf: float  #: CG to front axle [m]
    lr: float  #: CG to rear axle [m]
    tf: float  #: front half track [m]
    tr: float  #: rear half track [m]
    mu_f: float  #: unsprung mass of each front wheel [kg]
    mu_r: float  #: unsprung mass of each rear wheel [kg]
    k_f: float  #: suspension stiffness of each front corner [N/m]
    k_r: float  #: suspension stiffness of each rear corner [N/m]
    c_f: float  #: suspension damping of each front corner [N s/m]
    c_r: float  #: suspension damping of each rear corner [N s/m]
    kt_f: float  #: tire stiffness, each front wheel [N/m]
    kt_r: float  #: tire stiffness, each rear wheel [N/m]
    ct_f: float = 0.0  #: tire damping, each front wheel [N s/m]
    ct_r: float = 0.0  #: tire damping, each rear wheel [N s/m]
    k_arb_f: float = 0.0  #: front anti-roll bar roll stiffness [N m/rad]
    k_arb_r: float = 0.0  #: rear anti-roll bar roll stiffness [N m/rad]

    def __post_init__(self):
        validate_fields(self, positive=("M", "I_pitch", "I_roll", "lf", "lr", "tf", "tr",
                                        "mu_f", "mu_r", "k_f", "k_r", "kt_f", "kt_r"),
                        nonnegative=("c_f", "c_r", "ct_f", "ct_r", "k_arb_f", "k_arb_r"))

    @property
    def body_mass(self) -> float:
        """The sprung (body) mass [kg], ``M``."""
        return self.M

    @property
    def wheelbase(self) -> float:
        """Distance between the axles, ``lf + lr`` [m]."""
        return self.lf + self.lr


PlantParams = QuarterCarParams | HalfCarParams | FullCarParams
