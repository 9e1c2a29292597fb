"""Road profiles: ISO 8608 random roads and deterministic test profiles.

Every profile is a function of the distance travelled ``x`` [m] (``height(x)`` [m],
``slope(x)`` = dz/dx [-]); at a constant speed ``V`` [m/s] the time signal is
``z(t) = height(V t)`` and the road vertical velocity is ``V * slope``.
:class:`RoadInput` maps one or two tracks onto the wheels of a car, the rear wheels
seeing the same track ``wheelbase`` metres later (a delay of ``wheelbase / V``).

ISO 8608: displacement PSD ``Gd(n) = Gd(n0) (n / n0)^-w``, ``n0 = 0.1`` cycles/m,
``w = 2``, one-sided; class geometric means ``Gd(n0)`` A 16e-6 .. H 262144e-6 m^3
(class bounds are half and double the mean; several public generators use the upper
bounds by mistake).  In time at speed ``V``: ``Gd(f) = Gd(n = f / V) / V``.

All randomness comes from a ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import lfilter
from scipy.special import k1

from ..validation import check_finite, check_nonnegative, check_positive
from .params import FullCarParams, HalfCarParams, PlantParams, QuarterCarParams

N0 = 0.1  #: ISO 8608 reference spatial frequency [cycles/m]
ISO8608_GD0 = {c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")}  #: geometric means [m^3]
DEFAULT_BAND = (0.011, 2.83)  #: default spatial band [cycles/m] (octave bands 1/64 .. 2)
#: cut-on spatial frequency of the shaping filter of the envs' ISO roads and of the
#: designs' road model [cycles/m]: the lower edge of ISO 8608's band
SHAPING_FILTER_N00 = DEFAULT_BAND[0]
#: constant left/right coherence of the envs' ISO roads (full cars); the isotropic
#: coherence of a 1.5 m track, averaged over the body-mode band 0.05-0.2 cycles/m, is ~0.5
ISO_LR_COHERENCE = 0.5


def iso8608_gd0(road_class: str) -> float:
    """Geometric-mean ``Gd(n0)`` [m^3] of an ISO 8608 class ``"A"`` .. ``"H"``."""
    if not isinstance(road_class, str) or road_class.upper() not in ISO8608_GD0:
        raise ValueError(f"unknown ISO 8608 road class {road_class!r}; valid classes are "
                         f"{', '.join(ISO8608_GD0)}")
    return ISO8608_GD0[road_class.upper()]


def iso8608_class_bounds(road_class: str) -> tuple[float, float]:
    """Lower and upper ``Gd(n0)`` bounds of a class (half and double the mean)."""
    g = iso8608_gd0(road_class)
    return g / 2.0, g * 2.0


def iso8608_psd(n: ArrayLike, gd0: float, w: float = 2.0) -> np.ndarray:
    """One-sided spatial displacement PSD ``Gd(n)`` [m^3] at ``n`` [cycles/m]."""
    return gd0 * (np.asarray(n, dtype=float) / N0) ** (-w)


def iso8608_band_variance(gd0: float, n_min: float, n_max: float, w: float = 2.0) -> float:
    """``integral Gd(n) dn`` over ``[n_min, n_max]`` [m^2] (closed form)."""
    if w == 1.0:
        return gd0 * N0 * math.log(n_max / n_min)
    return gd0 * N0**w * (n_max ** (1 - w) - n_min ** (1 - w)) / (1 - w)


def resolve_gd0(road_class: str | None, gd0: float | None) -> float:
    """``Gd(n0)`` [m^3] from exactly one of an ISO class name and an explicit value."""
    if (road_class is None) == (gd0 is None):
        raise ValueError("give exactly one of road_class ('A'..'H') and gd0 [m^3]")
    return iso8608_gd0(road_class) if gd0 is None else check_positive("road", "gd0", gd0)


def _check_band(n_min, n_max):
    n_min = check_positive("road", "n_min", n_min)
    n_max = check_positive("road", "n_max", n_max)
    if n_max <= n_min:
        raise ValueError(f"road band needs n_min < n_max, got {n_min} >= {n_max}")
    return n_min, n_max


def isotropic_coherence(n: ArrayLike, track_width: float) -> np.ndarray:
    """Coherence ``G_LR / G`` of two tracks ``track_width`` apart on an isotropic road
    with ``w = 2``: ``2 pi n B K1(2 pi n B)``.  Its square is the (ensemble)
    magnitude-squared coherence that ``scipy.signal.coherence`` estimates.

    Isotropy (Dodds and Robson, "The description of road surface roughness", J. Sound
    Vib. 31(2), 1973) makes the 2-D spectrum a function ``S(kappa)`` of the wavenumber
    magnitude only.  A track's PSD is ``G(n) = int S(sqrt(n^2 + m^2)) dm`` and the
    cross-PSD of tracks ``B`` apart is ``int S(sqrt(n^2 + m^2)) cos(2 pi m B) dm`` (``m``
    the lateral wavenumber).  ``G ~ n^-2`` needs ``S ~ kappa^-3``: ``int (n^2 + m^2)^(-3/2)
    dm = 2 / n^2``, and differentiating ``K0(a n) = int_0^inf cos(a m) / sqrt(n^2 + m^2) dm``
    (Abramowitz and Stegun 9.6.21) with respect to ``n`` gives
    ``int_0^inf cos(a m) (n^2 + m^2)^(-3/2) dm = (a / n) K1(a n)``, so the ratio is
    ``a n K1(a n)`` with ``a = 2 pi B`` (tested against the quadrature)."""
    x = 2 * np.pi * np.asarray(n, dtype=float) * track_width
    with np.errstate(invalid="ignore"):
        out = x * k1(x)
    return np.where(x == 0, 1.0, out)


def coherence_values(coherence: str | float | Callable[[np.ndarray], ArrayLike], n: ArrayLike,
                     track_width: float) -> np.ndarray:
    """Left/right coherence ``rho(n)`` in ``[0, 1]`` from ``"isotropic"`` (track width
    ``track_width`` [m]), a constant, or a callable of ``n`` [cycles/m]."""
    n = np.asarray(n, dtype=float)
    if isinstance(coherence, str):
        if coherence != "isotropic":
            raise ValueError(f"coherence must be 'isotropic', a number in [0, 1] or a "
                             f"callable, got {coherence!r}")
        rho = isotropic_coherence(n, check_positive("coherence", "track_width", track_width))
    elif callable(coherence):
        rho = np.asarray(coherence(n), dtype=float) * np.ones_like(n)
    else:
        rho = np.full(n.shape, check_finite("coherence", "coherence", coherence))
    if np.any(~np.isfinite(rho)) or np.any(rho < 0) or np.any(rho > 1):
        raise ValueError("coherence values must lie in [0, 1]")
    return rho


def wheel_layout(plant_params: PlantParams, wheelbase_delay: bool = True
                 ) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """``(wheel_track, wheel_offset)`` of a quarter (1 wheel, 1 track), half (front, rear
    on one track) or full car (FL, FR, RL, RR; track 0 left, 1 right); ``wheel_offset``
    is the distance behind the front axle [m] (0 for all with ``wheelbase_delay=False``).
    """
    if isinstance(plant_params, QuarterCarParams):
        return (0,), (0.0,)
    if not isinstance(plant_params, HalfCarParams | FullCarParams):
        raise ValueError(f"unsupported plant {type(plant_params).__name__}")
    L = plant_params.wheelbase if wheelbase_delay else 0.0
    if isinstance(plant_params, HalfCarParams):
        return (0, 0), (0.0, L)
    return (0, 1, 0, 1), (0.0, 0.0, L, L)


# ------------------------------------------------------------------- profile classes


class Profile:
    """A road track: height and slope as functions of the distance ``x`` [m]."""

    def height(self, x: ArrayLike) -> np.ndarray:
        """Road height [m] (up positive) at the distances ``x`` [m]."""
        raise NotImplementedError

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Road slope ``dz/dx`` [-] at the distances ``x`` [m]."""
        raise NotImplementedError


