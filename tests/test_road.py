"""Road profiles against ISO 8608 and their own closed forms."""

import numpy as np
import pytest
from scipy import signal

from suspension_env.physics import get_parameter_set
from suspension_env.physics.road import (
    ISO8608_GD0,
    Bump,
    Chirp,
    Flat,
    Pothole,
    RoadInput,
    Sine,
    Step,
    SumOfSines,
    Tabulated,
    iso8608_band_variance,
    iso8608_class_bounds,
    iso8608_gd0,
    iso8608_psd,
    iso8608_tracks,
    isotropic_coherence,
    seed000_bump,
    shaping_filter_psd,
    shaping_filter_road,
    shaping_filter_variance,
)


def test_iso8608_class_means_and_bounds():
    assert iso8608_gd0("A") == pytest.approx(16e-6)
    assert iso8608_gd0("C") == pytest.approx(256e-6)  # seed 001's class C; seed 000's "D"
    assert iso8608_gd0("H") == pytest.approx(262144e-6)
    assert list(ISO8608_GD0) == list("ABCDEFGH")
    lo, hi = iso8608_class_bounds("B")
    assert (lo, hi) == pytest.approx((32e-6, 128e-6))
    for bad in ("I", "", "CC", 3, None):
        with pytest.raises(ValueError, match="unknown ISO 8608 road class"):
            iso8608_gd0(bad)


def test_band_variance_closed_form():
    g = 256e-6
    n = np.geomspace(0.011, 2.83, 200001)
    assert iso8608_band_variance(g, 0.011, 2.83) == pytest.approx(
        np.trapezoid(iso8608_psd(n, g), n), rel=1e-6)


def test_sum_of_sines_variance_equals_band_integral(rng):
    road = SumOfSines.iso8608(rng, "C")
    exact = iso8608_band_variance(256e-6, 0.011, 2.83)
    assert road.variance == pytest.approx(exact, rel=1e-12)
    x = np.arange(0.0, 40000.0, 0.1)
    assert np.var(road.height(x)) == pytest.approx(exact, rel=0.03)


def _band_power(f, p, lo, hi):
    m = (f >= lo) & (f < hi)
    return np.trapezoid(p[m], f[m])


@pytest.mark.parametrize("spacing", ["log", "linear"])
def test_sum_of_sines_spectrum_matches_iso_over_band(rng, spacing):
    gd0 = iso8608_gd0("D")
    road = SumOfSines.iso8608(rng, "D", n_waves=2000 if spacing == "linear" else 500,
                              spacing=spacing)
    dx = 0.1
    x = np.arange(0.0, 60000.0, dx)
    f, p = signal.welch(road.height(x), fs=1 / dx, nperseg=2**14)
    edges = np.geomspace(0.03, 2.5, 13)  # ~1/2-octave bands across the ISO band
    for lo, hi in zip(edges[:-1], edges[1:]):
        est = _band_power(f, p, lo, hi)
        target = iso8608_band_variance(gd0, lo, hi)
        assert est == pytest.approx(target, rel=0.12), (lo, hi)


def test_shaping_filter_variance_is_exact_and_dt_independent(rng):
    gd0 = iso8608_gd0("C")
    var = shaping_filter_variance(gd0, 0.011)
    for dx in (0.02, 0.25, 1.0):
        z = shaping_filter_road(rng, 200000.0, dx, "C")[0].z
        assert np.var(z) == pytest.approx(var, rel=0.08), dx
        # one-step autocorrelation exp(-2 pi n00 dx) exactly, at any dx
        r1 = np.corrcoef(z[:-1], z[1:])[0, 1]
        assert r1 == pytest.approx(np.exp(-2 * np.pi * 0.011 * dx), abs=0.003)


def test_shaping_filter_spectrum(rng):
    gd0 = iso8608_gd0("C")
    dx = 0.05
    z = shaping_filter_road(rng, 80000.0, dx, gd0=gd0)[0].z
    f, p = signal.welch(z, fs=1 / dx, nperseg=2**15)
    edges = np.geomspace(0.05, 2.0, 9)
    for lo, hi in zip(edges[:-1], edges[1:]):
        est = _band_power(f, p, lo, hi)
        n = np.linspace(lo, hi, 2000)
        own = np.trapezoid(shaping_filter_psd(n, gd0, 0.011), n)
        assert est == pytest.approx(own, rel=0.12)
        # above ~4 n00 the filter road is ISO 8608 to within 6 %
        if lo >= 0.05:
            assert own == pytest.approx(iso8608_band_variance(gd0, lo, hi), rel=0.06)


