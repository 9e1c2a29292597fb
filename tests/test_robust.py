"""Seed 001's robust baselines: the LFT against the env's model, the weights, the
synthesis, the runtime, robustness at the corners and the r.m.s. on the paper's road."""

import itertools

import numpy as np
import pytest

ct = pytest.importorskip("control")
pytest.importorskip("slycot")
pytest.importorskip("dkpy")
gym = pytest.importorskip("gymnasium")

import suspension_env  # noqa: E402,F401
from baselines import available, env_kwargs, make, robust, robust_plant, rollout  # noqa: E402
from baselines.base import closed_loop  # noqa: E402
from baselines.robust_plant import (  # noqa: E402
    FIELD,
    PARAMETRIC,
    PRINTED,
    PROJECT,
    MotorQuarterCar,
    close_uncertainty,
    generalized_plant,
    uncertain_core,
)

ENV_ID = "QuarterCarMotor-v0"
OUT = ["z_acc", "defl1", "tire1", "defl1_vel"]


@pytest.fixture(scope="module")
def env():
    return gym.make(ENV_ID, **env_kwargs("mu", ENV_ID))


@pytest.fixture(scope="module")
def car(env):
    return MotorQuarterCar.from_env(env)


@pytest.fixture(scope="module")
def hinf(env):
    return make("hinf", env)


@pytest.fixture(scope="module")
def mu(env):
    return make("mu", env)


@pytest.fixture(scope="module")
def hinf_printed(env):
    return make("hinf", env, weights="printed")


@pytest.fixture(scope="module")
def mu_printed(env):
    return make("mu", env, weights="printed")


def _sub(sys_, outputs, inputs):
    return sys_[[list(sys_.output_labels).index(o) for o in outputs],
                [list(sys_.input_labels).index(i) for i in inputs]]


W_GRID = np.logspace(-1, 3, 80)


def _max_rel_diff(a, b, w=W_GRID):
    Ha, Hb = a(1j * w), b(1j * w)
    return np.max(np.abs(Ha - Hb)) / np.max(np.abs(Ha))


# ----------------------------------------------------------------------- the model
def test_lft_equals_the_env_model_at_random_parameters(env, car):
    """F_u(core, diag(delta)) is linear_model(params(delta)) for the five real
    uncertainties, on the voltage plant (the env's own input)."""
    uw = env.unwrapped
    core = uncertain_core(car, "voltage")
    rng = np.random.default_rng(3)
    for _ in range(6):
        d = rng.uniform(-1, 1, 5)
        params = {FIELD[c]: getattr(car, c) * (1 + PARAMETRIC[c] * x)
                  for c, x in zip(PARAMETRIC, d)}
        ref = _sub(uw.linear_model(params), OUT, ["zr1", "u1"])
        assert _max_rel_diff(ref, close_uncertainty(core, d)) < 1e-9


def test_paper_plant_is_the_env_plant_with_the_back_emf_cancelled(env, car):
    """V_bat = u + K_emf SWS' on the env's voltage plant gives the paper's V_act plant."""
    G = _sub(env.unwrapped.linear_model(), OUT, ["zr1", "u1"])
    # V = u + K_emf SWS' closed around G by hand: A + B_u K_emf C_SWS'
    A = np.asarray(G.A) + np.asarray(G.B)[:, [1]] * car.K_emf @ np.asarray(G.C)[[3]]
    C = np.asarray(G.C) + np.asarray(G.D)[:, [1]] * car.K_emf @ np.asarray(G.C)[[3]]
    paper = ct.ss(A, G.B, C, G.D)
    mine = close_uncertainty(uncertain_core(car, "paper"), np.zeros(5))
    assert _max_rel_diff(paper, mine) < 1e-9
    # the back-EMF is a large electrical damper: 47.7 V s/m, ~1,900 N s/m at zero volts
    assert car.K_emf == pytest.approx(2 * np.pi * 0.1518 / 0.02, rel=1e-9)
    assert car.Phi * car.K_mc * car.K_emf == pytest.approx(1896, rel=1e-3)


