"""The baselines: one SB3-style interface, every baseline on every env it applies to,
batch = row by row, the discretised controller against the continuous closed loop, and
the reference controllers beating the passive car."""

import control as ct
import gymnasium as gym
import numpy as np
import pytest

import baselines
import suspension_env  # noqa: F401  (registers the ids)
from suspension_env.envs import ENV_SPECS
from suspension_env.physics import simulate

IDS = sorted(ENV_SPECS)


def _env(name, env_id, **kw):
    return gym.make(env_id, **baselines.env_kwargs(name, env_id), **kw)


def test_registry_and_clear_errors():
    assert baselines.available("HalfCarSharp-v0") == [
        "passive", "lqr", "lqg", "mpc", "mpc_kalman", "lqr_preview", "mpc_preview",
        "mpc_kalman_preview", "smith_wang"]
    assert "mpc_clipped" in baselines.available("QuarterCarMR-v0")
    assert set(baselines.available("HalfCarMR-v0")) >= {"skyhook", "groundhook", "hybrid",
                                                         "add", "sh_add", "lqr", "lqg"}
    assert baselines.signals("passive", "HalfCarMR-v0") == []
    assert baselines.signals("skyhook", "QuarterCarMR-v0") == ["zs1_vel", "defl1_vel"]
    assert baselines.signals("lqr", "QuarterCarSharp-v0") == list(
        gym.make("QuarterCarSharp-v0").unwrapped.state_names) + ["tire1"]
    with pytest.raises(ValueError, match="unknown baseline"):
        baselines.make("fuzzy", gym.make("HalfCarMR-v0"))
    with pytest.raises(ValueError, match="does not apply"):
        baselines.make("skyhook", gym.make("HalfCarSharp-v0"))
    with pytest.raises(ValueError, match=r"reads \['zs1_vel', 'zs1_acc'\].*observation="):
        baselines.make("add", gym.make("QuarterCarMR-v0", observation=["defl1_vel"]))
    with pytest.raises(ValueError, match="full_state|observation="):
        baselines.make("lqr", gym.make("QuarterCarSharp-v0"))
    with pytest.raises(ValueError, match="law"):
        baselines.make("skyhook", gym.make("HalfCarMR-v0"), law="sometimes")
    assert baselines.make("lqr", _env("lqr", "HalfCarMR-v0")).privileged
    with pytest.raises(ValueError, match="observation must have shape"):
        baselines.make("passive", gym.make("HalfCarMR-v0")).predict(np.zeros(3))


#: baselines run on the nominal plant only here, and why (docs/baselines.md, seed 001)
NOT_ROBUST = {
    "hinf": "seed 001's nominal design: unstable at 64 of the 128 corners "
            "(tests/test_robust.py), as the paper's mu analysis says",
    "mu": "runs at 1 kHz: its 128 corner runs are baselines.mu_checks' and "
          "tests/test_robust.py's (none reaches the bump stop with the project weights)",
}


#: (baseline, env id) -> the episodes of the corner test that may end early, and why
RARE_ENDS = {("lqg", "QuarterCarMotor-v0"):
             1}  # (the design search's choice, effort scale 100: the better return; its
#                  strut reaches the bump stop in 1 of these 130 runs and in 1 of 256 10-s
#                  corner runs on other roads, where the slower 1e4 design does in none)


@pytest.mark.parametrize("env_id", IDS)
def test_every_baseline_runs_on_corners_and_draws(env_id):
    """Class C at 20 m/s, 2 s: every corner plant of the env's uncertainty box and two
    random draws, no termination (but the rare ends listed in ``RARE_ENDS``), finite
    actions."""
    env0 = gym.make(env_id)
    corners = env0.unwrapped.corner_params()
    for name in baselines.available(env_id):
        env = _env(name, env_id, episode_seconds=2.0)
        policy = baselines.make(name, env)
        plants = ([env0.unwrapped.nominal_params] if name in NOT_ROBUST
                  else [*corners, None, None])
        ended = []
        for k, pinned in enumerate(plants):
            opts = None if pinned is None else {"params": pinned}
            obs, _ = env.reset(seed=k, options=opts)
            policy.reset()
            done = False
            while not done:
                action, _ = policy.predict(obs)
                assert action.shape == env.action_space.shape and np.all(np.isfinite(action))
                obs, _, term, trunc, info = env.step(action)
                if term:
                    ended.append((pinned, info.get("termination")))
                done = term or trunc
        assert len(ended) <= RARE_ENDS.get((name, env_id), 0), (name, ended)


