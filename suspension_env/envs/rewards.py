"""The task's reward and episode summary: named terms and metrics, each defined once.

The reward is minus a weighted sum of named, non-negative, dimensionless terms
(:data:`TERMS`, weights :class:`RewardWeights`), each reported in
``info["reward_terms"]``; the episode summary ``info["episode_metrics"]`` is the list
:data:`METRICS`.  Everything else is generated from these two tables: the compiled
kernel's slots (:mod:`~suspension_env.envs.layout`), the names in ``info``, the vector
env's infos.  The per-step values are computed in the compiled step
(:func:`suspension_env.envs._kernels._task_step`, one block per term and metric):
compiled code is one module because numba's cache tracks only the source file of the
function it compiles, and a callee in another file could go stale in the cache.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields

import numpy as np

from ..physics.road import iso8608_gd0
from ..validation import replace_checked, validate_fields


@dataclass(frozen=True)
class Term:
    """One reward term: its name (a field of :class:`RewardWeights`), its definition,
    and the body degree of freedom it needs (``None``: every car has it)."""

    name: str
    definition: str
    needs: str | None = None


#: the reward terms, in ``info["reward_terms"]`` order (a car without ``needs`` skips it)
TERMS = (
    Term("comfort", "(a_wk / 1 m/s^2)^2: ISO 2631-1 Wk-weighted heave acceleration"),
    Term("travel", "sum_i (max(0, |defl_i| - ws) / ws)^2: travel beyond the working space"),
    Term("tire", "sum_i (F_dyn,i / F_static,i)^2: dynamic tire load ratio squared"),
    Term("effort", "sum_i (Fa_i / Fa_max)^2: actuator force relative to its scale"),
    Term("deflection", "sum_i (defl_i / ws)^2: suspension travel inside the working space"),
    Term("power", "sum_i |Fa_i defl_vel_i| / (Fa_max x 1 m/s): actuator power at the strut"),
    Term("pitch", "(pitch_acc / 1 rad/s^2)^2", needs="pitch"),
    Term("roll", "(roll_acc / 1 rad/s^2)^2", needs="roll"),
)


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (:data:`TERMS`; all terms are dimensionless).

    ========== ==============================================================
    term       definition (per control step)
    ========== ==============================================================
    comfort    ``(a_wk / 1 m/s^2)^2``: ISO 2631-1 Wk-weighted heave acceleration
    pitch      ``(pitch_acc / 1 rad/s^2)^2`` (half and full cars)
    roll       ``(roll_acc / 1 rad/s^2)^2`` (full cars)
    travel     ``sum_i (max(0, |defl_i| - ws) / ws)^2``: travel beyond the working space
    tire       ``sum_i (F_dyn,i / F_static,i)^2``: dynamic tire load ratio squared
    effort     ``sum_i (Fa_i / Fa_max)^2``: actuator force relative to its bound
    deflection ``sum_i (defl_i / ws)^2``: suspension travel inside the working space
    power      ``sum_i |Fa_i defl_vel_i| / (Fa_max 1 m/s)``: actuator power at the strut
    ========== ==============================================================

    ``deflection`` is 0 by default: on the passive and MR cars the strut's static length
    is fixed and the travel is a response to the road, charged where it matters by
    ``travel``.  An active actuator in series with the spring (the Sharp struts) can hold
    a static offset of the body for free under the other terms, and a policy drifts to
    one; a small ``deflection`` weight charges that offset (docs/agents.md).  ``power``
    is 0 by default (the force is charged by ``effort``); a weight on it charges the
    mechanical power the actuator exchanges with the strut (for an MR damper the power
    it dissipates).
    """

    comfort: float = 1.0
    pitch: float = 0.5
    roll: float = 0.5
    travel: float = 100.0
    tire: float = 1.0
    effort: float = 0.01
    deflection: float = 0.0
    power: float = 0.0

    def __post_init__(self):
        validate_fields(self, nonnegative=[f.name for f in fields(self)])

    def as_dict(self) -> dict[str, float]:
        """The weights by term name, in field order."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_any(cls, weights: RewardWeights | Mapping[str, float] | None) -> RewardWeights:
        """``weights`` as a ``RewardWeights``: itself, a dict of fields (the rest at their
        defaults, checked), or ``None`` for the defaults; anything else is a
        ``ValueError``."""
        if weights is None:
            return cls()
        if isinstance(weights, cls):
            return weights
        if isinstance(weights, Mapping):
            return replace_checked(cls(), **weights)
        raise ValueError(f"reward_weights must be a dict or RewardWeights, got {weights!r}")


@dataclass(frozen=True)
class Metric:
    """One entry of the episode summary: the running sum the compiled step keeps for it
    and how the sum becomes the value (``summary``): ``"rms"`` ``sqrt(sum v^2 / N)``,
    ``"mean"`` ``sum v / N``, ``"peak"`` ``max |v|``, ``"fraction"`` ``(steps with the
    condition) / N``, ``"vdv"`` ``(sum v^4 dt)^(1/4)`` (ISO 2631-1 Eq. (5)); per corner
    (an array, wheel order) or one value; ``needs`` as for :class:`Term`."""

    name: str
    summary: str
    per_corner: bool
    unit: str
    definition: str
    needs: str | None = None


#: the episode summary ``info["episode_metrics"]`` (as the physics layer's metrics
#: define them, on the control-rate samples: ``suspension_env.physics.metrics``)
METRICS = (
    Metric("a_w", "rms", False, "m/s^2", "Wk-weighted heave acceleration, ISO 2631-1 Eq. (1)"),
    Metric("vdv", "vdv", False, "m/s^1.75", "vibration dose value of a_wk, ISO 2631-1 Eq. (5)"),
    Metric("pitch_acc_rms", "rms", False, "rad/s^2", "pitch acceleration", needs="pitch"),
    Metric("roll_acc_rms", "rms", False, "rad/s^2", "roll acceleration", needs="roll"),
    Metric("travel_rms", "rms", True, "m", "strut deflection"),
    Metric("travel_peak", "peak", True, "m", "largest |strut deflection|"),
    Metric("working_space_exceed_fraction", "fraction", True, "1",
           "share of steps with |defl| beyond the working space"),
    Metric("dynamic_tire_load_ratio", "rms", True, "1", "dynamic over static tire load"),
    Metric("actuator_force_rms", "rms", True, "N", "actuator force Fa"),
    Metric("actuator_force_peak", "peak", True, "N", "largest |actuator force Fa|"),
    Metric("actuator_power_mean", "mean", True, "W", "|Fa defl_vel|, the power at the strut"),
)
SUMMARIES = ("rms", "mean", "peak", "fraction", "vdv")


def present(items: Sequence[Term | Metric], body_dofs: Sequence[str]) -> tuple:
    """The terms or metrics a car with body ``body_dofs`` has (in table order)."""
    return tuple(t for t in items if t.needs is None or t.needs in body_dofs)


def episode_metrics(acc: np.ndarray, layout: tuple[int, ...], metrics: Sequence[Metric],
                    control_dt: float) -> dict:
    """The episode summary from the running sums ``acc`` (slots ``layout.a_<name>``,
    ``layout.a_steps`` of a :data:`~suspension_env.envs.layout.KernelLayout`, the named
    tuple of offsets): each of ``metrics`` by its ``summary``; plus ``steps`` and
    ``seconds`` [s] (``control_dt`` [s])."""
    steps = max(acc[layout.a_steps], 1.0)
    n = layout.n
    out = {"steps": int(acc[layout.a_steps]), "seconds": acc[layout.a_steps] * control_dt}
    for m in metrics:
        j = getattr(layout, f"a_{m.name}")
        s = acc[j:j + n] if m.per_corner else acc[j]
        if m.summary == "rms":
            v = np.sqrt(s / steps) if m.per_corner else math.sqrt(s / steps)
        elif m.summary in ("mean", "fraction"):
            v = s / steps
        elif m.summary == "peak":
            v = s.copy() if m.per_corner else s
        else:  # vdv
            v = (s * control_dt) ** 0.25
        out[m.name] = v
    return out


#: how a reward may be scaled per episode (``EnvConfig.reward_scaling``)
REWARD_SCALINGS = ("none", "road")
#: the excitation ``reward_scaling="road"`` refers an episode's to: ISO class C at 20 m/s
REFERENCE_ROAD_CLASS, REFERENCE_SPEED = "C", 20.0


def road_excitation(road_class: str | None, speed: float) -> float:
    """An episode's road excitation relative to ISO 8608 class C at 20 m/s,
    ``Gd(n0) V / (Gd_C(n0) 20 m/s)``; 1 for a road that is no ISO class or at standing
    still (an ISO road is flat then).

    Why: ISO 8608's profiles have ``Gd(n) = Gd(n0) (n / n0)^-2``, so the road's vertical
    velocity under a wheel at speed ``V`` has the flat temporal spectrum
    ``(2 pi n0)^2 Gd(n0) V``; the variance of every response of a linear car to it, and so
    every quadratic reward term, is proportional to ``Gd(n0) V``.  From class A at 5 m/s
    to class D at 35 m/s that is a factor of 448.  Dividing an episode's reward by it
    gives every condition the same weight in a policy's training, instead of the roughest
    roads' outweighing the rest."""
    if road_class is None or speed == 0:
        return 1.0
    return (iso8608_gd0(road_class) / iso8608_gd0(REFERENCE_ROAD_CLASS)
            * float(speed) / REFERENCE_SPEED)

