"""``road_response_rms(spectrum="shaping_filter")`` against exact closed forms.

**The shaping-filter road in time.**  In space the track is
``dz/dx = -2 pi n00 z + 2 pi n0 sqrt(Gd0) w_x(x)`` with ``w_x`` of one-sided unit PSD,
``E[w_x(x) w_x(x')] = delta(x - x') / 2``: its PSD is
``|2 pi n0 sqrt(Gd0) / (2 pi j n + 2 pi n00)|^2 = n0^2 Gd0 / (n^2 + n00^2)``.  Driving at
``x = V t`` (``d/dt = V d/dx``)::

    dz/dt = -2 pi n00 V z + 2 pi n0 sqrt(Gd0) V w_x(V t)

and ``E[w_x(Vt) w_x(Vt')] = delta(V (t - t')) / 2 = delta(t - t') / (2 V)``, so
``V w_x(V t) = sqrt(V) w(t)`` with ``w`` of one-sided unit PSD in time::

    dz/dt = -2 pi n00 V z + 2 pi n0 sqrt(Gd0 V) w(t).

In terms of unit-intensity white noise ``xi`` (``E[xi xi'] = delta``, two-sided PSD 1),
``w = xi / sqrt(2)``: ``dz/dt = -alpha z + b xi`` with ``alpha = 2 pi n00 V``,
``b = pi n0 sqrt(2 Gd0 V)``; its stationary variance ``b^2 / (2 alpha) =
pi n0^2 Gd0 / (2 n00)`` is :func:`shaping_filter_variance` (checked below).

**Continuous closed form.**  Stack the independent road states ``W`` (one per track;
a full car's right track is ``c W1 + sqrt(1 - c^2) W2``, coherence ``c``) with one copy
``x_i`` of the model per wheel, driven by that wheel's track *without* delay:
``dX = A X dt + G dxi``.  The stationary covariance solves ``A P + P A^T + G G^T = 0``
(``scipy.linalg.solve_continuous_lyapunov``) and ``E[X(t + d) X(t)^T] = e^{A d} P`` for
``d >= 0``.  Wheel ``i`` sees its track ``tau_i = o_i / V`` late; by time invariance its
response is copy ``i``'s output delayed by ``tau_i``, so ``y(t) = sum_i C_i X(t - tau_i)``
and ``Var y = sum_ij C_i E[X(t - tau_i) X(t - tau_j)^T] C_j^T`` exactly (no frequency grid).

**Sampled closed form.**  The environments' road: per step ``dt`` each track sample is
``W_{k+1} = a W_k + q xi_k`` (:func:`shaping_filter_step`, ``dx = V dt``); a register holds
the past samples; wheel ``i`` reads ``(1 - f_i) W_{k - s_i} + f_i W_{k - s_i - 1}``
(``s_i + f_i = o_i / dx``, linear interpolation); each copy steps by exact ZOH,
``x_{k+1} = Ad x_k + Bd r_k``; ``y_k = C x_k + D r_k``.  The covariance of this finite
linear system solves ``P = F P F^T + Q`` (``solve_discrete_lyapunov``).
"""

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_lyapunov, solve_discrete_lyapunov

from suspension_env.physics import get_parameter_set, simulate
from suspension_env.physics.discretize import zoh
from suspension_env.physics.iso2631 import weighting_statespace
from suspension_env.physics.metrics import _weighted_outputs, rms, road_response_rms
from suspension_env.physics.road import (
    N0,
    RoadInput,
    iso8608_gd0,
    shaping_filter_road,
    shaping_filter_step,
    shaping_filter_variance,
    wheel_layout,
)

N00 = 0.011


def _paths(model, outputs, plant, weighting):
    nw = len(wheel_layout(plant)[0])
    sub = model.select(inputs=[f"zr{i + 1}" for i in range(nw)], outputs=list(outputs))
    A, B, C, D = sub.A, sub.B, sub.C, sub.D
    if weighting is not None:  # the weighting filter in series with every output
        A, B, C, D = _weighted_outputs(A, B, C, D, weighting_statespace(weighting))
    return A, B, C, D


def _mixing(plant, c):
    nt = max(wheel_layout(plant)[0]) + 1
    return np.array([[1.0, 0.0], [c, np.sqrt(1 - c * c)]])[:nt, :nt]


