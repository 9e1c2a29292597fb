"""Comfort and road-holding metrics.

Time records are arrays with time on the last axis, sampled at ``fs`` [Hz].  ISO 2631-1
weighting and the comfort quantities live in :mod:`suspension_env.physics.iso2631`
and are re-exported here.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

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
from .model import G_ACC


def rms(x, axis: int = -1) -> np.ndarray:
    """Root mean square."""
    return np.sqrt(np.mean(np.square(np.asarray(x, dtype=float)), axis=axis))


def peak(x, axis: int = -1) -> np.ndarray:
    """Largest absolute value."""
    return np.max(np.abs(np.asarray(x, dtype=float)), axis=axis)


def iae(x, dt: float, axis: int = -1) -> np.ndarray:
    """Integral of the absolute value, ``sum |x| dt`` (rectangle rule)."""
    return np.sum(np.abs(np.asarray(x, dtype=float)), axis=axis) * dt


def weighted_acceleration(acc, fs: float, weighting: str = "Wk",
                          method: str = "filter") -> np.ndarray:
    """ISO 2631-1 weighted acceleration: ``method="filter"`` (causal, see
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


def psd(x, fs: float, nperseg: int | None = None, **kw):
    """One-sided Welch PSD ``(f, Pxx)`` (``scipy.signal.welch``, Hann window)."""
    x = np.asarray(x, dtype=float)
    if nperseg is None:
        nperseg = min(x.shape[-1], int(2 ** np.floor(np.log2(max(8, x.shape[-1] // 8)))))
    return signal.welch(x, fs=fs, nperseg=nperseg, **kw)


def transmissibility(x, y, fs: float, nperseg: int | None = None):
    """``(f, |H1|)`` with ``H1 = Pxy / Pxx`` estimated from input ``x`` and output ``y``."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if nperseg is None:
        nperseg = min(x.shape[-1], int(2 ** np.floor(np.log2(max(8, x.shape[-1] // 8)))))
    f, pxy = signal.csd(x, y, fs=fs, nperseg=nperseg)
    _, pxx = signal.welch(x, fs=fs, nperseg=nperseg)
    return f, np.abs(pxy / pxx)


def model_transmissibility(model, input_name: str, output_name: str, f) -> np.ndarray:
    """``|G(j 2 pi f)|`` of a :class:`~suspension_env.physics.model.LinearModel` path."""
    sub = model.select(inputs=[input_name], outputs=[output_name])
    return np.abs(sub.freqresp(2 * np.pi * np.asarray(f, dtype=float))[0, 0])


def static_tire_loads(plant_params, g: float = G_ACC) -> np.ndarray:
    """Static tyre loads [N] of each wheel: the wheel's weight plus the body's share by
    moment balance about the axles (a full car's left and right wheels share an axle's
    load equally: its parameters are left-right symmetric).  Equals
    ``static_equilibrium(...)["tire_load"]`` (tested); written out because a parameter
    draw needs it."""
    from .params import FullCarParams, HalfCarParams, QuarterCarParams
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


def dynamic_tire_load_ratio(tire_force, static_load, axis: int = -1) -> np.ndarray:
    """``rms(F_dyn) / F_static`` per wheel (road holding; 1/3 is a usual design limit,
    since a Gaussian load then leaves the tyre on the road ~99.7 % of the time)."""
    s = np.asarray(static_load, dtype=float)
    if np.any(s <= 0):
        raise ValueError(f"static_load must be > 0, got {static_load!r}")
    return rms(tire_force, axis=axis) / s


def liftoff_fraction(tire_force, static_load) -> np.ndarray:
    """Fraction of samples in which the dynamic load would lift the tyre off."""
    f = np.asarray(tire_force, dtype=float)
    s = np.asarray(static_load, dtype=float)
    if s.ndim and f.ndim > 1:
        s = s.reshape(s.shape + (1,) * (f.ndim - s.ndim))
    return np.mean(f < -s, axis=-1)


def travel_usage(deflection, working_space: float) -> dict[str, np.ndarray]:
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
    "COMFORT_BANDS", "WeightingFilter", "a_w_rms", "comfort_label", "dynamic_tire_load_ratio",
    "iae", "liftoff_fraction", "model_transmissibility", "mtvv", "peak", "psd",
    "rms", "road_response_rms", "running_rms", "static_tire_loads", "transmissibility",
    "travel_usage", "vdv",
    "weight_fft", "weighted_acceleration", "weighting_response",
]


def road_response_rms(model, outputs, plant_params, speed: float, road_class: str | None = None,
                      gd0: float | None = None, coherence="isotropic",
                      track_width: float | None = None, weighting: str | None = None,
                      wheelbase_delay: bool = True, band=None, n_freq: int = 4000
                      ) -> dict[str, float]:
    """Stationary r.m.s. of ``outputs`` of a linear model driven by an ISO 8608 road,
    from the spectral density (no simulation)::

        S_y(f) = sum_ij H_i(f) S_ij(f) conj(H_j(f)),
        S_ij(f) = Gd(f / V) / V * rho_ij(f / V) * exp(-j 2 pi f (o_i - o_j) / V)

    with ``H_i`` the response to the road under wheel ``i`` (optionally times an ISO 2631
    ``weighting``), ``o_i`` the wheel's distance behind the front axle and ``rho_ij`` 1 on
    one track and the left/right ``coherence`` across tracks (as in
    :func:`~suspension_env.physics.road.iso8608_tracks`; a full car's default track width
    is the mean track ``tf + tr``).  Integrated over the road band at speed ``speed``.
    """
    from .road import DEFAULT_BAND, coherence_values, iso8608_psd, resolve_gd0, wheel_layout
    if isinstance(outputs, str):
        outputs = [outputs]
    V = float(speed)
    if not np.isfinite(V) or V <= 0:
        raise ValueError(f"speed must be > 0 m/s, got {speed!r}")
    g = resolve_gd0(road_class, gd0)
    band = DEFAULT_BAND if band is None else band
    wheel_track, offset = wheel_layout(plant_params, wheelbase_delay)
    nw = len(wheel_track)
    f = np.geomspace(band[0] * V, band[1] * V, int(n_freq))
    n = f / V
    G = iso8608_psd(n, g) / V
    H = model.select(inputs=[f"zr{i + 1}" for i in range(nw)], outputs=list(outputs)
                     ).freqresp(2 * np.pi * f)  # (ny, nw, nf)
    if weighting is not None:
        H = H * weighting_response(f, weighting)
    if len(set(wheel_track)) > 1:  # a full car: left and right tracks
        B = (plant_params.tf + plant_params.tr) if track_width is None else track_width
        rho_lr = coherence_values(coherence, n, B)
    else:
        rho_lr = np.ones_like(n)
    tau = np.asarray(offset) / V
    Sy = np.zeros((H.shape[0], f.size))
    for i in range(nw):
        for j in range(nw):
            rho = 1.0 if wheel_track[i] == wheel_track[j] else rho_lr
            Sij = G * rho * np.exp(-2j * np.pi * f * (tau[i] - tau[j]))
            Sy += (H[:, i] * Sij * np.conj(H[:, j])).real
    return {name: float(np.sqrt(np.trapezoid(Sy[k], f))) for k, name in enumerate(outputs)}
