"""The environment family as a table of (plant, actuator, parameter set)."""

from __future__ import annotations

from dataclasses import dataclass

from ..physics.parameter_sets import ParameterSet, get_parameter_set


@dataclass(frozen=True)
class EnvSpec:
    """One registered environment id."""

    env_id: str
    parameter_set: str  #: name in :data:`~suspension_env.physics.PARAMETER_SETS`
    description: str
    road: str = "iso:C"
    speed: float = 20.0  #: [m/s]
    working_space: float = 0.08  #: strut travel limit +- [m] used when the set has none
    loads: bool = False  #: whether the paper behind it uses body load disturbances

    @property
    def pset(self) -> ParameterSet:
        """The parameter set named by :attr:`parameter_set` (nominal values, uncertainty
        box, plant and actuator)."""
        return get_parameter_set(self.parameter_set)


ENV_SPECS: dict[str, EnvSpec] = {s.env_id: s for s in (
    EnvSpec("QuarterCarMR-v0", "quarter_mr",
            "quarter car (front corner of seed 000's car) with one MR damper"),
    EnvSpec("QuarterCarMotor-v0", "seed001_quarter_motor",
            "seed 001 quarter car with DC-motor ball-screw actuator and its uncertainties"),
    EnvSpec("QuarterCarSharp-v0", "seed002_quarter_sharp",
            "seed 002 Example 1 quarter car with a Sharp series actuator", loads=True,
            working_space=0.1),
    EnvSpec("HalfCarMR-v0", "seed000_halfcar_mr",
            "seed 000 half car, two MR dampers, uncertain M, I, tau"),
    EnvSpec("HalfCarSharp-v0", "seed002_halfcar_sharp",
            "seed 002 bounce/pitch half car of the Section VI full car", loads=True,
            working_space=0.1),
    EnvSpec("FullCarSharp-v0", "seed002_fullcar_sharp",
            "seed 002 Section VI full car, four Sharp actuators", loads=True,
            working_space=0.1),
    EnvSpec("FullCarMR-v0", "fullcar_mr",
            "full car with four MR dampers (seed 000's half car on both sides)"),
)}