@pytest.mark.parametrize("name,env_id", [("skyhook", "HalfCarMR-v0"), ("sh_add", "FullCarMR-v0"),
                                         ("lqr", "HalfCarSharp-v0"), ("lqg", "QuarterCarMotor-v0"),
                                         ("lqg", "FullCarMR-v0")])
def test_batch_predict_equals_row_by_row(name, env_id):
    """The vector env's batch through one predict equals each row through its own policy
    (a dynamic controller keeps one state per row; episode_start resets rows)."""
    kw = {"observation": baselines.observation(name, env_id), "max_episode_steps": 30}
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **kw)
    batch = baselines.make(name, gym.make(env_id, **kw))
    rows = [baselines.make(name, gym.make(env_id, **kw)) for _ in range(3)]
    obs, _ = venv.reset(seed=4)
    state, start = None, np.ones(3, dtype=bool)
    for _ in range(45):  # past an episode end (autoreset rows)
        act, state = batch.predict(obs, state=state, episode_start=start)
        for i, p in enumerate(rows):
            if start[i]:
                p.reset()
            a_i, _ = p.predict(obs[i])
            assert np.allclose(act[i], a_i, rtol=1e-6, atol=1e-6)
        obs, _, term, trunc, _ = venv.step(act)
        start = term | trunc
    if isinstance(batch, baselines.LinearPolicy) and batch.linear_controller().nstates:
        with pytest.raises(ValueError, match="state must have shape"):
            batch.predict(obs, state=np.zeros((2, 1)))


@pytest.mark.parametrize("env_id,name", [("QuarterCarMotor-v0", "lqg"),
                                         ("QuarterCarMotor-v0", "lqr"),
                                         ("HalfCarSharp-v0", "lqg")])
def test_discretised_controller_reproduces_the_continuous_closed_loop(env_id, name):
    """The env with the controller discretised (Tustin) at 10 ms, against the continuous
    closed loop ``interconnect([linear_model(), linear_controller()])`` (closed by
    name) simulated at the physics rate on the same road from the same state.  On class
    A no command reaches the actuator's limit, so the loop is linear in both; they
    differ only by sampling the measurements and holding the command (the motor's
    current lag and the Sharp actuator put closed-loop poles at 30-80 Hz, near the
    50 Hz Nyquist frequency): the r.m.s. body acceleration agrees within 8 % and the
    trajectories correlate > 0.98 (measured: 1.03-1.07, 0.987-0.998).  On the motor car
    at effort scale 1e4: the default there (100, the better return in the sampled env)
    is a faster design whose sampled loop departs from the continuous one (on class A
    its a_w is several times the continuous loop's), which the discrete-time designs
    (``mpc``, the preview LQR) avoid."""
    from suspension_env.physics.model import LinearModel
    # (Sharp: a slower filter, see docs; motor: the slower design, above)
    kw = {"noise_floor": 0.3} if "Sharp" in env_id else {"effort_scale": 1e4}
    env = gym.make(env_id, randomize=False, record_road=True, road="iso:A",
                   episode_seconds=5.0, run_in_seconds=0,
                   observation=baselines.observation(name, env_id))
    uw = env.unwrapped
    policy = baselines.make(name, env, **kw)
    obs, _ = env.reset(seed=0)
    x_start = uw.state
    zacc, clipped = [], 0
    for _ in range(500):
        a, _ = policy.predict(obs)
        obs, _, _, _, info = env.step(a)
        zacc.append(info["z_acc"])
        clipped += info["action_clipped"]
    assert clipped == 0
    plant, K = uw.linear_model(), policy.linear_controller()
    n = uw.n_actuators
    roads = [f"zr{i + 1}" for i in range(n)]
    loop = ct.interconnect(
        [plant, K], inputs=roads, outputs=["z_acc"], check_unused=False,
        connections=[[f"{K.name}.{s}", f"{plant.name}.{s}"] for s in K.input_labels]
        + [[f"{plant.name}.u{i + 1}", f"{K.name}.u{i + 1}"] for i in range(n)])
    model = LinearModel(*(np.asarray(m) for m in (loop.A, loop.B, loop.C, loop.D)),
                        tuple(f"x{i}" for i in range(loop.nstates)), tuple(roads),
                        ("z_acc",))
    x0 = np.zeros(loop.nstates)  # [plant, controller]: the car at rest, the filter at 0
    x0[:plant.nstates] = x_start
    _, y = simulate(model, uw.input_signal()[:n, :5001], uw.physics_dt, x0=x0)
    want, got = y[0, uw.substeps::uw.substeps][:500], np.array(zacc)
    assert np.sqrt(np.mean(got**2)) == pytest.approx(np.sqrt(np.mean(want**2)), rel=0.08)
    assert np.corrcoef(got, want)[0, 1] > 0.98