def test_motor_weight_covers_the_gain_and_lag_uncertainty(car):
    """Eq. (34): |G_m/G_m0 - 1| < |W_m| for K_mc +-10 %, T_mc +-20 % (whole box)."""
    w = np.logspace(-1, 5, 400)
    Wm = np.abs(ct.tf(*robust_plant.W_M)(1j * w))
    worst = np.zeros_like(w)
    for k, t in itertools.product(np.linspace(0.9, 1.1, 9), np.linspace(0.8, 1.2, 9)):
        rel = np.abs(k * (car.T_mc * 1j * w + 1) / (t * car.T_mc * 1j * w + 1) - 1)
        worst = np.maximum(worst, rel)
    assert np.all(worst < Wm)
    assert np.max(worst / Wm) > 0.95  # and it is tight (the paper fitted it)


def test_printed_ba_weight_is_not_a_4_to_8_hz_weight():
    num, den = PRINTED.W_z1
    assert sorted(np.abs(np.roots(den))) == pytest.approx([0.2143, 3364.6], rel=1e-3)
    assert np.abs(np.roots(num)) == pytest.approx([120.13, 120.13], rel=1e-3)
    w = np.logspace(-2, 4, 300)
    mag = np.abs(ct.tf(*PRINTED.W_z1)(1j * w))
    assert mag.max() < 1.1e-3
    band = (w > 25) & (w < 50)
    assert mag[band].max() < mag[w < 1].min()  # it falls through 4-8 Hz


@pytest.mark.parametrize("weights", [PRINTED, PROJECT], ids=["printed", "project"])
def test_generalized_plant_shapes_and_road_channel(car, weights):
    P = generalized_plant(car, weights)
    assert P.ninputs == 6 + 3 + 1 and P.noutputs == 6 + 4 + 2
    P0 = generalized_plant(car, weights, uncertain=False)
    assert P0.ninputs == 4 and P0.noutputs == 6
    # the nominal plant's road -> y2 is alpha2 * SWS/x_g * W_i (a constant or a filter)
    core = close_uncertainty(uncertain_core(car, "paper"), np.zeros(5))
    W_i = weights.W_i if isinstance(weights.W_i, tuple) else ((weights.W_i,), (1.0,))
    ref = _sub(core, ["SWS"], ["xg"]) * ct.tf(*W_i) * robust_plant.ALPHA2
    assert _max_rel_diff(ct.ss(ref), _sub(P0, ["y2"], ["w"])) < 1e-9


def test_weights_are_named_or_given():
    """weights= takes "printed", "project" or a Weights; anything else names the
    choices."""
    assert robust_plant.resolve_weights("printed") is PRINTED
    assert robust_plant.resolve_weights("project") is PROJECT
    mine = PRINTED.replace(ba_gain=2.0)
    assert robust_plant.resolve_weights(mine) is mine
    for bad in ("paper", None, 0.1):
        with pytest.raises(ValueError, match=r"\['printed', 'project'\]"):
            robust_plant.resolve_weights(bad)


def test_project_road_weight_is_the_iso8608_spectrum():
    """|W_i(j 2 pi f)|^2 is the class C road's displacement PSD at 20 m/s (ISO 8608,
    Gd(f/V)/V, one-sided) above the band's lower edge, and flattens below it."""
    from suspension_env.physics.road import DEFAULT_BAND, iso8608_gd0, iso8608_psd
    V = 20.0
    f = np.logspace(0, 1.7, 20)  # 1-50 Hz, well above n_lo V = 0.22 Hz
    W = np.abs(ct.tf(*PROJECT.W_i)(2j * np.pi * f)) ** 2
    iso = iso8608_psd(f / V, iso8608_gd0("C")) / V
    assert W == pytest.approx(iso, rel=0.05)
    assert np.abs(np.roots(PROJECT.W_i[1])) == pytest.approx(2 * np.pi * DEFAULT_BAND[0] * V)


def test_project_ba_weight_covers_4_to_8_hz_and_not_tire_hop(car):
    """W_z1 (project) is largest over 4-8 Hz, 0.4 of it below 1.6 Hz, and at the tire-hop
    invariant frequency sqrt(K_t/m_w) (14.6 Hz) under half its 4-8 Hz level."""
    f = np.logspace(-1, 2, 400)
    mag = np.abs(ct.tf(*PROJECT.W_z1)(2j * np.pi * f))
    assert 3.5 < f[np.argmax(mag)] < 8.0
    band = mag[(f >= 4) & (f <= 8)]
    assert band.min() > 0.7 * mag.max()
    assert mag[0] == pytest.approx(0.4 * 4.0, rel=0.02)  # 0.4 k_ba, k_ba = 4
    hop = np.sqrt(car.kt / car.mw) / (2 * np.pi)
    assert hop == pytest.approx(14.6, abs=0.1)
    assert np.abs(ct.tf(*PROJECT.W_z1)(2j * np.pi * hop)) < 0.5 * band.min()


