"""Copies of the envs (deepcopy, pickle) step exactly as the originals; the run-in is
streamed in bounded memory; a tabulated road must cover the episode's whole path."""

import copy
import pickle
import tracemalloc

import gymnasium as gym
import numpy as np
import pytest

import suspension_env  # noqa: F401 (registers the ids)
from suspension_env.envs import car as car_module
from suspension_env.envs.car import BOUND_ARRAYS
from suspension_env.envs.vector import SuspensionVectorEnv
from suspension_env.physics.road import RoadInput, Tabulated

# (env id, keywords): episodes of 0.3-0.5 s, so that every car's episode ends a few
# times in the 200+ steps compared (autoresets and window refills included)
COPY_CASES = [
    ("HalfCarMR-v0", {"episode_seconds": 0.5}),
    ("FullCarSharp-v0", {"episode_seconds": 0.4}),
    ("QuarterCarMotor-v0", {"episode_seconds": 0.3}),
    ("HalfCarMR-v0", {"episode_seconds": 0.5, "preview": 3, "sensor_noise": 0.05}),
    ("FullCarMR-v0", {"episode_seconds": 0.4, "road": "bump", "speed": 5.0}),
]
COPIERS = {"deepcopy": copy.deepcopy, "pickle": lambda e: pickle.loads(pickle.dumps(e))}
STEPS = 220


def assert_same(a, b, where=""):
    """``a`` and ``b`` equal exactly, through dicts, lists and arrays."""
    assert type(a) is type(b), where
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        if a.dtype == object:
            for i, (x, y) in enumerate(zip(a.ravel(), b.ravel())):
                assert_same(x, y, f"{where}[{i}]")
        else:
            np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), where
    else:
        assert a == b, where


def lockstep(envs, actions):
    """Step every env with the same actions; assert identical results; return the
    number of episode ends (the same for all)."""
    ends = 0
    for t, a in enumerate(actions):
        results = [e.step(a) for e in envs]
        for r in results[1:]:
            assert_same(results[0], r, f"step {t}")
        ends += int(np.sum(results[0][2] | results[0][3]))
    return ends


def _actions(env, seed, n=STEPS, shape=None):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, shape or env.action_space.shape) for _ in range(n)]


def _started(env_id, kw, n=3):
    venv = SuspensionVectorEnv(env_id, n, **kw)
    venv.reset(seed=7)
    for a in _actions(venv, 1, 5):
        venv.step(a)
    return venv


def assert_bound_to_own_rows(venv, other=None):
    """Every car's state arrays are views of its rows of ``venv``'s batch arrays (and
    share no memory with ``other``'s)."""
    batch = dict(zip(BOUND_ARRAYS, ("_X", "_Y", "_P", "_OUT", "_ACC", "_CLOCK", "_H")))
    for i, car in enumerate(venv.cars):
        for name, big in batch.items():
            arr, row = getattr(car, name), getattr(venv, big)[i]
            assert arr.shape == row.shape and np.shares_memory(arr, row), (i, name)
            assert arr.__array_interface__["data"][0] == row.__array_interface__["data"][0]
            if other is not None:
                assert not np.shares_memory(arr, getattr(other, big)), (i, name)
    if other is not None:
        for big in ("_W", "_Wv", "_base", "_autoreset"):
            assert not np.shares_memory(getattr(venv, big), getattr(other, big)), big


