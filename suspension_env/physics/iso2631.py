"""ISO 2631-1 frequency weightings (ISO 8041-1 formulae) and the comfort quantities.

``W(p) = Hh Hl Ht Hs`` with ``p = j 2 pi f`` and ``w_i = 2 pi f_i``::

    Hh = 1 / (1 + w1/(Q1 p) + (w1/p)^2)                    band-limiting high-pass
    Hl = 1 / (1 + p/(Q2 w2) + (p/w2)^2)                    band-limiting low-pass
    Ht = K (1 + p/w3) / (1 + p/(Q4 w4) + (p/w4)^2)         acceleration-velocity transition
    Hs = (w5/w6)^2 (1 + p/(Q5 w5) + (p/w5)^2) / (1 + p/(Q6 w6) + (p/w6)^2)   upward step

``Q1 = Q2 = 1/sqrt(2)``; a corner at infinity makes its factor 1.  Three ways to weight:

* :func:`weighting_response` evaluates ``W(j 2 pi f)`` directly (the reference);
* :func:`weight_fft` weights a record offline in the frequency domain (exact for a
  periodic record, no sampling error at all);
* :class:`WeightingFilter` is a causal discrete filter for streaming use.  A bilinear
  transform without prewarping warps frequency: the digital filter at ``f`` has the
  analogue response at ``(fs / pi) tan(pi f / fs)`` (Oppenheim and Schafer,
  *Discrete-Time Signal Processing*, bilinear transformation), 17.5 Hz for 16 Hz at
  ``fs = 100`` Hz, so its Wk magnitude there is 7 % low; and
  the exact ZOH equivalent is exact only for staircase inputs (its ``sinc`` droop is
  1 % at 80 Hz and 1 kHz).  So the filter is the ZOH equivalent of the analogue
  cascade (well-conditioned second-order sections) followed by a short linear-phase
  FIR magnitude equaliser fitted by least squares to ``|W|`` over the band; the
  equaliser costs ``delay_samples`` samples of pure delay and ``max_error`` reports the
  measured worst relative magnitude error over the check band.  Where the band-limiting
  low-pass ``Hl`` sits near the Nyquist frequency its ZOH equivalent aliases badly, so
  the filter is built both with ``Hl`` in the IIR part and with ``Hl`` left to the
  equaliser, and the more accurate of the two is kept.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from .discretize import zoh


@dataclass(frozen=True)
class WeightingSpec:
    """Corner frequencies [Hz] and quality factors of one ISO 2631-1 weighting."""

    name: str
    f1: float
    f2: float
    f3: float
    f4: float
    Q4: float
    f5: float
    Q5: float
    f6: float
    Q6: float
    K: float = 1.0
    use: str = ""


INF = math.inf
WEIGHTINGS = {
    "Wk": WeightingSpec("Wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, 1.0,
                        "vertical (z) whole-body vibration, seated/standing"),
    "Wd": WeightingSpec("Wd", 0.4, 100.0, 2.0, 2.0, 0.63, INF, 0.0, INF, 0.0, 1.0,
                        "horizontal (x, y) whole-body vibration"),
    "Wf": WeightingSpec("Wf", 0.08, 0.63, INF, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80, 1.0,
                        "motion sickness (vertical)"),
}

Q_BAND = 1.0 / math.sqrt(2.0)


def get_weighting(name: str) -> WeightingSpec:
    """The weighting ``"Wk"``, ``"Wd"`` or ``"Wf"`` of :data:`WEIGHTINGS`; another name
    raises ``ValueError``."""
    try:
        return WEIGHTINGS[name]
    except KeyError:
        raise ValueError(f"unknown ISO 2631 weighting {name!r}; valid: {sorted(WEIGHTINGS)}"
                         ) from None


def weighting_response(f: ArrayLike, weighting: str = "Wk") -> np.ndarray:
    """Complex ``W(j 2 pi f)`` at ``f`` [Hz] straight from the ISO 8041 product formula."""
    s = get_weighting(weighting)
    f = np.asarray(f, dtype=float)
    p = 2j * np.pi * f
    w = lambda x: 2.0 * np.pi * x  # noqa: E731
    with np.errstate(divide="ignore", invalid="ignore"):
        hh = 1.0 / (1.0 + w(s.f1) / (Q_BAND * p) + (w(s.f1) / p) ** 2)
        hh = np.where(f == 0.0, 0.0, hh)
    hl = 1.0 / (1.0 + p / (Q_BAND * w(s.f2)) + (p / w(s.f2)) ** 2)
    num_t = 1.0 if math.isinf(s.f3) else 1.0 + p / w(s.f3)
    ht = s.K * num_t / (1.0 + p / (s.Q4 * w(s.f4)) + (p / w(s.f4)) ** 2)
    if math.isinf(s.f5):
        hs = 1.0
    else:
        w5, w6 = w(s.f5), w(s.f6)
        hs = (w5 / w6) ** 2 * (1.0 + p / (s.Q5 * w5) + (p / w5) ** 2) / (
            1.0 + p / (s.Q6 * w6) + (p / w6) ** 2)
    return hh * hl * ht * hs


def weighting_sections(weighting: str = "Wk") -> list[tuple[np.ndarray, np.ndarray]]:
    """The weighting as second-order sections ``(num, den)`` in ``s`` (descending)."""
    s = get_weighting(weighting)
    w1, w2, w4 = 2 * np.pi * s.f1, 2 * np.pi * s.f2, 2 * np.pi * s.f4
    secs = [(np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / Q_BAND, w1**2])),
            (np.array([0.0, 0.0, w2**2]), np.array([1.0, w2 / Q_BAND, w2**2]))]
    if math.isinf(s.f3):
        num = np.array([0.0, 0.0, s.K * w4**2])
    else:
        w3 = 2 * np.pi * s.f3
        num = np.array([0.0, s.K * w4**2 / w3, s.K * w4**2])
    secs.append((num, np.array([1.0, w4 / s.Q4, w4**2])))
    if not math.isinf(s.f5):
        w5, w6 = 2 * np.pi * s.f5, 2 * np.pi * s.f6
        secs.append((np.array([1.0, w5 / s.Q5, w5**2]), np.array([1.0, w6 / s.Q6, w6**2])))
    return secs


@functools.lru_cache(maxsize=16)
def _weighting_statespace(weighting: str, band_lowpass: bool):
    A, B, C, D = _build_weighting_statespace(weighting, band_lowpass)
    for a in (A, B, C, D):
        a.flags.writeable = False
    return A, B, C, D


def weighting_statespace(weighting: str = "Wk", band_lowpass: bool = True
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Continuous-time ``(A, B, C, D)`` of the weighting, a series of SOS realisations
    (cached, read-only arrays).

    Useful to append the weighting to a plant so that the weighted acceleration is an
    exact linear output of the discretised model.  ``band_lowpass=False`` leaves out the
    band-limiting low-pass ``Hl``.
    """
    return _weighting_statespace(get_weighting(weighting).name, bool(band_lowpass))


