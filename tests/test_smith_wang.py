"""Seed 002's disturbance-response-decoupling controllers (quarter car, Example 1)."""

import numpy as np
import pytest

ct = pytest.importorskip("control")
gym = pytest.importorskip("gymnasium")

import suspension_env  # noqa: E402,F401
from baselines import available, make, rollout  # noqa: E402
from baselines import smith_wang as sw  # noqa: E402
from baselines.base import closed_loop  # noqa: E402

ENV_ID = "QuarterCarSharp-v0"
W = np.logspace(-1, 3, 120)
PASSIVE_EIGS = [-83.97, -3.95, -21.18 + 13.09j, -21.18 - 13.09j, -70.71 + 70.71j,
                -70.71 - 70.71j]


@pytest.fixture(scope="module")
def env():
    return gym.make(ENV_ID)


def _resp(sys_, out, inp):
    return sys_[list(sys_.output_labels).index(out), list(sys_.input_labels).index(inp)](1j * W)


def _same_set(got, printed, tol):
    """Every printed value is within tol of a computed one and vice versa."""
    got, printed = np.asarray(got), np.asarray(printed)
    return (all(np.min(np.abs(got - p)) < tol for p in printed)
            and all(np.min(np.abs(printed - g)) < tol for g in got))


def test_u2_from_the_model_is_eq19_and_u2p22_is_table1(env):
    p = sw.strut_model(env)
    plant = env.unwrapped.parameter_set.plant
    assert (p["Mb"][0, 0], p["c"][0], p["k"][0]) == pytest.approx(
        (plant.ms, plant.cs, plant.ks), rel=1e-12)
    U2 = sw.u2_filter(env)
    s = 1j * W
    assert U2(s)[0, 0] == pytest.approx(250.0 / (4000.0 * s + 12000.0), rel=1e-10)
    assert U2(s)[0, 1] == pytest.approx(np.ones_like(s), rel=1e-12)
    wn, d = 100.0, 0.7071
    table1 = 12000.0 * wn**2 / ((4000.0 * s + 12000.0) * (s**2 + 2 * d * wn * s + wn**2))
    assert np.squeeze(sw.u2_p22(env, U2)(s)) == pytest.approx(table1, rel=1e-9)
    # and U2 annihilates the road: U2 P21 = 0 from zr1
    G = env.unwrapped.linear_model()
    road = ct.interconnect([G, U2], inplist=["zr1"], outlist=["v1"], check_unused=False)
    assert np.max(np.abs(road(s))) < 1e-9 * np.max(np.abs(_resp(G, "defl1", "zr1")))


@pytest.mark.parametrize("options", [{"design": "q1"}, {"design": "hinf"},
                                     {"design": "hinf", "recompute": True}])
def test_road_responses_stay_passive(env, options):
    pol = make("smith_wang", env, **options)
    cl = closed_loop(env, pol.linear_controller())
    G = env.unwrapped.linear_model()
    for out in ("z", "zu1", "z_acc", "defl1", "tire1"):
        a, b = _resp(cl, out, "zr1"), _resp(G, out, "zr1")
        assert np.max(np.abs(a - b)) < 1e-9 * np.max(np.abs(b)), out
    # while the load response changes
    assert np.max(np.abs(_resp(cl, "z", "Fs") - _resp(G, "z", "Fs"))) > 0.1 * np.max(
        np.abs(_resp(G, "z", "Fs")))


def test_q1_eigenvalues_and_zero_static_load_response(env):
    pol = make("smith_wang", env, design="q1")
    assert pol.parameters == pytest.approx([1.08])
    cl = closed_loop(env, pol.linear_controller())
    assert _same_set(cl.poles(), PASSIVE_EIGS + [-3.00], 0.01)
    dc = cl[list(cl.output_labels).index("z"), 1].dcgain()
    passive = env.unwrapped.linear_model()
    assert abs(dc) < 1e-9 * abs(passive[0, 2].dcgain())
    # the passive static compliance is (ks + kt)/(ks kt)
    assert passive[0, 2].dcgain() == pytest.approx((12000 + 150000) / (12000 * 150000))


