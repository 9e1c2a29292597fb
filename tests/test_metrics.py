"""Metrics, load disturbances and the end-to-end passive half-car example."""

import numpy as np
import pytest

from suspension_env._optional import require
from suspension_env.demo import passive_half_car_aw
from suspension_env.physics import (
    HalfCarParams,
    IdealForce,
    IdealForceParams,
    build_linear_model,
    get_parameter_set,
    simulate,
)
from suspension_env.physics.loads import (
    EVENT_CHANNELS,
    LoadDraw,
    LoadRamp,
    LoadScenario,
    accelerating,
    braking,
    cornering,
    step_load,
)
from suspension_env.physics.metrics import (
    dynamic_tire_load_ratio,
    iae,
    liftoff_fraction,
    model_transmissibility,
    peak,
    psd,
    rms,
    static_tire_loads,
    transmissibility,
    travel_usage,
    weighted_acceleration,
)

from .conftest import HC, QC


def test_basic_statistics():
    x = np.array([3.0, -4.0, 0.0, 0.0])
    assert rms(x) == pytest.approx(2.5)
    assert peak(x) == 4.0
    assert iae(x, 0.5) == pytest.approx(3.5)


def test_welch_psd_of_white_noise():
    fs, sigma = 200.0, 0.3
    x = np.random.default_rng(1).normal(0, sigma, 200000)
    _, p = psd(x, fs)
    assert np.mean(p[5:-5]) == pytest.approx(2 * sigma**2 / fs, rel=0.03)  # one-sided


def test_transmissibility_estimate_matches_model():
    m = build_linear_model(QC, IdealForce(), IdealForceParams())
    fs = 500.0
    rng = np.random.default_rng(2)
    zr = rng.normal(0, 0.005, 200000)
    u = np.zeros((len(m.inputs), zr.size))
    u[m.input_index("zr1")[0]] = zr
    _, y = simulate(m, u, 1 / fs)
    f, T = transmissibility(zr, y[m.output_index("z")[0]], fs, nperseg=4096)
    band = (f > 0.5) & (f < 20)
    # ZOH input: compare against the model at the band's frequencies
    Tm = model_transmissibility(m, "zr1", "z", f[band])
    assert T[band] == pytest.approx(Tm, rel=0.08)
    peak_f = f[band][np.argmax(T[band])]
    assert peak_f == pytest.approx(np.sqrt(QC.ks * QC.kt / (QC.ks + QC.kt) / QC.ms)
                                   / (2 * np.pi), rel=0.15)  # body resonance


def test_static_tire_loads_closed_form_equals_stiffness_solution(asym_full_car):
    from suspension_env.physics import static_equilibrium
    for p in (QC, HC, asym_full_car, get_parameter_set("seed000_halfcar_mr").plant):
        assert static_tire_loads(p) == pytest.approx(static_equilibrium(p)["tire_load"],
                                                     rel=1e-10)


def test_tire_load_and_travel_metrics():
    loads = static_tire_loads(HC)
    F = np.vstack([np.full(100, 0.5 * loads[0]), np.r_[np.full(90, 0.1), np.full(10, -2e4)]])
    dtl = dynamic_tire_load_ratio(F, loads)
    assert dtl[0] == pytest.approx(0.5)
    assert liftoff_fraction(F, loads) == pytest.approx([0.0, 0.1])
    d = np.r_[np.full(95, 0.01), np.full(5, 0.09)]
    u = travel_usage(d, 0.08)
    assert u["peak_ratio"] == pytest.approx(0.09 / 0.08)
    assert u["exceed_fraction"] == pytest.approx(0.05)
    with pytest.raises(ValueError, match="working_space"):
        travel_usage(d, 0.0)
    with pytest.raises(ValueError, match="static_load"):
        dynamic_tire_load_ratio(F, [1.0, -1.0])


