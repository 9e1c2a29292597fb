"""Plant models against closed forms and physical invariants."""

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from suspension_env.physics import (
    G_ACC,
    DCMotorBallScrew,
    HalfCarParams,
    IdealForce,
    IdealForceParams,
    MRDamper,
    QuarterCarParams,
    SharpActuator,
    build_linear_model,
    get_parameter_set,
    second_order_matrices,
    simulate,
    static_equilibrium,
)
from suspension_env.physics.model import mechanics

from .conftest import HC, QC

IDEAL = (IdealForce(), IdealForceParams())


def test_physics_layer_does_not_import_gymnasium():
    import ast
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[1] / "suspension_env" / "physics"
    for path in root.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            else:
                continue
            assert not any(n.split(".")[0] in ("gymnasium", "suspension_env") or
                           n.startswith("..envs") for n in names), path.name
            if (isinstance(node, ast.ImportFrom) and node.level >= 2
                    and node.module not in ("validation", "_optional")):
                raise AssertionError(f"{path.name} imports from outside the physics layer")


# ---------------------------------------------------------------- statics


def test_quarter_car_static_deflection():
    s = static_equilibrium(QC)
    assert s["defl"][0] == pytest.approx(-QC.ms * G_ACC / QC.ks)
    assert s["tire"][0] == pytest.approx(-(QC.ms + QC.mu) * G_ACC / QC.kt)
    assert s["tire_load"][0] == pytest.approx((QC.ms + QC.mu) * G_ACC)


def test_half_car_static_load_split_by_moment_balance():
    s = static_equilibrium(HC)
    L = HC.lf + HC.lr
    front_body = HC.M * G_ACC * HC.lr / L  # moments about the rear axle
    rear_body = HC.M * G_ACC * HC.lf / L
    assert -s["defl"] * np.array([HC.k_f, HC.k_r]) == pytest.approx([front_body, rear_body])
    assert s["tire_load"] == pytest.approx([front_body + HC.mu_f * G_ACC,
                                            rear_body + HC.mu_r * G_ACC])
    # body heave and pitch follow from the two strut points
    zf = s["zu"][0] + s["defl"][0]
    zr = s["zu"][1] + s["defl"][1]
    z, pitch = s["q_body"]
    assert zf == pytest.approx(z + HC.lf * pitch)
    assert zr == pytest.approx(z - HC.lr * pitch)


def test_full_car_static_loads(asym_full_car):
    p = asym_full_car
    s = static_equilibrium(p)
    L = p.lf + p.lr
    loads = s["tire_load"]
    assert loads.sum() == pytest.approx((p.M + 2 * p.mu_f + 2 * p.mu_r) * G_ACC)
    assert loads[0] == pytest.approx(loads[1])  # left = right: the ARB carries no load
    assert loads[0] + loads[1] == pytest.approx(p.M * G_ACC * p.lr / L + 2 * p.mu_f * G_ACC)
    assert s["q_body"][2] == pytest.approx(0.0, abs=1e-15)  # no static roll


def test_dc_compliance_from_statespace():
    # heave force on a quarter car: springs in series, 1/ks + 1/kt (python-control path)
    sys_ = build_linear_model(QC, *IDEAL).to_statespace()
    g = ct.dcgain(sys_[sys_.output_labels.index("z"), sys_.input_labels.index("Fs")])
    assert float(np.real(g)) == pytest.approx(1 / QC.ks + 1 / QC.kt, rel=1e-9)


def test_road_step_final_values_follow_geometry():
    m = build_linear_model(HC, *IDEAL)
    g = m.select(inputs=["zr1"], outputs=["z", "pitch", "defl1", "defl2", "tire1"]).dcgain()
    L = HC.lf + HC.lr
    assert g[:, 0] == pytest.approx([HC.lr / L, 1 / L, 0, 0, 0], abs=1e-12)


# ---------------------------------------------------------------- dynamics


def _undamped_qc_frequencies(p):
    a = p.ms * p.mu
    b = -(p.ms * (p.ks + p.kt) + p.mu * p.ks)
    c = p.ks * p.kt
    w2 = np.roots([a, b, c])
    return np.sort(np.sqrt(w2))


@settings(max_examples=40, deadline=None)
@given(ms=st.floats(100, 1000), mu=st.floats(15, 80), ks=st.floats(8e3, 6e4),
       kt=st.floats(1e5, 4e5))
def test_quarter_car_natural_frequencies_closed_form(ms, mu, ks, kt):
    p = QuarterCarParams(ms=ms, mu=mu, ks=ks, cs=0.0, kt=kt)
    lam = np.linalg.eigvals(build_linear_model(p, *IDEAL).A)
    assert np.abs(lam.real).max() < 1e-6 * np.abs(lam).max()
    w = np.sort(np.abs(lam.imag))[::2]
    assert w == pytest.approx(_undamped_qc_frequencies(p), rel=1e-8)