def test_wheelbase_delay_in_front_rear_cross_correlation(rng):
    hc = get_parameter_set("seed000_halfcar_mr").plant
    V = 15.0
    road = RoadInput.for_plant(hc, SumOfSines.iso8608(rng, "C"))
    fs = 200.0
    t = np.arange(0, 300.0, 1 / fs)
    zf, zr = road.time_series(t, V)
    c = signal.correlate(zr - zr.mean(), zf - zf.mean(), mode="full")
    lags = signal.correlation_lags(zr.size, zf.size, mode="full") / fs
    assert lags[np.argmax(c)] == pytest.approx(hc.wheelbase / V, abs=1.5 / fs)
    same = RoadInput.for_plant(hc, road.tracks[0], wheelbase_delay=False).time_series(t, V)
    assert np.array_equal(same[0], same[1])


def test_isotropic_left_right_coherence(rng):
    """Ensemble cross-spectrum of the two tracks is rho(n) G(n) (rho: isotropic formula).

    A single sum of sines is fully coherent line by line, so the check averages the
    cross-spectrum over independent realisations."""
    B, dx = 1.5, 0.1
    x = np.arange(0.0, 3000.0, dx)
    edges = np.array([0.03, 0.06, 0.12, 0.25, 0.5, 1.0])
    num, den = np.zeros(edges.size - 1), np.zeros(edges.size - 1)
    for _ in range(30):
        left, right = iso8608_tracks(rng, "C", tracks=2, track_width=B, n_waves=600)
        zl, zr = left.height(x), right.height(x)
        f, pxy = signal.csd(zl, zr, fs=1 / dx, nperseg=2**13)
        _, pxx = signal.welch(zl, fs=1 / dx, nperseg=2**13)
        for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
            num[i] += _band_power(f, pxy.real, lo, hi)
            den[i] += _band_power(f, pxx, lo, hi)
    for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        n = np.geomspace(lo, hi, 500)
        g = iso8608_psd(n, 1.0)
        expected = np.trapezoid(isotropic_coherence(n, B) * g, n) / np.trapezoid(g, n)
        assert num[i] / den[i] == pytest.approx(expected, abs=0.05), (lo, hi)
    assert isotropic_coherence(0.0, B) == 1.0
    assert isotropic_coherence(5.0, B) < 1e-10
    assert np.all(np.diff(isotropic_coherence(np.geomspace(0.01, 2, 50), B)) < 0)


@pytest.mark.parametrize("n", [0.02, 0.1, 0.5])
def test_isotropic_coherence_is_the_isotropic_surface_integral(n):
    """2-D spectrum S(kappa) = kappa^-3 (track PSD ~ n^-2): the cross-PSD of tracks B
    apart over the track PSD, by quadrature over the lateral wavenumber m."""
    from scipy.integrate import quad
    B = 1.5

    def spec(m):
        return (n * n + m * m) ** -1.5

    track = quad(spec, 0, np.inf)[0]
    assert track == pytest.approx(1 / n**2, rel=1e-9)  # int_0^inf: half of 2 / n^2
    cross = quad(spec, 0, np.inf, weight="cos", wvar=2 * np.pi * B)[0]
    assert cross / track == pytest.approx(float(isotropic_coherence(n, B)), rel=1e-7)


def test_constant_coherence_values():
    from suspension_env.physics.road import coherence_values
    n = np.geomspace(0.01, 3, 7)
    assert np.array_equal(coherence_values(0.5, n, 1.5), np.full(7, 0.5))
    assert np.array_equal(coherence_values(np.float64(0.25), n, 1.5), np.full(7, 0.25))
    assert coherence_values(lambda n: 0.3 + 0 * n, n, 1.5) == pytest.approx(np.full(7, 0.3))
    for bad in (1.5, -0.1):
        with pytest.raises(ValueError, match=r"coherence values must lie in \[0, 1\]"):
            coherence_values(bad, n, 1.5)
    with pytest.raises(ValueError, match="coherence.coherence must be a real number"):
        coherence_values(b"0.5", n, 1.5)
    with pytest.raises(ValueError, match="coherence must be 'isotropic'"):
        coherence_values("0.5", n, 1.5)