def test_load_scenarios_signs_and_shapes():
    t = np.linspace(0, 3, 3001)
    b = braking(mass=1600, decel=6.0, cg_height=0.5, t0=1.0, rise=0.5)
    T = b.evaluate(t, ("Fs", "T_pitch"))
    assert T[1, -1] == pytest.approx(-1600 * 6.0 * 0.5)  # nose-down dive moment
    assert T[1, t < 1.0].max() == 0.0 and T[1, 1250] == pytest.approx(-2400.0, rel=1e-3)
    assert accelerating(1600, 3.0, 0.5).evaluate(t)[1, -1] > 0  # squat, nose up
    assert cornering(1600, 4.0, 0.5).evaluate(t)[2, -1] == pytest.approx(3200.0)
    with pytest.raises(ValueError, match="does not have"):
        cornering(1600, 4.0, 0.5).evaluate(t, ("Fs", "T_pitch"))
    with pytest.raises(ValueError, match="load channel"):
        LoadRamp("F_yaw", 1.0)
    s = LoadScenario((LoadRamp("Fs", 100.0, 0.5, 0.0, 1.0), LoadRamp("Fs", 50.0, 0.8)))
    assert s.evaluate(np.array([0.6, 0.9, 1.1]), ("Fs",))[0] == pytest.approx([100, 150, 50])
    assert step_load("Fs", -500.0).evaluate(np.array([1.0]), ("Fs",))[0, 0] == -500.0


def test_load_draw_events_are_within_their_ranges_and_the_car_s_channels():
    """A ``LoadDraw`` gives each episode its events: only the kinds the car has inputs
    for, each starting within its ``start`` window, each magnitude
    the physics of its kind (a payload ``-m g`` held to the end; braking ``-M d h`` and a
    turn ``+-M a_y h``, back to zero after their ramp and hold) within its range."""
    draw = LoadDraw(events=3, payload_fraction=(0.05, 0.2), decel=(1.0, 6.0),
                    lat_accel=(1.0, 4.0), duration=(1.0, 5.0), rise=0.5, cg_height=0.5,
                    start=(2.0, 10.0))
    M = 1600.0
    seen = set()
    for seed in range(40):
        scenario = draw.draw(np.random.default_rng(seed), ("Fs", "T_pitch", "T_roll"), M)
        assert len(scenario.components) == 3
        for c in scenario.components:
            assert 2.0 <= c.t0 <= 10.0
            if c.channel == "Fs":
                seen.add("payload")
                assert 0.05 * M * 9.80665 <= -c.magnitude <= 0.2 * M * 9.80665
                assert c.rise == 0.0 and c.t_end == float("inf")
            elif c.channel == "T_pitch":
                seen.add("braking")
                assert 1.0 * M * 0.5 <= -c.magnitude <= 6.0 * M * 0.5
                assert 1.0 <= c.t_end - c.t0 - c.rise <= 5.0
            else:
                seen.add("cornering")
                assert 1.0 * M * 0.5 <= abs(c.magnitude) <= 4.0 * M * 0.5
        # the same generator state, the same episode
        assert draw.draw(np.random.default_rng(seed), ("Fs", "T_pitch", "T_roll"),
                         M) == scenario
    assert seen == set(EVENT_CHANNELS)
    quarter = {c.channel for s in range(20) for c in
               draw.draw(np.random.default_rng(s), ("Fs",), 250.0).components}
    assert quarter == {"Fs"}  # a quarter car meets payloads only
    assert LoadDraw(events=0).draw(np.random.default_rng(0), ("Fs",), 250.0).name == "none"
    # the data form (a run record's, a YAML file's): "random" or fields, lists as ranges
    assert LoadDraw.from_any("random") == LoadDraw()
    assert LoadDraw.from_any({"events": 1, "start": [1, 2]}) == LoadDraw(events=1,
                                                                          start=(1.0, 2.0))
    with pytest.raises(ValueError, match="unknown parameter name"):
        LoadDraw.from_any({"evnts": 1})
    for bad, match in (({"decel": (6.0, 1.0)}, "low <= high"), ({"events": -1}, "events"),
                       ({"payload_fraction": (0.0, 1.5)}, "below the body mass"),
                       ({"start": (-1.0, 2.0)}, "start"), ({"lat_accel": 3.0}, "pair")):
        with pytest.raises(ValueError, match=match):
            LoadDraw(**bad)