def lyapunov_rms(model, outputs, plant, V, gd0, coherence=0.0, wheelbase_delay=True,
                 weighting=None):
    """Exact stationary r.m.s. for the continuous shaping-filter road (module doc)."""
    A, B, C, D = _paths(model, outputs, plant, weighting)
    track, offset = wheel_layout(plant, wheelbase_delay)
    L = _mixing(plant, coherence)
    nt, nw, nx, ny = L.shape[0], len(track), A.shape[0], C.shape[0]
    alpha, b = 2 * np.pi * N00 * V, np.pi * N0 * np.sqrt(2 * gd0 * V)
    N = nt + nw * nx
    Aa, Ga = np.zeros((N, N)), np.zeros((N, nt))
    Aa[:nt, :nt] = -alpha * np.eye(nt)
    Ga[:nt] = b * np.eye(nt)
    Cs = []
    for i in range(nw):
        s = slice(nt + i * nx, nt + (i + 1) * nx)
        Aa[s, s] = A
        Aa[s, :nt] = np.outer(B[:, i], L[track[i]])
        Ci = np.zeros((ny, N))
        Ci[:, s] = C
        Ci[:, :nt] = np.outer(D[:, i], L[track[i]])
        Cs.append(Ci)
    P = solve_continuous_lyapunov(Aa, -Ga @ Ga.T)
    assert P[0, 0] == pytest.approx(shaping_filter_variance(gd0, N00), rel=1e-12)
    tau = np.asarray(offset) / V
    var = np.zeros((ny, ny))
    for i in range(nw):
        for j in range(nw):
            d = tau[j] - tau[i]
            E = expm(Aa * d) @ P if d >= 0 else P @ expm(Aa.T * -d)
            var += Cs[i] @ E @ Cs[j].T
    return dict(zip(outputs, np.sqrt(np.diag(var))))


def sampled_lyapunov_rms(model, outputs, plant, V, gd0, dt, coherence=0.0, weighting=None):
    """Exact stationary r.m.s. of the sampled simulation (module doc)."""
    A, B, C, D = _paths(model, outputs, plant, weighting)
    Ad, Bd = zoh(A, B, dt)
    track, offset = wheel_layout(plant)
    L = _mixing(plant, coherence)
    nt, nw, nx, ny = L.shape[0], len(track), Ad.shape[0], C.shape[0]
    a, q, _ = shaping_filter_step(gd0, N00, V * dt)
    lag = np.asarray(offset) / (V * dt)
    sh = np.floor(lag).astype(int)
    fr = lag - sh
    K = int(sh.max()) + 2  # register: W_k, W_k-1, ..., W_k-K+1
    nr = K * nt
    N = nr + nw * nx
    F, Q = np.zeros((N, N)), np.zeros((N, N))
    F[:nt, :nt] = a * np.eye(nt)
    Q[:nt, :nt] = q * q * np.eye(nt)
    for k in range(1, K):
        F[k * nt:(k + 1) * nt, (k - 1) * nt:k * nt] = np.eye(nt)
    Cy = np.zeros((ny, N))
    for i in range(nw):
        r = np.zeros(nr)  # the road under wheel i as a row over the register
        r[sh[i] * nt:(sh[i] + 1) * nt] += (1 - fr[i]) * L[track[i]]
        r[(sh[i] + 1) * nt:(sh[i] + 2) * nt] += fr[i] * L[track[i]]
        s = slice(nr + i * nx, nr + (i + 1) * nx)
        F[s, s] = Ad
        F[s, :nr] = np.outer(Bd[:, i], r)
        Cy[:, s] = C
        Cy[:, :nr] += np.outer(D[:, i], r)
    P = solve_discrete_lyapunov(F, Q, method="bilinear")
    return dict(zip(outputs, np.sqrt(np.diag(Cy @ P @ Cy.T))))