def test_printed_hinf_eigenvalues(env):
    cl = closed_loop(env, make("smith_wang", env).linear_controller())
    printed = [-3.95, -21.18 + 13.09j, -21.18 - 13.09j, -35.52 + 25.75j, -35.52 - 25.75j,
               -83.97, -56.52 + 64.31j, -56.52 - 64.31j, -76.44 + 93.06j, -76.44 - 93.06j]
    assert _same_set(cl.poles(), printed, 0.02)


def test_recomputed_loop_shaping_margin(env):
    """Example 1 reports a stability margin of 0.3864 for W1 = 10 (s + 80)/(s + 8)."""
    pol = make("smith_wang", env, recompute=True)
    assert pol.parameters == pytest.approx([0.3864], abs=1e-4)
    assert pol.K1.nstates == 3
    assert np.max(closed_loop(env, pol.linear_controller()).poles().real) < 0


def test_stable_at_the_corners_and_invariance_off_nominal(env):
    """Stable at the corners of the (project's) +-20 % payload box; off the nominal mass
    the road invariance holds only approximately (U2 is built for the nominal m_s)."""
    G0 = env.unwrapped.linear_model()
    for design in ("q1", "hinf"):
        pol = make("smith_wang", env, design=design)
        for corner in env.unwrapped.corner_params():
            cl = closed_loop(env, pol.linear_controller(), corner)
            assert np.max(cl.poles().real) < 0
            G = env.unwrapped.linear_model(corner)
            a, b = _resp(cl, "z", "zr1"), _resp(G, "z", "zr1")
            rel = np.max(np.abs(a - b)) / np.max(np.abs(b))
            assert 1e-4 < rel < 0.5  # not exact any more, and bounded
    assert G0.nstates == 6


def test_runs_in_the_env_and_the_road_response_is_passive_in_time(env):
    """Same seed, no load: the sampled controller (Tustin at 10 ms) leaves the body
    motion within a few per cent of the passive car's."""
    e = gym.make(ENV_ID, episode_seconds=20.0, randomize=False, road="iso:C")
    runs = {name: rollout(make(name, e), e, seed=5, record=("z", "z_acc"))
            for name in ("passive", "smith_wang")}
    zp, za = runs["passive"]["z"], runs["smith_wang"]["z"]
    assert np.sqrt(np.mean((za - zp) ** 2)) < 0.05 * np.sqrt(np.mean(zp**2))
    assert "smith_wang" in available(ENV_ID)


def test_bad_options(env):
    with pytest.raises(ValueError, match="design"):
        make("smith_wang", env, design="h2")
    with pytest.raises(ValueError, match="recompute"):
        make("smith_wang", env, design="q1", recompute=True)
    with pytest.raises(ValueError, match="does not apply"):
        make("smith_wang", gym.make("QuarterCarMR-v0"))


# ----------------------------------------------------------------------- half car
HALF = "HalfCarSharp-v0"


@pytest.fixture(scope="module")
def half():
    return gym.make(HALF)


def test_half_car_u2_is_eq56_and_u2p22_is_eq30(half):
    """Eq. (56), which is Eq. (29) with the half car's pitch z_psi (= the env's pitch,
    nose up: docs/conventions.md); U2 P22 = gamma diag(k_i / (c_i s + k_i)) (Eq. (30))."""
    U2 = sw.u2_filter(half)
    assert list(U2.input_labels) == ["z_acc", "pitch_acc", "defl1", "defl2"]
    s = 1j * W
    ms, I, lf, lr, kf, cf = 1600.0, 1000.0, 1.15, 1.35, 20000.0, 5000.0
    den = 2 * (cf * s + kf) * (lr + lf)
    H = U2(s)
    assert H[0, 0] == pytest.approx(ms * lr / den, rel=1e-9)
    assert H[0, 1] == pytest.approx(I / den, rel=1e-9)
    assert H[1, 0] == pytest.approx(ms * lf / den, rel=1e-9)
    assert H[1, 1] == pytest.approx(-I / den, rel=1e-9)
    assert H[0, 2] == pytest.approx(np.ones_like(s)) and np.all(H[0, 3] == 0)
    act = half.unwrapped.parameter_set.actuator_params  # wn 100, delta 0.707 (Section VI)
    wn, d = act.wn, act.delta
    gamma = wn**2 / (s**2 + 2 * d * wn * s + wn**2)
    P = sw.u2_p22(half, U2)(s)
    assert P[0, 0] == pytest.approx(gamma * 40000 / (10000 * s + 40000), rel=1e-9)
    assert np.max(np.abs(P[0, 1])) < 1e-12 and np.max(np.abs(P[1, 0])) < 1e-12