def _build_weighting_statespace(weighting: str, band_lowpass: bool):
    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((1, 0))
    D = np.ones((1, 1))
    secs = weighting_sections(weighting)
    if not band_lowpass:
        secs = secs[:1] + secs[2:]
    for num, den in secs:
        # controllable canonical form of (b0 s^2 + b1 s + b2)/(s^2 + a1 s + a2) with the
        # first state scaled by w = sqrt(a2): A = [[0, w], [-w, -a1]], entries of order
        # w instead of w^2 (the 100 Hz band limit made ||A dt|| ~ 400 at 1 ms, and expm's
        # scaling and squaring pays for every factor of two of it)
        b0, b1, b2 = num
        _, a1, a2 = den
        w = math.sqrt(a2) if a2 > 0 else 1.0
        As = np.array([[0.0, w], [-w, -a1]])
        Bs = np.array([[0.0], [1.0]])
        Cs = np.array([[(b2 - b0 * a2) / w, b1 - b0 * a1]])
        Ds = np.array([[b0]])
        # series: previous output feeds this section
        n = A.shape[0]
        An = np.zeros((n + 2, n + 2))
        An[:n, :n] = A
        An[n:, :n] = Bs @ C
        An[n:, n:] = As
        Bn = np.vstack([B, Bs @ D])
        Cn = np.hstack([Ds @ C, Cs])
        Dn = Ds @ D
        A, B, C, D = An, Bn, Cn, Dn
    return A, B, C, D


