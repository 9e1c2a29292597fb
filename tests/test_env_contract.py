"""What controllers and long experiments rely on: the episode start, one
episode clock, the public controller interface, atomic resets, bounded memory, episode
summaries and clear errors for bad input."""

import tracemalloc

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import suspension_env  # registers the ids
from suspension_env.envs import ENV_SPECS, SuspensionEnv
from suspension_env.physics import get_parameter_set, metrics

IDS = sorted(ENV_SPECS)


# ---------------------------------------------------------------- the episode start
@pytest.mark.parametrize("env_id", IDS)
def test_no_start_transient_in_the_reward_terms(env_id):
    """Zero action, ISO C at 20 m/s, 40 seeds: per seed the mean of each reward term over
    the first 0.3 s minus its mean over 1-3 s; the mean of these differences is within
    4 standard errors of zero (the statistical noise of 40 seeds).  From rest (no run-in)
    the lightly damped MR cars start with far too little vibration (checked for comfort).
    """
    def differences(**kw):
        env = gym.make(env_id, episode_seconds=3.0, **kw)
        d = []
        for s in range(40):
            env.reset(seed=s)
            T = np.array([list(env.step(np.zeros(env.action_space.shape))[4]
                               ["reward_terms"].values()) for _ in range(300)])
            d.append(T[:30].mean(0) - T[100:].mean(0))
        return np.array(d), np.array(T[100:].mean(0))

    d, later = differences()
    se = d.std(axis=0, ddof=1) / np.sqrt(len(d))
    active = later > 1e-12  # (terms that stay 0 at zero action: travel, MR effort)
    assert np.all(np.abs(d.mean(0)[active]) <= 4 * se[active] + 1e-12)
    if "MR" in env_id:  # lightly damped: from rest the comfort term starts far too low
        d_rest, _ = differences(run_in_seconds=0)
        se_rest = d_rest[:, 0].std(ddof=1) / np.sqrt(len(d_rest))  # (its own spread)
        assert d_rest.mean(0)[0] < -4 * se_rest


@pytest.mark.parametrize("env_id", IDS)
def test_the_start_has_the_stationary_rms_of_the_passive_car(env_id):
    """4000 starts of the nominal car (ISO C, 20 m/s, zero action): the r.m.s. over the
    starts of each body, wheel, strut and tire output at t = 0 equals the passive car's
    stationary r.m.s. predicted from the road's spectrum (``road_response_rms``) within
    4 standard errors (``rms / sqrt(2 N)`` for a Gaussian: 1.1 %).  This is what the
    run-in is for; with half as long a run-in the MR half and full cars started with
    their pitch rate ~5 % low, which this test sees (4-5 standard errors)."""
    env = gym.make(env_id, randomize=False)
    env.reset(seed=0)
    sim = env.unwrapped.sim
    kinds = ("z_vel", "z_acc", "pitch", "pitch_vel", "roll", "roll_vel")
    names = [s for s in sim.signal_names if s in kinds
             or (s.startswith(("defl", "tire", "zu")) and not s.startswith("tire_force")
             and not s.endswith("_acc") and s[-1] != "u")]
    predicted = sim.road_response_rms(names)
    n = 4000
    starts = np.empty((n, len(names)))
    for seed in range(n):
        env.reset(seed=seed)
        outputs = sim.outputs
        starts[seed] = [outputs[s] for s in names]
    rms = np.sqrt((starts**2).mean(axis=0))
    expected = np.array([predicted[s] for s in names])
    se = rms / np.sqrt(2 * n)
    assert np.all(np.abs(rms - expected) <= 4 * se), dict(zip(names, rms / expected))


@pytest.mark.parametrize("env_id", IDS)
def test_no_start_jolt_on_class_e(env_id):
    """ISO class E at 20 m/s, zero action, 20 seeds.  From rest at the static equilibrium
    (``run_in_seconds=0``) no car reaches its bump stop in the first 0.2 s (from zero
    deflections, 10 of 20 FullCarMR episodes did).  With the default run-in the cars
    whose passive suspension stays inside its working space on this road (the Sharp
    cars, tested over 10 s) never end in the first 0.5 s; the passive MR and motor cars
    leave theirs within ~2 s even from rest, so a stationary start on class E cannot
    keep them inside it (docs/envs.md)."""
    def first_end(steps, **kw):
        env = gym.make(env_id, road="iso:E", speed=20.0, episode_seconds=steps / 100, **kw)
        ends = []
        for s in range(20):
            env.reset(seed=s)
            for k in range(steps):
                _, _, term, _, info = env.step(np.zeros(env.action_space.shape))
                if term:
                    ends.append((s, k, info["termination"]))
                    break
        return ends

    assert first_end(20, run_in_seconds=0) == []
    if "Sharp" in env_id:
        assert first_end(1000) == []