@pytest.mark.parametrize("recompute", [False, True])
def test_half_car_road_invariance(half, recompute):
    cl = closed_loop(half, make("smith_wang", half, recompute=recompute).linear_controller())
    G = half.unwrapped.linear_model()
    for road in ("zr1", "zr2"):
        for out in ("z", "pitch", "zu1", "zu2"):
            a, b = _resp(cl, out, road), _resp(G, out, road)
            assert np.max(np.abs(a - b)) < 1e-9 * np.max(np.abs(b)), (road, out)


def test_half_car_static_compliances(half):
    """Section VI-A: T_Fs->zs(0) = 1.32e-6 and T_Ttheta->ztheta(0) = 8.39e-7 with K_bp,
    against 1.36e-5 and 8.64e-6 passive (T_theta -> z_theta = T_pitch -> pitch)."""
    G = half.unwrapped.linear_model()
    cl = closed_loop(half, make("smith_wang", half).linear_controller())

    def dc(sys_, out, inp):
        return sys_[list(sys_.output_labels).index(out),
                    list(sys_.input_labels).index(inp)].dcgain()
    assert dc(G, "z", "Fs") == pytest.approx(1.36e-5, rel=5e-3)
    assert dc(G, "pitch", "T_pitch") == pytest.approx(8.64e-6, rel=5e-3)
    assert dc(cl, "z", "Fs") == pytest.approx(1.32e-6, rel=5e-3)
    assert dc(cl, "pitch", "T_pitch") == pytest.approx(8.39e-7, rel=5e-3)
    K = make("smith_wang", half).linear_controller()
    for corner in half.unwrapped.corner_params():
        assert np.max(closed_loop(half, K, corner).poles().real) < 0


# ----------------------------------------------------------------------- full car
FULL = "FullCarSharp-v0"
#: road inputs per mode (wheels FL, FR, RL, RR; tf = tr): front and rear bounce (the
#: bounce/pitch half car), roll, and warp
ROAD_MODES = {"front": [1, 1, 0, 0], "rear": [0, 0, 1, 1], "roll": [1, -1, 1, -1],
              "warp": [1, -1, -1, 1]}


@pytest.fixture(scope="module")
def full():
    return gym.make(FULL)


def _road(sys_, vec, out):
    idx = [list(sys_.input_labels).index(f"zr{i + 1}") for i in range(4)]
    H = np.squeeze(sys_[list(sys_.output_labels).index(out), idx](1j * W))
    return np.tensordot(np.asarray(vec, dtype=float), H, axes=(0, 0))


@pytest.mark.parametrize("recompute", [False, True])
def test_full_car_road_invariance_except_warp(full, recompute):
    """Bounce, pitch and roll road inputs: every body and wheel response as passive (to
    1e-9 of that output's largest response); the warp input is deliberately not
    invariant (Section VI-C): the wheels follow it more softly."""
    cl = closed_loop(full, make("smith_wang", full, recompute=recompute).linear_controller())
    G = full.unwrapped.linear_model()
    outs = ("z", "pitch", "roll", "zu1", "zu2", "zu3", "zu4")
    scale = {o: max(np.max(np.abs(_road(G, v, o))) for v in ROAD_MODES.values()) for o in outs}
    for mode in ("front", "rear", "roll"):
        for o in outs:
            diff = np.max(np.abs(_road(cl, ROAD_MODES[mode], o) - _road(G, ROAD_MODES[mode], o)))
            assert diff < 1e-9 * scale[o], (mode, o)
    warp = np.max(np.abs(_road(cl, ROAD_MODES["warp"], "zu1") - _road(G, ROAD_MODES["warp"],
                                                                      "zu1")))
    assert warp > 0.1 * scale["zu1"]