def test_seed002_example1_open_loop_eigenvalues():
    # seed 002, Example 1 prints the eigenvalues -3.95, -21.18 +- 13.09j, -83.97 (the
    # road-response poles, invariant under the controller) and the actuator -70.71 +- 70.71j
    lam = np.linalg.eigvals(get_parameter_set("seed002_quarter_sharp").linear_model().A)
    lam = lam[np.argsort(lam.real)]
    expected = np.array([-83.97, -70.71 - 70.71j, -70.71 + 70.71j, -21.18 - 13.09j,
                         -21.18 + 13.09j, -3.95])
    for e in expected:
        assert np.min(np.abs(lam - e)) < 0.01


def test_seed000_rga_matches_eq18():
    # seed 000, Eq. (18): steady-state RGA of [u1, u2] -> [z_c, phi] at M0, I0, tau0
    m = get_parameter_set("seed000_halfcar_mr").linear_model()
    G0 = m.select(inputs=["u1", "u2"], outputs=["z", "pitch"]).dcgain()
    rga = G0 * np.linalg.inv(G0).T
    assert rga == pytest.approx(np.array([[0.5833, 0.4167], [0.4167, 0.5833]]), abs=5e-5)


def test_seed000_pitch_row_signs_from_moment_balance():
    # Eq. (3) and (A1) disagree on the wheel-coupling signs of the pitch row; moment
    # balance about the CG gives +k1 b1 / I (front) and -k2 b2 / I (rear).
    pset = get_parameter_set("seed000_halfcar_mr")
    p = pset.plant
    m = pset.linear_model()
    i_pacc = m.states.index("pitch_vel")
    A = m.A
    assert A[i_pacc, m.states.index("zu1")] == pytest.approx(p.k_f * p.lf / p.I)
    assert A[i_pacc, m.states.index("zu2")] == pytest.approx(-p.k_r * p.lr / p.I)
    assert A[i_pacc, m.states.index("z")] == pytest.approx(-(p.k_f * p.lf - p.k_r * p.lr) / p.I)
    assert A[i_pacc, m.states.index("pitch")] == pytest.approx(
        -(p.k_f * p.lf**2 + p.k_r * p.lr**2) / p.I)


def test_seed001_body_row_matches_appendix_A():
    # seed 001 appendix: x_b'' row = beta [-m_w K_s, -m_w C_f, m_w K_s - I_d K_t, m_w C_f],
    # beta = 1 / (m_b (m_w + I_d) + m_w I_d); B2 = beta m_w Phi (current input)
    pset = get_parameter_set("seed001_quarter_motor")
    p, a = pset.plant, pset.actuator_params
    beta = 1.0 / (p.ms * (p.mu + a.I_d) + p.mu * a.I_d)
    m = pset.linear_model()
    row = m.A[m.states.index("z_vel")]
    cols = [m.states.index(s) for s in ("z", "z_vel", "zu1", "zu1_vel", "i1")]
    assert row[cols] == pytest.approx(beta * np.array(
        [-p.mu * p.ks, -p.mu * p.cs, p.mu * p.ks - a.I_d * p.kt, p.mu * p.cs, p.mu * a.Phi]))


def test_motor_back_emf_is_a_damper_at_low_frequency():
    pset = get_parameter_set("seed001_quarter_motor")
    p, a = pset.params()
    fast = a.replace(T_mc=1e-7, I_d=0.0)
    c_emf = a.Phi * a.K_mc * a.K_emf  # i = -K_mc K_emf v -> F = -Phi K_mc K_emf v
    mot = build_linear_model(p, DCMotorBallScrew(back_emf=True), fast)
    ref = build_linear_model(p.replace(cs=p.cs + c_emf), *IDEAL)
    w = 2 * np.pi * np.array([0.5, 1.5, 5.0, 12.0])
    h1 = mot.select(["zr1"], ["z_acc", "defl1"]).freqresp(w)
    h2 = ref.select(["zr1"], ["z_acc", "defl1"]).freqresp(w)
    assert np.abs(h1 - h2).max() < 1e-4 * np.abs(h2).max()
    no_emf = build_linear_model(p, DCMotorBallScrew(back_emf=False), fast)
    h3 = no_emf.select(["zr1"], ["defl1"]).freqresp(w)
    assert np.abs(h3 - h2[1:]).max() > 0.05 * np.abs(h2[1:]).max()


