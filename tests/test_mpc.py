"""Model predictive control (``baselines.mpc``), the preview LQR and the Wk-weighted
LQR/LQG: equivalences with the LQR, constraints held over whole episodes, preview,
batching, bad options."""

from __future__ import annotations

import control as ct
import gymnasium as gym
import numpy as np
import pytest

import baselines
import suspension_env  # noqa: F401
from baselines.base import closed_loop, rollout
from baselines.lqr import reward_cost
from baselines.mpc import MPC, discretise, road_decay_matrix
from suspension_env.envs import ENV_SPECS
from suspension_env.physics.metrics import road_response_rms
from suspension_env.physics.model import LinearModel

ENV_IDS = sorted(ENV_SPECS)


def _env(name, env_id, **kw):
    return gym.make(env_id, randomize=False, **{**baselines.env_kwargs(name, env_id), **kw})


@pytest.mark.parametrize("env_id", ["QuarterCarSharp-v0", "HalfCarMR-v0", "FullCarSharp-v0"])
def test_unconstrained_first_move_is_the_infinite_horizon_lqr(env_id):
    """With no constraint active, the first move of the QP equals the discrete LQR of the
    same stage cost (python-control's ``dlqr``, computed here independently of the MPC's
    own Riccati solution) to 1e-6 of the command limit."""
    env = _env("mpc", env_id)
    policy = MPC(env, horizon=40, semi_active="clipped" if env.unwrapped.is_semi_active
                 else "constrained")
    obs, _ = env.reset(seed=3)
    small = obs * 1e-3  # (far inside every bound: no constraint active)
    action, _ = policy.predict(small, episode_start=np.array([True]))
    uw = env.unwrapped
    n, nx = uw.n_actuators, len(uw.state_names)
    x = small[:nx] * uw.observation_scale[:nx]
    tire = small[nx:] * uw.observation_scale[nx:]
    model = policy.model
    s0 = np.zeros(model.n_states)
    s0[:nx] = x
    s0[model.road] = [x[list(uw.state_names).index(f"zu{i + 1}")] - tire[i] for i in range(n)]
    Ad, Bd, Ed = discretise(model, uw.control_dt)
    Ar = Ad + Ed @ road_decay_matrix(model, uw.control_dt)
    Cy, Dy, W, Rc = reward_cost(env, model, policy.travel_weight, policy.effort_scale)
    Mx, Mu = Cy @ Ar, Cy @ Bd + Dy
    def sym(M):  # (symmetric in exact arithmetic; python-control checks it to 1e-10)
        return 0.5 * (M + M.T)
    K, _, _ = ct.dlqr(Ar, Bd, sym(Mx.T @ W @ Mx), sym(Mu.T @ W @ Mu + Rc), Mx.T @ W @ Mu)
    expected = -np.asarray(K) @ s0 / uw.command_limit
    assert np.abs(expected).max() > 5e-5  # (a move, 50x the tolerance below: not zero)
    np.testing.assert_allclose(action, expected, atol=1e-6, rtol=0)


def test_preview_lqr_is_the_unconstrained_preview_mpc():
    """The preview LQR is the preview MPC without constraints: with the same cost, where
    none is active (the quarter motor car on class B), the two give the same commands."""
    env = _env("mpc_preview", "QuarterCarMotor-v0", road="iso:B", speed=20.0,
               episode_seconds=1.0)
    lqr = baselines.make("lqr_preview", env)
    mpc = MPC(env, preview=lqr.preview, horizon=lqr.horizon, comfort=lqr.comfort,
              effort_scale=lqr.effort_scale, travel_weight=lqr.travel_weight)
    a = rollout(mpc, env, seed=4, record=("actuator_force",))
    b = rollout(lqr, env, seed=4, record=("actuator_force",))
    assert mpc.stats["solves"] > 0 and not isinstance(mpc, type(lqr))
    np.testing.assert_allclose(a["actuator_force"], b["actuator_force"], atol=1e-6)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_whole_episodes_hold_the_constraints(env_id):
    """Over whole episodes on class D: the command never exceeds its limit (the env
    clips nothing), no QP fails (the soft working space keeps every one feasible), and
    on the MR cars the env's semi-active projection refuses nothing of what ``mpc``
    asks (beyond solver tolerance, 1e-6 of the force bound)."""
    env = _env("mpc", env_id, road="iso:D", speed=20.0, episode_seconds=2.0)
    uw = env.unwrapped
    policy = baselines.make("mpc", env)
    record = ("action_clipped",) + (("semi_active_refused",) if uw.is_semi_active else ())
    for seed in (11, 12):
        out = rollout(policy, env, seed=seed, record=record)
        assert out["steps"] == uw.episode_steps
        assert out["action_clipped"].sum() == 0
        if uw.is_semi_active:
            assert out["semi_active_refused"].max() <= 1e-6 * uw.command_limit.max()
    assert policy.stats["solves"] > 0 and policy.stats["failed"] == 0


