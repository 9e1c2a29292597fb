"""Observation presets and the physical scales that bring each signal to order 1."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from .roads import ISO_CLASSES

#: (pattern, scale, unit) -- first match wins; ``{ws}`` is the working space [m] and the
#: actuator scales come from the actuator's command bound
SCALES = (
    (r"z_acc(_wk)?$", 5.0, "m/s^2"),
    (r"(pitch|roll)_acc$", 5.0, "rad/s^2"),
    (r"zs\d+_acc$", 5.0, "m/s^2"),
    (r"zu\d+_acc$", 50.0, "m/s^2"),
    (r"(z|zs\d+|defl\d+)_vel$", 0.5, "m/s"),
    (r"(pitch|roll)_vel$", 0.5, "rad/s"),
    (r"zu\d+_vel(_shifted)?$", 1.0, "m/s"),
    (r"defl\d+$", "ws", "m"),
    (r"tire\d+$", 0.01, "m"),
    (r"tire_force\d+$", 2000.0, "N"),
    (r"(z|zs\d+|zu\d+)$", 0.05, "m"),
    (r"(pitch|roll)$", 0.05, "rad"),
    (r"(Fa|F)\d+$", "force", "N"),
    (r"i\d+$", "current", "A"),
    (r"e\d+$", "extension", "m"),
    (r"e\d+_vel$", "extension_rate", "m/s"),
    (r"preview_[lr]?\d+$", 0.05, "m"),
)

PRESETS = ("sensors", "full_state")


@dataclass(frozen=True)
class EpisodeSignal:
    """A signal constant over an episode (drawn or set at reset), observable like the
    model's outputs: its scale and unit, and its value read from the car
    (:class:`~suspension_env.envs.car.CarSimulation`) when the episode starts."""

    scale: float
    unit: str
    definition: str
    value: Callable[[object], float]


def road_class_number(road_label: str) -> float:
    """ISO 8608 class of a road label as a number: ``"iso:A"`` 0 ... ``"iso:H"`` 7; -1
    for a road that is not an ISO class."""
    kind, _, cls = road_label.partition(":")
    return float(ISO_CLASSES.index(cls)) if kind == "iso" and cls in ISO_CLASSES else -1.0


#: the episode signals by name (observation names, like the model's outputs)
EPISODE_SIGNALS = {
    "speed": EpisodeSignal(20.0, "m/s", "forward speed of the episode",
                           lambda car: car.speed),
    "road_class": EpisodeSignal(4.0, "1", "ISO 8608 class of the episode's road, A = 0 .. "
                                "H = 7 (-1: not an ISO road)",
                                lambda car: road_class_number(car.road_label)),
}


def preset_signals(preset: str, outputs: tuple[str, ...], states: tuple[str, ...],
                   body_dofs: tuple[str, ...], n: int) -> list[str]:
    """Signal names of a preset.

    ``"sensors"``: what a car measures or estimates: body accelerations (an IMU), the
    vertical velocity of the body above each corner (integrated accelerometers, as
    skyhook needs), strut deflections (potentiometers) and their rates, and the
    actuator's own state (MR force, motor current, Sharp extension).
    ``"full_state"``: exactly the states of the linear model, in its order (so a
    full-state controller designed on ``linear_model()`` applies directly; with tire
    damping the wheel velocity states are the shifted ``zu<i>_vel_shifted``, see
    ``suspension_env.physics.model``).
    """
    if preset == "full_state":
        return list(states)
    if preset != "sensors":
        raise ValueError(f"unknown observation preset {preset!r}; valid presets are {PRESETS}"
                         " or a list of signal names")
    actuator_states = states[2 * (len(body_dofs) + n):]
    sig = [f"{d}_acc" for d in body_dofs]
    sig += [f"zs{i + 1}_vel" for i in range(n)]
    sig += [f"defl{i + 1}" for i in range(n)] + [f"defl{i + 1}_vel" for i in range(n)]
    sig += [s for s in actuator_states if not s.endswith("_vel")]
    missing = [s for s in sig if s not in outputs]
    if missing:  # cannot happen for the registered plants; guards new ones
        raise ValueError(f"preset {preset!r} needs signals {missing} the model lacks")
    return sig


def scale_of(name: str, ws: float, actuator_scales: dict[str, float]) -> float:
    """The physical scale observation ``name`` is divided by."""
    if name in EPISODE_SIGNALS:
        return EPISODE_SIGNALS[name].scale
    for pat, scale, _unit in SCALES:
        if re.match(pat, name):
            if scale == "ws":
                return ws
            if isinstance(scale, str):
                return actuator_scales[scale]
            return float(scale)
    raise ValueError(f"no observation scale for signal {name!r}")