def test_motor_dc_gain_voltage_to_deflection():
    pset = get_parameter_set("seed001_quarter_motor")
    p, a = pset.params()
    g = pset.linear_model().select(["u1"], ["defl1", "Fa1", "i1"]).dcgain()[:, 0]
    assert g == pytest.approx([a.Phi * a.K_mc / p.ks, a.Phi * a.K_mc, a.K_mc])


def test_sharp_actuator_is_gamma_and_sets_strut_length():
    pset = get_parameter_set("seed002_quarter_sharp")
    a = pset.actuator_params
    m = pset.linear_model()
    w = np.array([1.0, 30.0, 100.0, 300.0])
    gam = a.wn**2 / ((1j * w) ** 2 + 2 * a.delta * a.wn * 1j * w + a.wn**2)
    assert m.select(["u1"], ["e1"]).freqresp(w)[0, 0] == pytest.approx(gam)
    # a held extension lengthens the strut by exactly that much (Eq. (10), (14))
    assert m.select(["u1"], ["defl1", "z"]).dcgain()[:, 0] == pytest.approx([1.0, 1.0])


def test_output_identities():
    for plant, act in ((HC, MRDamper()), (QC, SharpActuator())):
        m = build_linear_model(plant, act)
        n = len(mechanics(plant).mu)
        for i in range(1, n + 1):
            o = m.output_index([f"defl{i}", f"zs{i}", f"zu{i}", f"tire{i}"])
            C, D = m.C[o], m.D[o]
            assert np.allclose(C[0], C[1] - C[2]) and np.allclose(D[0], D[1] - D[2])
            zr = m.input_index(f"zr{i}")[0]
            assert np.allclose(C[3], C[2]) and D[3, zr] == -1.0


def test_to_statespace_matches_arrays():
    m = get_parameter_set("seed002_fullcar_sharp").linear_model()
    sys_ = m.to_statespace()
    w = np.array([3.0, 40.0])
    assert np.allclose(np.asarray(sys_.frequency_response(w).complex), m.freqresp(w))


def test_tire_damping_outputs_that_need_road_velocity_are_absent():
    m = get_parameter_set("seed000_halfcar_mr").linear_model()  # ct_f, ct_r > 0
    assert "zu1_acc" not in m.outputs and "tire_force1" not in m.outputs
    assert "z_acc" in m.outputs and "zu1_vel" in m.outputs
    assert "zu1_vel_shifted" in m.states


def _mech_energy(plant, model, x):
    M, _, K, _ = second_order_matrices(mechanics(plant))
    nq = M.shape[0]
    q, v = x[:nq], x[nq:2 * nq]
    return 0.5 * np.einsum("i...,ij,j...->...", v, M, v) + 0.5 * np.einsum(
        "i...,ij,j...->...", q, K, q)


@pytest.mark.parametrize("plant", ["qc", "hc", "fc", "seed000"])
def test_passive_system_never_gains_energy(plant, asym_full_car):
    plant = {"qc": QC, "hc": HC, "fc": asym_full_car,
             "seed000": get_parameter_set("seed000_halfcar_mr").plant}[plant]
    model = build_linear_model(plant, *IDEAL)
    M, _, K, _ = second_order_matrices(mechanics(plant))
    nq = M.shape[0]
    # dE/dt = x' (A' P + P A) x / 2 <= 0 for every state (road and inputs at zero)
    P = np.block([[K, np.zeros((nq, nq))], [np.zeros((nq, nq)), M]])
    Q = model.A.T @ P + P @ model.A
    assert np.linalg.eigvalsh(0.5 * (Q + Q.T)).max() <= 1e-9 * np.abs(Q).max()
    # and along simulated trajectories from random states
    rng = np.random.default_rng(3)
    x0 = rng.normal(size=model.A.shape[0]) * 0.05
    u = np.zeros((len(model.inputs), 4000))
    x, _ = simulate(model, u, 1e-3, x0)
    E = _mech_energy(plant, model, x)
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < 0.05 * E[0]


def test_undamped_system_conserves_energy():
    p = HalfCarParams(**{**HC.as_dict(), "c_f": 0.0, "c_r": 0.0})
    model = build_linear_model(p, *IDEAL)
    x0 = np.random.default_rng(4).normal(size=model.A.shape[0]) * 0.05
    x, _ = simulate(model, np.zeros((len(model.inputs), 3000)), 1e-3, x0)
    E = _mech_energy(p, model, x)
    assert np.ptp(E) < 1e-9 * E[0]


def test_inertance_enters_the_mass_matrix():
    pset = get_parameter_set("seed001_quarter_motor")
    p, a = pset.params()
    M, _, _, _ = second_order_matrices(mechanics(p), np.array([a.I_d]))
    assert M == pytest.approx(np.array([[p.ms + a.I_d, -a.I_d], [-a.I_d, p.mu + a.I_d]]))