@dataclass(frozen=True, eq=False)
class Flat(Profile):
    """A perfectly flat road."""

    def height(self, x: ArrayLike) -> np.ndarray:
        """Zero height [m] at every ``x`` [m]."""
        return np.zeros_like(np.asarray(x, dtype=float))

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Zero slope at every ``x`` [m]."""
        return np.zeros_like(np.asarray(x, dtype=float))


@dataclass(frozen=True, eq=False)
class SumOfSines(Profile):
    """``z(x) = sum_i A_i cos(2 pi n_i x + phi_i)`` (exact at any ``x``)."""

    n: np.ndarray  #: spatial frequencies [cycles/m]
    amplitude: np.ndarray  #: amplitudes [m]
    phase: np.ndarray  #: phases [rad]

    def __post_init__(self):
        arrs = [np.asarray(a, dtype=float).ravel() for a in (self.n, self.amplitude, self.phase)]
        if not (arrs[0].size == arrs[1].size == arrs[2].size):
            raise ValueError("SumOfSines: n, amplitude and phase must have equal lengths")
        if not all(np.all(np.isfinite(a)) for a in arrs):
            raise ValueError("SumOfSines: n, amplitude and phase must be finite")
        for name, a in zip(("n", "amplitude", "phase"), arrs):
            object.__setattr__(self, name, a)

    @property
    def variance(self) -> float:
        """Mean-square height over a long distance, ``sum A_i^2 / 2`` [m^2]."""
        return float(np.sum(self.amplitude**2) / 2.0)

    def _eval(self, x, deriv: bool):
        x = np.asarray(x, dtype=float)
        flat = x.ravel()
        k = 2 * np.pi * self.n
        coef = self.amplitude * np.exp(1j * self.phase)  # z = Re(sum coef e^{i k x})
        if deriv:
            coef = coef * (1j * k)
        if flat.size > 4096 and self._uniform(flat):
            return self._eval_uniform(flat, k, coef).reshape(x.shape)
        out = np.empty(flat.size)
        chunk = max(1, 2_000_000 // max(1, self.n.size))
        for s in range(0, flat.size, chunk):
            out[s:s + chunk] = (np.exp(1j * np.outer(flat[s:s + chunk], k)) @ coef).real
        return out.reshape(x.shape)

    @staticmethod
    def _uniform(x):
        dx = (x[-1] - x[0]) / (x.size - 1)
        scale = max(1.0, float(np.max(np.abs(x))))
        return dx != 0 and np.allclose(x, x[0] + dx * np.arange(x.size), rtol=0,
                                       atol=1e-9 * scale)

    @staticmethod
    def _eval_uniform(x, k, coef, block: int = 1024):
        """Equally spaced ``x``: ``e^{i k (x_b + j dx)} = e^{i k x_b} e^{i k j dx}``, so all
        blocks are one matrix product (exact angle addition, no recursion error)."""
        dx = (x[-1] - x[0]) / (x.size - 1)
        nb = -(-x.size // block)
        base = np.exp(1j * np.outer(np.arange(block) * dx, k))  # (block, K)
        starts = x[0] + np.arange(nb) * block * dx
        w = coef[:, None] * np.exp(1j * np.outer(k, starts))  # (K, nb)
        return (base @ w).real.T.ravel()[: x.size]

    def height(self, x: ArrayLike) -> np.ndarray:
        """``sum_i A_i cos(2 pi n_i x + phi_i)`` [m] at ``x`` [m]."""
        return self._eval(x, False)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """``dz/dx = -sum_i 2 pi n_i A_i sin(2 pi n_i x + phi_i)`` [-] at ``x`` [m]."""
        return self._eval(x, True)

    @classmethod
    def iso8608(cls, rng: np.random.Generator, road_class: str | None = None,
                gd0: float | None = None, n_min: float = DEFAULT_BAND[0],
                n_max: float = DEFAULT_BAND[1], n_waves: int = 500, spacing: str = "log",
                w: float = 2.0) -> SumOfSines:
        """ISO 8608 road by a sum of sinusoids with random phases.

        The band is cut into ``n_waves`` bins (``spacing="log"`` or ``"linear"``); each
        bin's sinusoid sits at the bin's centre and carries exactly the bin's power,
        ``A_i = sqrt(2 integral_bin Gd dn)``, so the variance equals the band integral.
        """
        return cls._iso(rng, resolve_gd0(road_class, gd0), n_min, n_max, n_waves, spacing, w)[0]

    @classmethod
    def _iso(cls, rng, gd0, n_min, n_max, n_waves, spacing, w):
        _check_rng(rng)
        n_min, n_max = _check_band(n_min, n_max)
        if int(n_waves) != n_waves or n_waves < 1:
            raise ValueError(f"n_waves must be a positive integer, got {n_waves!r}")
        if spacing == "log":
            edges = np.geomspace(n_min, n_max, int(n_waves) + 1)
            centres = np.sqrt(edges[:-1] * edges[1:])
        elif spacing == "linear":
            edges = np.linspace(n_min, n_max, int(n_waves) + 1)
            centres = 0.5 * (edges[:-1] + edges[1:])
        else:
            raise ValueError(f"spacing must be 'log' or 'linear', got {spacing!r}")
        power = np.array([iso8608_band_variance(gd0, a, b, w) for a, b in
                          zip(edges[:-1], edges[1:])])
        amp = np.sqrt(2.0 * power)
        phase = rng.uniform(0.0, 2 * np.pi, centres.size)
        return cls(centres, amp, phase), edges


@dataclass(frozen=True, eq=False)
class Tabulated(Profile):
    """Heights given at increasing positions ``x`` [m], linearly interpolated.

    ``outside`` says what happens beyond the table: ``"error"`` (default), ``"hold"``
    the end values, or ``"zero"``.
    """

    x: np.ndarray
    z: np.ndarray
    outside: str = "error"

    def __post_init__(self):
        x = np.asarray(self.x, dtype=float).ravel()
        z = np.asarray(self.z, dtype=float).ravel()
        if x.size != z.size or x.size < 2:
            raise ValueError(f"Tabulated needs x and z of equal length >= 2, got {x.size} "
                             f"and {z.size}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
            raise ValueError("Tabulated: x and z must be finite (NaN or inf found)")
        if np.any(np.diff(x) <= 0):
            i = int(np.argmax(np.diff(x) <= 0))
            raise ValueError(f"Tabulated: x must be strictly increasing; x[{i}]={x[i]} >= "
                             f"x[{i + 1}]={x[i + 1]}")
        if self.outside not in ("error", "hold", "zero"):
            raise ValueError(f"Tabulated outside must be 'error', 'hold' or 'zero', got "
                             f"{self.outside!r}")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "z", z)

    def _check(self, x):
        x = np.asarray(x, dtype=float)
        if self.outside == "error" and x.size and (x.min() < self.x[0] or x.max() > self.x[-1]):
            raise ValueError(f"road position outside the table [{self.x[0]}, {self.x[-1]}] m"
                             f": requested [{x.min()}, {x.max()}] m")
        return x

    def height(self, x: ArrayLike) -> np.ndarray:
        """Height [m] at ``x`` [m], linearly interpolated (beyond the table: ``outside``)."""
        x = self._check(x)
        if self.outside == "zero":
            return np.interp(x, self.x, self.z, left=0.0, right=0.0)
        return np.interp(x, self.x, self.z)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Slope [-] of the table segment containing ``x`` [m] (0 outside the table)."""
        x = self._check(x)
        s = np.diff(self.z) / np.diff(self.x)
        i = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, s.size - 1)
        inside = (x >= self.x[0]) & (x <= self.x[-1])
        return np.where(inside, s[i], 0.0)


