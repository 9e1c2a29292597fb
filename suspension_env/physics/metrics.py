"""Comfort and road-holding metrics.

Time records are arrays with time on the last axis, sampled at ``fs`` [Hz].  ISO 2631-1
weighting and the comfort quantities live in :mod:`suspension_env.physics.iso2631`
and are re-exported here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from ..validation import check_positive
from .iso2631 import (
    COMFORT_BANDS,
    WeightingFilter,
    a_w_rms,
    comfort_label,
    mtvv,
    running_rms,
    vdv,
    weight_fft,
    weighting_response,
)
from .model import G_ACC, LinearModel, Mechanics, frequency_response
from .params import FullCarParams, HalfCarParams, PlantParams, QuarterCarParams


def rms(x: ArrayLike, axis: int = -1) -> np.ndarray:
    """Root mean square of ``x`` along ``axis`` (in the unit of ``x``)."""
    return np.sqrt(np.mean(np.square(np.asarray(x, dtype=float)), axis=axis))


def peak(x: ArrayLike, axis: int = -1) -> np.ndarray:
    """Largest absolute value of ``x`` along ``axis``."""
    return np.max(np.abs(np.asarray(x, dtype=float)), axis=axis)


def iae(x: ArrayLike, dt: float, axis: int = -1) -> np.ndarray:
    """Integral of the absolute value, ``sum |x| dt`` with ``dt`` [s] (rectangle rule)."""
    return np.sum(np.abs(np.asarray(x, dtype=float)), axis=axis) * dt


def weighted_acceleration(acc: ArrayLike, fs: float, weighting: str = "Wk",
                          method: str = "filter") -> np.ndarray:
    """ISO 2631-1 weighted acceleration [m/s^2] of ``acc`` [m/s^2] sampled at ``fs`` [Hz]:
    ``method="filter"`` (causal, see
    :class:`WeightingFilter`; its pure delay is removed) or ``"fft"`` (offline)."""
    acc = np.asarray(acc, dtype=float)
    if method == "fft":
        return weight_fft(acc, fs, weighting)
    if method != "filter":
        raise ValueError(f"method must be 'filter' or 'fft', got {method!r}")
    filt = WeightingFilter(fs, weighting)
    y = filt.lfilter(acc)
    d = filt.delay_samples
    if d:
        y = np.concatenate([y[..., d:], np.zeros(y.shape[:-1] + (d,))], axis=-1)
    return y


def psd(x: ArrayLike, fs: float, nperseg: int | None = None,
        **kw: Any) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch PSD ``(f, Pxx)``, ``f`` [Hz] and ``Pxx`` [unit^2/Hz]
    (``scipy.signal.welch``, Hann window; ``kw`` go to it)."""
    x = np.asarray(x, dtype=float)
    if nperseg is None:
        nperseg = min(x.shape[-1], int(2 ** np.floor(np.log2(max(8, x.shape[-1] // 8)))))
    return signal.welch(x, fs=fs, nperseg=nperseg, **kw)


def transmissibility(x: ArrayLike, y: ArrayLike, fs: float,
                     nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(f, |H1|)`` with ``H1 = Pxy / Pxx`` estimated from input ``x`` and output ``y``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if nperseg is None:
        nperseg = min(x.shape[-1], int(2 ** np.floor(np.log2(max(8, x.shape[-1] // 8)))))
    f, pxy = signal.csd(x, y, fs=fs, nperseg=nperseg)
    _, pxx = signal.welch(x, fs=fs, nperseg=nperseg)
    return f, np.abs(pxy / pxx)


def model_transmissibility(model: LinearModel, input_name: str, output_name: str,
                           f: ArrayLike) -> np.ndarray:
    """``|G(j 2 pi f)|`` at ``f`` [Hz] of the path ``input_name`` -> ``output_name`` of a
    :class:`~suspension_env.physics.model.LinearModel`."""
    sub = model.select(inputs=[input_name], outputs=[output_name])
    return np.abs(sub.freqresp(2 * np.pi * np.asarray(f, dtype=float))[0, 0])


def static_tire_loads(plant_params: PlantParams | Mechanics, g: float = G_ACC) -> np.ndarray:
    """Static tire loads [N] of each wheel: the wheel's weight plus the body's share by
    moment balance about the axles (a full car's left and right wheels share an axle's
    load equally: its parameters are left-right symmetric).  Equals
    ``static_equilibrium(...)["tire_load"]`` (tested); written out because a parameter
    draw needs it."""
    p = plant_params
    if isinstance(p, QuarterCarParams):
        return np.array([(p.ms + p.mu) * g])
    if isinstance(p, HalfCarParams | FullCarParams):
        L = p.lf + p.lr
        front, rear = p.M * g * p.lr / L, p.M * g * p.lf / L
        if isinstance(p, HalfCarParams):
            return np.array([front + p.mu_f * g, rear + p.mu_r * g])
        f, r = front / 2 + p.mu_f * g, rear / 2 + p.mu_r * g
        return np.array([f, f, r, r])
    from .model import static_equilibrium
    return static_equilibrium(p, g)["tire_load"]


def dynamic_tire_load_ratio(tire_force: ArrayLike, static_load: ArrayLike,
                            axis: int = -1) -> np.ndarray:
    """``rms(F_dyn) / F_static`` per wheel, both in [N] (road holding; 1/3 is a usual design limit,
    since a Gaussian load then leaves the tire on the road ~99.7 % of the time)."""
    s = np.asarray(static_load, dtype=float)
    if np.any(s <= 0):
        raise ValueError(f"static_load must be > 0, got {static_load!r}")
    return rms(tire_force, axis=axis) / s


def liftoff_fraction(tire_force: ArrayLike, static_load: ArrayLike) -> np.ndarray:
    """Fraction of samples (time on the last axis) in which the dynamic load [N] would lift
    the tire off (``F_dyn < -F_static``)."""
    f = np.asarray(tire_force, dtype=float)
    s = np.asarray(static_load, dtype=float)
    if s.ndim and f.ndim > 1:
        s = s.reshape(s.shape + (1,) * (f.ndim - s.ndim))
    return np.mean(f < -s, axis=-1)


def travel_usage(deflection: ArrayLike, working_space: float) -> dict[str, np.ndarray]:
    """Suspension travel against its working space ``+- working_space`` [m].

    Returns the peak and r.m.s. travel [m], their ratios to the working space, and the
    fraction of samples beyond it (a bump-stop hit in the real car).
    """
    if not np.isfinite(working_space) or working_space <= 0:
        raise ValueError(f"working_space must be > 0 m, got {working_space!r}")
    d = np.asarray(deflection, dtype=float)
    pk, r = peak(d), rms(d)
    return {"peak": pk, "rms": r, "peak_ratio": pk / working_space,
            "rms_ratio": r / working_space,
            "exceed_fraction": np.mean(np.abs(d) > working_space, axis=-1)}


__all__ = [
    "COMFORT_BANDS", "SPECTRA", "WeightingFilter", "a_w_rms", "comfort_label",
    "dynamic_tire_load_ratio", "iae", "liftoff_fraction", "model_transmissibility", "mtvv",
    "peak", "psd", "rms", "road_response_rms", "running_rms", "static_tire_loads",
    "transmissibility", "travel_usage", "vdv", "weight_fft", "weighted_acceleration",
    "weighting_response",
]


SPECTRA = ("iso8608", "shaping_filter")  #: road spectra of :func:`road_response_rms`


def road_response_rms(model: LinearModel, outputs: str | Sequence[str],
                      plant_params: PlantParams, speed: float, road_class: str | None = None,
                      gd0: float | None = None,
                      coherence: str | float | Callable[[np.ndarray], ArrayLike] = "isotropic",
                      track_width: float | None = None, weighting: str | None = None,
                      wheelbase_delay: bool = True, band: tuple[float, float] | None = None,
                      n_freq: int = 4000,
                      spectrum: str = "iso8608", n00: float | None = None,
                      sample_dt: float | None = None) -> dict[str, float]:
    """Stationary r.m.s. of ``outputs`` of a linear model driven by a random road, from
    the spectral density (no simulation)::

        S_y(f) = sum_ij H_i(f) S_ij(f) conj(H_j(f)),
        S_ij(f) = G(f / V) / V * rho_ij(f / V) * exp(-j 2 pi f (o_i - o_j) / V)

    with ``H_i`` the response to the road under wheel ``i`` (optionally times an ISO 2631
    ``weighting``), ``o_i`` the wheel's distance behind the front axle (0 for all with
    ``wheelbase_delay=False``) and ``rho_ij`` 1 on one track and the left/right
    ``coherence`` across tracks: ``"isotropic"`` (track width ``track_width``, default
    a full car's mean track ``tf + tr``), a constant in ``[0, 1]`` or a callable of
    ``n`` [cycles/m] (:func:`~suspension_env.physics.road.coherence_values`).  The other
    inputs (actuator commands, loads) are zero: for an MR damper at zero command this is
    the passive car.

    ``spectrum`` selects the spatial PSD ``G(n)`` [m^3] of each track:

    * ``"iso8608"`` (default): the pure power law ``Gd(n0) (n / n0)^-2``
      (:func:`~suspension_env.physics.road.iso8608_psd`) over ``band`` (default
      ``DEFAULT_BAND``, 0.011-2.83 cycles/m), the road of
      :meth:`~suspension_env.physics.road.SumOfSines.iso8608` and
      :func:`~suspension_env.physics.road.iso8608_tracks`.
    * ``"shaping_filter"``: the first-order shaping-filter (Ornstein-Uhlenbeck) road
      ``n0^2 Gd0 / (n^2 + n00^2)`` (:func:`~suspension_env.physics.road.shaping_filter_psd`;
      ``n00`` defaults to ``DEFAULT_BAND[0]`` = 0.011 cycles/m as in
      :func:`~suspension_env.physics.road.shaping_filter_road`).  Its spectrum is not
      band-limited, so with ``band=None`` the integral is over **all** frequencies: the
      mean square of a record is its pointwise variance, which sampling does not change
      (aliasing moves power, it does not remove it).  Cutting at a simulation's Nyquist
      frequency would drop the tail of every output with a direct road feedthrough (a
      tire deflection ``wheel - road`` follows ``-road`` above wheel hop; the road's
      variance above ``F`` is ``~ n0^2 Gd0 V / F``).  The integral is taken on a log grid
      of ``n_freq`` points from ``f_lo = 1e-3`` times the slowest corner (``n00 V``, the
      model's and the weighting's poles) to ``f_hi = 1e3`` times the fastest; below
      ``f_lo`` the integrand is constant and ``[0, f_lo]`` adds ``f_lo S_y(f_lo)``; above
      ``f_hi`` the response is its direct feedthrough ``D`` to a relative ``1e-6``, and
      the tail ``sum D_i D_j rho_ij int_f_hi^inf G df`` is added in closed form for the
      wheel pairs without relative delay.  Left out: a delayed pair's tail (it
      oscillates, and is below ``1 / (pi f_hi delay)`` of an undelayed one) and, with a
      ``weighting``, the whole tail (the weighting's band limit makes it negligible).
      A ``band`` [cycles/m] restricts the integral to that band instead.

    ``sample_dt`` [s] (``spectrum="shaping_filter"`` only) gives instead the exact
    stationary r.m.s. of the **sampled** simulation that the environments and
    :func:`~suspension_env.physics.discretize.simulate` run: each track is the shaping
    filter sampled every ``dx = V sample_dt`` (the exact AR(1) of
    :func:`~suspension_env.physics.road.shaping_filter_step`), the front wheels read
    the samples, a wheel ``o`` behind reads the track ``o / dx`` samples back
    interpolated linearly (as :class:`~suspension_env.physics.road.Tabulated` and the
    environments do), the road is held over each step (exact ZOH of the model, with
    the ``weighting`` appended to each output before discretising, as the environments
    append Wk) and the outputs are read at the sample instants.  The integral is over
    ``[0, 1 / (2 sample_dt)]`` of the discrete-time spectrum
    ``2 dt |H_d(e^{j theta})|^2 q^2 / |1 - a e^{-j theta}|^2``, ``theta = 2 pi f dt``, with
    the interpolation filters ``z^-s ((1 - frac) + frac z^-1)`` in place of the delays.
    The held road lags the continuous one by half a step on average, so outputs with a
    direct road feedthrough differ from the continuous prediction by ``O(dt)``: a
    quarter car's tire deflection r.m.s. is about 1.5 % above it at ``dt = 1 ms``
    (tested); body motions agree to ~1e-4.

    The model must be asymptotically stable (otherwise no stationary r.m.s. exists).
    """
    from .discretize import zoh
    from .iso2631 import weighting_statespace
    from .road import (
        DEFAULT_BAND,
        N0,
        coherence_values,
        iso8608_psd,
        resolve_gd0,
        shaping_filter_psd,
        shaping_filter_step,
        wheel_layout,
    )
    if isinstance(outputs, str):
        outputs = [outputs]
    V = float(speed)
    if not np.isfinite(V) or V <= 0:
        raise ValueError(f"speed must be > 0 m/s, got {speed!r}")
    if spectrum not in SPECTRA:
        raise ValueError(f"spectrum must be one of {SPECTRA}, got {spectrum!r}")
    for name, val in (("n00", n00), ("sample_dt", sample_dt)):
        if val is not None and spectrum != "shaping_filter":
            raise ValueError(f"{name} applies to spectrum='shaping_filter' only, got "
                             f"{name}={val!r} with spectrum={spectrum!r}")
    if sample_dt is not None and band is not None:
        raise ValueError("band does not apply with sample_dt: the sampled road's spectrum "
                         "is integrated up to the Nyquist frequency")
    g = resolve_gd0(road_class, gd0)
    wheel_track, offset = wheel_layout(plant_params, wheelbase_delay)
    nw = len(wheel_track)
    sub = model.select(inputs=[f"zr{i + 1}" for i in range(nw)], outputs=list(outputs))
    A, Bm, Cm, Dm = sub.A, sub.B, sub.C, sub.D
    if weighting is not None and sample_dt is not None:
        A, Bm, Cm, Dm = _weighted_outputs(A, Bm, Cm, Dm, weighting_statespace(weighting))
    poles = np.linalg.eigvals(A)
    if poles.size and np.max(poles.real) >= 0:
        raise ValueError(f"the model is not asymptotically stable (pole "
                         f"{poles[np.argmax(poles.real)]:.4g}): no stationary r.m.s.")
    if spectrum == "shaping_filter":
        n00 = check_positive("road_response_rms", "n00",
                             DEFAULT_BAND[0] if n00 is None else n00)
    whole_axis = spectrum == "shaping_filter" and band is None and sample_dt is None
    tau = np.asarray(offset) / V
    if sample_dt is not None:
        dt = check_positive("road_response_rms", "sample_dt", sample_dt)
        a, q, _ = shaping_filter_step(g, n00, V * dt)
        corners = np.r_[np.abs(poles) * dt, -math.log(a)]  # [rad/sample]
        theta = np.geomspace(1e-3 * corners[corners > 0].min(), np.pi, int(n_freq))
        f = theta / (2 * np.pi * dt)
        z = np.exp(1j * theta)
        Ad, Bd = zoh(A, Bm, dt)
        H = frequency_response(Ad, Bd, Cm, Dm, z)
        G = 2 * dt * q * q / np.abs(1 - a / z) ** 2  # one-sided [m^2/Hz] of the samples
        lag = tau / dt  # [samples]
        shift = np.floor(lag)
        frac = lag - shift
        delay = [z ** -s * ((1 - fr) + fr / z) for s, fr in zip(shift, frac)]
    else:
        if whole_axis:
            corners = np.abs(poles) / (2 * np.pi)
            if weighting is not None:
                corners = np.r_[corners, np.abs(np.linalg.eigvals(
                    weighting_statespace(weighting)[0])) / (2 * np.pi)]
            corners = np.r_[corners[corners > 0], n00 * V]
            f = np.geomspace(1e-3 * corners.min(), 1e3 * corners.max(), int(n_freq))
        else:
            band = DEFAULT_BAND if band is None else band
            f = np.geomspace(band[0] * V, band[1] * V, int(n_freq))
        n = f / V
        G = (iso8608_psd(n, g) if spectrum == "iso8608" else
             shaping_filter_psd(n, g, n00)) / V
        H = frequency_response(A, Bm, Cm, Dm, 2j * np.pi * f)
        if weighting is not None:
            H = H * weighting_response(f, weighting)
        delay = [np.exp(-2j * np.pi * f * t) for t in tau]
    n = f / V
    if len(set(wheel_track)) > 1:  # a full car: left and right tracks
        B = (plant_params.tf + plant_params.tr) if track_width is None else track_width
        rho_lr = coherence_values(coherence, n, B)
    else:
        rho_lr = np.ones_like(n)
    Sy = np.zeros((H.shape[0], f.size))
    for i in range(nw):
        for j in range(nw):
            rho = 1.0 if wheel_track[i] == wheel_track[j] else rho_lr
            Sij = G * rho * delay[i] * np.conj(delay[j])
            Sy += (H[:, i] * Sij * np.conj(H[:, j])).real
    var = np.trapezoid(Sy, f, axis=-1)
    if whole_axis or sample_dt is not None:
        var += f[0] * Sy[:, 0]  # [0, f_lo]: the integrand is constant there
    if whole_axis and weighting is None:  # (f_hi, inf): the direct feedthrough sees the road
        # int_F^inf n0^2 Gd0 V / (f^2 + (n00 V)^2) df
        tail = N0**2 * g / n00 * (np.pi / 2 - np.arctan(f[-1] / (n00 * V)))
        for i in range(nw):
            for j in range(nw):
                if tau[i] == tau[j]:
                    rho = 1.0 if wheel_track[i] == wheel_track[j] else rho_lr[-1]
                    var += Dm[:, i] * Dm[:, j] * rho * tail
    return {name: float(np.sqrt(var[k])) for k, name in enumerate(outputs)}


def _weighted_outputs(A, B, C, D, wss):
    """The model with the filter ``wss = (Aw, Bw, Cw, Dw)`` (one input, one output) in
    series with each output: states ``[x, w_1, ..., w_ny]``, outputs ``W y_k``."""
    Aw, Bw, Cw, Dw = (np.asarray(m, dtype=float) for m in wss)
    nx, ny, m = A.shape[0], C.shape[0], Aw.shape[0]
    N = nx + ny * m
    Aa = np.zeros((N, N))
    Ba = np.zeros((N, B.shape[1]))
    Ca = np.zeros((ny, N))
    Aa[:nx, :nx] = A
    Ba[:nx] = B
    for k in range(ny):
        s = slice(nx + k * m, nx + (k + 1) * m)
        Aa[s, s] = Aw
        Aa[s, :nx] = Bw @ C[k:k + 1]
        Ba[s] = Bw @ D[k:k + 1]
        Ca[k, s] = Cw[0]
        Ca[k, :nx] = Dw[0, 0] * C[k]
    return Aa, Ba, Ca, Dw[0, 0] * D
