"""Physics layer: plain, tested math (no gymnasium import here)."""

from .actuators import (
    DCMotorBallScrew,
    DCMotorParams,
    IdealForce,
    IdealForceParams,
    MRDamper,
    MRDamperParams,
    SharpActuator,
    SharpParams,
    make_actuator,
)
from .discretize import discretize, simulate, zoh
from .model import (
    G_ACC,
    LinearModel,
    Mechanics,
    build_linear_model,
    mechanics,
    second_order_matrices,
    static_equilibrium,
)
from .parameter_sets import PARAMETER_SETS, ParameterSet, get_parameter_set
from .params import FullCarParams, HalfCarParams, QuarterCarParams
from .plausibility import PLAUSIBLE_RANGES, check_plausible
from .uncertainty import UncertainParameter, UncertaintySet

__all__ = [
    "G_ACC", "PARAMETER_SETS", "PLAUSIBLE_RANGES", "DCMotorBallScrew", "DCMotorParams",
    "FullCarParams", "HalfCarParams", "IdealForce", "IdealForceParams", "LinearModel",
    "MRDamper", "MRDamperParams", "Mechanics", "ParameterSet", "QuarterCarParams",
    "SharpActuator", "SharpParams", "UncertainParameter", "UncertaintySet",
    "build_linear_model", "check_plausible", "discretize", "get_parameter_set",
    "make_actuator", "mechanics", "second_order_matrices", "simulate",
    "static_equilibrium", "zoh",
]