@dataclass(frozen=True, eq=False)
class Bump(Profile):
    """Single ``1 - cos`` bump: ``z = h/2 (1 - cos(2 pi (x - start)/length))`` on
    ``start <= x <= start + length``, zero elsewhere (seed 000, Eq. (28)-(29))."""

    height_m: float = 0.03  #: bump height h [m]
    length: float = 0.8  #: bump length D [m]
    start: float = 0.0  #: position of the bump's beginning [m]

    def __post_init__(self):
        object.__setattr__(self, "height_m", check_finite("Bump", "height_m", self.height_m))
        object.__setattr__(self, "length", check_positive("Bump", "length", self.length))
        object.__setattr__(self, "start", check_finite("Bump", "start", self.start))

    def _phase(self, x):
        x = np.asarray(x, dtype=float)
        u = (x - self.start) / self.length
        return u, (u >= 0) & (u <= 1)

    def height(self, x: ArrayLike) -> np.ndarray:
        """Bump height [m] at ``x`` [m] (zero outside the bump)."""
        u, on = self._phase(x)
        return np.where(on, 0.5 * self.height_m * (1 - np.cos(2 * np.pi * u)), 0.0)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Bump slope [-] at ``x`` [m] (zero outside the bump)."""
        u, on = self._phase(x)
        return np.where(on, np.pi * self.height_m / self.length * np.sin(2 * np.pi * u), 0.0)


def seed000_bump(speed: float = 0.833, t_front: float = 0.1) -> Bump:
    """Seed 000 bump: ``h = 0.03 m``, ``D = 0.8 m``, met by the front wheel at
    ``t_front`` [s] when driving at ``speed`` [m/s] (Eq. (28)-(29), Section 5.1).

    Eq. (28)-(29) as printed use ``cos(w_r t)`` with ``w_r = 2 pi V / D`` over windows
    of 0.65 s (0.1-0.75 s front, 1-1.75 s rear), which neither start at zero height nor
    last ``D / V = 0.96 s``, and put the rear 0.9 s behind the front although
    ``wheelbase / V = 2.88 s``.  This function takes the physical reading: a complete
    bump of length ``D`` in space, seen by the rear wheel ``wheelbase / V`` later.
    """
    speed = check_positive("seed000_bump", "speed", speed)
    return Bump(0.03, 0.8, start=check_nonnegative("seed000_bump", "t_front", t_front) * speed)


@dataclass(frozen=True, eq=False)
class Sine(Profile):
    """``z = amplitude sin(2 pi x / wavelength + phase)``."""

    amplitude: float
    wavelength: float
    phase: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "amplitude", check_finite("Sine", "amplitude", self.amplitude))
        object.__setattr__(self, "wavelength",
                           check_positive("Sine", "wavelength", self.wavelength))
        object.__setattr__(self, "phase", check_finite("Sine", "phase", self.phase))

    @classmethod
    def at_frequency(cls, amplitude: float, frequency: float, speed: float,
                     phase: float = 0.0) -> Sine:
        """The sine that excites ``frequency`` [Hz] at ``speed`` [m/s]."""
        f = check_positive("Sine", "frequency", frequency)
        v = check_positive("Sine", "speed", speed)
        return cls(amplitude, v / f, phase)

    def height(self, x: ArrayLike) -> np.ndarray:
        """``amplitude sin(2 pi x / wavelength + phase)`` [m] at ``x`` [m]."""
        return self.amplitude * np.sin(2 * np.pi * np.asarray(x, dtype=float) / self.wavelength
                                       + self.phase)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Slope [-] of the sine at ``x`` [m]."""
        k = 2 * np.pi / self.wavelength
        return self.amplitude * k * np.cos(k * np.asarray(x, dtype=float) + self.phase)