# ----------------------------------------------------------------------- synthesis
def test_hinf_synthesis_achieves_its_gamma(car):
    P = generalized_plant(car, uncertain=False)
    K, gamma = robust.hinf_synthesis(P, 2, 1)
    cl = P.lft(K)
    assert np.max(cl.poles().real) < 0
    achieved = ct.linfnorm(cl)[0]
    assert achieved <= gamma * (1 + 1e-6)
    assert achieved > 0.9 * gamma


def test_controllers_read_the_paper_sensors_and_command_the_voltage(env, hinf, mu):
    for pol in (hinf, mu):
        K = pol.linear_controller()
        assert list(K.input_labels) == ["z_acc", "defl1", "defl1_vel"]
        assert list(K.output_labels) == ["u1"]
        # the back-EMF compensation is a direct K_emf on the strut velocity
        assert np.asarray(K.D)[0, 2] == pytest.approx(pol.car.K_emf)
    assert set(available(ENV_ID)) >= {"hinf", "mu"}
    assert "hinf" not in available("HalfCarMR-v0")


def test_nominal_closed_loop_equals_the_design_loop(env, car, hinf):
    """Closing linear_controller() on linear_model() by name gives the loop the design
    saw (the paper's plant with its K on the scaled sensors)."""
    cl = closed_loop(env, hinf.linear_controller())
    core = close_uncertainty(uncertain_core(car, "paper"), np.zeros(5))
    K = hinf.design.K
    sens = ct.ss([], [], [], np.diag([robust_plant.ALPHA1, robust_plant.ALPHA2]),
                 inputs=["BA", "SWS"], outputs=["y1", "y2"])
    Kn = ct.ss(K.A, K.B, K.C, K.D, inputs=["y1", "y2"], outputs=["u"])
    ref = ct.interconnect([core, sens, Kn], inplist=["xg"], outlist=["BA", "SWS", "DTD"],
                          check_unused=False)
    assert _max_rel_diff(ref, _sub(cl, ["z_acc", "defl1", "tire1"], ["zr1"])) < 1e-7


@pytest.mark.parametrize("which", ["project", "printed"])
def test_mu_controller_is_stable_at_every_corner(env, mu, mu_printed, which):
    """Continuous loops from linear_controller() and linear_model(corner), and the
    sampled loops the env runs at the baseline's control_dt (1 ms)."""
    from baselines.mu_checks import corner_stability
    mu = mu if which == "project" else mu_printed
    s = corner_stability(env, mu)
    assert s["corners"] == 128
    assert s["nominal"] < 0 and s["unstable"] == 0
    K = mu.linear_controller()
    assert env.unwrapped.control_dt == robust.CONTROL_DT
    radii = [robust.sampled_loop_radius(env, K, c) for c in env.unwrapped.corner_params()]
    assert max(radii) < 1.0


def test_mu_on_the_default_control_rate_is_a_clear_error():
    """Sampled at the envs' default 10 ms the paper-plant mu loop is unstable: making the
    baseline there says so and names the control_dt to use."""
    e = gym.make(ENV_ID)
    mu = make("mu", gym.make(ENV_ID, control_dt=0.001), weights="printed")
    assert robust.sampled_loop_radius(e, mu.linear_controller()) > 1.0
    with pytest.raises(ValueError, match="control_dt=0.001"):
        make("mu", e, weights="printed")
    make("hinf", e, weights="printed")  # stable there (if degraded): allowed


def test_hinf_controller_is_not_robustly_stable(env, hinf_printed):
    """The nominal design (printed weights) loses stability at corners of the box (as
    the paper's mu analysis says: its RS mu is above 1)."""
    from baselines.mu_checks import corner_stability
    s = corner_stability(env, hinf_printed)
    assert s["nominal"] < 0 and s["unstable"] > 0