def test_braking_pitches_the_half_car_nose_down():
    m = build_linear_model(HC, IdealForce(), IdealForceParams())
    t = np.arange(0, 4.0, 1e-3)
    loads = braking(HC.M, 7.0, 0.55, t0=0.5).evaluate(t, ("Fs", "T_pitch"))
    u = np.zeros((len(m.inputs), t.size))
    u[m.input_index(["Fs", "T_pitch"])] = loads
    _, y = simulate(m, u, 1e-3)
    pitch = y[m.output_index("pitch")[0]]
    g = m.select(["T_pitch"], ["pitch"]).dcgain()[0, 0]
    assert pitch[-1] < 0
    assert pitch[-1] == pytest.approx(g * loads[1, -1], rel=0.05)


@pytest.mark.parametrize("method", ["filter", "fft"])
def test_weighted_acceleration_methods_agree(method):
    fs = 500.0
    t = np.arange(0, 20, 1 / fs)
    x = np.sin(2 * np.pi * 6.0 * t)
    y = weighted_acceleration(x, fs, method=method)
    from suspension_env.physics.metrics import weighting_response
    assert rms(y[2000:-2000]) == pytest.approx(abs(weighting_response(6.0)) / np.sqrt(2),
                                               rel=0.01)


def test_passive_half_car_readme_example():
    """The README example: time simulation and frequency-domain integral agree, and the
    passive seed-000 car on class C at 20 m/s is in ISO 2631's 'uncomfortable' range."""
    r = passive_half_car_aw("C", 20.0, seed=0, duration=60.0, fs=500.0)
    assert r["a_w"] == pytest.approx(r["a_w_frequency_domain"], rel=0.05)
    assert 0.3 < r["a_w"] < 1.0
    # one class rougher multiplies Gd by 4, hence a_w by 2 (linear system)
    r_d = passive_half_car_aw("D", 20.0, seed=0, duration=60.0, fs=500.0)
    assert r_d["a_w_frequency_domain"] == pytest.approx(2 * r["a_w_frequency_domain"],
                                                        rel=1e-9)


def test_optional_import_names_the_extra():
    with pytest.raises(ImportError, match=r"suspension_env\[train\]"):
        _missing("stable_baselines3")


def _missing(name):
    import sys
    saved = sys.modules.get(name)
    sys.modules[name] = None  # make the import fail even if installed
    try:
        require(name)
    finally:
        if saved is None:
            del sys.modules[name]
        else:
            sys.modules[name] = saved


def test_half_car_params_wheelbase():
    assert HalfCarParams(**HC.as_dict()).wheelbase == pytest.approx(HC.lf + HC.lr)
    assert get_parameter_set("seed000_halfcar_mr").plant.wheelbase == pytest.approx(2.4)


def test_road_response_rms_matches_full_car_simulation():
    """Spectral r.m.s. (cross-spectra with wheelbase delay and isotropic left/right
    coherence) against a time simulation of the passive seed-002 full car."""
    from suspension_env.physics.metrics import road_response_rms
    from suspension_env.physics.road import RoadInput, iso8608_tracks
    pset = get_parameter_set("seed002_fullcar_sharp")
    fc = pset.plant
    m = pset.linear_model()
    V, fs = 15.0, 400.0
    outs = ["z_acc", "pitch_acc", "roll_acc", "defl1", "tire4"]
    spec = road_response_rms(m, outs, fc, V, "C")
    rng = np.random.default_rng(5)
    sims = []
    for _ in range(3):  # average a few realisations: a sum of sines has no ensemble noise
        tracks = iso8608_tracks(rng, "C", tracks=2, track_width=fc.tf + fc.tr, n_waves=800)
        road = RoadInput.for_plant(fc, tracks)
        t = np.arange(0, 100.0, 1 / fs)
        u = np.zeros((len(m.inputs), t.size))
        u[m.input_index(["zr1", "zr2", "zr3", "zr4"])] = road.time_series(t, V)
        _, y = simulate(m, u, 1 / fs)
        sims.append(rms(y[m.output_index(outs)][:, int(5 * fs):]))
    sim = np.mean(sims, axis=0)
    assert sim == pytest.approx([spec[o] for o in outs], rel=0.08)
    # no coherence between the tracks means more roll; identical tracks mean none
    assert road_response_rms(m, "roll_acc", fc, V, "C", coherence=0.0)["roll_acc"] > \
        spec["roll_acc"]
    assert road_response_rms(m, "roll_acc", fc, V, "C", coherence=1.0)["roll_acc"] < \
        1e-6 * spec["z_acc"]