def test_start_at_rest_is_the_static_equilibrium_for_the_road_and_loads():
    """``run_in_seconds=0``: the state is the continuous model's steady state for the
    road and load inputs at t = 0 (velocities zero), so the first step barely moves."""
    from suspension_env.physics.loads import braking
    env = gym.make("HalfCarSharp-v0", road="iso:E", run_in_seconds=0, record_road=True,
                   load=braking(1600.0, 6.0, 0.5, t0=0.0, rise=0.0))
    env.reset(seed=3)
    uw = env.unwrapped
    model = uw.linear_model(uw.params)
    r0 = uw.input_signal()[:, 0]
    x_ss = -np.linalg.solve(model.A, model.B[:, 2:] @ r0)
    # (the env solves the discrete model's (I - Ad) x = Bd r0; I - Ad is ill-conditioned
    # at a 1 ms step, so its zeros come out at ~1e-13 of rounding)
    assert uw.state == pytest.approx(x_ss, rel=1e-9, abs=1e-12)
    vel = [i for i, s in enumerate(uw.state_names) if s.endswith("_vel")]
    assert np.all(uw.state[vel] == pytest.approx(0.0, abs=1e-12))
    assert abs(x_ss[uw.state_names.index("pitch")]) > 1e-4  # the load pitched the body


