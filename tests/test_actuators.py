"""Actuator maps, the semi-active constraint (property tests) and the MR forms."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from suspension_env.physics import (
    DCMotorBallScrew,
    IdealForce,
    IdealForceParams,
    MRDamper,
    MRDamperParams,
    get_parameter_set,
    make_actuator,
    zoh,
)

P = MRDamperParams(tau=0.02, f_max=2500.0, c_min=300.0, c_max=6000.0)
real = st.floats(-1e6, 1e6, allow_nan=False)
vel = st.floats(-5.0, 5.0, allow_nan=False)


@settings(max_examples=500, deadline=None)
@given(u=real, v=vel)
def test_projected_command_never_pushes_and_is_bounded(u, v):
    up = float(MRDamper.project_command(u, v, P))
    assert up * v <= 0.0
    assert abs(up) <= P.f_max
    if u * v <= 0 and abs(u) <= P.f_max:  # already feasible: passed through unchanged
        assert up == u


@settings(max_examples=500, deadline=None)
@given(F=st.floats(-P.f_max, P.f_max), v=vel)
def test_delivered_force_is_dissipative(F, v):
    fd = float(MRDamper.delivered_force(F, v))
    assert fd * v <= 0.0
    assert fd in (F, 0.0)


@settings(max_examples=300, deadline=None)
@given(c0=st.floats(P.c_min, P.c_max), cmd=real, dt=st.floats(1e-5, 1.0), v=vel)
def test_coefficient_form_stays_in_bounds_and_dissipates(c0, cmd, dt, v):
    c1 = float(MRDamper.coefficient_step(c0, cmd, dt, P))
    assert P.c_min - 1e-9 <= c1 <= P.c_max + 1e-9
    F = float(MRDamper.coefficient_force(c1, v))
    assert F * v <= 0.0
    assert P.c_min * abs(v) - 1e-6 <= abs(F) <= P.c_max * abs(v) + 1e-6


@settings(max_examples=300, deadline=None)
@given(F=real, v=vel)
def test_coefficient_for_desired_force(F, v):
    c = float(MRDamper.coefficient_for_force(F, v, P))
    assert P.c_min <= c <= P.c_max
    if F * v < 0 and P.c_min <= -F / v <= P.c_max:  # realisable: realised exactly
        assert -c * v == pytest.approx(F)
    if F * v >= 0:
        assert c == P.c_min


def test_seed000_eq27_alone_is_not_dissipative():
    # Eq. (27) gates on v only: it passes a force that pushes in the direction of motion
    u, v = np.array([500.0, -500.0]), np.array([0.2, 0.2])
    gated = MRDamper.seed000_eq27(u, v)
    assert gated[0] * v[0] > 0  # power injected: why the actuator projects as well
    assert np.all(MRDamper.project_command(gated, v, P) * v <= 0)
    assert MRDamper.seed000_eq27(300.0, -0.1) == 0.0


def test_force_lag_matches_first_order_step_response():
    # tau F' + F = u (seed 000, Eq. (1)): F(t) = u (1 - exp(-t / tau)) at the samples
    blocks = MRDamper().stacked_blocks(P, [0.0])
    Ad, Bd = zoh(blocks.Aa, blocks.Ba, 1e-3)
    F, out = 0.0, []
    for _ in range(100):
        F = float(Ad[0, 0] * F + Bd[0, 0] * 1000.0)
        out.append(F)
    t = 1e-3 * np.arange(1, 101)
    assert out == pytest.approx(1000.0 * (1 - np.exp(-t / P.tau)), rel=1e-12)


def test_semi_active_loop_never_injects_power():
    """Half car (seed 000) with random MR commands: the delivered force opposes the strut
    velocity at every physics step, and the lag state tracks the projected command."""
    pset = get_parameter_set("seed000_halfcar_mr")
    p, a = pset.params()
    from suspension_env.physics import build_linear_model
    mech = build_linear_model(p, IdealForce(), IdealForceParams())  # force inputs u1, u2
    dt = 1e-3
    Ad, Bd = zoh(mech.A, mech.B, dt)
    iv = mech.output_index(["defl1_vel", "defl2_vel"])
    rng = np.random.default_rng(0)
    x = rng.normal(size=mech.A.shape[0]) * 0.02
    F = np.zeros(2)
    lag = np.exp(-dt / a.tau)
    powers = []
    for _ in range(3000):
        ni = len(mech.inputs)
        v = mech.C[iv] @ x  # zero road: no D term
        cmd = rng.uniform(-a.f_max * 2, a.f_max * 2, 2)
        up = MRDamper.project_command(cmd, v, a)
        F = up + (F - up) * lag
        fd = MRDamper.delivered_force(F, v)
        powers.append(fd * v)
        u = np.zeros(ni)
        u[:2] = fd
        x = Ad @ x + Bd @ u
        assert np.all(np.abs(fd) <= a.f_max)
    assert np.max(powers) <= 0.0
    assert np.min(powers) < 0.0  # it does act


def test_action_mapping_and_limits():
    assert IdealForce().from_action(np.array([-1.0, 0.5]), IdealForceParams(100.0)) == \
        pytest.approx([-100.0, 50.0])
    m = get_parameter_set("seed001_quarter_motor").actuator_params
    assert DCMotorBallScrew().command_limit(m) == m.v_max
    assert MRDamper.coefficient_from_action([-1, 0, 1], P) == pytest.approx(
        [P.c_min, 0.5 * (P.c_min + P.c_max), P.c_max])


def test_command_clipping_counts_and_rejects_nan():
    p = IdealForceParams(1000.0)
    u, n = IdealForce().clip_command([200.0, -1500.0, 1000.0, 3000.0], p)
    assert u == pytest.approx([200.0, -1000.0, 1000.0, 1000.0]) and n == 2
    m = get_parameter_set("seed001_quarter_motor").actuator_params
    u, n = DCMotorBallScrew().clip_command(60.0, m)
    assert float(u) == m.v_max and n == 1
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match="NaN or inf"):
            MRDamper().clip_command([0.0, bad], P)


def test_bad_actuator_options():
    with pytest.raises(ValueError, match="unknown actuator kind 'hydraulic'"):
        make_actuator("hydraulic")
    with pytest.raises(ValueError, match="back_emf must be bool"):
        DCMotorBallScrew(back_emf="yes")


def test_mr_damper_has_one_form():
    # the force-lag model is the only one; a coefficient-commanding controller uses the
    # static coefficient_* utilities, so there is no option that nothing reads
    assert not hasattr(MRDamper, "FORMS")
    with pytest.raises(TypeError):
        MRDamper(form="coefficient")
    with pytest.raises(TypeError):
        make_actuator("mr", form="coefficient")
    assert repr(make_actuator("mr")) == "MRDamper()"
    assert MRDamper() == MRDamper() and hash(MRDamper()) == hash(MRDamper())
