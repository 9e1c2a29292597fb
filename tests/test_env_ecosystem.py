"""The conventions gymnasium's and Stable-Baselines3's own wrappers rely on."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import RecordEpisodeStatistics, TimeAwareObservation, TimeLimit

import suspension_env  # noqa: F401 (registers the ids)
from suspension_env.envs.specs import ENV_SPECS

IDS = sorted(ENV_SPECS)


def run_episode(env, seed=0):
    """Steps to the end of one episode at zero action: ``(steps, last obs, last info,
    terminated)``."""
    env.reset(seed=seed)
    n = 0
    while True:
        obs, _, term, trunc, info = env.step(np.zeros(env.action_space.shape))
        n += 1
        if term or trunc:
            return n, obs, info, term


# ---------------------------------------------------------------- the time limit
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_wrappers_stack_on_every_id(env_id):
    """TimeAwareObservation reads ``spec.max_episode_steps``; RecordEpisodeStatistics and
    an outer TimeLimit count the same episode as the env's own clock."""
    kw = {"episode_seconds": 0.2, "road": "flat"}
    env = TimeAwareObservation(RecordEpisodeStatistics(gym.make(env_id, **kw)))
    assert env.spec.max_episode_steps == 20
    n, obs, info, term = run_episode(env)
    assert (n, term) == (20, False)
    assert obs[-1] == 20  # TimeAwareObservation's step count
    assert info["episode"]["l"] == 20 and "episode_metrics" in info
    # a shorter outer TimeLimit ends the episode first, as gymnasium defines it
    short = TimeLimit(gym.make(env_id, **kw), max_episode_steps=7)
    assert short.spec.max_episode_steps == 7 and run_episode(short)[0] == 7


def test_spec_reports_the_episode_length():
    cases = [({}, 1000), ({"episode_seconds": 30.0}, 3000), ({"control_dt": 0.02}, 500)]
    for kw, steps in cases:
        env = gym.make("QuarterCarMR-v0", **kw)
        assert env.spec.max_episode_steps == env.unwrapped.episode_steps == steps, kw
        assert env.unwrapped.spec.max_episode_steps == steps
    # the spec makes the same env again
    again = gym.make(gym.make("QuarterCarMR-v0", episode_seconds=0.25).spec)
    assert again.spec.max_episode_steps == again.unwrapped.episode_steps == 25
    assert run_episode(again)[0] == 25
    with pytest.raises(ValueError, match="disagrees"):
        gym.make("QuarterCarMR-v0").unwrapped.spec = dataclasses.replace(
            gym.spec("QuarterCarMR-v0"), max_episode_steps=3)


def test_rl_zoo_time_feature_wrapper():
    """sb3-contrib's TimeFeatureWrapper (rl-zoo's default for many envs) reads the
    length from the spec."""
    pytest.importorskip("sb3_contrib")
    from sb3_contrib.common.wrappers import TimeFeatureWrapper
    env = TimeFeatureWrapper(gym.make("QuarterCarSharp-v0", episode_seconds=0.1))
    obs, _ = env.reset(seed=0)
    assert obs[-1] == pytest.approx(1.0)
    for _ in range(9):
        obs, *_ = env.step(np.zeros(1))
    assert obs[-1] == pytest.approx(0.1)