def test_skyhook_law_eq27_and_semi_active_forces():
    env = gym.make("QuarterCarMR-v0")
    sky = baselines.make("skyhook", env, c_sky=1000.0)
    zs = np.array([[1.0], [1.0], [-1.0], [-1.0]])
    v = np.array([[0.5], [-0.5], [0.5], [-0.5]])
    # seed 000 Eq. (27): -c_sky zs' passed only while the strut extends (v > 0)
    assert sky.force(zs, v, None)[:, 0].tolist() == [-1000.0, 0.0, 1000.0, 0.0]
    karnopp = baselines.make("skyhook", env, c_sky=1000.0, law="karnopp")
    assert karnopp.force(zs, v, None)[:, 0].tolist() == [-1000.0, 0.0, 0.0, 1000.0]
    for name in ("groundhook", "hybrid", "add", "sh_add"):
        p = baselines.make(name, gym.make("QuarterCarMR-v0",
                                          observation=baselines.observation(name,
                                                                            "QuarterCarMR-v0")))
        rng = np.random.default_rng(0)
        zs, v, acc = (rng.normal(size=(200, 1)) for _ in range(3))
        f = p.force(zs, v, acc)
        assert np.all(f * v <= 0.0)  # every law asks for a dissipative force


def _metrics(name, env_id, seeds=3, **kw):
    env = _env(name, env_id, randomize=False, **kw)
    policy = baselines.make(name, env)
    return [baselines.rollout(policy, env, seed=s)["metrics"] for s in range(seeds)]


def test_skyhook_beats_passive_on_the_half_car():
    """HalfCarMR-v0, class C at 20 m/s, nominal plant, 3 seeds x 10 s: the Wk-weighted
    r.m.s. body acceleration with skyhook is below passive's on every seed."""
    sky = [m["a_w"] for m in _metrics("skyhook", "HalfCarMR-v0")]
    passive = [m["a_w"] for m in _metrics("passive", "HalfCarMR-v0")]
    assert all(s < 0.95 * p for s, p in zip(sky, passive))


@pytest.mark.parametrize("env_id", ["QuarterCarSharp-v0", "HalfCarSharp-v0",
                                    "QuarterCarMotor-v0"])
def test_lqr_and_lqg_beat_passive_on_the_active_cars(env_id):
    passive = np.mean([m["a_w"] for m in _metrics("passive", env_id, seeds=2)])
    for name in ("lqr", "lqg"):
        aw = np.mean([m["a_w"] for m in _metrics(name, env_id, seeds=2)])
        assert aw < 0.9 * passive, (name, aw, passive)


def test_lqr_follows_the_reward_weights():
    """The LQR's cost is the env's reward weights: on FullCarSharp-v0 with the pitch and
    roll weights at 0.1 instead of 0.5 the design still builds (its Q, rounded, once
    failed python-control's symmetry check there) and trades pitch and roll for heave,
    on the same episodes."""
    low = {"pitch": 0.1, "roll": 0.1}
    default = _metrics("lqr", "FullCarSharp-v0", seeds=2)
    light = _metrics("lqr", "FullCarSharp-v0", seeds=2, reward_weights=low)
    for m0, m1 in zip(default, light):
        assert m1["pitch_acc_rms"] > 1.1 * m0["pitch_acc_rms"]
        assert m1["roll_acc_rms"] > 1.1 * m0["roll_acc_rms"]
        assert m1["a_w"] < m0["a_w"]