@pytest.mark.parametrize("name", ["mpc_kalman", "mpc_kalman_preview"])
def test_the_sensor_level_mpc_is_refused_nothing_either(name):
    """On the MR half car the sensor-level MPC bounds its first command by the measured
    strut velocities (a sensor), not the filter's estimate: the damper refuses nothing."""
    env = _env(name, "HalfCarMR-v0", road="iso:C", speed=20.0, episode_seconds=2.0)
    out = rollout(baselines.make(name, env), env, seed=13, record=("semi_active_refused",))
    assert out["semi_active_refused"].max() <= 1e-6 * env.unwrapped.command_limit.max()


def test_clipped_mpc_is_refused_by_the_damper():
    """The clipped form asks for forces the damper cannot give (the env refuses them),
    the constrained form does not: the constraint is in the problem."""
    env = _env("mpc_clipped", "QuarterCarMR-v0", road="iso:C", speed=20.0,
               episode_seconds=1.0)
    out = rollout(baselines.make("mpc_clipped", env), env, seed=5,
                  record=("semi_active_refused",))
    assert np.mean(out["semi_active_refused"] > 1.0) > 0.2


@pytest.mark.parametrize("env_id,speed,gain", [("HalfCarMR-v0", 0.833, 0.1),
                                               ("HalfCarSharp-v0", 20.0, 0.2)])
def test_preview_beats_no_preview_on_the_bump(env_id, speed, gain):
    """Seed 000's bump: knowing the road ahead, ``mpc`` lowers the episode's cost against
    ``mpc`` without preview by over a tenth on seed 000's semi-active half car at the
    paper's speed (0.833 m/s) and by over a fifth on the active half car at 20 m/s."""
    kw = dict(road="bump", speed=speed, episode_seconds=4.0)
    plain = _env("mpc", env_id, **kw)
    ahead = _env("mpc_preview", env_id, **kw)
    cost_plain = -rollout(baselines.make("mpc", plain), plain, seed=0)["return"]
    cost_ahead = -rollout(baselines.make("mpc_preview", ahead), ahead, seed=0)["return"]
    assert cost_ahead < (1.0 - gain) * cost_plain


@pytest.mark.parametrize("name", ["mpc", "mpc_kalman_preview"])
def test_batched_predict_equals_row_by_row(name):
    """One batched ``predict`` over several cars equals each car run alone."""
    env_id = "HalfCarMR-v0"
    envs = [_env(name, env_id, road="iso:C", speed=20.0) for _ in range(3)]
    obs = np.stack([e.reset(seed=20 + i)[0] for i, e in enumerate(envs)])
    batch = baselines.make(name, envs[0])
    singles = [baselines.make(name, envs[0]) for _ in envs]
    start = np.ones(len(envs), dtype=bool)
    for step in range(30):
        a_batch, _ = batch.predict(obs, episode_start=start)
        a_rows = np.stack([p.predict(o, episode_start=np.array([step == 0]))[0]
                           for p, o in zip(singles, obs)])
        np.testing.assert_allclose(a_batch, a_rows, atol=1e-9)
        start[:] = False
        obs = np.stack([e.step(a)[0] for e, a in zip(envs, a_batch)])


