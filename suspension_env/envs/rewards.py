"""Reward: minus a weighted sum of named, non-negative terms (each reported in ``info``)."""

from __future__ import annotations

from dataclasses import dataclass, fields

from ..validation import replace_checked, validate_fields


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (all terms are dimensionless squares).

    ========== ==============================================================
    term       definition (per control step)
    ========== ==============================================================
    comfort    ``(a_wk / 1 m/s^2)^2``: ISO 2631-1 Wk-weighted heave acceleration
    pitch      ``(pitch_acc / 1 rad/s^2)^2`` (half and full cars)
    roll       ``(roll_acc / 1 rad/s^2)^2`` (full cars)
    travel     ``sum_i (max(0, |defl_i| - ws) / ws)^2``: travel beyond the working space
    tire       ``sum_i (F_dyn,i / F_static,i)^2``: dynamic tyre load ratio squared
    effort     ``sum_i (Fa_i / Fa_max)^2``: actuator force relative to its bound
    deflection ``sum_i (defl_i / ws)^2``: suspension travel inside the working space
    ========== ==============================================================

    ``deflection`` is 0 by default: on the passive and MR cars the strut's static length
    is fixed and the travel is a response to the road, charged where it matters by
    ``travel``.  An active actuator in series with the spring (the Sharp struts) can hold
    a static offset of the body for free under the other terms, and a policy drifts to
    one; a small ``deflection`` weight charges that offset (docs/agents.md).
    """

    comfort: float = 1.0
    pitch: float = 0.5
    roll: float = 0.5
    travel: float = 100.0
    tire: float = 1.0
    effort: float = 0.01
    deflection: float = 0.0

    def __post_init__(self):
        validate_fields(self, nonnegative=[f.name for f in fields(self)])

    def as_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_any(cls, weights) -> RewardWeights:
        if weights is None:
            return cls()
        if isinstance(weights, cls):
            return weights
        if isinstance(weights, dict):
            return replace_checked(cls(), **weights)
        raise ValueError(f"reward_weights must be a dict or RewardWeights, got {weights!r}")
