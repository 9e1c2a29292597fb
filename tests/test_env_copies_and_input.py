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