@dataclass(frozen=True, eq=False)
class Chirp(Profile):
    """Swept sine for transmissibility: at ``speed`` the excitation frequency goes from
    ``f0`` to ``f1`` [Hz] over ``duration`` [s] (``sweep="linear"`` or ``"log"``); zero
    height before the start and after the end."""

    amplitude: float
    f0: float
    f1: float
    duration: float
    speed: float
    sweep: str = "log"
    start: float = 0.0  #: position where the sweep starts [m]

    def __post_init__(self):
        for name in ("f0", "f1", "duration", "speed"):
            object.__setattr__(self, name, check_positive("Chirp", name, getattr(self, name)))
        object.__setattr__(self, "amplitude", check_finite("Chirp", "amplitude", self.amplitude))
        object.__setattr__(self, "start", check_finite("Chirp", "start", self.start))
        if self.sweep not in ("linear", "log"):
            raise ValueError(f"Chirp sweep must be 'linear' or 'log', got {self.sweep!r}")

    def _t(self, x):
        t = (np.asarray(x, dtype=float) - self.start) / self.speed
        return t, (t >= 0) & (t <= self.duration)

    def _phase_freq(self, t):
        T, f0, f1 = self.duration, self.f0, self.f1
        if self.sweep == "linear":
            k = (f1 - f0) / T
            return 2 * np.pi * (f0 * t + 0.5 * k * t * t), f0 + k * t
        if f1 == f0:
            return 2 * np.pi * f0 * t, f0 + 0 * t
        beta = math.log(f1 / f0) / T
        return 2 * np.pi * f0 * (np.exp(beta * t) - 1) / beta, f0 * np.exp(beta * t)

    def frequency(self, x: ArrayLike) -> np.ndarray:
        """Instantaneous excitation frequency [Hz] at position ``x``."""
        t, on = self._t(x)
        return np.where(on, self._phase_freq(np.clip(t, 0, self.duration))[1], np.nan)

    def height(self, x: ArrayLike) -> np.ndarray:
        """Swept-sine height [m] at ``x`` [m] (zero outside the sweep)."""
        t, on = self._t(x)
        ph, _ = self._phase_freq(np.clip(t, 0, self.duration))
        return np.where(on, self.amplitude * np.sin(ph), 0.0)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Swept-sine slope [-] at ``x`` [m] (zero outside the sweep)."""
        t, on = self._t(x)
        ph, f = self._phase_freq(np.clip(t, 0, self.duration))
        return np.where(on, self.amplitude * np.cos(ph) * 2 * np.pi * f / self.speed, 0.0)


@dataclass(frozen=True, eq=False)
class Step(Profile):
    """Step of ``height_m`` at ``start``; ``rise`` > 0 makes it a ramp over that length."""

    height_m: float
    start: float = 0.0
    rise: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "height_m", check_finite("Step", "height_m", self.height_m))
        object.__setattr__(self, "start", check_finite("Step", "start", self.start))
        object.__setattr__(self, "rise", check_nonnegative("Step", "rise", self.rise))

    def height(self, x: ArrayLike) -> np.ndarray:
        """Step (or ramp) height [m] at ``x`` [m]."""
        x = np.asarray(x, dtype=float)
        if self.rise == 0.0:
            return np.where(x >= self.start, self.height_m, 0.0)
        return self.height_m * np.clip((x - self.start) / self.rise, 0.0, 1.0)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Ramp slope [-] at ``x`` [m]; zero for a sharp step (its Dirac is left out)."""
        x = np.asarray(x, dtype=float)
        if self.rise == 0.0:
            return np.zeros_like(x)  # a Dirac at the step; a ZOH road sample takes the jump
        on = (x >= self.start) & (x <= self.start + self.rise)
        return np.where(on, self.height_m / self.rise, 0.0)