@pytest.mark.parametrize("how", sorted(COPIERS))
@pytest.mark.parametrize(("env_id", "kw"), COPY_CASES)
def test_vector_env_copy_steps_exactly_as_the_original(env_id, kw, how):
    venv = _started(env_id, kw)
    clone = COPIERS[how](venv)
    assert_bound_to_own_rows(clone, other=venv)
    ends = lockstep([venv, clone], _actions(venv, 2))
    # every car's episode ended a few times (so autoresets and refills were compared)
    steps = round(kw["episode_seconds"] / 0.01)
    assert ends >= venv.num_envs * (STEPS // (steps + 1))
    # and a copy of a copy, after all that
    again = COPIERS[how](clone)
    assert_bound_to_own_rows(again, other=clone)
    lockstep([venv, clone, again], _actions(venv, 3, 60))


@pytest.mark.parametrize("how", sorted(COPIERS))
def test_vector_env_copy_is_independent(how):
    env_id, kw = COPY_CASES[0]
    venv = _started(env_id, kw)
    a, b = COPIERS[how](venv), COPIERS[how](venv)
    before = {k: np.copy(getattr(venv, k)) for k in ("_X", "_Y", "_CLOCK", "_W", "_base")}
    lockstep([a], _actions(venv, 4, 150))  # past refills and autoresets of the copy
    for k, v in before.items():
        np.testing.assert_array_equal(getattr(venv, k), v, err_msg=k)
    assert [c.k for c in venv.cars] == list(before["_CLOCK"][:, 0])
    # the original goes on exactly as a copy that was never stepped
    lockstep([venv, b], _actions(venv, 5))


@pytest.mark.parametrize("how", sorted(COPIERS))
@pytest.mark.parametrize(("env_id", "kw"), COPY_CASES[:4])
def test_single_env_copy_steps_exactly_as_the_original(env_id, kw, how):
    env = gym.make(env_id, **kw)
    env.reset(seed=7)
    acts = _actions(env, 2)
    for a in acts[:5]:
        env.step(a)
    clone = COPIERS[how](env)
    ends = 0
    for t, a in enumerate(acts):
        r0, r1 = env.step(a), clone.step(a)
        assert_same(r0, r1, f"step {t}")
        if r0[2] or r0[3]:
            ends += 1
            assert_same(env.reset(), clone.reset(), f"reset at step {t}")
    assert ends >= STEPS // (round(kw["episode_seconds"] / 0.01) + 1)


@pytest.mark.parametrize("how", sorted(COPIERS))
def test_sb3_vec_env_copy_steps_exactly_as_the_original(how):
    pytest.importorskip("stable_baselines3")
    from suspension_env.envs.sb3 import SB3VecEnv
    env_id, kw = COPY_CASES[3]  # preview and sensor noise
    venv = SB3VecEnv(env_id, num_envs=3, **kw)
    venv.seed(7)
    venv.reset()
    acts = _actions(venv, 2, shape=(3, *venv.action_space.shape))
    for a in acts[:5]:
        venv.step(a)
    clone = COPIERS[how](venv)
    assert_bound_to_own_rows(clone.venv, other=venv.venv)
    ends = 0
    for t, a in enumerate(acts):
        r0, r1 = venv.step(a), clone.step(a)
        # (infos[i]["episode"]["t"] is wall-clock time since the adapter was made: the
        # copy goes on counting from the original's elapsed time)
        t0 = [i0.get("episode", {}).pop("t", None) for i0 in r0[3]]
        t1 = [i1.get("episode", {}).pop("t", None) for i1 in r1[3]]
        for a0, a1 in zip(t0, t1):
            assert (a0 is None) == (a1 is None)
            if a0 is not None:
                assert 0 < a0 and abs(a1 - a0) < 10.0
        assert_same(r0, r1, f"step {t}")
        ends += int(r0[2].sum())
    assert ends >= 3 * (STEPS // 51)


# ---------------------------------------------------------------- long run-ins
def _reset_peak_bytes(env_id, run_in_seconds):
    env = gym.make(env_id, run_in_seconds=run_in_seconds)
    env.reset(seed=0)  # (compiled, warm)
    tracemalloc.start()
    try:
        env.reset(seed=1)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize("env_id", ["HalfCarMR-v0", "FullCarMR-v0"])
def test_long_run_in_streams_in_bounded_memory(env_id):
    """The run-in's road is generated and released in chunks: a reset after a 2000 s
    run-in (2 M road rows of 4-7 inputs plus velocities: 64-180 MB in one piece) needs
    no more memory than one after 100 s, a few MB."""
    short, long = _reset_peak_bytes(env_id, 100.0), _reset_peak_bytes(env_id, 2000.0)
    assert long < short + 0.5e6
    assert long < 10e6


@pytest.mark.parametrize(("env_id", "road"), [("HalfCarMR-v0", "iso:C"),
                                              ("FullCarSharp-v0", "iso:D"),
                                              ("QuarterCarMR-v0", "bump")])
def test_run_in_does_not_depend_on_the_chunk_size(env_id, road, monkeypatch):
    def started(chunk):
        monkeypatch.setattr(car_module, "RUN_IN_CHUNK_STEPS", chunk)
        env = gym.make(env_id, road=road, run_in_seconds=30.0, record_road=True)
        obs, _ = env.reset(seed=3)
        return obs, env.unwrapped.sim.x.copy(), env.unwrapped.input_signal()
    ref = started(10**9)  # (one chunk: the whole run-in at once)
    for chunk in (1, 7, 1024):
        got = started(chunk)
        for a, b in zip(ref, got):
            np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------- tabulated roads
WHEELBASE = {"HalfCarMR-v0": 2.4, "FullCarSharp-v0": 2.5}  # lf + lr of the nominal cars
REAR = {"HalfCarMR-v0": "the rear wheel starts",
        "FullCarSharp-v0": "the rear-left and rear-right wheels start"}


def _table(x0, x1, outside="error"):
    x = np.linspace(x0, x1, 4001)
    return Tabulated(x, 0.005 + 0.01 * np.sin(0.7 * x), outside)


def _run_episodes(env, episodes=2):
    env.reset(seed=0)
    for _ in range(episodes):
        while True:
            _o, _r, term, trunc, _i = env.step(env.action_space.sample())
            if term or trunc:
                break
        env.reset()


@pytest.mark.parametrize("env_id", sorted(WHEELBASE))
def test_table_shorter_than_the_episode_is_refused_before_it_starts(env_id):
    L = WHEELBASE[env_id]
    short = _table(-L - 1.0, 50.0)  # 10 s at 20 m/s drive to x = 200 m
    with pytest.raises(ValueError, match=r"covers x = \[-3\.[45], 50\] m.*reach\w* x = 200 m"
                       r" \(20 m/s for 10 s of episode\)"):  # (the default length)
        gym.make(env_id, road=short, speed=20.0)
    # refused at construction, with the run-in and the preview counted
    with pytest.raises(ValueError, match=r"x = 70\.4 m \(20 m/s for 1\.5 s of run-in and 2 s "
                       r"of episode, plus a preview of 0\.4 m \(2 control steps\)"):
        gym.make(env_id, road=short, speed=20.0, episode_seconds=2.0, run_in_seconds=1.5,
                 preview=2)
    with pytest.raises(ValueError, match="covers x = "):
        SuspensionVectorEnv(env_id, 2, road=short, speed=20.0, max_episode_steps=300)
    # as a reset option: refused, and the env is as it was (the next reset equals a
    # fresh env's)
    for kw in ({"episode_seconds": 3.0}, {}):  # (refused with the options, or at start)
        env, ref = gym.make(env_id, **kw), gym.make(env_id, **kw)
        env.reset(seed=4)
        ref.reset(seed=4)
        with pytest.raises(ValueError, match="covers x = "):
            env.reset(options={"road": short})
        np.testing.assert_array_equal(env.reset()[0], ref.reset()[0])


@pytest.mark.parametrize("env_id", sorted(WHEELBASE))
@pytest.mark.parametrize("kw", [{}, {"preview": 5, "run_in_seconds": 0.5}])
def test_table_covering_the_whole_path_drives_whole_episodes(env_id, kw):
    """A table from the rear wheel's start to the front wheel's last position (run-in,
    episode and preview at the speed) is enough, in the single and the vector env (whose
    road window reaches past the episode's end); 1 mm less is refused."""
    L, V, T = WHEELBASE[env_id], 15.0, 0.8
    reach = V * (kw.get("run_in_seconds", 0.0) + T + kw.get("preview", 0) * 0.01)
    kw = {**kw, "speed": V, "episode_seconds": T}
    table = _table(-L, reach + 1e-9)
    _run_episodes(gym.make(env_id, road=table, **kw))
    venv = SuspensionVectorEnv(env_id, 2, road=table, **kw)
    venv.reset(seed=0)
    for a in _actions(venv, 0, 2 * 81 + 5):  # two episodes each, with the autoresets
        venv.step(a)
    with pytest.raises(ValueError, match="so the table must reach that far"):
        gym.make(env_id, road=_table(-L, reach - 1e-3), **kw)
    with pytest.raises(ValueError, match="so the table must start there or earlier"):
        gym.make(env_id, road=_table(-L + 1e-3, reach + 1e-9), **kw)


@pytest.mark.parametrize("env_id", sorted(WHEELBASE))
def test_table_starting_under_the_front_axle_needs_outside_for_the_rear_wheels(env_id):
    L = WHEELBASE[env_id]
    table = _table(0.0, 400.0)
    with pytest.raises(ValueError, match=f"covers x = \\[0, 400\\] m, but {REAR[env_id]} at "
                       f"x = -{L} m \\({L} m behind the front axle.*must start there or "
                       "earlier.*outside='hold' or 'zero'"):
        gym.make(env_id, road=table, speed=20.0)
    # the same table as one track of a RoadInput
    n = gym.make(env_id).unwrapped.n_actuators
    road = RoadInput((table,), (0,) * n, (0.0,) * (n // 2) + (L,) * (n // 2))
    with pytest.raises(ValueError, match=f"x = -{L} m"):
        gym.make(env_id, road=road, speed=20.0)
    # 'hold' and 'zero' define the road before the table: the rear wheels start on the
    # table's first height, or on zero
    rear = slice(n // 2, n)
    for outside, first in (("hold", table.z[0]), ("zero", 0.0)):
        env = gym.make(env_id, road=_table(0.0, 400.0, outside), speed=20.0,
                       episode_seconds=1.0, record_road=True)
        _run_episodes(env, 1)
        _t, zr = env.unwrapped.road_signal()
        np.testing.assert_array_equal(zr[rear, 0], first)
        np.testing.assert_array_equal(zr[:n // 2, 0], table.z[0])


def test_quarter_car_table_may_start_under_the_wheel():
    _run_episodes(gym.make("QuarterCarMR-v0", road=_table(0.0, 10.0), speed=10.0,
                           episode_seconds=1.0))