def test_constant_coherence_and_full_car_mapping(rng):
    fc = get_parameter_set("seed002_fullcar_sharp").plant
    left, right = shaping_filter_road(rng, 5000.0, 0.05, "B", tracks=2, coherence=0.6)
    assert np.corrcoef(left.z, right.z)[0, 1] == pytest.approx(0.6, abs=0.06)
    road = RoadInput.for_plant(fc, [left, right])
    h = road.heights(np.array([100.0]))
    L = fc.wheelbase
    assert h[:, 0] == pytest.approx([left.height(100.0), right.height(100.0),
                                     left.height(100.0 - L), right.height(100.0 - L)])
    with pytest.raises(ValueError, match="isotropic|coherence"):
        shaping_filter_road(rng, 100.0, 0.1, "B", tracks=2, coherence=1.5)
    with pytest.raises(ValueError, match="coherence must be"):
        iso8608_tracks(rng, "B", coherence="anisotropic")


def test_seed000_bump_timing_and_shape():
    V = 0.833
    b = seed000_bump(V)
    t = np.arange(0.0, 1.2, 1e-4)
    z = b.height(V * t)
    on = t[z > 0]
    assert on[0] == pytest.approx(0.1, abs=2e-4)
    assert on[-1] - on[0] == pytest.approx(0.8 / V, abs=2e-4)  # D / V, not 0.65 s
    assert z.max() == pytest.approx(0.03, rel=1e-6)
    assert np.abs(np.diff(z)).max() < 1e-3  # continuous: no jump at the window edges
    hc = get_parameter_set("seed000_halfcar_mr").plant
    t2 = np.arange(2.5, 4.0, 1e-4)
    zr = RoadInput.for_plant(hc, b).time_series(t2, V)[1]
    t_rear = t2[zr > 0][0]
    assert t_rear == pytest.approx(0.1 + hc.wheelbase / V, abs=2e-4)


@pytest.mark.parametrize("profile", [
    Bump(0.05, 1.2, start=2.0), Sine(0.01, 3.0, 0.3), Sine.at_frequency(0.01, 2.0, 10.0),
    Chirp(0.01, 0.5, 8.0, 10.0, 12.0), Chirp(0.01, 0.5, 8.0, 10.0, 12.0, sweep="linear"),
    Step(0.04, 3.0, rise=0.5), Pothole(0.06, 0.8, 1.0), Tabulated([0, 1, 2, 4], [0, .1, 0, .2]),
], ids=lambda p: type(p).__name__)
def test_slope_is_derivative_of_height(profile, rng):
    x = np.linspace(0.05, 3.95, 3901)
    x = x[np.abs(2 * x - np.round(2 * x)) > 2e-3]  # keep away from kinks at k/2 m
    h = 1e-6
    num = (profile.height(x + h) - profile.height(x - h)) / (2 * h)
    assert profile.slope(x) == pytest.approx(num, abs=1e-5 + 1e-5 * np.abs(num).max())


def test_sum_of_sines_slope(rng):
    road = SumOfSines.iso8608(rng, "A", n_waves=50)
    x = np.linspace(0, 30, 50000)  # long enough for the uniform-grid fast path
    num = np.gradient(road.height(x), x)
    assert road.slope(x)[5:-5] == pytest.approx(num[5:-5], abs=2e-4 * np.abs(num).max())
    assert road.height(x[:100]) == pytest.approx(road.height(x)[:100], abs=1e-13)


def test_deterministic_profiles():
    s = Sine.at_frequency(0.01, 2.0, 10.0)
    assert s.wavelength == pytest.approx(5.0)
    c = Chirp(0.01, 1.0, 4.0, 10.0, 5.0, sweep="log")
    assert c.frequency(np.array([0.0, 25.0, 50.0])) == pytest.approx([1.0, 2.0, 4.0])
    assert c.height(np.array([-1.0, 51.0])) == pytest.approx([0.0, 0.0])
    assert Step(0.05, 1.0).height(np.array([0.99, 1.0])) == pytest.approx([0.0, 0.05])
    assert Pothole(0.06, 0.8, 1.0).height(1.4) == pytest.approx(-0.06)
    assert Pothole(0.06, 0.8, 1.0, "rectangular").height(np.array([1.0, 1.9])) == \
        pytest.approx([-0.06, 0.0])
    assert np.all(Flat().height(np.arange(5.0)) == 0)


def test_tabulated_profile_checks():
    t = Tabulated([0.0, 1.0, 3.0], [0.0, 0.2, -0.2])
    assert t.height(2.0) == pytest.approx(0.0)
    with pytest.raises(ValueError, match="outside the table"):
        t.height(np.array([3.5]))
    assert Tabulated([0.0, 1.0], [0.0, 0.2], outside="hold").height(5.0) == pytest.approx(0.2)
    assert Tabulated([0.0, 1.0], [0.0, 0.2], outside="zero").height(5.0) == 0.0
    with pytest.raises(ValueError, match="strictly increasing"):
        Tabulated([0.0, 1.0, 1.0], [0.0, 0.1, 0.2])
    with pytest.raises(ValueError, match="finite"):
        Tabulated([0.0, 1.0], [0.0, np.nan])
    with pytest.raises(ValueError, match="equal length"):
        Tabulated([0.0, 1.0], [0.0])