CASES = [  # (set, outputs, speed [m/s], coherence, wheelbase delay)
    ("seed001_quarter_motor", ["z", "z_acc", "defl1", "defl1_vel", "tire1", "tire_force1",
                               "zu1_vel"], 20.0, 0.0, True),
    # tire damping: the body acceleration has a direct road term; V = 13 m/s makes the
    # rear lag a non-integer number of samples at 1 ms
    ("seed000_halfcar_mr", ["z", "pitch", "z_acc", "pitch_acc", "defl1", "defl2", "tire1",
                            "tire2", "F1"], 13.0, 0.0, True),
    ("fullcar_mr", ["z", "roll", "roll_acc", "pitch_acc", "defl1", "defl4", "tire2",
                    "tire3"], 17.0, 0.5, True),
    ("seed002_fullcar_sharp", ["z", "roll_acc", "defl2", "tire4", "e1"], 25.0, 0.5, False),
]
IDS = [c[0] for c in CASES]


@pytest.mark.parametrize("name,outs,V,c,delay", CASES, ids=IDS)
def test_shaping_filter_rms_equals_continuous_lyapunov(name, outs, V, c, delay):
    pset = get_parameter_set(name)
    m, plant, g = pset.linear_model(), pset.plant, iso8608_gd0("C")
    got = road_response_rms(m, outs, plant, V, "C", spectrum="shaping_filter",
                            coherence=c, wheelbase_delay=delay)
    exact = lyapunov_rms(m, outs, plant, V, g, coherence=c, wheelbase_delay=delay)
    assert [got[o] for o in outs] == pytest.approx([exact[o] for o in outs], rel=2e-5)
    # the default spectrum is a different road: the pure power law over the ISO band
    iso = road_response_rms(m, outs, plant, V, "C", coherence=c, wheelbase_delay=delay)
    assert iso["z"] != pytest.approx(got["z"], rel=0.02)


@pytest.mark.parametrize("name,V", [("seed001_quarter_motor", 20.0),
                                    ("seed000_halfcar_mr", 13.0)])
def test_weighted_shaping_filter_rms_equals_lyapunov(name, V):
    pset = get_parameter_set(name)
    m, g = pset.linear_model(), iso8608_gd0("D")
    got = road_response_rms(m, ["z_acc"], pset.plant, V, "D", spectrum="shaping_filter",
                            weighting="Wk")["z_acc"]
    exact = lyapunov_rms(m, ["z_acc"], pset.plant, V, g, weighting="Wk")["z_acc"]
    assert got == pytest.approx(exact, rel=2e-5)


@pytest.mark.parametrize("weighting", [None, "Wk"])
@pytest.mark.parametrize("name,outs,V,c,delay", CASES[:3], ids=IDS[:3])
def test_sampled_shaping_filter_rms_equals_discrete_lyapunov(name, outs, V, c, delay,
                                                             weighting):
    pset = get_parameter_set(name)
    m, plant, g, dt = pset.linear_model(), pset.plant, iso8608_gd0("C"), 1e-3
    if weighting:
        outs = ["z_acc", "defl1"]
    got = road_response_rms(m, outs, plant, V, "C", spectrum="shaping_filter", coherence=c,
                            sample_dt=dt, weighting=weighting)
    exact = sampled_lyapunov_rms(m, outs, plant, V, g, dt, coherence=c, weighting=weighting)
    assert [got[o] for o in outs] == pytest.approx([exact[o] for o in outs], rel=2e-5)


def test_sampling_offset_is_first_order_in_dt():
    """The held road lags by half a step: outputs with a direct road term (the tire
    deflection) come out O(dt) above the continuous value, body motions do not."""
    pset = get_parameter_set("quarter_mr")
    m, outs = pset.linear_model(), ["z", "defl1", "tire1"]
    kw = dict(spectrum="shaping_filter")
    cont = road_response_rms(m, outs, pset.plant, 20.0, "C", **kw)
    rel = {dt: {o: road_response_rms(m, outs, pset.plant, 20.0, "C", sample_dt=dt, **kw)[o]
                / cont[o] - 1 for o in outs} for dt in (1e-3, 1e-4)}
    assert 0.01 < rel[1e-3]["tire1"] < 0.02
    assert rel[1e-4]["tire1"] == pytest.approx(rel[1e-3]["tire1"] / 10, rel=0.05)
    for o in ("z", "defl1"):
        assert abs(rel[1e-3][o]) < 1e-4
    # cutting the continuous integral at the 500 Hz Nyquist frequency goes the other way
    cut = road_response_rms(m, ["tire1"], pset.plant, 20.0, "C", band=(1e-6, 500 / 20.0),
                            n_freq=8000, **kw)["tire1"]
    assert cut < cont["tire1"] * (1 - 1e-3)


