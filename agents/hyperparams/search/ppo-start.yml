# The PPO block the HalfCarMR-v0 search started from (the starting point:
# VecNormalize, log_std_init=-1.5, SB3's other defaults on 8 cars); the candidates of
# HalfCarMR-v0-ppo*.yml change it (python -m agents.search --conf-file <this>).
default: &default
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 256
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