def weight_fft(x: ArrayLike, fs: float, weighting: str = "Wk", axis: int = -1) -> np.ndarray:
    """Weight a record sampled at ``fs`` [Hz] in the frequency domain (treats the record
    as periodic)."""
    x = np.asarray(x, dtype=float)
    n = x.shape[axis]
    X = np.fft.rfft(x, axis=axis)
    h = weighting_response(np.fft.rfftfreq(n, 1.0 / fs), weighting)
    shape = [1] * x.ndim
    shape[axis] = h.size
    return np.fft.irfft(X * h.reshape(shape), n=n, axis=axis)


class WeightingFilter:
    """Causal discrete ISO 2631-1 weighting filter at sample rate ``fs`` [Hz].

    ``lfilter(x)`` filters whole records (zero initial state, last axis = time);
    ``reset(shape)`` / ``step(x)`` stream samples for a batch of channels of ``shape``.
    """

    def __init__(self, fs: float, weighting: str = "Wk", equalizer_order: int = 3):
        fs = float(fs)
        if not math.isfinite(fs) or fs <= 0:
            raise ValueError(f"WeightingFilter fs must be a positive sample rate, got {fs!r}")
        if int(equalizer_order) != equalizer_order or equalizer_order < 0:
            raise ValueError(f"equalizer_order must be an integer >= 0, got {equalizer_order!r}")
        self.fs = fs
        self.weighting = get_weighting(weighting).name
        self.delay_samples = int(equalizer_order)
        f = self.check_band()
        ref = np.abs(weighting_response(f, weighting))
        best = None
        for band_lowpass in (True, False):
            A, B, C, D = weighting_statespace(weighting, band_lowpass)
            self.Ad, self.Bd = zoh(A, B, 1.0 / fs)
            self.C, self.D = C, D
            self.fir = self._fit_equalizer(self.delay_samples)
            err = float(np.max(np.abs(np.abs(self.frequency_response(f)) / ref - 1.0)))
            if best is None or err < best[0]:
                best = (err, self.Ad, self.Bd, C, D, self.fir)
        #: worst relative magnitude error over :meth:`check_band`
        self.max_error, self.Ad, self.Bd, self.C, self.D, self.fir = best
        self._modal = None
        self.reset()

    def check_band(self) -> np.ndarray:
        """Frequencies [Hz] where the accuracy is measured: 0.5 Hz .. min(80 Hz, 0.4 fs)."""
        spec = get_weighting(self.weighting)
        lo = 0.5 if spec.f1 >= 0.2 else 0.1
        hi = min(80.0 if spec.f2 > 10 else 1.0, 0.4 * self.fs)
        return np.geomspace(lo, hi, 400)

    def _zoh_response(self, f) -> np.ndarray:
        z = np.exp(2j * np.pi * np.asarray(f) / self.fs)
        n = self.Ad.shape[0]
        out = np.empty(z.shape, dtype=complex)
        for k, zk in enumerate(z.ravel()):
            out.flat[k] = (self.C @ np.linalg.solve(zk * np.eye(n) - self.Ad, self.Bd)
                           + self.D)[0, 0]
        return out

    def _fit_equalizer(self, m: int) -> np.ndarray:
        if m == 0:
            return np.ones(1)
        spec = get_weighting(self.weighting)
        hi = min(0.4 * self.fs, 1.25 * (spec.f2 if spec.f2 > 10 else 1.0))
        f = np.geomspace(min(0.1, hi / 10), hi, 600)
        r = np.abs(weighting_response(f, self.weighting)) / np.abs(self._zoh_response(f))
        wT = 2 * np.pi * f / self.fs
        X = np.column_stack([np.ones_like(wT)] + [2 * np.cos(k * wT) for k in range(1, m + 1)])
        c, *_ = np.linalg.lstsq(X / r[:, None], np.ones_like(r), rcond=None)
        return np.r_[c[:0:-1], c]  # symmetric taps c_m .. c_1 c_0 c_1 .. c_m

    def frequency_response(self, f: ArrayLike, include_delay: bool = False) -> np.ndarray:
        """Complex response at ``f`` [Hz]; by default without the equaliser's pure delay."""
        f = np.asarray(f, dtype=float)
        wT = 2 * np.pi * f / self.fs
        m = self.delay_samples
        k = np.arange(-m, m + 1)
        eq = (self.fir[None, :] * np.exp(-1j * np.outer(wT.ravel(), k))).sum(axis=1)
        eq = eq.reshape(f.shape)
        if include_delay:
            eq = eq * np.exp(-1j * wT * m)
        return self._zoh_response(f) * eq

    def lfilter(self, x: ArrayLike) -> np.ndarray:
        """Filter records ``x`` (time on the last axis) from a zero state; causal.

        Same filter as :meth:`step`, run in modal coordinates (``Ad = V diag(lam) V^-1``,
        one first-order ``scipy.signal.lfilter`` per mode) for speed.
        """
        x = np.asarray(x, dtype=float)
        if self._modal is None:
            lam, V = np.linalg.eig(self.Ad)
            self._modal = (lam, np.linalg.solve(V, self.Bd[:, 0]), self.C[0] @ V)
        lam, b, c = self._modal
        y = self.D[0, 0] * x
        for lk, bk, ck in zip(lam, b, c):
            # m[j+1] = lam m[j] + b u[j], y += c m[j]  (state before the input: 1 delay)
            m = signal.lfilter([0.0, bk], [1.0, -lk], x, axis=-1)
            y = y + (ck * m).real
        return signal.lfilter(self.fir, [1.0], y, axis=-1)

    def reset(self, shape: tuple[int, ...] = ()) -> None:
        """Zero the streaming state for a batch of channels of ``shape`` (``()``: one)."""
        self._x = np.zeros(tuple(shape) + (self.Ad.shape[0],))
        self._buf = np.zeros(tuple(shape) + (self.fir.size,))

    def step(self, u: ArrayLike) -> np.ndarray:
        """Advance by one sample; returns the weighted value ``delay_samples`` late."""
        u = np.asarray(u, dtype=float)
        y = self._x @ self.C[0] + self.D[0, 0] * u
        self._x = self._x @ self.Ad.T + u[..., None] * self.Bd[:, 0]
        self._buf = np.roll(self._buf, 1, axis=-1)
        self._buf[..., 0] = y
        return self._buf @ self.fir