@dataclass(frozen=True, eq=False)
class Pothole(Profile):
    """A pothole of ``depth`` [m] (> 0, the road goes down) and ``length`` [m].

    ``shape="cosine"``: a smooth ``-(depth/2)(1 - cos)`` dip; ``"rectangular"``: vertical
    edges and a flat bottom.
    """

    depth: float = 0.05
    length: float = 0.5
    start: float = 0.0
    shape: str = "cosine"

    def __post_init__(self):
        object.__setattr__(self, "depth", check_positive("Pothole", "depth", self.depth))
        object.__setattr__(self, "length", check_positive("Pothole", "length", self.length))
        object.__setattr__(self, "start", check_finite("Pothole", "start", self.start))
        if self.shape not in ("cosine", "rectangular"):
            raise ValueError(f"Pothole shape must be 'cosine' or 'rectangular', got "
                             f"{self.shape!r}")

    def height(self, x: ArrayLike) -> np.ndarray:
        """Pothole height [m] at ``x`` [m] (negative inside, zero elsewhere)."""
        if self.shape == "rectangular":
            x = np.asarray(x, dtype=float)
            return np.where((x >= self.start) & (x <= self.start + self.length), -self.depth,
                            0.0)
        return -Bump(self.depth, self.length, self.start).height(x)

    def slope(self, x: ArrayLike) -> np.ndarray:
        """Pothole slope [-] at ``x`` [m] (zero for the rectangular shape)."""
        if self.shape == "rectangular":
            return np.zeros_like(np.asarray(x, dtype=float))
        return -Bump(self.depth, self.length, self.start).slope(x)