def test_evaluate_policy_scores_baselines_like_agents():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    env = gym.make("QuarterCarMR-v0", episode_seconds=1.0)
    for name in ("passive", "skyhook"):
        mean, _ = evaluate_policy(baselines.make(name, env), env, n_eval_episodes=2)
        assert np.isfinite(mean) and mean < 0


def test_default_skyhook_gain_beats_its_half_and_double():
    """The stored default gain (the search of ``python -m reports.skyhook``)
    against half and twice itself, same episodes: it is the best of the three, and all
    beat passive."""
    from baselines.semi_active import C_SKY_DEFAULT, skyhook_gain_search
    c = C_SKY_DEFAULT["HalfCarMR-v0"]
    aw = skyhook_gain_search("HalfCarMR-v0", gains=(c / 2, c, 2 * c))
    assert aw[c] <= min(aw[c / 2], aw[2 * c])
    assert max(aw[g] for g in (c / 2, c, 2 * c)) < aw[0.0]


def _closed_loop_poles(plant, controller):
    """Poles of the loop closed by name (controller inputs = plant outputs, plant
    u1..un = controller outputs)."""
    n = len(controller.output_labels)
    loop = ct.interconnect(
        [plant, controller], inputs=[f"zr{i + 1}" for i in range(n)], outputs=["z"],
        check_unused=False,
        connections=[[f"{controller.name}.{s}", f"{plant.name}.{s}"]
                     for s in controller.input_labels]
        + [[f"{plant.name}.u{i + 1}", f"{controller.name}.u{i + 1}"] for i in range(n)])
    return np.linalg.eigvals(np.asarray(loop.A))


@pytest.mark.parametrize("decoupler", ["printed", "recomputed"])
def test_qft_loop_stable_at_every_corner(decoupler):
    """Seed 000's decoupler + g11, g22 on the linear half car: stable at the nominal
    plant and at the 8 corners of the (M, I, tau) box (Section 4)."""
    env = gym.make("HalfCarMR-v0", observation=baselines.observation("qft", "HalfCarMR-v0"))
    K = baselines.make("qft", env, decoupler=decoupler).linear_controller()
    uw = env.unwrapped
    for params in [None, *uw.corner_params()]:
        poles = _closed_loop_poles(uw.linear_model(params), K)
        assert np.max(poles.real) < -0.1, params


def test_qft_decouplers_against_the_model():
    """The recomputed decoupler makes the nominal plant diagonal (its RGA at DC is the
    identity, Eq. 21, and P0 De has zero off-diagonal response at every frequency); the
    printed polynomials (Eq. 19-20) are of the same order (6) but a little off: their
    DC gains are -0.709 and 1.221 against the model's.  Closed form at DC: the body on
    two effective springs ``k_e = k kt / (k + kt)`` is statically determinate, a force at
    one corner deflects only that corner, so ``-p12/p11 = -lf kf_e / (lr kr_e)`` and
    ``-p21/p22 = kr_e / kf_e`` (-6/7 and 5/6 for seed 000's car)."""
    from baselines.qft import D12_PRINTED, D21_PRINTED, recomputed_decoupler
    env = gym.make("HalfCarMR-v0")
    P = env.unwrapped.linear_model()
    h = env.unwrapped.parameter_set.plant
    kf_e, kr_e = h.k_f * h.kt_f / (h.k_f + h.kt_f), h.k_r * h.kt_r / (h.k_r + h.kt_r)
    d12, d21 = recomputed_decoupler(P)
    assert len(d12.den[0][0]) - 1 == len(D12_PRINTED[1]) - 1 == 6
    assert ct.dcgain(d12) == pytest.approx(-h.lf * kf_e / (h.lr * kr_e), rel=1e-6)
    assert ct.dcgain(d21) == pytest.approx(kr_e / kf_e, rel=1e-6)
    assert ct.dcgain(ct.tf(*D12_PRINTED)) == pytest.approx(-0.7088, rel=1e-3)
    assert ct.dcgain(ct.tf(*D21_PRINTED)) == pytest.approx(1.2211, rel=1e-3)
    o = list(P.output_labels)
    for w in (0.0, 3.0, 30.0):
        s = 1j * w
        Pw = np.array([[ct.evalfr(P[o.index(y), i], s) for i in range(2)]
                       for y in ("z", "pitch")])
        De = np.array([[1.0, ct.evalfr(d12, s)], [ct.evalfr(d21, s), 1.0]])
        Pe = Pw @ De
        assert abs(Pe[0, 1]) < 1e-6 * abs(Pe[0, 0]) and abs(Pe[1, 0]) < 1e-6 * abs(Pe[1, 1])


