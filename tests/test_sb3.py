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


def test_the_adapter_leaves_torch_threads_alone_and_training_sets_them(monkeypatch):
    import torch

    from agents.training import set_torch_threads
    from suspension_env.envs.sb3 import SB3VecEnv
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        SB3VecEnv("QuarterCarMR-v0", num_envs=2)
        assert torch.get_num_threads() == 2  # no process-wide side effect
        monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
        set_torch_threads("auto")
        assert torch.get_num_threads() == 1  # "auto": small MLPs, one thread
        torch.set_num_threads(2)
        set_torch_threads(None)
        assert torch.get_num_threads() == 2  # left alone
        monkeypatch.setenv("OMP_NUM_THREADS", "2")
        set_torch_threads("auto")
        assert torch.get_num_threads() == 2  # the user's OMP_NUM_THREADS wins
        with pytest.raises(ValueError, match="torch threads"):
            set_torch_threads(0)
    finally:
        torch.set_num_threads(before)


# ---------------------------------------------------------------- the VecEnv contract
def _adapter(n=3, **kw):
    from suspension_env.envs.sb3 import SB3VecEnv
    return SB3VecEnv("HalfCarMR-v0", num_envs=n, **{"max_episode_steps": 20, **kw})


def test_reset_takes_seeds_and_options_once_as_dummy_vec_env_does():
    venv = _adapter()
    venv.seed(5)
    venv.set_options({"params": {"M": 610.0}})
    venv.reset()
    assert [i["params"]["M"] for i in venv.reset_infos] == [610.0] * 3
    assert venv.get_attr("params")[0]["M"] == 610.0
    # per car, and forgotten after one reset
    venv.set_options([{"params": {"M": 600.0 + i}} for i in range(3)])
    venv.reset()
    assert [i["params"]["M"] for i in venv.reset_infos] == [600.0, 601.0, 602.0]
    venv.reset()
    assert all(i["params"]["M"] not in (600.0, 601.0, 602.0) for i in venv.reset_infos)
    # the seeds: car i as a single env reset with seed s + i
    venv.seed(11)
    obs = venv.reset()
    for i in range(3):
        single, _ = gym.make("HalfCarMR-v0").reset(seed=11 + i)
        np.testing.assert_array_equal(obs[i], single)
    with pytest.raises(ValueError, match="unknown reset option"):
        venv.set_options({"weather": "rain"})
        venv.reset()


def test_set_attr_reward_weights_changes_the_reward():
    from suspension_env.envs.sb3 import SB3VecEnv
    # (an active actuator: its force, and so the effort term, is never refused)
    venv = SB3VecEnv("HalfCarSharp-v0", num_envs=3, max_episode_steps=20)
    a = np.full((3, 2), 0.5)
    venv.seed(0)
    venv.reset()
    base = venv.step(a)[1]
    venv.seed(0)
    venv.reset()
    venv.set_attr("reward_weights", {"effort": 10.0})
    r, infos = venv.step(a)[1::2]
    effort = np.array([i["reward_terms"]["effort"] for i in infos])
    assert np.all(effort > 0)
    np.testing.assert_allclose(r, base - (10.0 - 0.01) * effort, rtol=1e-5)
    assert venv.get_attr("reward_weights")[0].effort == 10.0
    assert venv.venv.config.reward_weights.effort == 10.0
    with pytest.raises(ValueError, match="shared by the 3 cars"):
        venv.set_attr("reward_weights", {"effort": 1.0}, indices=[0])
    with pytest.raises(ValueError, match="can change only"):
        venv.set_attr("speed", 30.0)
    with pytest.raises(ValueError, match="unknown parameter name"):
        venv.set_attr("reward_weights", {"smoothness": 1.0})


def test_evaluate_policy_counts_whole_episodes_with_raw_returns():
    """``env_is_wrapped(Monitor)`` is True, so ``evaluate_policy`` reads the episodes'
    own returns from ``info["episode"]``, also under ``VecNormalize`` (whose rewards it
    would otherwise sum normalised)."""
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import VecNormalize

    venv = _adapter(2)
    assert venv.env_is_wrapped(Monitor) == [True, True]
    assert venv.env_is_wrapped(gym.wrappers.TimeLimit) == [False, False]

    class Zero:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return np.zeros((obs.shape[0], 2)), None

    venv.seed(1)
    rets, lens = evaluate_policy(Zero(), venv, n_eval_episodes=4, return_episode_rewards=True,
                                 warn=True)
    assert lens == [20] * 4
    # the same episodes by hand: car i's first and second episode from seed 1 + i
    ref = []
    for i in range(2):
        env = gym.make("HalfCarMR-v0", episode_seconds=0.2)
        env.reset(seed=1 + i)
        for _ in range(2):
            total, done = 0.0, False
            while not done:
                _, r, te, tr, _ = env.step(np.zeros(2))
                total, done = total + r, te or tr
            ref.append(total)
            env.reset()
    assert sorted(rets) == pytest.approx(sorted(ref), rel=1e-6)
    normed = VecNormalize(_adapter(2), norm_reward=True)
    normed.seed(1)
    rets_n, _ = evaluate_policy(Zero(), normed, n_eval_episodes=4,
                                return_episode_rewards=True)
    assert sorted(rets_n) == pytest.approx(sorted(ref), rel=1e-6)  # not the normalised sums