def _check_rng(rng):
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator (np.random.default_rng(seed)), "
                         f"got {type(rng).__name__}")


# ------------------------------------------------------------- shaping-filter roads


def shaping_filter_variance(gd0: float, n00: float) -> float:
    """Stationary variance [m^2] of the first-order shaping filter
    ``dz/dx = -2 pi n00 z + 2 pi n0 sqrt(Gd0) w(x)`` (``w`` with one-sided unit PSD):
    its PSD is ``n0^2 Gd0 / (n^2 + n00^2)``, whose integral is ``pi n0^2 Gd0 / (2 n00)``."""
    return math.pi * N0**2 * gd0 / (2.0 * n00)


def shaping_filter_step(gd0: float, n00: float, dx: float) -> tuple[float, float, float]:
    """Exact discretisation of the shaping filter over ``dx`` [m]: ``(a, q, sigma)`` with
    ``z[k+1] = a z[k] + q xi[k]``, ``a = exp(-2 pi n00 dx)``, ``q = sigma sqrt(1 - a^2)``
    and ``sigma^2`` the stationary variance (:func:`shaping_filter_variance`)."""
    a = math.exp(-2 * math.pi * n00 * dx)
    sigma = math.sqrt(shaping_filter_variance(gd0, n00))
    return a, sigma * math.sqrt(1.0 - a * a), sigma


