"""Road specifications of the environments: ``"iso:C"``, ``"bump"``, ``"sine:<Hz>"``,
``"chirp"``, ``"step"``, ``"pothole"``, ``"flat"`` or a physics-layer road object.

Each episode streams its road from the road's own random stream (:class:`RoadStream`).
ISO roads are the exactly discretised shaping filter (the Ornstein-Uhlenbeck process of
:func:`~suspension_env.physics.road.shaping_filter_road`) stepped in time, chunk by
chunk, which keeps ``reset()`` cheap; a full car's left and right tracks get a constant
coherence (``ISO_LR_COHERENCE``).  For an isotropic coherence pass tracks from
:func:`~suspension_env.physics.road.iso8608_tracks` as the road.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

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
    shaping_filter_step,
    wheel_layout,
)

#: constant left/right coherence of the envs' ISO roads (full cars); the isotropic
#: coherence of a 1.5 m track, averaged over the body-mode band 0.05-0.2 cycles/m, is ~0.5
ISO_LR_COHERENCE = 0.5
SINE_AMPLITUDE = 0.01  #: [m], seed 000 Eq. (30)
CHIRP_SECONDS = 9.0  #: sweep duration of ``"chirp"`` [s] (0.5 -> 20 Hz, log sweep)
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


def make_road(spec: RoadSpec, plant, speed: float) -> RoadInput:
    """The deterministic (or user-given) road under each wheel; ISO roads are streamed by
    :class:`RoadStream` instead."""
    if spec.kind == "input":
        return spec.profile
    if spec.kind == "profile":
        return RoadInput.for_plant(plant, spec.profile)
    if spec.kind == "bump":
        profile: Profile = seed000_bump(speed)
    elif spec.kind == "sine":
        profile = Sine.at_frequency(SINE_AMPLITUDE, spec.frequency, speed)
    elif spec.kind == "chirp":
        profile = Chirp(SINE_AMPLITUDE, 0.5, 20.0, CHIRP_SECONDS, speed, start=0.5 * speed)
    elif spec.kind == "step":
        profile = Step(0.02, start=0.5 * speed)
    elif spec.kind == "pothole":
        profile = Pothole(0.05, 0.5, start=1.0 * speed)
    elif spec.kind == "flat":
        profile = Flat()
    else:
        raise ValueError(f"make_road does not build {spec.kind!r} roads")
    return RoadInput.for_plant(plant, profile)


class RoadStream:
    """The episode's road under each wheel, sampled at the physics rate and generated in
    chunks as the car drives (so ``reset()`` only pays for the first chunk).

    ``rows(k0, k1)`` returns the input rows (the heights under the ``n_wheels`` wheels,
    then the body loads of ``load_channels``) and the road vertical velocities at physics
    steps ``k0 .. k1 - 1`` (time ``k dt``, front axle at ``x = V k dt``).  ISO roads are
    the exactly discretised shaping filter (Ornstein-Uhlenbeck) stepped in time,
    ``dx = V dt`` per sample; a wheel ``o`` metres behind the front axle reads the track
    ``o / dx`` samples back, interpolated linearly, and the track starts far enough
    behind the car to cover the rear wheels.  Road velocities of sampled tracks are the
    slopes of that linear interpolation.  Two tracks (a full car) are
    ``left = w1``, ``right = c w1 + sqrt(1 - c^2) w2`` of two independent OU processes.
    """

    FIRST_CHUNK, MAX_CHUNK = 32, 2048  #: chunks grow geometrically from the first one

    def __init__(self, spec: RoadSpec, plant, speed: float, dt: float,
                 rng: np.random.Generator, load=None, load_channels: tuple[str, ...] = ()):
        self.spec, self.speed, self.dt = spec, float(speed), float(dt)
        self.rng = rng
        self.load, self.load_channels = load, tuple(load_channels)
        self.wheel_track, self.offsets = wheel_layout(plant)
        self.nw = len(self.wheel_track)
        self._k_end = 0
        self._chunk = self.FIRST_CHUNK
        self._R = _Growing(self.nw + len(self.load_channels))
        self._vel = _Growing(self.nw)
        self.iso = spec.kind == "iso" and self.speed > 0
        if self.iso:
            gd0 = iso8608_gd0(spec.road_class)
            n00 = 0.011
            self._dx = self.speed * self.dt
            self._a, self._q, self._sigma = shaping_filter_step(gd0, n00, self._dx)
            self.n_tracks = 2 if max(self.wheel_track) > 0 else 1
            lag = np.asarray(self.offsets) / self._dx
            self._back = int(math.ceil(lag.max())) + 1  # track samples behind the car
            self._shift = np.floor(lag).astype(int)
            self._frac = lag - self._shift
            self._raw = _Growing(self.n_tracks)  # independent OU processes
            self._tracks = _Growing(self.n_tracks)  # left (and right) track
        else:
            if spec.kind == "iso":  # standing still on a random road: a flat one
                self.spec = spec = RoadSpec("flat")
            self._input = make_road(spec, plant, speed)

    def _extend_tracks(self, n_new: int):
        a, q = self._a, self._q
        xi = self.rng.standard_normal((n_new, self.n_tracks))
        out = np.empty((n_new, self.n_tracks))
        last = self._raw.data[-1] if len(self._raw) else None
        for i in range(self.n_tracks):
            z0 = self._sigma * xi[0, i] if last is None else a * last[i] + q * xi[0, i]
            out[0, i] = z0
            out[1:, i] = lfilter([q], [1.0, -a], xi[1:, i], zi=[a * z0])[0]
        self._raw.extend(out)
        if self.n_tracks == 2:  # right = c left + sqrt(1 - c^2) independent: same PSD
            c = ISO_LR_COHERENCE
            out = np.column_stack([out[:, 0], c * out[:, 0] + math.sqrt(1 - c * c) * out[:, 1]])
        self._tracks.extend(out)

    def _generate(self, k_end: int):
        k0, k1 = self._k_end, max(k_end, self._k_end + self._chunk)
        self._chunk = min(2 * self._chunk, self.MAX_CHUNK)
        k = np.arange(k0, k1)
        if self.iso:
            need = self._back + k1 + 1
            if len(self._tracks) < need:
                self._extend_tracks(need - len(self._tracks) + self._chunk)
            tracks = self._tracks.data
            h = np.empty((k.size, self.nw))
            v = np.empty((k.size, self.nw))
            for w, (tr, s, f) in enumerate(zip(self.wheel_track, self._shift, self._frac)):
                j = self._back + k - s  # track index at or just ahead of the wheel
                z1, z0 = tracks[j, tr], tracks[j - 1, tr]
                h[:, w] = z1 - f * (z1 - z0)
                v[:, w] = (z1 - z0) / self.dt  # slope of the linear interpolant
        else:
            x = self.speed * self.dt * k
            h = self._input.heights(x).T
            v = self._input.velocities(x, self.speed).T
        if self.load_channels:
            w = (self.load.evaluate(k * self.dt, self.load_channels).T if self.load is not None
                 else np.zeros((k.size, len(self.load_channels))))
            h = np.hstack([h, w])
        self._R.extend(h)
        self._vel.extend(v)
        self._k_end = k1

    def rows(self, k0: int, k1: int) -> tuple[np.ndarray, np.ndarray]:
        """Input rows ``[zr_1..zr_n, loads]`` and road velocities for steps ``k0..k1-1``."""
        if k1 > self._k_end:
            self._generate(k1)
        return self._R.data[k0:k1], self._vel.data[k0:k1]


class _Growing:
    """Rows appended in place with capacity doubling (amortised O(1) per row)."""

    def __init__(self, width: int):
        self._buf = np.empty((1024, width))
        self._n = 0

    def __len__(self):
        return self._n

    @property
    def data(self) -> np.ndarray:
        return self._buf[:self._n]

    def extend(self, rows: np.ndarray):
        m = rows.shape[0]
        if self._n + m > self._buf.shape[0]:
            new = np.empty((max(2 * self._buf.shape[0], self._n + m), self._buf.shape[1]))
            new[:self._n] = self._buf[:self._n]
            self._buf = new
        self._buf[self._n:self._n + m] = rows
        self._n += m