def test_the_kalman_mpc_reads_only_sensors():
    env = _env("mpc_kalman", "HalfCarMR-v0")
    policy = baselines.make("mpc_kalman", env)
    assert not policy.privileged and baselines.is_privileged("mpc", "HalfCarMR-v0")
    assert set(policy.signals) <= set(gym.make("HalfCarMR-v0").unwrapped.observation_names)


def test_bad_options_are_refused():
    env = _env("mpc", "HalfCarMR-v0")
    with pytest.raises(ValueError, match="horizon"):
        MPC(env, horizon=0)
    with pytest.raises(ValueError, match="solver"):
        MPC(env, solver="cplex")
    with pytest.raises(ValueError, match="preview=5"):
        MPC(env, preview=5)  # (the env has no preview)
    with pytest.raises(ValueError, match="semi_active"):
        MPC(_env("mpc", "QuarterCarSharp-v0"), semi_active="clipped")
    with pytest.raises(TypeError):
        MPC(env, horizn=10)
    with pytest.raises(ValueError, match="state=None"):
        MPC(env).predict(env.reset(seed=0)[0], state=np.zeros(3))


def test_osqp_and_daqp_agree():
    """The two solvers give the same commands (to OSQP's tolerance)."""
    env = _env("mpc", "QuarterCarMR-v0", road="iso:D", speed=20.0, episode_seconds=0.5)
    a = rollout(baselines.make("mpc", env), env, seed=6, record=("actuator_force",))
    b = rollout(baselines.make("mpc", env, solver="osqp"), env, seed=6,
                record=("actuator_force",))
    np.testing.assert_allclose(a["actuator_force"], b["actuator_force"], atol=1e-2 * 3000)


@pytest.mark.parametrize("env_id", ["QuarterCarMotor-v0", "HalfCarSharp-v0"])
def test_wk_design_lowers_the_weighted_acceleration_at_equal_effort(env_id):
    """Spectral, nominal plant, class C at 20 m/s, a cost of heave comfort and effort
    only (tire, pitch and travel weights ~0): the LQR with the Wk filter in its cost
    gives a lower a_w than the unweighted design at the same r.m.s. actuator force (the
    unweighted design's effort scale bisected to match).  (With the reward's tire and
    travel terms as well the comparison is not at equal terms: weighting the heave by
    Wk, whose gain at the body mode is ~0.5, shifts the design towards the tire.)"""
    env = _env("lqr", env_id, road="iso:C", speed=20.0,
               reward_weights={"tire": 1e-9, "pitch": 1e-9, "roll": 1e-9})
    uw = env.unwrapped
    n = uw.n_actuators
    outs = [f"Fa{i + 1}" for i in range(n)]

    def rms(comfort, scale):
        K = baselines.make("lqr", env, comfort=comfort, effort_scale=scale,
                           travel_weight=1e-9)
        sys_ = closed_loop(env, K.linear_controller())
        cl = LinearModel(*(np.asarray(m, dtype=float) for m in (sys_.A, sys_.B, sys_.C, sys_.D)),
                         tuple(f"x{i}" for i in range(sys_.nstates)),
                         tuple(sys_.input_labels), tuple(sys_.output_labels))
        r = road_response_rms(cl, outs, uw.parameter_set.plant, 20.0, road_class="C")
        aw = road_response_rms(cl, ["z_acc"], uw.parameter_set.plant, 20.0, road_class="C",
                               weighting="Wk")["z_acc"]
        return aw, np.sqrt(np.mean([r[o] ** 2 for o in outs]))

    aw_wk, force_wk = rms("wk", 1.0)  # (an effort scale where the force is well above
    lo, hi = -4.0, 4.0  # the motor's back-EMF damping; log10 of the unweighted one's)
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        _, f = rms("heave", 10**mid)
        lo, hi = (mid, hi) if f > force_wk else (lo, mid)
    aw_heave, force_heave = rms("heave", 10 ** (0.5 * (lo + hi)))
    assert force_heave == pytest.approx(force_wk, rel=1e-3)
    assert aw_wk < aw_heave
