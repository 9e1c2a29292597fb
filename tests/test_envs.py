"""The environment family: API conformance, physics fidelity, reproducibility, errors."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import suspension_env  # registers the ids
from suspension_env.envs import ENV_SPECS
from suspension_env.envs.car import CarSimulation
from suspension_env.envs.config import EnvConfig
from suspension_env.envs.roads import RoadStream, parse_road
from suspension_env.physics import get_parameter_set, simulate
from suspension_env.physics.loads import LoadDraw, braking, step_load

IDS = sorted(ENV_SPECS)
ROADS = ["iso:C", "bump", "sine:2.0", "chirp", "step", "pothole", "flat"]


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    # the registered time limit is the env's own clock (10 s)
    assert env.spec.max_episode_steps == env.unwrapped.episode_steps == 1000
    assert gym.spec(env_id).max_episode_steps is None  # (it depends on the keywords)
    assert env.action_space.shape == (env.unwrapped.n_actuators,)
    assert len(env.unwrapped.observation_names) == env.observation_space.shape[0]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("road", ROADS)
def test_observations_finite_and_inside_space(env_id, road):
    env = gym.make(env_id, road=road, speed=10.0, preview=2)
    obs, _ = env.reset(seed=3)
    env.action_space.seed(3)
    for _ in range(1000):  # a whole episode
        obs, r, term, trunc, _info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        assert np.isfinite(r)
        if term or trunc:
            break


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_trajectory_and_pickle(env_id):
    def run(env, n=60):
        out = [env.reset(seed=11)[0]]
        rng = np.random.default_rng(0)
        for _ in range(n):
            out.append(env.step(rng.uniform(-1, 1, env.action_space.shape))[0])
        return np.array(out)
    a, b = run(gym.make(env_id)), run(gym.make(env_id))
    assert np.array_equal(a, b)
    env = gym.make(env_id)
    env.reset(seed=2)
    env.step(np.full(env.action_space.shape, 0.3))
    clone = pickle.loads(pickle.dumps(env))
    act = np.full(env.action_space.shape, -0.4)
    assert np.array_equal(env.step(act)[0], clone.step(act)[0])


def test_episode_k_does_not_depend_on_earlier_lengths():
    def second_episode(first_len):
        env = gym.make("HalfCarMR-v0", record_road=True)
        env.reset(seed=5)
        for _ in range(first_len):
            env.step(env.action_space.sample())
        _obs, info = env.reset()
        _t, zr = env.unwrapped.road_signal()
        return info["params"], zr
    p1, z1 = second_episode(3)
    p2, z2 = second_episode(400)
    assert p1 == p2 and np.array_equal(z1, z2)


def test_parameters_randomised_within_box_and_pinnable():
    env = gym.make("HalfCarMR-v0")
    box = get_parameter_set("seed000_halfcar_mr").uncertainty
    seen = []
    for s in range(20):
        _, info = env.reset(seed=s)
        for name in box.names:
            assert box[name].low <= info["params"][name] <= box[name].high
        seen.append(info["params"]["M"])
    assert np.ptp(seen) > 100
    _, info = env.reset(seed=0, options={"params": {"M": 600, "I": 1100, "tau": 0.018}})
    assert (info["params"]["M"], info["params"]["I"], info["params"]["tau"]) == (600, 1100,
                                                                                  0.018)
    env2 = gym.make("HalfCarMR-v0", randomize=False)
    assert env2.reset(seed=1)[1]["params"]["M"] == 800.0
    assert len(env.unwrapped.corner_params()) == 8


@pytest.mark.parametrize("env_id", IDS)
def test_zero_action_matches_direct_simulation_of_linear_model(env_id):
    load = braking(1000.0, 4.0, 0.5, t0=0.5) if ENV_SPECS[env_id].loads and \
        "Quarter" not in env_id else None
    env = gym.make(env_id, road="iso:D", speed=15.0, load=load, record_road=True)
    _, info0 = env.reset(seed=4)
    uw = env.unwrapped
    x0 = uw.state  # where the run-in left the car at t = 0
    steps = 150
    infos = [env.step(np.zeros(env.action_space.shape))[4] for _ in range(steps)]
    model = get_parameter_set(ENV_SPECS[env_id].parameter_set).linear_model(info0["params"])
    n_phys = steps * uw.substeps
    u = np.zeros((len(model.inputs), n_phys + 1))
    r = uw.input_signal()  # road heights and loads at the physics rate
    n = uw.n_actuators
    u[n:] = r[:, :n_phys + 1]
    _, y = simulate(model, u, uw.physics_dt, x0=x0)
    for name in ("z_acc", "defl1", f"tire{n}", "zs1_vel"):
        sim = y[model.output_index(name)[0], uw.substeps::uw.substeps][:steps]
        got = np.array([inf[name] for inf in infos])
        assert got == pytest.approx(sim, rel=1e-7, abs=1e-10 * np.abs(sim).max())


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), scale=st.floats(0.1, 3.0))
def test_mr_envs_never_inject_power(seed, scale):
    for env_id in ("HalfCarMR-v0", "QuarterCarMR-v0"):
        env = gym.make(env_id, road="iso:D")
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        n = env.action_space.shape[0]
        for _ in range(40):
            _, _, term, trunc, info = env.step(rng.uniform(-scale, scale, n))
            for i in range(n):
                assert info["actuator_force"][i] * info[f"defl{i + 1}_vel"] <= 0.0
            if term or trunc:  # (class D can reach an MR car's bump stop)
                env.reset()


def test_wk_output_is_the_weighted_acceleration():
    from suspension_env.physics.metrics import a_w_rms, weighted_acceleration
    env = gym.make("HalfCarMR-v0", road="iso:C", randomize=False, episode_seconds=60.0)
    env.reset(seed=0)
    zacc, wk = [], []
    for _ in range(5000):
        info = env.step(np.zeros(2))[4]
        zacc.append(info["z_acc"])
        wk.append(info["z_acc_wk"])
    fs = 1 / env.unwrapped.control_dt
    ref = a_w_rms(weighted_acceleration(np.array(zacc), fs, "Wk")[500:])
    assert a_w_rms(np.array(wk)[500:]) == pytest.approx(ref, rel=0.03)


def test_bad_arguments_give_clear_errors():
    with pytest.raises(TypeError, match="wheel_count"):
        gym.make("HalfCarMR-v0", wheel_count=3)
    with pytest.raises(ValueError, match="unknown ISO 8608 road class"):
        gym.make("HalfCarMR-v0", road="iso:Z")
    with pytest.raises(ValueError, match="unknown road 'gravel'"):
        gym.make("HalfCarMR-v0", road="gravel")
    with pytest.raises(ValueError, match="positive frequency"):
        gym.make("HalfCarMR-v0", road="sine:-2")
    with pytest.raises(ValueError, match="speed must be"):
        gym.make("HalfCarMR-v0", speed=-5.0)
    with pytest.raises(ValueError, match="integer multiple"):
        gym.make("HalfCarMR-v0", control_dt=0.0105)
    with pytest.raises(ValueError, match="unknown observation preset"):
        gym.make("HalfCarMR-v0", observation="cameras")
    with pytest.raises(ValueError, match="unknown observation signal"):
        gym.make("HalfCarMR-v0", observation=["z_acc", "roll_acc"])
    with pytest.raises(ValueError, match="unknown parameter name"):
        gym.make("HalfCarMR-v0", reward_weights={"smoothness": 1.0})
    with pytest.raises(ValueError, match="needs speed > 0"):
        gym.make("HalfCarMR-v0", road="bump", speed=0.0)
    from suspension_env.physics.loads import cornering
    with pytest.raises(ValueError, match="does not have"):
        gym.make("HalfCarSharp-v0", load=cornering(1600.0, 4.0, 0.5))
    with pytest.raises(ValueError, match="load must be"):
        gym.make("HalfCarSharp-v0", load="braking")
    env = gym.make("HalfCarMR-v0")
    with pytest.raises(ValueError, match="does not have"):
        env.reset(options={"load": cornering(800.0, 4.0, 0.5)})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"weather": "rain"})
    with pytest.raises(ValueError, match="unknown parameter name"):
        env.reset(options={"params": {"mass": 700}})
    env.reset(seed=0)
    for dtype in (np.float64, np.float32):  # (float32, SB3's, goes in unconverted)
        with pytest.raises(ValueError, match="NaN or inf"):
            env.unwrapped.step(np.array([0.0, np.nan], dtype))
        with pytest.raises(ValueError, match="shape"):
            env.unwrapped.step(np.zeros(3, dtype))
    # float32 and float64 actions give the same step, bit for bit
    a32 = np.array([0.37, -0.81], np.float32)
    envs = [gym.make("HalfCarMR-v0") for _ in range(2)]
    for e in envs:
        e.reset(seed=4)
    steps = [e.step(a)[:4] for e, a in zip(envs, (a32, a32.astype(np.float64)))]
    assert np.array_equal(steps[0][0], steps[1][0]) and steps[0][1:] == steps[1][1:]


def test_standing_still_with_a_braking_load():
    """Speed 0: no road input at all; the load alone pitches the car nose down."""
    env = gym.make("HalfCarSharp-v0", speed=0.0, road="iso:C", record_road=True,
                   load=braking(1600.0, 6.0, 0.5, t0=0.1, rise=0.1))
    _, info0 = env.reset(seed=0)
    for _ in range(300):
        info = env.step(np.zeros(2))[4]
    assert np.abs(env.unwrapped.road_signal()[1]).max() == 0.0
    model = get_parameter_set("seed002_halfcar_sharp").linear_model(info0["params"])
    g = model.select(["T_pitch"], ["z", "pitch"]).dcgain()[:, 0]  # static compliance
    T = -1600.0 * 6.0 * 0.5
    assert info["pitch"] < 0.0  # dive
    assert [info["z"], info["pitch"]] == pytest.approx(g * T, rel=0.03)


def test_loads_drawn_per_episode_settle_where_the_linear_model_says():
    """``load=LoadDraw(...)`` draws each episode's loads from its own stream: the same
    seed the same loads, another seed others, listed in the reset's ``info["load"]``;
    a load pinned by the reset's options holds for that episode only.  At speed 0 a
    payload put on at the start settles the body where the model's static compliance
    puts it (``z = g Fs``, ``Fs = -m g`` for the drawn mass)."""
    draw = LoadDraw(events=1, payload_fraction=(0.1, 0.2), start=(0.0, 0.0))
    env = gym.make("QuarterCarMR-v0", speed=0.0, road="iso:C", load=draw,
                   episode_seconds=6.0)
    _, info = env.reset(seed=3)
    assert info["load"].startswith("payload ") and info["load"].endswith(" kg at 0.0 s")
    for _ in range(500):
        step = env.step(np.zeros(1))[4]
    mass = float(info["load"].split()[1])  # (the label rounds to the kilogram)
    model = get_parameter_set("quarter_mr").linear_model(info["params"])
    g = model.select(["Fs"], ["z"]).dcgain()[0, 0]
    assert step["z"] == pytest.approx(g * -mass * 9.80665, rel=0.02)
    assert env.reset(seed=3)[1]["load"] == info["load"]
    assert env.reset(seed=4)[1]["load"] != info["load"]
    pinned = step_load("Fs", -100.0)
    assert env.reset(seed=3, options={"load": pinned})[1]["load"] == pinned.name
    assert env.reset(seed=3)[1]["load"] == info["load"]  # (drawn again)
    assert gym.make("QuarterCarMR-v0").reset(seed=0)[1]["load"] == "none"


def test_out_of_range_actions_clipped_and_counted():
    env = gym.make("QuarterCarMotor-v0")
    env.reset(seed=0)
    info = env.step(np.array([3.0]))[4]
    assert info["action_clipped"] == 1
    assert env.step(np.array([0.5]))[4]["action_clipped"] == 0


@pytest.mark.parametrize("env_id", IDS)
def test_reward_terms_from_the_physical_signals(env_id):
    """Every reward term recomputed from the step's physical signals in ``info`` by the
    definitions of RewardWeights, the reward their weighted sum, the observation the
    scaled signals; on a class F road at speed with full actions, so the travel term acts."""
    from suspension_env.envs import RewardWeights
    from suspension_env.physics.metrics import static_tire_loads
    from suspension_env.physics.model import mechanics
    w = RewardWeights(comfort=1.3, pitch=0.7, roll=0.2, travel=50.0, tire=2.0, effort=0.1,
                      deflection=3.0, power=0.4)
    env = gym.make(env_id, road="iso:F", speed=25.0, reward_weights=w)
    env.reset(seed=5)
    uw = env.unwrapped
    n, ws = uw.n_actuators, uw.working_space
    mech = mechanics(uw.sim.plant)
    static = static_tire_loads(uw.sim.plant)
    fa_max = uw.force_scale
    rng = np.random.default_rng(2)
    travel_seen = 0.0
    for _ in range(250):
        k = uw.sim.k
        obs, r, term, trunc, info = env.step(rng.choice([-1.0, 1.0], n))
        zr_vel = uw.sim.road.rows(k + uw.substeps, k + uw.substeps + 1)[1][0]
        defl = np.array([info[f"defl{i + 1}"] for i in range(n)])
        f_dyn = np.array([-mech.kt[i] * info[f"tire{i + 1}"]
                          + mech.ct[i] * (zr_vel[i] - info[f"zu{i + 1}_vel"])
                          for i in range(n)])
        want = {"comfort": info["z_acc_wk"] ** 2,
                "travel": np.sum((np.maximum(np.abs(defl) - ws, 0.0) / ws) ** 2),
                "tire": np.sum((f_dyn / static) ** 2),
                "effort": sum((info[f"Fa{i + 1}"] / fa_max) ** 2 for i in range(n)),
                "deflection": np.sum((defl / ws) ** 2),
                "power": sum(abs(info[f"Fa{i + 1}"] * info[f"defl{i + 1}_vel"])
                             for i in range(n)) / (fa_max * 1.0)}  # (W over Fa_max x 1 m/s)
        for d in ("pitch", "roll"):
            if d in uw.body_dofs:
                want[d] = info[f"{d}_acc"] ** 2
        terms = info["reward_terms"]
        assert set(terms) == set(want)
        for key, val in want.items():
            assert terms[key] == pytest.approx(val, rel=1e-12, abs=1e-300)
        assert r == pytest.approx(-sum(getattr(w, key) * v for key, v in want.items()),
                                  rel=1e-12)
        sig = np.array([info[s] for s in uw.observation_names])
        assert np.array_equal(obs, (sig / uw.observation_scale).astype(np.float32))
        travel_seen += terms["travel"]
        if term or trunc:
            break
    assert travel_seen > 0.0


@pytest.mark.parametrize("env_id", IDS)
def test_terminates_at_the_bump_stop(env_id):
    """A 0.5 m step in the road drives the struts past 1.5 x the working space."""
    from suspension_env.physics.road import Step
    env = gym.make(env_id, road=Step(0.5, start=2.0), speed=10.0)
    env.reset(seed=0)
    for _ in range(200):
        _, _, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        if term:
            break
    assert term and not trunc and info["termination"] == "bump_stop"
    defl = max(abs(info[f"defl{i + 1}"]) for i in range(env.unwrapped.n_actuators))
    assert defl > 1.5 * env.unwrapped.working_space
    assert info["t"] > 0.2  # not before the wheel reaches the step (2 m at 10 m/s)


@pytest.mark.filterwarnings("ignore:.*(NaN|not within the observation space)")
def test_terminates_on_numerical_blowup_single_and_vector():
    env = gym.make("HalfCarMR-v0")
    env.reset(seed=0)
    env.unwrapped.sim.x[3] = np.nan
    _, _, term, _, info = env.step(np.zeros(2))
    assert term and info["termination"] == "numerical_blowup"
    venv = gym.make_vec("HalfCarMR-v0", num_envs=3, vectorization_mode="vector_entry_point")
    venv.reset(seed=0)
    venv.unwrapped.cars[1].x[0] = np.inf
    _, _, term, trunc, infos = venv.step(np.zeros((3, 2)))
    assert list(term) == [False, True, False] and not trunc.any()
    assert infos["termination"][1] == "numerical_blowup"
    assert list(infos["_termination"]) == [False, True, False]


def test_linear_model_named_signals():
    env = gym.make("FullCarSharp-v0")
    sys_ = env.unwrapped.linear_model()
    assert sys_.input_labels[:8] == ["u1", "u2", "u3", "u4", "zr1", "zr2", "zr3", "zr4"]
    assert sys_.input_labels[8:] == ["Fs", "T_pitch", "T_roll"]
    for name in ("z", "pitch", "roll", "z_acc", "pitch_acc", "roll_acc", "defl4", "tire4"):
        assert name in sys_.output_labels
    for name in env.unwrapped.observation_names:
        assert name in sys_.output_labels


@pytest.mark.parametrize("env_id", ["HalfCarMR-v0", "FullCarMR-v0"])
def test_mr_stepping_equals_physics_step_by_step_reference(env_id):
    """The compiled MR step against the plain numpy loop: project the lag force and the
    command at every physics step, then one exact ZOH step."""
    from suspension_env.physics import MRDamper
    env = gym.make(env_id, road="iso:D")
    env.reset(seed=8)
    car = env.unwrapped.sim  # (white box: the car's discretised matrices)
    n, S = car.n_actuators, car.substeps
    x = car.x.copy()
    Cv, Dv = car._C[car._i_vel], car._D[car._i_vel]
    nx = car._AB.shape[0]
    Ad, Bd = car._AB[:, :nx], car._AB[:, nx:]
    i_F = [car.state_names.index(f"F{i + 1}") for i in range(n)]
    rng = np.random.default_rng(1)
    for _ in range(120):
        a = rng.uniform(-1, 1, n)
        k = car.k
        r, _ = car.road.rows(k, k + S + 1)
        u = car.action_to_command(a)
        for j in range(S):
            uin = np.concatenate([u, r[j]])
            v = Cv @ x + Dv @ uin
            x[i_F] = MRDamper.delivered_force(x[i_F], v)
            uin[:n] = MRDamper.project_command(u, v, car.actuator_params)
            x = Ad @ x + Bd @ uin
        env.step(a)
        uin = np.concatenate([uin[:n], r[S]])
        v = Cv @ x + Dv @ uin
        x[i_F] = MRDamper.delivered_force(x[i_F], v)
        assert car.x == pytest.approx(x, rel=1e-9, abs=1e-12)


def test_env_iso_road_statistics_across_chunks():
    """The streamed ISO road (generated in chunks) keeps the shaping filter's variance,
    its one-step correlation and the left/right coherence over a long episode."""
    from suspension_env.physics.road import ISO_LR_COHERENCE, iso8608_gd0, shaping_filter_variance
    env = gym.make("FullCarMR-v0", road="iso:C", speed=20.0, episode_seconds=600.0,
                   record_road=True)
    env.reset(seed=0)
    _, zr = env.unwrapped.road_signal()
    var = shaping_filter_variance(iso8608_gd0("C"), 0.011)
    fl, fr = zr[0], zr[1]
    assert np.var(fl) == pytest.approx(var, rel=0.12)
    assert np.var(fr) == pytest.approx(var, rel=0.12)
    assert np.corrcoef(fl, fr)[0, 1] == pytest.approx(ISO_LR_COHERENCE, abs=0.06)
    a = np.exp(-2 * np.pi * 0.011 * 20.0 * env.unwrapped.physics_dt)
    for track in (fl, fr):
        assert np.corrcoef(track[:-1], track[1:])[0, 1] == pytest.approx(a, abs=2e-4)
    # the rear wheels see the front track wheelbase / V later
    L = get_parameter_set("fullcar_mr").plant.wheelbase
    lag = int(round(L / 20.0 / env.unwrapped.physics_dt))
    assert np.corrcoef(zr[2, lag:], fl[:-lag])[0, 1] > 0.999


@pytest.mark.parametrize("env_id,extra", [(i, {}) for i in IDS] + [
    ("HalfCarMR-v0", {"preview": 3, "sensor_noise": 0.05}),
    ("FullCarSharp-v0", {"preview": 2, "road": "bump", "speed": 5.0}),
    # (slow on an ISO road: a single env keeps the road behind the car for drawing it,
    # more rows than the run-in's last 0.3 s, which a vector env's window does not)
    ("HalfCarSharp-v0", {"speed": 4.0}),
    ("QuarterCarMR-v0", {"max_episode_steps": 700, "steps": 720}),  # past a road chunk
    ("FullCarMR-v0", {"load": LoadDraw(events=3, start=(0.0, 0.1), duration=(0.02, 0.05),
                                       rise=0.01)})])  # (loads drawn per car and episode)
def test_vector_env_equals_single_envs(env_id, extra):
    N = 3
    extra = dict(extra)
    steps = extra.pop("steps", 40)
    kw = {"road": "iso:D", "max_episode_steps": 15, **extra}
    venv = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **kw)
    singles = [gym.make(env_id, **kw) for _ in range(N)]
    vo, _ = venv.reset(seed=21)
    so = [e.reset(seed=21 + i)[0] for i, e in enumerate(singles)]
    assert np.allclose(vo, np.stack(so), rtol=1e-9, atol=1e-9)
    rng = np.random.default_rng(0)
    pending = [False] * N  # gymnasium NEXT_STEP autoreset, done by hand for the singles
    ends = 0
    for _ in range(steps):
        acts = rng.uniform(-1.2, 1.2, (N,) + singles[0].action_space.shape)
        vo, vr, vt, vtr, _ = venv.step(acts)
        for i, e in enumerate(singles):
            if pending[i]:
                o, r, t, tr = e.reset()[0], 0.0, False, False
            else:
                o, r, t, tr, _ = e.step(acts[i])
            pending[i] = t or tr
            ends += pending[i]
            # one compiled kernel steps a car in both: bit-identical states and outputs
            assert np.array_equal(vo[i], o)
            assert np.array_equal(venv.unwrapped.cars[i].x, e.unwrapped.sim.x)
            assert vr[i] == pytest.approx(r, rel=1e-12, abs=1e-15)
            assert (vt[i], vtr[i]) == (t, tr)
    assert ends >= N  # every car ended an episode (the time limit) and was reset
    venv.close()


def test_vector_env_road_memory_bounded_over_a_long_episode():
    """The vector env's cars release the road they have driven: after a 40 s episode a
    car's road stream still writes into its fixed window of the batch (what the compiled
    step reads), not into buffers that grew with the episode; the trajectory still
    equals a single env's, which releases its road too."""
    kw = {"road": "iso:D", "episode_seconds": 40.0, "max_episode_steps": 4000}
    venv = gym.make_vec("FullCarMR-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        **kw)
    single = gym.make("FullCarMR-v0", **kw)
    venv.reset(seed=4)
    single.reset(seed=5)  # the vector env's car 1
    rng = np.random.default_rng(0)
    for _ in range(3990):
        a = rng.uniform(-1, 1, (2, 4))
        vo = venv.step(a)[0]
        so = single.step(a[1])[0]
    assert np.array_equal(vo[1], so)
    car = venv.unwrapped.cars[1]
    road = car.road
    W = venv.unwrapped._W
    assert road._R._buf.base is W and road._R._buf.shape == W.shape[1:]
    # (the track samples: the rear wheels' lag and a few chunks)
    assert road._tracks._buf.shape[0] <= 8 * W.shape[1]
    assert road.offset > 30000  # released most of the 40 000 rows driven
    with pytest.raises(ValueError, match="released"):
        road.rows(0, 10)
    assert single.unwrapped.sim.road.offset > 30000  # a single env releases it too


def test_vector_env_refuses_to_record_the_road():
    """A vector env's car keeps only its road window: ``record_road`` is refused with
    the reason, not ignored."""
    with pytest.raises(ValueError, match="record_road=True keeps the whole episode's road"):
        gym.make_vec("HalfCarMR-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     record_road=True)


def test_a_road_stream_on_given_buffers_writes_there_and_never_grows():
    """``RoadStream(buffers=...)`` writes its rows into the given arrays, serves the same
    road as a stream with its own buffers, and refuses (naming the rows) a read that
    does not fit once the driven rows are released."""
    car = CarSimulation("HalfCarMR-v0", EnvConfig(road="iso:C"))
    R, V = np.zeros((400, car.n_actuators)), np.zeros((400, car.n_actuators))  # (no loads)
    plant = car.parameter_set.plant

    def stream(**kw):
        return RoadStream(parse_road("iso:C"), plant, 20.0, 1e-3,
                          np.random.default_rng(3), **kw)

    own, bound = stream(), stream(buffers=(R, V), max_chunk=100)
    for k in range(0, 3000, 50):
        bound.release(k)
        r, v = bound.rows(k, k + 60)
        assert np.shares_memory(r, R) and np.shares_memory(v, V)
        ro, vo = own.rows(k, k + 60)
        np.testing.assert_array_equal(r, ro)
        np.testing.assert_array_equal(v, vo)
    with pytest.raises(RuntimeError, match="road buffer of 400 rows cannot take"):
        bound.rows(3000, 3500)


@pytest.mark.parametrize("env_id", ["QuarterCarMR-v0", "HalfCarMR-v0", "FullCarSharp-v0"])
def test_rgb_array_rendering(env_id):
    env = gym.make(env_id, render_mode="rgb_array", road="bump", speed=5.0)
    check_env(env.unwrapped)  # includes gymnasium's render checks
    env.reset(seed=0)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape[1] == (960 if "Full" in env_id else 640)
    for _ in range(30):  # over the bump: the picture must change
        env.step(np.zeros(env.action_space.shape))
    assert np.any(env.render() != first)
    plain = gym.make(env_id)
    plain.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert plain.render() is None  # no render_mode: nothing, and a warning
    from suspension_env.envs import SuspensionEnv
    with pytest.raises(ValueError, match="render_mode"):
        SuspensionEnv(env_id, render_mode="ansi")


def test_docstring_example_runs():
    from suspension_env.envs import SuspensionEnv
    doc = SuspensionEnv.__doc__
    block = doc.split("Example::", 1)[1]
    code = "\n".join(line[8:] for line in block.splitlines() if line.startswith(" " * 8))
    scope = {}
    exec(compile(code, "SuspensionEnv docstring", "exec"), scope)
    assert scope["obs"].shape == scope["env"].observation_space.shape
    assert scope["info"]["params"]["M"] == 600


def test_reset_options_switch_the_road_and_register_envs_works():
    gym.register_envs(suspension_env)
    env = gym.make("QuarterCarSharp-v0", road="flat", record_road=True)
    env.reset(seed=0)
    assert np.abs(env.unwrapped.road_signal()[1]).max() == 0.0
    env.reset(seed=0, options={"road": "bump"})
    z = env.unwrapped.road_signal()[1][0]
    assert z.max() == pytest.approx(0.03, rel=1e-3)  # seed 000's 30 mm bump
    env.reset(seed=0, options={"road": "iso:E"})
    z_e = env.unwrapped.road_signal()[1][0]
    env.reset(seed=0, options={"road": "iso:A"})
    z_a = env.unwrapped.road_signal()[1][0]
    # four classes apart: Gd x 4**4, so the same random stream scaled by 16
    assert np.std(z_e) / np.std(z_a) == pytest.approx(16.0, rel=1e-9)
    with pytest.raises(ValueError, match="unknown road"):
        env.reset(options={"road": "cobbles"})
