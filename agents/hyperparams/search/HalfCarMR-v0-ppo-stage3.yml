# Stage 3 of the PPO search on HalfCarMR-v0 (docs/agents.md): stage 2's trade of pitch
# for heave, at two pitch weights, trained 3 M steps (seed 0; seeds 1 and 2 of the
# winner are the pretrained agents' other runs).
default:
  candidates:
    gamma0995_pitch0.1:
      hyperparams: {n_envs: 16, batch_size: 1024, gamma: 0.995}
      env_kwargs: {reward_weights: {pitch: 0.1}}
    gamma0995_pitch0.25:
      hyperparams: {n_envs: 16, batch_size: 1024, gamma: 0.995}
      env_kwargs: {reward_weights: {pitch: 0.25}}
