# Stage 2 of the PPO search on HalfCarMR-v0 (docs/agents.md): around stage 1's best
# (batch1024_gamma0995), one seed, 1 M steps each.
default:
  candidates:
    gamma0999:
      hyperparams: {n_envs: 16, batch_size: 1024, gamma: 0.999}
    gamma0995_pitch0.1:
      hyperparams: {n_envs: 16, batch_size: 1024, gamma: 0.995}
      env_kwargs: {reward_weights: {pitch: 0.1}}
    gamma0995_gae0.98:
      hyperparams: {n_envs: 16, batch_size: 1024, gamma: 0.995, gae_lambda: 0.98}
    gamma0995_lr1e-4:
      hyperparams: {n_envs: 16, batch_size: 1024, gamma: 0.995, learning_rate: !!float 1e-4}
