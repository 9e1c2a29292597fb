# Candidates of the PPO search on HalfCarMR-v0 (python -m agents.search --space <this>
# --conf-file agents/hyperparams/search/ppo-start.yml):
# each changes the block of ppo-start.yml (hyperparams) or the env
# keywords the agent trains with (env_kwargs; the reward weights are those of
# suspension_env.envs.rewards.RewardWeights).  Stage 1: one seed, 1 M steps each.
default:
  candidates:
    default: {}
    batch1024:
      hyperparams: {n_envs: 16, batch_size: 1024}
    batch1024_gamma098:
      hyperparams: {n_envs: 16, batch_size: 1024, gamma: 0.98}
    batch1024_gamma0995:
      hyperparams: {n_envs: 16, batch_size: 1024, gamma: 0.995}
    batch1024_lr1e-3:
      hyperparams: {n_envs: 16, batch_size: 1024, learning_rate: !!float 1e-3}
    batch1024_net128:
      hyperparams: {n_envs: 16, batch_size: 1024,
                    policy_kwargs: "dict(log_std_init=-1.5, net_arch=dict(pi=[128, 128], vf=[128, 128]))"}
    batch1024_std-2.5:
      hyperparams: {n_envs: 16, batch_size: 1024,
                    policy_kwargs: "dict(log_std_init=-2.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"}
    batch1024_envs32:
      hyperparams: {n_envs: 32, n_steps: 128, batch_size: 1024}
    batch1024_epochs20:
      hyperparams: {n_envs: 16, batch_size: 1024, n_epochs: 20}
    batch1024_tire0.3:
      hyperparams: {n_envs: 16, batch_size: 1024}
      env_kwargs: {reward_weights: {tire: 0.3}}
    batch1024_pitch1_tire0.3:
      hyperparams: {n_envs: 16, batch_size: 1024}
      env_kwargs: {reward_weights: {pitch: 1.0, tire: 0.3}}
    batch1024_episode30:
      hyperparams: {n_envs: 16, batch_size: 1024}
      env_kwargs: {episode_seconds: 30}