def test_bad_model_arguments():
    with pytest.raises(ValueError, match="Actuator instance"):
        build_linear_model(QC, "mr")
    with pytest.raises(ValueError, match="needs MRDamperParams"):
        build_linear_model(QC, MRDamper(), IdealForceParams())
    with pytest.raises(ValueError, match="plant parameters"):
        build_linear_model({"ms": 1}, MRDamper())
    m = build_linear_model(QC, MRDamper())
    with pytest.raises(ValueError, match="unknown output name"):
        m.output_index("pitch")


@pytest.mark.parametrize("name", ["seed000_halfcar_mr", "seed002_fullcar_sharp",
                                  "seed002_quarter_sharp"])
def test_cached_mass_scaling_equals_full_assembly(name):
    """A draw reuses the cached model and rescales the body rows; it must equal the full
    assembly for every draw, including the first (cache miss) and repeats (hits)."""
    from suspension_env.physics.model import _build_general
    pset = get_parameter_set(name)
    rng = np.random.default_rng(11)
    for _ in range(6):
        plant, act = pset.params(pset.sample(rng))
        fast = build_linear_model(plant, pset.actuator, act)
        full = _build_general(mechanics(plant), pset.actuator.stacked_blocks(act, mechanics(
            plant).k), "ref")
        for a, b in ((fast.A, full.A), (fast.B, full.B), (fast.C, full.C), (fast.D, full.D)):
            assert np.allclose(a, b, rtol=1e-12, atol=1e-12)
        assert fast.outputs == full.outputs and fast.states == full.states


def test_seed002_passive_load_dc_gains():
    # seed 002, Section VI-A/B: passive T_Fs->zs(0) = 1.36e-5, T_Ttheta->ztheta(0) = 8.64e-6,
    # T_Tphi->zphi(0) = 2.4e-5 (T_theta = -T_pitch and z_theta = -pitch: the sign cancels)
    m = get_parameter_set("seed002_fullcar_sharp").linear_model()
    g = m.select(["Fs", "T_pitch", "T_roll"], ["z", "pitch", "roll"]).dcgain()
    assert np.diag(g) == pytest.approx([1.36e-5, 8.64e-6, 2.4e-5], rel=5e-3)
    # left-right symmetry: roll decoupled from heave and pitch
    assert np.abs(g[2, :2]).max() < 1e-12 * g[0, 0] and np.abs(g[:2, 2]).max() < 1e-12 * g[0, 0]
    # heave and pitch are coupled (lf != lr): four corners of k_eff = k kt / (k + kt) give
    # K_body = 2 k_eff [[2, lf - lr], [lf - lr, lf^2 + lr^2]]
    fc = get_parameter_set("seed002_fullcar_sharp").plant
    k_eff = fc.k_f * fc.kt_f / (fc.k_f + fc.kt_f)
    Kb = 2 * k_eff * np.array([[2, fc.lf - fc.lr], [fc.lf - fc.lr, fc.lf**2 + fc.lr**2]])
    assert g[:2, :2] == pytest.approx(np.linalg.inv(Kb), rel=1e-9)
    # Example 1, Q1 = 0: T_Fs->zs(0) = (ks + kt) / (ks kt)
    p = get_parameter_set("seed002_quarter_sharp").plant
    g1 = get_parameter_set("seed002_quarter_sharp").linear_model().select(["Fs"], ["z"])
    assert g1.dcgain()[0, 0] == pytest.approx((p.ks + p.kt) / (p.ks * p.kt))


def test_full_car_static_roll_stiffness_with_anti_roll_bars(asym_full_car):
    """Static roll under a roll moment: per axle the struts (2 k t^2) and the anti-roll bar
    (k_arb) in parallel, in series with the tires (2 kt t^2); the axles in parallel."""
    p = asym_full_car
    m = build_linear_model(p, *IDEAL).select(["T_roll"], ["roll", "z", "pitch"])
    roll, z, pitch = m.dcgain()[:, 0]

    def axle(k, k_arb, kt, t):
        return 1.0 / (1.0 / (2 * k * t**2 + k_arb) + 1.0 / (2 * kt * t**2))

    K = axle(p.k_f, p.k_arb_f, p.kt_f, p.tf) + axle(p.k_r, p.k_arb_r, p.kt_r, p.tr)
    assert roll == pytest.approx(1.0 / K, rel=1e-9)
    assert abs(z) < 1e-12 and abs(pitch) < 1e-12  # left-right symmetric: pure roll