def test_bad_road_arguments(rng):
    with pytest.raises(ValueError, match="speed must be >= 0"):
        RoadInput.for_plant(get_parameter_set("seed002_quarter_sharp").plant,
                            Flat()).time_series(np.arange(3.0), -5.0)
    with pytest.raises(ValueError, match="numpy.random.Generator"):
        SumOfSines.iso8608(np.random.RandomState(0), "C")
    with pytest.raises(ValueError, match="exactly one"):
        SumOfSines.iso8608(rng, "C", gd0=1e-4)
    with pytest.raises(ValueError, match="n_min < n_max"):
        SumOfSines.iso8608(rng, "C", n_min=3.0, n_max=2.0)
    with pytest.raises(ValueError, match="Bump.length"):
        Bump(0.03, -0.8)
    with pytest.raises(ValueError, match="Sine.frequency"):
        Sine.at_frequency(0.01, 0.0, 10.0)


def test_road_input_track_count_checked(rng):
    qc = get_parameter_set("seed002_quarter_sharp").plant
    fc = get_parameter_set("seed002_fullcar_sharp").plant
    with pytest.raises(ValueError, match="at most 1 track"):
        RoadInput.for_plant(qc, [Flat(), Flat()])
    with pytest.raises(ValueError, match="at most 2 track"):
        RoadInput.for_plant(fc, [Flat(), Flat(), Flat()])
    one = RoadInput.for_plant(fc, SumOfSines.iso8608(rng, "B", n_waves=20))
    h = one.heights(np.array([50.0]))
    assert h[0, 0] == h[1, 0] and h[2, 0] == h[3, 0]  # one track on both sides


# ---------------------------------------------------------------- the coarse run-in's road
def test_coarse_run_in_rows_have_the_ou_law_and_join_the_stream():
    """``RoadStream.coarse_rows`` samples the track only where a coarse run-in reads it
    (every ``every``-th physics step, front and rear axle).  Over 20 000 coarse steps of
    a half car (ISO C, 20 m/s, 1 ms, 1 m apart) the front heights have the stationary
    variance, and the mean squared differences front(c+1) - front(c) and front(c) -
    rear(c) are the OU process's ``2 sigma^2 (1 - a^d)`` over their distances (within 4
    standard errors); the rows after the coarse part continue the same track: the last
    coarse row's front height is the stream's at that step, its rear height the
    stream's to within the track's roughness between two samples."""
    from suspension_env.envs.roads import RoadStream, parse_road
    from suspension_env.physics.road import (
        SHAPING_FILTER_N00,
        iso8608_gd0,
        shaping_filter_step,
    )

    plant = get_parameter_set("seed000_halfcar_mr").plant
    speed, dt, every, n_c = 20.0, 1e-3, 50, 20000
    stream = RoadStream(parse_road("iso:C"), plant, speed, dt, np.random.default_rng(5))
    rows = [r for r in stream.coarse_rows(n_c * every, every, 777)]
    rows = np.concatenate([rows[0]] + [r[1:] for r in rows[1:]])
    assert rows.shape == (n_c + 1, 2)  # front, rear
    a, _, sigma = shaping_filter_step(iso8608_gd0("C"), SHAPING_FILTER_N00, speed * dt)
    lag = plant.wheelbase / (speed * dt)  # rear behind front, in track samples
    front, rear = rows[:, 0], rows[:, 1]
    # (the track decorrelates over 1 / (2 pi n00) = 16 m: ~1300 independent stretches)
    var_se = sigma**2 * np.sqrt(2.0 / (n_c * every * speed * dt * 2 * np.pi
                                       * SHAPING_FILTER_N00 / 2))
    assert abs(front.var() - sigma**2) < 4 * var_se
    for d, value in ((every, np.diff(front) ** 2), (lag, (front - rear) ** 2)):
        expected = 2 * sigma**2 * (1 - a**d)
        assert abs(value.mean() - expected) < 4 * value.std() / np.sqrt(value.size)
    r, _ = stream.rows(n_c * every, n_c * every + 1)
    assert r[0, 0] == front[-1]
    step = sigma * np.sqrt(2 * (1 - a))  # r.m.s. change over one track sample
    assert abs(r[0, 1] - rear[-1]) < 3 * step
