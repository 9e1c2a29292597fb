# TD3 hyperparameters per env id (rl-baselines3-zoo format; see ppo.yml and sac.yml).
default: &default
  n_envs: 8
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: true
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"

QuarterCarMR-v0: *default
QuarterCarMotor-v0: *default
QuarterCarSharp-v0: *default
HalfCarMR-v0: *default
HalfCarSharp-v0: *default
FullCarMR-v0: *default
FullCarSharp-v0: *default
