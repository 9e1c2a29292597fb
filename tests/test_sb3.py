"""Stable-Baselines3: its env checker on every id, and the VecEnv adapter."""

import gymnasium as gym
import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")

import suspension_env  # noqa: E402, F401
from suspension_env.envs import ENV_SPECS  # noqa: E402

IDS = sorted(ENV_SPECS)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    from stable_baselines3.common.env_checker import check_env
    check_env(gym.make(env_id), warn=True)


def test_sb3_vec_env_same_step_reset_and_terminal_observation():
    from suspension_env.envs.sb3 import SB3VecEnv
    venv = SB3VecEnv("HalfCarSharp-v0", num_envs=2, max_episode_steps=5)
    venv.seed(3)
    obs = venv.reset()
    single = gym.make("HalfCarSharp-v0", max_episode_steps=5)
    so, _ = single.reset(seed=3)
    assert np.allclose(obs[0], so, atol=1e-7)
    for _step in range(5):
        act = np.full((2, 2), 0.2)
        obs, rew, done, infos = venv.step(act)
        so, sr, st, str_, _ = single.step(act[0])
        assert rew[0] == pytest.approx(sr, rel=1e-7)
    assert done.all() and str_ and not st  # the 5-step limit ended both cars
    assert np.allclose(infos[0]["terminal_observation"], so, atol=1e-6)
    assert infos[0]["TimeLimit.truncated"] is True
    s2, _ = single.reset()  # the same car's next episode is what the adapter returned
    assert np.allclose(obs[0], s2, atol=1e-7)


def test_ppo_trains_on_the_adapter():
    from stable_baselines3 import PPO

    from suspension_env.envs.sb3 import SB3VecEnv
    venv = SB3VecEnv("QuarterCarMR-v0", num_envs=4, max_episode_steps=50)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, verbose=0, seed=0,
                device="cpu")
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    act, _ = model.predict(venv.reset(), deterministic=True)
    assert act.shape == (4, 1) and np.all(np.abs(act) <= 1.0 + 1e-6)


def test_adapter_reports_episodes_like_vec_monitor():
    """The step that ends an episode carries ``episode`` (return, length, time) as SB3's
    VecMonitor writes it, so PPO fills its ``ep_info_buffer`` (``rollout/ep_rew_mean``)
    with no wrapper; the return is the sum of the episode's rewards."""
    from stable_baselines3 import PPO

    from suspension_env.envs.sb3 import SB3VecEnv
    venv = SB3VecEnv("QuarterCarMR-v0", num_envs=2, max_episode_steps=30)
    venv.seed(0)
    venv.reset()
    total, ends = np.zeros(2), []
    for _ in range(30):
        _, rew, done, infos = venv.step(np.zeros((2, 1)))
        total += rew
        ends.append(done)
    assert ends[-1].all() and not np.any(ends[:-1])
    for i in range(2):
        ep = infos[i]["episode"]
        assert ep["l"] == 30 and ep["r"] == pytest.approx(total[i], rel=1e-5)
        assert infos[i]["episode_metrics"]["steps"] == 30
        assert infos[i]["episode_metrics"]["travel_rms"].shape == (1,)
    model = PPO("MlpPolicy", SB3VecEnv("QuarterCarMR-v0", num_envs=2, max_episode_steps=20),
                n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=64)
    assert len(model.ep_info_buffer) == 2  # 32 steps per car: one 20-step episode each
    assert all(e["l"] == 20 for e in model.ep_info_buffer)


def test_adapter_sets_torch_threads_unless_told_otherwise(monkeypatch):
    import torch

    from suspension_env.envs.sb3 import SB3VecEnv
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
        SB3VecEnv("QuarterCarMR-v0", num_envs=2)
        assert torch.get_num_threads() == 1  # "auto": small MLPs, one thread
        torch.set_num_threads(2)
        SB3VecEnv("QuarterCarMR-v0", num_envs=2, torch_threads=None)
        assert torch.get_num_threads() == 2  # left alone
        monkeypatch.setenv("OMP_NUM_THREADS", "2")
        SB3VecEnv("QuarterCarMR-v0", num_envs=2)
        assert torch.get_num_threads() == 2  # the user's OMP_NUM_THREADS wins
        with pytest.raises(ValueError, match="torch_threads"):
            SB3VecEnv("QuarterCarMR-v0", num_envs=2, torch_threads=0)
    finally:
        torch.set_num_threads(before)
