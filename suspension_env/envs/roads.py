"""Road specifications of the environments: ``"iso:C"``, ``"bump"``, ``"sine:<Hz>"``,
``"chirp"``, ``"step"``, ``"pothole"``, ``"flat"`` or a physics-layer road object.

Each episode builds a :class:`~suspension_env.physics.road.RoadInput` from the road's
own random stream.  ISO roads use the exactly discretised shaping filter
(:func:`~suspension_env.physics.road.shaping_filter_road`): generating a whole episode
costs a first-order recursion, which keeps ``reset()`` cheap; a full car's left and
right tracks get a constant coherence (``ISO_LR_COHERENCE``).  For an isotropic
coherence pass tracks from :func:`~suspension_env.physics.road.iso8608_tracks`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..physics.params import FullCarParams
from ..physics.road import (
    Chirp,
    Flat,
    Pothole,
    Profile,
    RoadInput,
    Sine,
    Step,
    iso8608_gd0,
    seed000_bump,
    shaping_filter_road,
)

#: constant left/right coherence of the envs' ISO roads (full cars); the isotropic
#: coherence of a 1.5 m track, averaged over the body-mode band 0.05-0.2 cycles/m, is ~0.5
ISO_LR_COHERENCE = 0.5
SINE_AMPLITUDE = 0.01  #: [m], seed 000 Eq. (30)
KINDS = ("iso:<A..H>", "bump", "sine:<Hz>", "chirp", "step", "pothole", "flat")


@dataclass(frozen=True)
class RoadSpec:
    """A parsed road specification (``kind`` plus its parameter)."""

    kind: str
    road_class: str | None = None
    frequency: float | None = None
    profile: object = None

    @property
    def label(self) -> str:
        if self.kind == "iso":
            return f"iso:{self.road_class}"
        if self.kind == "sine":
            return f"sine:{self.frequency:g}"
        return self.kind


def parse_road(road) -> RoadSpec:
    """Validate a road argument; raises ``ValueError`` naming what was wrong."""
    if isinstance(road, RoadSpec):
        return road
    if isinstance(road, Profile) or (isinstance(road, Sequence) and not isinstance(road, str)
                                     and road and all(isinstance(r, Profile) for r in road)):
        return RoadSpec("profile", profile=road)
    if isinstance(road, RoadInput):
        return RoadSpec("input", profile=road)
    if not isinstance(road, str):
        raise ValueError(f"road must be one of {KINDS} or a road Profile / RoadInput, got "
                         f"{road!r}")
    kind, _, arg = road.partition(":")
    if kind == "iso":
        iso8608_gd0(arg)  # raises for an unknown class
        return RoadSpec("iso", road_class=arg.upper())
    if kind == "sine":
        try:
            f = float(arg)
        except ValueError:
            f = float("nan")
        if not math.isfinite(f) or f <= 0:
            raise ValueError(f"road 'sine:<Hz>' needs a positive frequency in Hz, got {road!r}")
        return RoadSpec("sine", frequency=f)
    if kind in ("bump", "chirp", "step", "pothole", "flat") and not arg:
        return RoadSpec(kind)
    raise ValueError(f"unknown road {road!r}; valid roads are {KINDS} or a road Profile")


def make_road(spec: RoadSpec, plant, speed: float, duration: float, dx: float,
              rng: np.random.Generator) -> RoadInput:
    """The episode's road under each wheel (front axle at ``x = 0`` when it starts)."""
    if spec.kind == "input":
        return spec.profile
    if spec.kind == "profile":
        return RoadInput.for_plant(plant, spec.profile)
    if spec.kind == "iso":
        back = getattr(plant, "wheelbase", 0.0)
        n_tracks = 2 if isinstance(plant, FullCarParams) else 1
        tracks = shaping_filter_road(rng, speed * duration + back + 10.0, dx, spec.road_class,
                                     tracks=n_tracks, coherence=ISO_LR_COHERENCE)
        # the tables start at x = 0; shift them so they cover [-back, ...] under the rear
        shifted = [_Shifted(t, -back) for t in tracks]
        return RoadInput.for_plant(plant, shifted)
    if spec.kind == "bump":
        profile: Profile = seed000_bump(speed)
    elif spec.kind == "sine":
        profile = Sine.at_frequency(SINE_AMPLITUDE, spec.frequency, speed)
    elif spec.kind == "chirp":
        profile = Chirp(SINE_AMPLITUDE, 0.5, 20.0, max(duration - 1.0, 1.0), speed,
                        start=0.5 * speed)
    elif spec.kind == "step":
        profile = Step(0.02, start=0.5 * speed)
    elif spec.kind == "pothole":
        profile = Pothole(0.05, 0.5, start=1.0 * speed)
    else:
        profile = Flat()
    return RoadInput.for_plant(plant, profile)


@dataclass(frozen=True, eq=False)
class _Shifted(Profile):
    """A profile moved by ``offset`` metres: ``z(x) = base(x - offset)``."""

    base: Profile
    offset: float

    def height(self, x):
        return self.base.height(np.asarray(x, dtype=float) - self.offset)

    def slope(self, x):
        return self.base.slope(np.asarray(x, dtype=float) - self.offset)