def test_mu_robust_stability_bound_below_one(mu_printed, hinf_printed):
    """The printed weights' mu controller: complex and mixed bounds, the real-vertex
    lower bound, and the H-infinity controller destabilised inside the box."""
    from baselines.mu_checks import mu_curves, real_vertex_margin
    mu, hinf = mu_printed, hinf_printed
    c = mu_curves(mu, omega=np.logspace(-1, 3, 13))
    assert c["rs"].max() < 1.0
    assert np.all(c["rp"] >= c["rs"] - 1e-6)  # RP includes RS
    assert mu.history and len(mu.history) == mu.design.n_iterations + 1
    # the real-vertex lower bound lies below the upper bounds, and the nominal
    # H-infinity design is destabilised by a real perturbation inside the box;
    # and the mixed bound (the five parameters real) lies between the two
    k = real_vertex_margin(mu)
    fine = mu_curves(mu, omega=np.logspace(-1, 3, 25), performance=False, mixed=True)
    assert 1.0 / k <= fine["rs_mixed"].max() + 1e-3
    assert np.all(fine["rs_mixed"] <= fine["rs"] * (1 + 3e-3))
    assert real_vertex_margin(hinf) < 1.0


def test_passive_reference_rms_matches_a_lyapunov_solution(car):
    """The C_p car's spectral r.m.s. on the shaping-filter road equals the stationary
    covariance of the car + road filter (ct.lyap), an independent computation."""
    from suspension_env.physics.road import iso8608_gd0, shaping_filter_variance
    n00, V = 0.011, 20.0
    rms = robust.paper_passive_rms(car, spectrum="shaping_filter", n00=n00)
    m = _sub(robust.paper_passive_model(car).to_statespace(), ["z_acc", "defl1", "tire1"],
             ["zr1"])
    a = 2 * np.pi * n00 * V
    q = 2 * a * shaping_filter_variance(iso8608_gd0("C"), n00)
    A = np.block([[np.asarray(m.A), np.asarray(m.B)],
                  [np.zeros((1, m.nstates)), -a * np.ones((1, 1))]])
    C = np.hstack([np.asarray(m.C), np.asarray(m.D)])
    G = np.r_[np.zeros(m.nstates), 1.0][:, None]
    X = ct.lyap(A, q * G @ G.T)
    expect = np.sqrt(np.diag(C @ X @ C.T))
    got = [rms["z_acc"], rms["defl1"], rms["tire1"]]
    assert got == pytest.approx(expect, rel=2e-3)
    assert "i1" not in robust.paper_passive_model(car).states  # no motor


def test_rms_on_the_paper_road(env, car, hinf_printed, mu_printed):
    """Printed weights: BA cut against the paper's passive car and SWS within the
    17.7 mm of Section 4.2, from the closed loops' spectra (the numbers are in
    docs/baselines.md)."""
    hinf, mu = hinf_printed, mu_printed
    ref = robust.paper_passive_rms(car)
    h = robust.stationary_rms(closed_loop(env, hinf.linear_controller()), car)
    assert 1 - h["z_acc"] / ref["z_acc"] > 0.25
    assert h["defl1"] < car.extras["sws_rms_limit"]
    m = robust.stationary_rms(closed_loop(env, mu.linear_controller()), car)
    assert m["defl1"] < car.extras["sws_rms_limit"]
    # the documented shortfall: the committed mu controller raises BA against the C_p
    # car (the paper reports a 39.81 % cut; docs/baselines.md says why)
    assert m["z_acc"] > ref["z_acc"]
    # the env's passive car (the unpowered motor) is within 2 % of the C_p car
    motor = robust.stationary_rms(env.unwrapped.linear_model(), car)
    for k in ref:
        assert motor[k] == pytest.approx(ref[k], rel=0.02)


def test_policies_run_in_the_env(env, hinf):
    e = gym.make(ENV_ID, episode_seconds=2.0, randomize=False, **env_kwargs("hinf", ENV_ID))
    for name in ("hinf", "mu"):
        r = rollout(make(name, e), e, seed=0, record=("z_acc", "action_clipped"))
        assert r["steps"] == 2000 and np.all(np.isfinite(r["z_acc"]))
        assert "termination" not in r["info"]


