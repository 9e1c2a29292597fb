"""Named parameter sets from the seed papers, each with its uncertainty description.

==============================  ============================================================
name                            contents
==============================  ============================================================
``seed000_halfcar_mr``          seed 000 half car with two MR dampers, Section 2.2;
                                ``M in [600, 800]``, ``I in [1100, 1300]``,
                                ``tau in [0.018, 0.022]`` (8 corners), nominal
                                ``M0 = 800, I0 = 1275, tau0 = 0.02`` (Section 4.1)
``seed001_quarter_motor``       seed 001 quarter car with DC-motor ball screw, Table 1;
                                ``d_mb = d_ks = d_cf = d_Phi = 0.2``, ``d_kt = 0.1``
                                (Section 2.2), ``K_mc`` +-10 %, ``T_mc`` +-20 % (Section 2.3)
``seed002_quarter_sharp``       seed 002 Example 1 quarter car, Sharp actuator (Section III-A)
``seed002_fullcar_sharp``       seed 002 Section VI full car, four Sharp actuators
``seed002_halfcar_sharp``       its bounce/pitch half car (Table III, Section VI-A)
``quarter_mr``                  project: the front corner of the seed 000 car, one MR damper
``fullcar_mr``                  project: two seed 000 half cars side by side, four MR dampers
==============================  ============================================================

Seed 002 gives nominal values only; its uncertainty boxes here are a **project
choice** (body mass and inertias +-20 %, for payload), marked as such in ``source``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np

from .actuators import (
    SEED001_MOTOR,
    Actuator,
    DCMotorBallScrew,
    MRDamper,
    MRDamperParams,
    SharpActuator,
    SharpParams,
)
from .decoupling import bounce_pitch_half_car
from .model import LinearModel, build_linear_model
from .params import FullCarParams, HalfCarParams, PlantParams, QuarterCarParams, _Params
from .plausibility import check_plausible
from .uncertainty import UncertainParameter, UncertaintySet

if TYPE_CHECKING:
    import control


@dataclass(frozen=True, eq=False)
class ParameterSet:
    """Nominal plant + actuator, the uncertainty box over their fields, and metadata.

    Parameter values are addressed by field name; plant and actuator field names are
    disjoint, so ``{"M": 600, "tau": 0.018}`` is unambiguous.
    """

    name: str
    description: str
    plant: QuarterCarParams | HalfCarParams | FullCarParams
    actuator: Actuator
    actuator_params: _Params
    uncertainty: UncertaintySet = UncertaintySet()  # noqa: RUF009 (frozen, immutable)
    working_space: float | None = None  #: strut travel limit +- [m], where the seed gives one
    source: str = ""
    notes: tuple[str, ...] = ()
    extras: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self):
        self.actuator.check_params(self.actuator_params)
        pf = {f.name for f in fields(self.plant)}
        af = {f.name for f in fields(self.actuator_params)}
        if pf & af:
            raise ValueError(f"{self.name}: plant and actuator share field names {pf & af}")
        unknown = set(self.uncertainty.names) - pf - af
        if unknown:
            raise ValueError(f"{self.name}: uncertain names {sorted(unknown)} are not fields")
        object.__setattr__(self, "_pnames", frozenset(pf))
        object.__setattr__(self, "_anames", frozenset(af))
        nominal = self.values()
        for p in self.uncertainty.parameters:
            if not math.isclose(p.nominal, nominal[p.name], rel_tol=1e-12):
                raise ValueError(f"{self.name}: uncertainty nominal of {p.name} ({p.nominal})"
                                 f" differs from the parameter value ({nominal[p.name]})")

    @property
    def field_names(self) -> tuple[str, ...]:
        """The plant's field names, then the actuator parameters' ones."""
        return tuple(f.name for f in fields(self.plant)) + tuple(
            f.name for f in fields(self.actuator_params))

    def values(self) -> dict[str, float]:
        """All nominal parameter values by field name."""
        return {**self.plant.as_dict(), **self.actuator_params.as_dict()}

    def _unknown_names(self, values: Mapping[str, float]):
        """Raise ``ValueError`` listing the names in ``values`` that are not fields."""
        pn, an = self._pnames, self._anames
        unknown = sorted(k for k in values if k not in pn and k not in an)
        if unknown:
            raise ValueError(f"{self.name}: unknown parameter name(s) {unknown}; "
                             f"valid names are {sorted(pn | an)}")

    def params(self, values: Mapping[str, float] | None = None) -> tuple[PlantParams, _Params]:
        """``(plant_params, actuator_params)`` with ``values`` overriding the nominal ones.

        Unknown names and non-physical values raise ``ValueError``.  Only what the
        dataclasses require is checked (a positive mass, ...); :meth:`check_plausible`
        checks values against the plausible ranges of real vehicles.
        """
        if not values:
            return self.plant, self.actuator_params
        pn, an = self._pnames, self._anames
        pv, av = {}, {}
        for k, v in values.items():
            if k in pn:
                pv[k] = v
            elif k in an:
                av[k] = v
            else:
                self._unknown_names(values)
        # construct anew (not dataclasses.replace: it introspects fields on every call);
        # __post_init__ validates every value
        plant = type(self.plant)(**{**self.plant.__dict__, **pv}) if pv else self.plant
        act = (type(self.actuator_params)(**{**self.actuator_params.__dict__, **av})
               if av else self.actuator_params)
        return plant, act

    def check_plausible(self, values: Mapping[str, float] | None = None) -> None:
        """Raise ``ValueError`` unless ``values`` lie in the plausible ranges of
        :mod:`~suspension_env.physics.plausibility` (the message names the set, the
        field, the value and the range with its unit).

        Names that are not fields of this set raise as in :meth:`params`.  With
        ``values=None`` the whole set is checked: its nominal values and both bounds of
        every uncertain parameter (so that every draw is plausible too).  It is meant
        for the environments, on pinned values; the dataclasses themselves do not
        enforce it (the physics layer may study extreme values).
        """
        if values is None:
            check_plausible(self.values(), self.name)
            for p in self.uncertainty.parameters:
                for bound in ("low", "high"):
                    check_plausible({p.name: getattr(p, bound)},
                                    f"{self.name} (uncertainty {bound} bound)")
            return
        self._unknown_names(values)
        check_plausible(values, self.name)

    def linear_model(self, values: Mapping[str, float] | None = None) -> LinearModel:
        """Continuous-time plant + actuator model (:func:`build_linear_model`) for the
        given parameter values (overriding the nominal ones, as in :meth:`params`)."""
        plant, act = self.params(values)
        return build_linear_model(plant, self.actuator, act, name=self.name)

    def statespace(self, values: Mapping[str, float] | None = None) -> control.StateSpace:
        """``control.StateSpace`` of plant + actuator for the given parameter values."""
        return self.linear_model(values).to_statespace()

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        """One draw of the uncertain parameters from ``rng`` (:meth:`UncertaintySet.sample`)."""
        return self.uncertainty.sample(rng)

    def corners(self) -> list[dict[str, float]]:
        """The ``2**k`` vertices of the uncertainty box (:meth:`UncertaintySet.corners`)."""
        return self.uncertainty.corners()


# ------------------------------------------------------------------ seed 000 (QFT half car)

SEED000_HALFCAR = HalfCarParams(M=800.0, I=1275.0, lf=1.0, lr=1.4, mu_f=45.0, mu_r=40.0,
                                k_f=24000.0, k_r=20000.0, c_f=600.0, c_r=600.0,
                                kt_f=240000.0, kt_r=200000.0, ct_f=1000.0, ct_r=900.0)
_S0 = "seed 000, Section 2.2 (ranges), Section 4.1 (nominal)"
#: seed 000's MR damper (tau nominal; f_max, c_min, c_max project choices) and its
#: uncertain time constant, shared by the MR sets derived from seed 000
SEED000_MR_DAMPER = MRDamperParams(tau=0.02, f_max=3000.0, c_min=0.0, c_max=9000.0)
_SEED000_TAU = UncertainParameter("tau", 0.02, 0.018, 0.022, source=_S0)

SEED000 = ParameterSet(
    name="seed000_halfcar_mr",
    description="Half car with two MR dampers, uncertain body mass, pitch inertia and "
                "damper time constant (Jeyasenthil et al. 2021)",
    plant=SEED000_HALFCAR, actuator=MRDamper(),
    actuator_params=SEED000_MR_DAMPER,
    uncertainty=UncertaintySet((
        UncertainParameter("M", 800.0, 600.0, 800.0, source=_S0),
        UncertainParameter("I", 1275.0, 1100.0, 1300.0, source=_S0),
        _SEED000_TAU,
    )),
    working_space=0.08,
    source="seed 000 (Jeyasenthil, Yoon, Choi, Kim, IJRNC 2021), Section 2.2",
    notes=(
        "b1 = 1 m (front) and b2 = 1.4 m (rear) are CG-to-axle distances; front is "
        "z + lf*pitch as in (A1), not Eq. (7)'s z_c - b1*phi.",
        "Eq. (3) and (A1) pitch rows carry sign typos; the model is derived from moment "
        "balance instead (see docs/physics.md).",
        "One damper time constant for both corners (the 8 plant cases are the corners of "
        "the (M, I, tau) box).",
        "f_max = 3 kN and c_max = 9 kN s/m are not in the seed: project choice, sized on "
        "the skyhook gain C_sky = 9000 N s/m of Section 5.",
        "working space 0.08 m from Section 5.1 ('<= 0.08 m^3' in print).",
    ),
    extras={"C_sky": 9000.0, "bump": {"height": 0.03, "length": 0.8, "speed": 0.833}},
)

# ------------------------------------------------------------- seed 001 (mu synthesis motor)

SEED001_QUARTER = QuarterCarParams(ms=255.5, mu=24.5, ks=33984.0, cs=200.0, kt=206450.0)
_S1 = "seed 001, Section 2.2, Eq. (9)"
_S1m = "seed 001, Section 2.3"

SEED001 = ParameterSet(
    name="seed001_quarter_motor",
    description="Quarter car with a DC-motor ball-screw active actuator and five "
                "parametric plus two motor uncertainties (Zhang, Zhang, Yu)",
    plant=SEED001_QUARTER, actuator=DCMotorBallScrew(back_emf=True),
    actuator_params=SEED001_MOTOR,
    uncertainty=UncertaintySet((
        UncertainParameter.relative("ms", 255.5, 0.2, source=_S1),
        UncertainParameter.relative("ks", 33984.0, 0.2, source=_S1),
        UncertainParameter.relative("kt", 206450.0, 0.1, source=_S1),
        UncertainParameter.relative("cs", 200.0, 0.2, source=_S1),
        UncertainParameter.relative("Phi", SEED001_MOTOR.Phi, 0.2, source=_S1),
        UncertainParameter.relative("K_mc", SEED001_MOTOR.K_mc, 0.1, source=_S1m),
        UncertainParameter.relative("T_mc", SEED001_MOTOR.T_mc, 0.2, source=_S1m),
    )),
    working_space=0.053,
    source="seed 001 (Zhang, Zhang, Yu), Table 1, Sections 2.2-2.3 and 4.2",
    notes=(
        "cs is the actuator's equivalent damping C_f = 200 N s/m; the passive reference "
        "car replaces it with C_p = 2083 N s/m and has no motor (extras['passive_plant']).",
        "I_d = 4 pi^2 (J_r + J_n)/P_l^2 = 2.4674 kg and Phi = 2 pi K_T/P_l = 47.69 N/A are "
        "computed from Table 1 (J in kg cm^2 converted to kg m^2).",
        "The motor's unmodelled dynamics are the multiplicative weight W_m of Eq. (33)-(34), "
        "kept in extras for the robust designs; the plant itself is the nominal lag.",
        "v_max = 48 V is not in the seed (project choice).",
    ),
    extras={
        "passive_plant": SEED001_QUARTER.replace(cs=2083.0),
        "C_p": 2083.0,
        "W_m": ((0.381, 36.6466), (1.0, 359.4713)),  # (num, den), Section 2.3
        "road_class": "C", "speed": 20.0,
        "sws_rms_limit": 0.0177,
    },
)

# --------------------------------------------------------------------- seed 002 (Smith & Wang)

_S2c = "project choice (seed 002 gives nominal values only): +-20 % payload"

SEED002_QUARTER = QuarterCarParams(ms=250.0, mu=35.0, ks=12000.0, cs=4000.0, kt=150000.0)
SEED002_QC = ParameterSet(
    name="seed002_quarter_sharp",
    description="Seed 002 Example 1 quarter car with a Sharp series actuator",
    plant=SEED002_QUARTER, actuator=SharpActuator(),
    actuator_params=SharpParams(wn=100.0, delta=0.7071, e_max=0.1),
    uncertainty=UncertaintySet((UncertainParameter.relative("ms", 250.0, 0.2, source=_S2c),)),
    source="seed 002 (Smith and Wang, IEEE TCST 2002), Section III-A, Example 1",
    notes=("e_max = 0.1 m is not in the seed (project choice).",),
)

SEED002_FULLCAR = FullCarParams(M=1600.0, I_pitch=1000.0, I_roll=450.0, lf=1.15, lr=1.35,
                                tf=0.75, tr=0.75, mu_f=50.0, mu_r=50.0, k_f=20000.0,
                                k_r=20000.0, c_f=5000.0, c_r=5000.0, kt_f=250000.0,
                                kt_r=250000.0)
SEED002_FC = ParameterSet(
    name="seed002_fullcar_sharp",
    description="Seed 002 Section VI full car (sports car) with four Sharp actuators",
    plant=SEED002_FULLCAR, actuator=SharpActuator(),
    actuator_params=SharpParams(wn=100.0, delta=0.707, e_max=0.1),
    uncertainty=UncertaintySet((
        UncertainParameter.relative("M", 1600.0, 0.2, source=_S2c),
        UncertainParameter.relative("I_pitch", 1000.0, 0.2, source=_S2c),
        UncertainParameter.relative("I_roll", 450.0, 0.2, source=_S2c),
    )),
    source="seed 002, Section VI",
    notes=("seed 002 writes the front point z_s - l_f z_theta: z_theta = -pitch here, "
           "T_theta = -T_pitch; wheels 1..4 = FL, FR, RL, RR with z_phi = roll.",
           "delta = 0.707 as printed in Section VI (0.7071 in Section III).",),
)

SEED002_HALFCAR = bounce_pitch_half_car(SEED002_FULLCAR)
SEED002_HC = ParameterSet(
    name="seed002_halfcar_sharp",
    description="Bounce/pitch half car of the seed 002 full car (Table III)",
    plant=SEED002_HALFCAR, actuator=SharpActuator(),
    actuator_params=SharpParams(wn=100.0, delta=0.707, e_max=0.1),
    uncertainty=UncertaintySet((
        UncertainParameter.relative("M", 1600.0, 0.2, source=_S2c),
        UncertainParameter.relative("I", 1000.0, 0.2, source=_S2c),
    )),
    source="seed 002, Table III and Section VI-A",
    notes=("Axle quantities are doubled corner quantities (m1 = 2 m_f, k1 = 2 k_f, ...).",),
)

# ------------------------------------------------- MR sets derived from seed 000 (project)

_SQ = ("project choice: the front corner of the seed 000 car (static load share "
       "M lr / (lf + lr)), seed 000 ranges scaled alike")
_FRONT_SHARE = SEED000_HALFCAR.lr / SEED000_HALFCAR.wheelbase  # 1.4 / 2.4
_H = SEED000_HALFCAR
QUARTER_MR = QuarterCarParams(ms=_H.M * _FRONT_SHARE, mu=_H.mu_f, ks=_H.k_f, cs=_H.c_f,
                              kt=_H.kt_f, ct=_H.ct_f)
QUARTER_MR_SET = ParameterSet(
    name="quarter_mr",
    description="Quarter car with one MR damper: the front corner of the seed 000 half car",
    plant=QUARTER_MR, actuator=MRDamper(),
    actuator_params=SEED000_MR_DAMPER,
    uncertainty=UncertaintySet((
        UncertainParameter("ms", QUARTER_MR.ms, 600.0 * _FRONT_SHARE, 800.0 * _FRONT_SHARE,
                           source=_SQ),
        _SEED000_TAU,
    )),
    working_space=0.08,
    source="project choice derived from seed 000, Section 2.2",
    notes=("ms = M0 lr/(lf + lr) = 466.7 kg is the front axle's static share of seed 000's "
           "body; wheel, spring, damper and tire are seed 000's front values.",),
)

_SF = "project choice: two seed 000 half cars side by side"
FULLCAR_MR = FullCarParams(M=2 * _H.M, I_pitch=2 * _H.I, I_roll=450.0, lf=_H.lf, lr=_H.lr,
                           tf=0.75, tr=0.75, mu_f=_H.mu_f, mu_r=_H.mu_r, k_f=_H.k_f,
                           k_r=_H.k_r, c_f=_H.c_f, c_r=_H.c_r, kt_f=_H.kt_f, kt_r=_H.kt_r,
                           ct_f=_H.ct_f, ct_r=_H.ct_r)
FULLCAR_MR_SET = ParameterSet(
    name="fullcar_mr",
    description="Full car with four MR dampers: seed 000's half car as the left and right "
                "halves (the extension seed 000, Section 6, names as future work)",
    plant=FULLCAR_MR, actuator=MRDamper(),
    actuator_params=SEED000_MR_DAMPER,
    uncertainty=UncertaintySet((
        UncertainParameter("M", 1600.0, 1200.0, 1600.0, source=_SF),
        UncertainParameter("I_pitch", 2550.0, 2200.0, 2600.0, source=_SF),
        UncertainParameter("I_roll", 450.0, 380.0, 450.0,
                           source="project choice: seed 002's roll inertia for a 1600 kg "
                                  "body, lowered in proportion to the lighter loads"),
        _SEED000_TAU,
    )),
    working_space=0.08,
    source="project choice derived from seed 000 (corners, ranges) and seed 002 (track, "
           "roll inertia)",
    notes=("Each corner carries seed 000's front or rear wheel, spring, damper and tire; "
           "M and I_pitch are twice seed 000's, so Table III's bounce/pitch half car of this "
           "car is seed 000's half car with every parameter doubled (same dynamics).",
           "Half tracks tf = tr = 0.75 m and I_roll = 450 kg m^2 are seed 002's values; no "
           "anti-roll bars.",),
)

PARAMETER_SETS: dict[str, ParameterSet] = {
    p.name: p for p in (SEED000, SEED001, SEED002_QC, SEED002_FC, SEED002_HC, QUARTER_MR_SET,
                        FULLCAR_MR_SET)}


def get_parameter_set(name: str) -> ParameterSet:
    """Named parameter set; an unknown name raises ``ValueError`` listing the valid ones."""
    try:
        return PARAMETER_SETS[name]
    except KeyError:
        raise ValueError(f"unknown parameter set {name!r}; available: "
                         f"{sorted(PARAMETER_SETS)}") from None