def test_sampled_road_under_the_rear_wheel_is_the_interpolated_track(rng):
    """What the sampled prediction assumes: at t = k dt the rear wheel of a half car
    reads the track s + f samples back, interpolated linearly."""
    hc = get_parameter_set("seed000_halfcar_mr").plant
    V, dt = 13.0, 1e-3
    dx = V * dt
    track = shaping_filter_road(rng, 60.0, dx, "C", outside="hold")[0]
    k = np.arange(400, 3000)
    zr = RoadInput.for_plant(hc, track).time_series(k * dt, V)
    lag = hc.wheelbase / dx
    s, f = int(np.floor(lag)), lag - np.floor(lag)
    assert 0.1 < f < 0.9
    tol = 1e-9 * np.abs(track.z).max()  # (x = V k dt and the grid k dx round apart)
    assert zr[0] == pytest.approx(track.z[k], abs=tol)
    assert zr[1] == pytest.approx((1 - f) * track.z[k - s] + f * track.z[k - s - 1], abs=tol)
    assert np.abs(zr[1] - track.z[k - s]).max() > 1e3 * tol  # (the interpolation matters)


@pytest.mark.slow
def test_sampled_prediction_against_a_long_simulation(rng):
    """One long simulate() run of a quarter car on a shaping_filter_road sampled at 1 ms."""
    pset = get_parameter_set("quarter_mr")
    m, V, dt, T = pset.linear_model(), 20.0, 1e-3, 1500.0
    outs = ["z", "z_acc", "defl1", "tire1"]
    pred = road_response_rms(m, outs, pset.plant, V, "C", spectrum="shaping_filter",
                             sample_dt=dt)
    track = shaping_filter_road(rng, V * T, V * dt, "C")[0]
    u = np.zeros((len(m.inputs), track.z.size))
    u[m.input_index(["zr1"])[0]] = track.z
    _, y = simulate(m, u, dt)
    sim = rms(y[m.output_index(outs)][:, int(20 / dt):])
    assert sim == pytest.approx([pred[o] for o in outs], rel=0.03)


def test_road_response_rms_argument_errors():
    pset = get_parameter_set("quarter_mr")
    m, p = pset.linear_model(), pset.plant
    with pytest.raises(ValueError, match="spectrum must be one of"):
        road_response_rms(m, "z", p, 20.0, "C", spectrum="white")
    with pytest.raises(ValueError, match="n00 applies to spectrum='shaping_filter' only"):
        road_response_rms(m, "z", p, 20.0, "C", n00=0.02)
    with pytest.raises(ValueError, match="sample_dt applies to spectrum='shaping_filter'"):
        road_response_rms(m, "z", p, 20.0, "C", sample_dt=1e-3)
    with pytest.raises(ValueError, match="band does not apply with sample_dt"):
        road_response_rms(m, "z", p, 20.0, "C", spectrum="shaping_filter", sample_dt=1e-3,
                          band=(0.01, 1.0))
    with pytest.raises(ValueError, match=r"road_response_rms\.n00 must be > 0, got -0\.01"):
        road_response_rms(m, "z", p, 20.0, "C", spectrum="shaping_filter", n00=-0.01)
    with pytest.raises(ValueError, match=r"sample_dt must be a real number, got '0\.001'"):
        road_response_rms(m, "z", p, 20.0, "C", spectrum="shaping_filter", sample_dt="0.001")
    free = m.__class__(m.A * 0.0, m.B, m.C, m.D, m.states, m.inputs, m.outputs)
    with pytest.raises(ValueError, match="not asymptotically stable"):
        road_response_rms(free, "z", p, 20.0, "C", spectrum="shaping_filter")
    # n00 is the road's low cut-off: a lower one puts more power into the body motion
    lo = road_response_rms(m, "z", p, 20.0, "C", spectrum="shaping_filter", n00=0.005)["z"]
    assert lo > road_response_rms(m, "z", p, 20.0, "C", spectrum="shaping_filter")["z"]