def test_full_car_static_compliances_and_warp_steady_state(full):
    """Section VI: heave 1.36e-5 -> 1.32e-6, pitch 8.64e-6 -> 8.39e-7, roll 2.4e-5 ->
    2.33e-6; Proposition 1: K_warp(0) = 1 makes the wheels follow a static warp of the
    road exactly, so no strut or tire force is left at the steady state."""
    G = full.unwrapped.linear_model()
    cl = closed_loop(full, make("smith_wang", full).linear_controller())

    def dc(sys_, out, inp):
        return sys_[list(sys_.output_labels).index(out),
                    list(sys_.input_labels).index(inp)].dcgain()
    for out, inp, passive, active in (("z", "Fs", 1.36e-5, 1.32e-6),
                                      ("pitch", "T_pitch", 8.64e-6, 8.39e-7),
                                      ("roll", "T_roll", 2.4e-5, 2.33e-6)):
        assert dc(G, out, inp) == pytest.approx(passive, rel=6e-3)
        assert dc(cl, out, inp) == pytest.approx(active, rel=6e-3)
    warp = np.array(ROAD_MODES["warp"], dtype=float)
    zu = sum(w * np.array([dc(cl, f"zu{j + 1}", f"zr{i + 1}") for j in range(4)])
             for i, w in enumerate(warp))
    assert zu == pytest.approx(warp, abs=1e-9)  # (z_u)_warp = (z_r)_warp
    tire = [sum(w * dc(cl, f"tire_force{j + 1}", f"zr{i + 1}") for i, w in enumerate(warp))
            for j in range(4)]
    passive_tire = [sum(w * dc(G, f"tire_force{j + 1}", f"zr{i + 1}")
                        for i, w in enumerate(warp)) for j in range(4)]
    assert np.max(np.abs(tire)) < 1e-9 * np.max(np.abs(passive_tire))
    assert np.max(np.abs(passive_tire)) > 1.0  # the passive car keeps a twist


def test_full_car_corners_and_env_run(full):
    pol = make("smith_wang", full)
    for corner in full.unwrapped.corner_params():
        assert np.max(closed_loop(full, pol.linear_controller(), corner).poles().real) < 0
    e = gym.make(FULL, episode_seconds=2.0, randomize=False)
    r = rollout(make("smith_wang", e), e, seed=0, record=("z",))
    assert r["steps"] == 200 and np.all(np.isfinite(r["z"]))
    with pytest.raises(ValueError, match="full car"):
        make("smith_wang", full, design="q1")


def test_report_parts():
    """The report's load steps (q1 holds the payload at zero, the others cut it ten-fold
    on the half and full cars), the env invariance and the off-nominal deviation."""
    from baselines import smith_wang_checks as rep
    rows = {r["controller"]: r for r in rep.load_step_table("QuarterCarSharp-v0")}
    assert abs(rows["smith_wang q1"]["steady"]) < 1e-3 * abs(rows["passive"]["steady"])
    assert abs(rows["smith_wang hinf"]["steady"]) < 0.2 * abs(rows["passive"]["steady"])
    full = rep.load_step_table(FULL)
    for load in {r["load"] for r in full}:
        by = {r["controller"]: r for r in full if r["load"] == load}
        assert abs(by["smith_wang"]["steady"]) < 0.15 * abs(by["passive"]["steady"]), load
    d = rep.road_invariance_in_the_env(FULL)
    assert set(d) == {"z", "pitch", "roll"} and max(d.values()) < 0.08
    dev = rep.invariance_off_nominal("QuarterCarSharp-v0")
    assert 0.01 < dev < 0.5
    comp = {(r["response"], r["controller"]): r["gain"] for r in rep.compliance_table(HALF)}
    assert comp[("Fs -> z", "smith_wang recomputed")] == pytest.approx(
        comp[("Fs -> z", "smith_wang")], rel=0.1)
    ws = rep.warp_road_step()
    assert ws["smith_wang"][-1] == pytest.approx(0.01, rel=1e-3)  # follows the step
    assert ws["passive"][-1] < 0.0099  # the passive car keeps a static twist
