"""Every baseline pickles and deep-copies mid-episode (so it can go to a subprocess or a
Ray task by value): the copy gives the original's actions bit for bit from the same
observations, its internal controller state included, it shares no state with the
original, and the ``control.StateSpace`` objects it holds (``linear_controller()``, the
design-time systems) come back equal and usable."""

from __future__ import annotations

import concurrent.futures
import copy
import dataclasses
import multiprocessing
import pickle

import control as ct
import gymnasium as gym
import numpy as np
import pytest

import baselines
import suspension_env  # noqa: F401  (registers the ids)
from baselines.base import closed_loop
from suspension_env.envs import ENV_SPECS

#: every (baseline, env id) it applies to: a new baseline or env id is covered by itself
CASES = [(name, env_id) for env_id in sorted(ENV_SPECS) for name in baselines.available(env_id)]
BEFORE, AFTER = 10, 15  #: steps before the copy, steps compared after it


def _pickle(policy):
    return pickle.loads(pickle.dumps(policy))


COPIES = {"pickle": _pickle, "deepcopy": copy.deepcopy}


def _reference(name: str, env_id: str):
    """``(policy, observations, actions)``: one policy run for ``BEFORE + AFTER`` steps on
    its env (seed 0), keeping its controller state itself (``state=None``)."""
    env = gym.make(env_id, **baselines.env_kwargs(name, env_id))
    policy = baselines.make(name, env)
    obs, _ = env.reset(seed=0)
    observations, actions = [], []
    for _ in range(BEFORE + AFTER):
        action, _ = policy.predict(obs)
        observations.append(obs)
        actions.append(action)
        obs, _, term, trunc, _ = env.step(action)
        assert not (term or trunc)
    policy.reset()
    return policy, observations, actions


def _run(policy, observations) -> list[np.ndarray]:
    return [policy.predict(o)[0] for o in observations]


def _is_dynamic(policy) -> bool:
    return (isinstance(policy, baselines.LinearPolicy)
            and policy.linear_controller().nstates > 0)


def _systems(value, path: str = "", seen=None):
    """``{path: StateSpace}`` of the systems held by ``value``: in a policy's attributes
    and, recursively, in lists, tuples, dicts and dataclass fields."""
    seen = set() if seen is None else seen
    if id(value) in seen:
        return {}
    seen.add(id(value))
    if isinstance(value, ct.StateSpace):
        return {path: value}
    if isinstance(value, baselines.Policy):
        items = vars(value).items()
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        items = ((f.name, getattr(value, f.name)) for f in dataclasses.fields(value))
    elif isinstance(value, dict):
        items = value.items()
    elif isinstance(value, (list, tuple)):
        items = enumerate(value)
    else:
        return {}
    out = {}
    for key, v in items:
        out.update(_systems(v, f"{path}.{key}", seen))
    return out


def _assert_same_system(a: ct.StateSpace, b: ct.StateSpace, where: str):
    assert type(b) is type(a), where
    for m in ("A", "B", "C", "D"):
        assert np.array_equal(getattr(a, m), getattr(b, m)), (where, m)
    assert (b.dt, b.name) == (a.dt, a.name), where
    assert (b.input_labels, b.output_labels, b.state_labels) == (
        a.input_labels, a.output_labels, a.state_labels), where


def test_every_baseline_is_covered():
    assert {name for name, _ in CASES} == set(baselines.NAMES)


@pytest.mark.parametrize("how", sorted(COPIES))
@pytest.mark.parametrize("name,env_id", CASES)
def test_copy_mid_episode_acts_as_the_original(name, env_id, how):
    policy, observations, reference = _reference(name, env_id)
    before, after = observations[:BEFORE], observations[BEFORE:]
    assert all(np.array_equal(a, r) for a, r in zip(_run(policy, before), reference))

    kept, disturbed = COPIES[how](policy), COPIES[how](policy)
    assert kept is not policy and type(kept) is type(policy)
    if _is_dynamic(policy):  # (the comparison below sees the controller state)
        fresh = COPIES[how](policy)
        fresh.reset()
        assert not np.array_equal(fresh.predict(after[0])[0], reference[BEFORE])
    # a copy stepped on other observations leaves the original and the other copy alone
    rng = np.random.default_rng(1)
    _run(disturbed, [o + rng.normal(size=o.shape).astype(o.dtype) for o in after])
    # the original first, then the copy: a state they shared would have moved on
    for actions in (_run(policy, after), _run(kept, after)):
        assert all(np.array_equal(a, r) for a, r in zip(actions, reference[BEFORE:]))

    systems = _systems(policy)
    restored = _systems(kept)
    assert sorted(restored) == sorted(systems)
    for path, sys_ in systems.items():
        _assert_same_system(sys_, restored[path], f"{name} {path}")
        assert restored[path] is not sys_
    if isinstance(policy, baselines.LinearPolicy):  # the public one, used by name
        _assert_same_system(policy.linear_controller(), kept.linear_controller(), name)
        env = gym.make(env_id, **baselines.env_kwargs(name, env_id))
        assert np.array_equal(closed_loop(env, kept.linear_controller()).A,
                              closed_loop(env, policy.linear_controller()).A)


def test_batched_states_survive_pickling():
    """Several rows (a vector env) keep one controller state each through a pickle."""
    name, env_id = "lqg", "HalfCarMR-v0"
    policy, observations, reference = _reference(name, env_id)
    rows = np.stack([observations, np.roll(observations, 3, axis=0)], axis=1)
    for r in rows[:BEFORE]:
        policy.predict(r)
    kept = _pickle(policy)
    for r in rows[BEFORE:]:
        a, _ = policy.predict(r)
        b, _ = kept.predict(r)
        assert np.array_equal(a, b)
    assert np.allclose(a[0], reference[-1], rtol=1e-6, atol=1e-9)  # (row 0 is the episode)


def _finish(policy, observations) -> list[np.ndarray]:
    """(In a worker process: the policy arrived pickled.)"""
    return _run(policy, observations)


def test_a_policy_goes_to_a_fresh_process_by_value():
    """A dynamic baseline sent mid-episode to a spawned worker (a new interpreter, as in
    a SubprocVecEnv with ``start_method="spawn"`` or a Ray task) goes on as here."""
    policy, observations, reference = _reference("smith_wang", "HalfCarSharp-v0")
    _run(policy, observations[:BEFORE])
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=ctx) as pool:
        actions = pool.submit(_finish, policy, observations[BEFORE:]).result(timeout=120)
    assert all(np.array_equal(a, r) for a, r in zip(actions, reference[BEFORE:]))