def test_bad_options_are_errors(env):
    with pytest.raises(ValueError, match="plant"):
        make("hinf", env, plant="battery")
    with pytest.raises(ValueError, match="fit_order"):
        make("mu", env, fit_order=-1)
    with pytest.raises(ValueError, match="does not apply"):
        make("mu", gym.make("QuarterCarMR-v0"))
    with pytest.raises(ValueError, match="motor quarter car"):
        MotorQuarterCar.from_env(gym.make("QuarterCarMR-v0"))
    with pytest.raises(ValueError, match="order"):
        make("hinf", env, order=0)
    for name in ("hinf", "mu"):
        with pytest.raises(ValueError, match=r"weights must be one of \['printed', 'project'\]"):
            make(name, env, weights="paper")


@pytest.mark.parametrize("weights", [PRINTED, PROJECT], ids=["printed", "project"])
def test_the_cache_is_keyed_to_the_car_and_the_options(car, weights):
    key = robust.cache_key(car, "paper", 1, 4, weights)
    assert robust.load_design(key, weights) is not None  # the committed controller
    assert robust.load_design(robust.cache_key(car, "voltage", 1, 4, weights),
                              weights) is not None
    heavier = MotorQuarterCar(**{**car.__dict__, "mb": car.mb * 1.1})
    assert robust.cache_key(heavier, "paper", 1, 4, weights) != key
    assert robust.cache_key(car, "paper", 2, 4, weights) != key
    assert robust.cache_key(car, "paper", 1, 4, weights.replace(ba_gain=2.0)) != key
    other = PROJECT if weights is PRINTED else PRINTED
    assert robust.cache_key(car, "paper", 1, 4, other) != key
    # an entry is taken only for the weights it was designed with
    assert robust.load_design(key, other) is None


def test_missing_robust_extra_is_named(monkeypatch, car):
    import importlib.util
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "dkpy" else real(name, *a))
    with pytest.raises(ImportError, match=r"robust.*\[robust\]"):
        robust.design_mu(car)