# ---------------------------------------------------------------- one episode clock
def test_one_episode_clock():
    def length(env):
        env.reset(seed=0)
        n = 0
        while True:
            n += 1
            if env.step(np.zeros(env.action_space.shape))[3]:
                return n

    assert length(gym.make("QuarterCarSharp-v0", episode_seconds=30.0)) == 3000
    assert length(gym.make("QuarterCarSharp-v0")) == 1000
    assert length(SuspensionEnv("QuarterCarSharp-v0", max_episode_steps=2500)) == 2500
    # gymnasium.make's max_episode_steps is gymnasium's TimeLimit around the env: it ends
    # an episode earlier than the env's length, never later
    assert length(gym.make("QuarterCarSharp-v0", max_episode_steps=40)) == 40
    assert length(gym.make("QuarterCarSharp-v0", max_episode_steps=40,
                           episode_seconds=0.2)) == 20
    with pytest.raises(ValueError, match="disagree"):
        SuspensionEnv("QuarterCarSharp-v0", max_episode_steps=40, episode_seconds=30.0)
    with pytest.raises(ValueError, match="whole number of control steps"):
        gym.make("QuarterCarSharp-v0", episode_seconds=0.015)
    venv = gym.make_vec("QuarterCarSharp-v0", num_envs=2,
                        vectorization_mode="vector_entry_point", episode_seconds=0.3)
    venv.reset(seed=0)
    ends = [venv.step(np.zeros((2, 1)))[3].all() for _ in range(30)]
    assert ends == [False] * 29 + [True]
    with pytest.raises(ValueError, match="disagree"):
        gym.make_vec("QuarterCarSharp-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     episode_seconds=0.3, max_episode_steps=100)


def test_registered_specs_serialise():
    """String entry points: gymnasium can write the specs as JSON and make from them."""
    spec = gym.spec("HalfCarMR-v0")
    again = gym.envs.registration.EnvSpec.from_json(spec.to_json())
    assert gym.make(again).unwrapped.env_id == "HalfCarMR-v0"


def test_env_id_cannot_be_overridden():
    with pytest.raises(TypeError, match="env_id is fixed"):
        gym.make("HalfCarMR-v0", env_id="FullCarMR-v0")
    with pytest.raises(TypeError, match="env_id is fixed"):
        gym.make_vec("HalfCarMR-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     env_id="FullCarMR-v0")


def test_step_before_reset_and_after_the_end():
    env = gym.make("QuarterCarMR-v0", episode_seconds=0.02).unwrapped
    with pytest.raises(ResetNeeded, match="not been reset"):
        env.step(np.zeros(1))
    env.reset(seed=0)
    env.step(np.zeros(1))
    assert env.step(np.zeros(1))[3]
    with pytest.raises(ResetNeeded, match="ended"):
        env.step(np.zeros(1))
    env.reset()
    env.step(np.zeros(1))  # a new episode steps again
    venv = gym.make_vec("QuarterCarMR-v0", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ResetNeeded):
        venv.step(np.zeros((2, 1)))


# ---------------------------------------------------------------- atomic reset
def _snapshot(env):
    uw = env.unwrapped
    return (dict(uw.params), uw.state, uw.sim.k, uw.sim.road.spec)


@pytest.mark.parametrize("bad", [
    {"params": {"M": 1e-6}}, {"params": {"M": "600"}}, {"params": {"mass": 700}},
    {"params": {"M": float("nan")}}, {"params": {"M": True}}, {"road": "gravel"},
    {"road": "iso:Z"}, {"load": "braking"}, {"weather": "rain"}, {"params": [("M", 600)]},
])
def test_a_failed_reset_changes_nothing(bad):
    env = gym.make("HalfCarMR-v0")
    env.reset(seed=7)
    env.step(np.full(2, 0.3))
    before = _snapshot(env)
    with pytest.raises((ValueError, TypeError)):
        env.reset(options=bad)
    with pytest.raises((ValueError, TypeError)):  # nor does a new seed take effect
        env.reset(seed=99, options=bad)
    after = _snapshot(env)
    assert before[0] == after[0] and before[2:] == after[2:]
    assert np.array_equal(before[1], after[1])
    # the episode's random draw is not used up: the next episode is the one it would be
    ref = gym.make("HalfCarMR-v0")
    ref.reset(seed=7)
    assert env.reset()[1]["params"] == ref.reset()[1]["params"]


def test_pinned_parameters_are_floats_within_plausible_ranges():
    env = gym.make("HalfCarMR-v0")
    _, info = env.reset(seed=0, options={"params": {"M": np.int64(700), "I": 1200}})
    assert info["params"]["M"] == 700.0 and type(info["params"]["M"]) is float
    with pytest.raises(ValueError, match="plausible"):
        env.reset(options={"params": {"M": 1e-6}})


@pytest.mark.parametrize("vector", [False, True])
def test_observation_beyond_the_bound_ends_the_episode(vector):
    """The kernel's rule, white box: with the observation bound lowered to 0.05 (scaled
    units) an ordinary road drives the observation past it; the episode ends with
    ``"observation_out_of_range"`` and the returned observation is inside the Box."""
    if vector:
        env = gym.make_vec("HalfCarSharp-v0", num_envs=2,
                           vectorization_mode="vector_entry_point")
        cars = env.unwrapped.cars
    else:
        env = gym.make("HalfCarSharp-v0")
        cars = [env.unwrapped.sim]
    env.reset(seed=0)
    cars[0].constants[cars[0].layout.k_obs_bound] = 0.05  # (the constants are shared by all cars)
    a = np.zeros((2, 2)) if vector else np.zeros(2)
    for _ in range(100):
        obs, _, term, _, info = env.step(a)
        assert np.all(np.abs(obs) <= 1000.0)
        if np.any(term):
            break
    why = info["termination"][0] if vector else info["termination"]
    assert np.all(term) and why == "observation_out_of_range"
    assert (info["episode_metrics"]["steps"][0] if vector
            else info["episode_metrics"]["steps"]) >= 1


# ---------------------------------------------------------------- controller interface
@pytest.mark.parametrize("env_id", IDS)
def test_public_interface_before_reset(env_id):
    uw = gym.make(env_id).unwrapped
    model = uw.linear_model()
    n = uw.n_actuators
    assert n == sum(1 for s in model.input_labels if s.startswith("u"))
    assert uw.state_names == tuple(model.state_labels)
    assert set(model.output_labels) <= set(uw.signal_names)
    assert uw.command_limit.shape == (n,) and np.all(uw.command_limit > 0)
    a = np.linspace(-1.5, 1.5, 3 * n).reshape(3, n)
    u = uw.action_to_command(a)
    assert np.array_equal(u, np.clip(a, -1, 1) * uw.command_limit)
    assert np.allclose(uw.command_to_action(u), np.clip(a, -1, 1))
    assert len(uw.observation_scale) == len(uw.observation_names)
    assert uw.reward_term_names[:5] == ("comfort", "travel", "tire", "effort", "deflection")
    assert uw.nominal_params == get_parameter_set(ENV_SPECS[env_id].parameter_set).values()
    assert uw.is_semi_active == ("MR" in env_id) and uw.working_space > 0
    assert uw.params is None
    uw.reset(seed=0)
    assert uw.state.shape == (len(uw.state_names),) and uw.params["kt_f" if n == 2 else
                                                                  next(iter(uw.params))]


@pytest.mark.parametrize("env_id", IDS)
def test_full_state_observation_is_the_linear_models_state(env_id):
    env = gym.make(env_id, observation="full_state")
    uw = env.unwrapped
    assert uw.observation_names == uw.state_names
    obs, _ = env.reset(seed=1)
    for _ in range(3):
        assert np.allclose(obs, (uw.state / uw.observation_scale).astype(np.float32),
                           rtol=1e-6, atol=1e-7)
        obs = env.step(env.action_space.sample())[0]


def test_applied_command_matches_the_env_mapping():
    """An active actuator's command is what action_to_command says: a constant Sharp
    extension settles to it."""
    env = gym.make("QuarterCarSharp-v0", road="flat")
    env.reset(seed=0)
    for _ in range(100):
        info = env.step(np.array([0.4]))[4]
    assert info["e1"] == pytest.approx(float(env.unwrapped.action_to_command([0.4])[0]),
                                       rel=1e-6)


def test_no_private_attributes_read_outside_the_owner():
    """The vector env, the SB3 adapter, the renderer and the benchmarks use the car's
    public interface: no ``obj._name`` on anything but ``self`` / ``cls``."""
    import ast
    import pathlib
    root = pathlib.Path(suspension_env.__file__).parent.parent
    files = [root / "suspension_env/envs" / f for f in ("vector.py", "sb3.py", "render.py")]
    files += sorted((root / "benchmarks").glob("*.py"))
    bad = []
    for f in files:
        for node in ast.walk(ast.parse(f.read_text())):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
                    and not node.attr.startswith("__")
                    and not (isinstance(node.value, ast.Name) and node.value.id in
                             ("self", "cls"))):
                bad.append(f"{f.name}:{node.lineno} .{node.attr}")
    assert bad == []


# ---------------------------------------------------------------- experiments at scale
def test_single_env_memory_flat_over_a_long_episode():
    """One hour of a 10-minute-per-episode run would grow the road by 40 MB; released as
    driven, the memory after 200 s equals that after 20 s (within 1 MB)."""
    env = gym.make("HalfCarMR-v0", episode_seconds=400.0)
    env.reset(seed=0)
    a = np.zeros(2)
    for _ in range(2000):
        env.step(a)
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    for _ in range(18000):
        env.step(a)
    grown = tracemalloc.get_traced_memory()[0] - base
    tracemalloc.stop()
    assert grown < 1e6
    with pytest.raises(RuntimeError, match="record_road=True"):
        env.unwrapped.road_signal()


def test_tiny_speeds():
    with pytest.raises(ValueError, match=r"speed must be 0 \(standing still\) or >= 0.1"):
        gym.make("HalfCarMR-v0", speed=1e-4)
    with pytest.raises(ValueError, match="speed must be 0"):
        gym.make("HalfCarMR-v0", speed=1e-9)
    env = gym.make("FullCarMR-v0", speed=0.1)  # the slowest: its reset stays cheap
    tracemalloc.start()
    env.reset(seed=0)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50e6
    env.step(np.zeros(4))
    gym.make("FullCarMR-v0", speed=0.0).reset(seed=0)  # standing still


# ---------------------------------------------------------------- episode summaries
@pytest.mark.parametrize("env_id", ["FullCarMR-v0", "QuarterCarMotor-v0"])
def test_episode_metrics_as_the_physics_layer_defines_them(env_id):
    env = gym.make(env_id, road="iso:D", episode_seconds=4.0)
    uw = env.unwrapped
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    rows, done = [], False
    n = uw.n_actuators
    while not done:
        _, _, term, trunc, info = env.step(rng.uniform(-1, 1, n))
        rows.append(info)
        done = term or trunc
    m = info["episode_metrics"]
    fs = 1 / uw.control_dt
    aw = np.array([r["z_acc_wk"] for r in rows])
    assert m["a_w"] == pytest.approx(metrics.a_w_rms(aw), rel=1e-9)
    assert m["vdv"] == pytest.approx(metrics.vdv(aw, fs), rel=1e-9)
    if "pitch_acc" in rows[0]:
        assert m["pitch_acc_rms"] == pytest.approx(
            metrics.rms([r["pitch_acc"] for r in rows]), rel=1e-9)
    for i in range(n):
        d = np.array([r[f"defl{i + 1}"] for r in rows])
        use = metrics.travel_usage(d, uw.working_space)
        assert m["travel_rms"][i] == pytest.approx(use["rms"], rel=1e-9)
        assert m["travel_peak"][i] == pytest.approx(use["peak"], rel=1e-12)
        assert m["working_space_exceed_fraction"][i] == pytest.approx(
            use["exceed_fraction"], abs=1e-12)
        assert m["actuator_force_rms"][i] == pytest.approx(
            metrics.rms([r[f"Fa{i + 1}"] for r in rows]), rel=1e-9)
        assert m["actuator_force_peak"][i] == max(abs(r[f"Fa{i + 1}"]) for r in rows)
        power = [abs(r[f"Fa{i + 1}"] * r[f"defl{i + 1}_vel"]) for r in rows]
        assert m["actuator_power_mean"][i] == pytest.approx(np.mean(power), rel=1e-9)
        assert m["actuator_power_mean"][i] > 0
    # the power term is the per-corner powers summed, over the force scale at 1 m/s
    assert np.sum(m["actuator_power_mean"]) * len(rows) / uw.force_scale == pytest.approx(
        sum(r["reward_terms"]["power"] for r in rows), rel=1e-9)
    assert (m["speed"], m["road"]) == (20.0, "iso:D")
    # every metric of the table, and nothing else
    from suspension_env.envs.rewards import METRICS, present
    names = {x.name for x in present(METRICS, uw.body_dofs)}
    assert set(m) == names | {"steps", "seconds", "speed", "road"}
    # the per-wheel dynamic tire load ratios add up to the tire reward term
    assert np.sum(np.square(m["dynamic_tire_load_ratio"])) * len(rows) == pytest.approx(
        sum(r["reward_terms"]["tire"] for r in rows), rel=1e-9)
    assert m["steps"] == len(rows) >= 50 and "episode_metrics" not in rows[0]


def test_dynamic_tire_load_ratio_per_wheel_from_the_tire_force():
    """A car whose model has the tire force as an output: the ratio is the physics
    layer's ``dynamic_tire_load_ratio`` of it."""
    env = gym.make("QuarterCarSharp-v0", road="iso:D", episode_seconds=2.0)
    env.reset(seed=0)
    rows = []
    while True:
        _, _, term, trunc, info = env.step(np.array([0.2]))
        rows.append(info["tire_force1"])
        if term or trunc:
            break
    static = metrics.static_tire_loads(env.unwrapped.sim.plant)
    want = metrics.dynamic_tire_load_ratio(np.array(rows), static[0])
    assert info["episode_metrics"]["dynamic_tire_load_ratio"][0] == pytest.approx(want,
                                                                                  rel=1e-9)


# ---------------------------------------------------------------- bad inputs
def test_bad_inputs_get_clear_errors():
    env = gym.make("HalfCarMR-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers"):
        env.step(np.array([1 + 2j, 0]))
    with pytest.raises(ValueError, match="real numbers"):
        env.step([None, 0])
    with pytest.raises(ValueError, match="takes no argument"):
        gym.make("HalfCarMR-v0", road="bump:")
    assert (gym.make("HalfCarMR-v0", road="ISO:c").unwrapped.sim.check_road("iso:C")
            == gym.make("HalfCarMR-v0", road="iso:c").unwrapped.sim.check_road("ISO:C"))
    with pytest.raises(ValueError, match="Nyquist"):
        gym.make("HalfCarMR-v0", road="sine:600")
    with pytest.raises(ValueError, match="Nyquist"):
        env.reset(options={"road": "sine:500"})
    gym.make("HalfCarMR-v0", road="sine:499")
    for bad in (True, 0, 2.5, "4"):
        with pytest.raises(ValueError, match="num_envs"):
            gym.make_vec("HalfCarMR-v0", num_envs=bad, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="speed must be a real number"):
        SuspensionEnv("HalfCarMR-v0", speed=True)
    with pytest.raises(ValueError, match="preview"):
        SuspensionEnv("HalfCarMR-v0", preview=True)


def test_spectral_prediction_uses_the_envs_road_model():
    """FullCarMR at zero action on its ISO C road: the measured r.m.s. of heave and roll
    acceleration (3 x 300 s) matches ``env.unwrapped.road_response_rms`` (the env's
    shaping-filter tracks with coherence 0.5, sampled at physics_dt) within 3 %, and
    is > 4 % away from a prediction with isotropic left/right coherence."""
    from suspension_env.physics.metrics import road_response_rms
    env = gym.make("FullCarMR-v0", randomize=False, episode_seconds=300.0)
    uw = env.unwrapped
    names = ["z_acc", "roll_acc"]
    sq = np.zeros(2)
    for s in range(3):
        env.reset(seed=s)
        for _ in range(30000):
            info = env.step(np.zeros(4))[4]
            sq += [info[n] ** 2 for n in names]
    measured = np.sqrt(sq / 90000)
    pred = uw.road_response_rms(names)
    iso = road_response_rms(uw.parameter_set.linear_model(), names, uw.parameter_set.plant,
                            uw.speed, road_class="C", spectrum="shaping_filter",
                            coherence="isotropic", sample_dt=uw.physics_dt)
    for j, name in enumerate(names):
        assert measured[j] == pytest.approx(pred[name], rel=0.03)
        assert abs(measured[j] / iso[name] - 1.0) > 0.04
    with pytest.raises(ValueError, match="ISO road"):
        gym.make("FullCarMR-v0", road="bump").unwrapped.road_response_rms(names)


def test_vector_env_thread_choice():
    """Small batches step on the calling thread (numba's pool stays asleep), large ones
    on the pool; ``num_threads`` overrides and is validated."""
    import numba

    from suspension_env.envs.vector import PARALLEL_MIN_CARS, SuspensionVectorEnv
    assert SuspensionVectorEnv("QuarterCarSharp-v0", 8).num_threads == 1
    big = SuspensionVectorEnv("QuarterCarSharp-v0", PARALLEL_MIN_CARS)
    assert big.num_threads == numba.get_num_threads()
    one = SuspensionVectorEnv("QuarterCarSharp-v0", 4, num_threads=1)
    pool = SuspensionVectorEnv("QuarterCarSharp-v0", 4, num_threads=numba.get_num_threads())
    for v in (one, pool):  # the same trajectories either way
        v.reset(seed=0)
    for _ in range(5):
        a = np.full((4, 1), 0.3)
        assert np.array_equal(one.step(a)[0], pool.step(a)[0])
    for bad in (0, True, 10**6, 1.5):
        with pytest.raises(ValueError, match="num_threads"):
            SuspensionVectorEnv("QuarterCarSharp-v0", 2, num_threads=bad)


def test_reward_gap_benchmark_runs_on_the_public_interface(capsys):
    """``benchmarks/reward_gap.py`` (the public interface only): a full-state LQR beats
    the passive car on the Sharp quarter car."""
    import importlib.util
    import pathlib
    path = pathlib.Path(suspension_env.__file__).parent.parent / "benchmarks/reward_gap.py"
    spec = importlib.util.spec_from_file_location("reward_gap", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main(["--seeds", "1", "--ids", "QuarterCarSharp-v0"])
    rows = [r.split("|") for r in capsys.readouterr().out.splitlines()[2:]]
    ret = {r[2].strip().split()[0]: float(r[3].replace(",", "")) for r in rows}
    assert ret["lqr"] > 0.7 * ret["passive"]  # (returns are negative: >= 30 % less cost)


def test_run_in_settles_the_car_under_the_loads_of_t0():
    """A load present at t = 0 on a random road: the run-in drives under it, so the
    episode starts with the body already pitched by it (its static compliance), not
    with a load step."""
    from suspension_env.physics.loads import braking
    load = braking(1600.0, 6.0, 0.5, t0=0.0, rise=0.0)
    env = gym.make("HalfCarSharp-v0", road="iso:A", randomize=False, load=load)
    env.reset(seed=0)
    uw = env.unwrapped
    model = uw.parameter_set.linear_model()
    pitch_static = model.select(["T_pitch"], ["pitch"]).dcgain()[0, 0] * (-1600.0 * 6.0 * 0.5)
    pitch0 = uw.state[uw.state_names.index("pitch")]
    assert pitch0 == pytest.approx(pitch_static, rel=0.05)  # (class A: a little road)