# ------------------------------------------------------------- comfort quantities

#: ISO 2631-1 Annex C, likely reactions to the overall weighted acceleration [m/s^2].
#: The bands overlap on purpose.
COMFORT_BANDS = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)


def comfort_label(a_w: float) -> tuple[str, ...]:
    """Every ISO 2631-1 Annex C reaction whose band contains ``a_w`` [m/s^2]."""
    a_w = float(a_w)
    if not math.isfinite(a_w) or a_w < 0:
        raise ValueError(f"a_w must be a finite value >= 0, got {a_w!r}")
    return tuple(lab for lo, hi, lab in COMFORT_BANDS
                 if (lo <= a_w < hi) or (lo == 0.0 and a_w == 0.0))


def a_w_rms(aw: ArrayLike, axis: int = -1) -> np.ndarray:
    """Overall weighted r.m.s. acceleration ``a_w`` [m/s^2] (ISO 2631-1, Eq. (1)) of the
    weighted acceleration ``aw`` [m/s^2]."""
    aw = np.asarray(aw, dtype=float)
    return np.sqrt(np.mean(aw**2, axis=axis))


def vdv(aw: ArrayLike, fs: float, axis: int = -1) -> np.ndarray:
    """Vibration dose value ``(int a_w^4 dt)^(1/4)`` [m/s^1.75] (ISO 2631-1, Eq. (5))."""
    aw = np.asarray(aw, dtype=float)
    return (np.sum(aw**4, axis=axis) / fs) ** 0.25


def running_rms(aw: ArrayLike, fs: float, tau: float = 1.0) -> np.ndarray:
    """Running r.m.s. with linear integration over the last ``tau`` seconds (Eq. (2)),
    ``sqrt(1/tau int_{t-tau}^{t} a_w^2 dt)``; the record is taken as zero before its start.
    """
    aw = np.asarray(aw, dtype=float)
    n = max(1, int(round(tau * fs)))
    c = np.cumsum(aw**2, axis=-1)
    c = np.concatenate([np.zeros(aw.shape[:-1] + (1,)), c], axis=-1)
    idx = np.arange(1, aw.shape[-1] + 1)
    lo = np.maximum(idx - n, 0)
    return np.sqrt((c[..., idx] - c[..., lo]) / n)


def mtvv(aw: ArrayLike, fs: float, tau: float = 1.0) -> np.ndarray:
    """Maximum transient vibration value: max of the 1 s running r.m.s. (Eq. (3))."""
    return np.max(running_rms(aw, fs, tau), axis=-1)