def shaping_filter_psd(n: ArrayLike, gd0: float, n00: float) -> np.ndarray:
    """One-sided PSD [m^3] of the shaping-filter road at ``n`` [cycles/m]."""
    n = np.asarray(n, dtype=float)
    return N0**2 * gd0 / (n**2 + n00**2)


def shaping_filter_road(rng: np.random.Generator, length: float, dx: float,
                        road_class: str | None = None, gd0: float | None = None,
                        n00: float = DEFAULT_BAND[0], tracks: int = 1,
                        coherence: float = 0.0, outside: str = "error") -> list[Tabulated]:
    """ISO 8608 road(s) from the first-order shaping filter, discretised exactly.

    Over a step ``dx`` the filter is an Ornstein-Uhlenbeck process, so
    ``z[k+1] = a z[k] + sigma sqrt(1 - a^2) xi[k]`` with ``a = exp(-2 pi n00 dx)`` and
    the stationary ``sigma^2`` of :func:`shaping_filter_variance` is exact and does not
    depend on ``dx``; ``z[0]`` is drawn from the stationary law.  Above ``n00`` the PSD
    follows ISO 8608's ``n^-2``; below it flattens (``n00`` is the low cut-off).

    ``tracks=2`` returns left and right tracks with a constant coherence ``coherence``
    in ``[0, 1]`` (``z_R = c z_L + sqrt(1 - c^2) z_indep`` keeps the PSD); a
    frequency-dependent (isotropic) coherence needs :func:`iso8608_tracks` with
    ``method="sines"``.
    """
    _check_rng(rng)
    g = resolve_gd0(road_class, gd0)
    length = check_positive("shaping_filter_road", "length", length)
    dx = check_positive("shaping_filter_road", "dx", dx)
    n00 = check_positive("shaping_filter_road", "n00", n00)
    c = check_finite("shaping_filter_road", "coherence", coherence)
    if not 0.0 <= c <= 1.0:
        raise ValueError(f"shaping_filter_road coherence must be in [0, 1], got {coherence!r}")
    if tracks not in (1, 2):
        raise ValueError(f"tracks must be 1 or 2, got {tracks!r}")
    n = int(math.ceil(length / dx)) + 1
    x = np.arange(n) * dx
    a, q, sigma = shaping_filter_step(g, n00, dx)

    def one():
        xi = rng.standard_normal(n)
        z = np.empty(n)
        z[0] = sigma * xi[0]
        # z[k] = a z[k-1] + q xi[k]: a first-order recursion
        z[1:] = lfilter([q], [1.0, -a], xi[1:], zi=[a * z[0]])[0]
        return z

    zl = one()
    out = [Tabulated(x, zl, outside)]
    if tracks == 2:
        zr = c * zl + math.sqrt(1.0 - c * c) * one()
        out.append(Tabulated(x, zr, outside))
    return out


def iso8608_tracks(rng: np.random.Generator, road_class: str | None = None,
                   gd0: float | None = None, tracks: int = 2, track_width: float = 1.5,
                   coherence: str | float | Callable = "isotropic",
                   n_min: float = DEFAULT_BAND[0], n_max: float = DEFAULT_BAND[1],
                   n_waves: int = 500, spacing: str = "log") -> list[SumOfSines]:
    """One or two ISO 8608 tracks by sums of sinusoids (left first).

    The right track reuses each left component with weight ``rho(n_i)`` and adds an
    independent component with weight ``sqrt(1 - rho^2)``, so both tracks have the ISO
    PSD and their cross-PSD is ``rho(n) Gd(n)``.  ``coherence`` is ``"isotropic"``
    (``rho = 2 pi n B K1(2 pi n B)``, ``B = track_width``), a constant in ``[0, 1]`` or a
    callable ``rho(n)``.
    """
    g = resolve_gd0(road_class, gd0)
    left, _ = SumOfSines._iso(rng, g, n_min, n_max, n_waves, spacing, 2.0)
    if tracks == 1:
        return [left]
    if tracks != 2:
        raise ValueError(f"tracks must be 1 or 2, got {tracks!r}")
    rho = coherence_values(coherence, left.n, track_width)
    psi = rng.uniform(0.0, 2 * np.pi, left.n.size)
    right = SumOfSines(np.r_[left.n, left.n], np.r_[rho * left.amplitude,
                                                    np.sqrt(1 - rho**2) * left.amplitude],
                       np.r_[left.phase, psi])
    return [left, right]