def test_reduced_controller_keeps_its_properties(env, car):
    """Balanced truncation of the mu controller keeps corner stability and the r.m.s."""
    from baselines.mu_checks import corner_stability
    full = make("mu", env, weights="printed")
    red = make("mu", env, weights="printed", order=12)
    assert red.design.K.nstates == 12 and red.design.reduced_from == full.design.K.nstates
    assert corner_stability(env, red)["unstable"] == 0
    a = robust.stationary_rms(closed_loop(env, full.linear_controller()), car)
    b = robust.stationary_rms(closed_loop(env, red.linear_controller()), car)
    for k in a:
        assert b[k] == pytest.approx(a[k], rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("which", ["project", "printed"])
def test_dk_iteration_reproduces_the_committed_mu_controller(env, car, mu, mu_printed, which):
    """Rerunning the D-K iteration with the default settings gives the committed
    controller (its history, and its closed loop's r.m.s. on the paper's road)."""
    mu = mu if which == "project" else mu_printed
    d = robust.design_mu(car, weights=robust_plant.WEIGHT_SETS[which])
    assert np.array(d.history) == pytest.approx(np.array(mu.history), rel=1e-3)
    fresh = robust.runtime_controller(d, car)
    a = robust.stationary_rms(closed_loop(env, mu.linear_controller()), car)
    b = robust.stationary_rms(closed_loop(env, fresh), car)
    for k in a:
        assert b[k] == pytest.approx(a[k], rel=1e-3)


# ----------------------------------------------------------------------- the project weights
def test_project_hinf_meets_its_targets(env, car, hinf):
    """The default H-infinity design (project weights), nominal plant, the paper's road:
    BA cut >= 40 % against the C_p car, SWS within 17.7 mm, DTD at most 1.25 C_p's."""
    from baselines.mu_checks import TARGETS, nominal_figures
    f = nominal_figures(env, hinf.linear_controller())
    assert f["ba_cut"] >= TARGETS["hinf_ba_cut"]
    assert f["sws"] <= car.extras["sws_rms_limit"]
    assert f["dtd_ratio"] <= TARGETS["dtd_ratio"]


def test_project_mu_meets_its_targets_nominal_and_at_every_corner(env, car, mu):
    """The default mu design (project weights): BA cut >= 33 % nominal and >= 25 % at the
    worst of the 128 corners (each against the C_p car with that corner's body, spring
    and tire), SWS within 17.7 mm at the nominal plant and every corner, DTD at most
    1.25 C_p's, every corner stable as a continuous loop and sampled at 1 ms."""
    from baselines.mu_checks import TARGETS, corner_figures, nominal_figures
    limit = car.extras["sws_rms_limit"]
    f = nominal_figures(env, mu.linear_controller())
    assert f["ba_cut"] >= TARGETS["mu_ba_cut"]
    assert f["sws"] <= limit
    assert f["dtd_ratio"] <= TARGETS["dtd_ratio"]
    c = corner_figures(env, mu.linear_controller())
    assert c["corners"] == 128 and c["unstable"] == 0
    assert c["worst_ba_cut"] >= TARGETS["mu_corner_ba_cut"]
    assert c["sws"] <= limit
    assert env.unwrapped.control_dt == robust.CONTROL_DT and c["sampled_radius"] < 1.0


def test_corner_passive_car_shares_the_corner_body_spring_and_tire(car):
    """The reference at a corner is the C_p car with that corner's m_b, K_s, K_t (and
    C_p, not the motor's C_f); at the nominal parameters it is the nominal C_p car."""
    corner = {"ms": car.mb * 0.8, "ks": car.ks * 1.2, "kt": car.kt * 1.1, "cs": 1.0,
              "Phi": 1.0}
    m = robust.paper_passive_model(car, corner)
    ref = robust.paper_passive_model(car)
    A, A0 = np.asarray(m.A), np.asarray(ref.A)
    assert not np.allclose(A, A0)
    plant = car.extras["passive_plant"]
    import dataclasses

    from suspension_env.physics.actuators import IdealForce
    from suspension_env.physics.model import build_linear_model
    expect = build_linear_model(dataclasses.replace(plant, ms=corner["ms"], ks=corner["ks"],
                                                    kt=corner["kt"]), IdealForce())
    assert np.allclose(A, np.asarray(expect.A))
    nominal = {"ms": car.mb, "ks": car.ks, "kt": car.kt}
    assert np.allclose(np.asarray(robust.paper_passive_model(car, nominal).A), A0)


def test_project_mu_robust_stability_mixed_bound_below_one(mu):
    """Robust stability over the paper's uncertainty: the mixed-mu upper bound (five
    real parameters, the complex motor block) below 1 on a coarse grid (the full
    61-point grid and the robust-performance bound: the slow test below)."""
    from baselines.mu_checks import mu_curves
    c = mu_curves(mu, omega=np.logspace(-1, 3, 9), performance=False, mixed=True)
    assert c["rs_mixed"].max() < 1.0
    assert np.all(c["rs_mixed"] <= c["rs"] * (1 + 3e-3))


@pytest.mark.slow
def test_project_mu_mixed_bounds_over_the_report_grid(mu):
    """The mixed-mu robust-stability bound below 1 at every frequency of the report's
    grid (robust.MU_OMEGA, 61 points), and the robust-performance bound, reported in
    docs/baselines.md, finite and at least the robust-stability one."""
    from baselines.mu_checks import mu_curves
    c = mu_curves(mu, omega=robust.MU_OMEGA, mixed=True)
    assert len(c["omega"]) == 61 and c["rs_mixed"].max() < 1.0
    assert np.all(np.isfinite(c["rp_mixed"]))
    assert np.all(c["rp_mixed"] >= c["rs_mixed"] * (1 - 3e-3))


@pytest.mark.parametrize("name", ["hinf", "mu"])
def test_project_designs_simulated_match_the_spectrum(env, car, name):
    """Simulated in the env (nominal plant, class C at 20 m/s, 2 x 60 s at 1 ms) the BA,
    SWS and DTD r.m.s. are within 5 % of the spectral figures on the same road."""
    from baselines.mu_checks import TARGETS, simulated_rms
    sim = simulated_rms(name, 60.0)
    pol = make(name, env)
    pred = robust.stationary_rms(closed_loop(env, pol.linear_controller()), car,
                                 spectrum="shaping_filter", n00=0.011)
    for k in ("z_acc", "defl1", "tire1"):
        assert sim[k] == pytest.approx(pred[k], rel=TARGETS["simulated"])