def test_qft_cuts_heave_and_pitch_on_seed000_bump_at_every_corner():
    """Seed 000, Section 5.1: the bump at 0.833 m/s; through the MR dampers the QFT
    controller lowers the r.m.s. heave and pitch against passive at each corner plant."""
    env_id = "HalfCarMR-v0"
    runs = {}
    for name in ("passive", "qft"):
        env = gym.make(env_id, observation=baselines.observation(name, env_id), road="bump",
                       speed=0.833, episode_seconds=5.0)
        policy = baselines.make(name, env)
        for c, params in enumerate(env.unwrapped.corner_params()):
            run = baselines.rollout(policy, env, seed=0, options={"params": params},
                                    record=("z", "pitch"))
            runs[name, c] = (np.sqrt(np.mean(run["z"] ** 2)),
                             np.sqrt(np.mean(run["pitch"] ** 2)))
    for c in range(8):
        assert runs["qft", c][0] < 0.8 * runs["passive", c][0]
        assert runs["qft", c][1] < 0.8 * runs["passive", c][1]


def test_qft_variants():
    """qft_active needs the active (semi_active=False) MR env and there pushes as well as
    pulls; qft_sequential (Table 2, no decoupler) closes a stable loop at every corner."""
    env_id = "HalfCarMR-v0"
    with pytest.raises(ValueError, match="semi_active=False"):
        baselines.make("qft_active", gym.make(env_id,
                                              observation=baselines.observation("qft", env_id)))
    env = gym.make(env_id, **baselines.env_kwargs("qft_active", env_id), road="iso:C")
    policy = baselines.make("qft_active", env)
    obs, _ = env.reset(seed=0)
    pushed = 0
    for _ in range(200):
        a, _ = policy.predict(obs)
        obs, _, term, _, info = env.step(a)
        pushed += sum(info["actuator_force"][i] * info[f"defl{i + 1}_vel"] > 0 for i in range(2))
        assert not term
    assert pushed > 0  # an active actuator: the force also injects power
    seq = gym.make(env_id, **baselines.env_kwargs("qft_sequential", env_id))
    K = baselines.make("qft_sequential", seq).linear_controller()
    for params in [None, *seq.unwrapped.corner_params()]:
        assert np.max(_closed_loop_poles(seq.unwrapped.linear_model(params), K).real) < -0.1


def test_qft_report(tmp_path):
    """The design checks run and find what holds on this model: Eq. (18)'s RGA, the
    identity RGA (Eq. 21) with the recomputed decoupler, the stability margin (Eq. 24)
    and stability at every corner; the Nichols figure is written."""
    from baselines import qft_checks
    from reports import qft, style
    for dec in ("printed", "recomputed"):
        r = qft_checks.design_checks(dec)
        assert r["rga"]["plant"][0, 0] == pytest.approx(0.5833, abs=1e-4)
        assert all(row[7] <= 2.5 and row[8] <= 2.5 for row in r["bounds"])  # Eq. (24)
        assert max(p[1] for p in r["poles"]) < 0
        assert "\n| 20 " in qft.markdown([r])
    assert np.allclose(r["rga"]["decoupled"], np.eye(2), atol=1e-9)
    path = tmp_path / "nichols.png"
    style.save(qft.nichols_figure(qft_checks.templates()), path)
    assert path.stat().st_size > 10_000