# ------------------------------------------------------------------- vehicle inputs


@dataclass(frozen=True, eq=False)
class RoadInput:
    """Road heights under each wheel of a car.

    Wheel ``i`` follows track ``wheel_track[i]`` at ``wheel_offset[i]`` metres behind
    the front axle: ``zr_i(x) = track.height(x - offset)`` where ``x`` is the front
    axle's position.
    """

    tracks: tuple[Profile, ...]
    wheel_track: tuple[int, ...]
    wheel_offset: tuple[float, ...]

    def __post_init__(self):
        object.__setattr__(self, "tracks", tuple(self.tracks))
        object.__setattr__(self, "wheel_track", tuple(int(i) for i in self.wheel_track))
        object.__setattr__(self, "wheel_offset", tuple(float(o) for o in self.wheel_offset))
        if len(self.wheel_track) != len(self.wheel_offset):
            raise ValueError("RoadInput: wheel_track and wheel_offset need equal lengths")
        if any(not 0 <= i < len(self.tracks) for i in self.wheel_track):
            raise ValueError(f"RoadInput: wheel_track {self.wheel_track} refers to a track "
                             f"beyond the {len(self.tracks)} given")
        if not all(isinstance(t, Profile) for t in self.tracks):
            raise ValueError("RoadInput: every track must be a Profile")

    @property
    def n_wheels(self) -> int:
        """Number of wheels the road feeds."""
        return len(self.wheel_track)

    @classmethod
    def for_plant(cls, plant_params: PlantParams, tracks: Profile | Sequence[Profile],
                  wheelbase_delay: bool = True) -> RoadInput:
        """Map tracks onto a quarter (1 wheel), half (front, rear) or full car (FL, FR,
        RL, RR; left track first, a single track is used on both sides).

        ``wheelbase_delay=False`` feeds the rear wheels in phase with the front ones
        (seed 000's sine tests, Eq. (30), excite both wheels with the same signal).
        """
        if isinstance(tracks, Profile):
            tracks = (tracks,)
        tracks = tuple(tracks)
        if not tracks:
            raise ValueError("RoadInput.for_plant needs at least one track")
        wheel_track, offset = wheel_layout(plant_params, wheelbase_delay)
        n_tracks = max(wheel_track) + 1
        if len(tracks) > n_tracks:
            raise ValueError(f"a {type(plant_params).__name__} takes at most {n_tracks} "
                             f"track(s), got {len(tracks)}")
        if len(tracks) < n_tracks:  # one track on both sides of a full car
            wheel_track = tuple(0 for _ in wheel_track)
        return cls(tracks, wheel_track, offset)

    def heights(self, x_front: ArrayLike) -> np.ndarray:
        """Road heights ``(n_wheels, *x.shape)`` [m] with the front axle at ``x_front``."""
        x = np.asarray(x_front, dtype=float)
        return np.stack([self.tracks[t].height(x - o)
                         for t, o in zip(self.wheel_track, self.wheel_offset)])

    def velocities(self, x_front: ArrayLike, speed: float) -> np.ndarray:
        """Road vertical velocities ``speed * slope`` [m/s] under each wheel, with the front
        axle at ``x_front`` [m] and ``speed`` [m/s]."""
        x = np.asarray(x_front, dtype=float)
        return speed * np.stack([self.tracks[t].slope(x - o)
                                 for t, o in zip(self.wheel_track, self.wheel_offset)])

    def time_series(self, t: ArrayLike, speed: float, x0: float = 0.0) -> np.ndarray:
        """Heights [m] under each wheel at times ``t`` [s] driving at constant ``speed``
        [m/s] from the front-axle position ``x0`` [m]."""
        speed = check_finite("RoadInput", "speed", speed)
        if speed < 0:
            raise ValueError(f"speed must be >= 0 m/s, got {speed!r}")
        return self.heights(x0 + speed * np.asarray(t, dtype=float))
