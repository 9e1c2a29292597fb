# SAC hyperparameters per env id (rl-baselines3-zoo format; see ppo.yml).  The update
# budget is a choice: `train_freq` env steps (per car) between updates and
# `gradient_steps` updates each time; with 8 cars, train_freq 1 and gradient_steps 2
# make one gradient step per 4 env steps (docs/agents.md).
default: &default
  n_envs: 8
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: true
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.005
  train_freq: 1
  gradient_steps: 2
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=[64, 64])"

QuarterCarMR-v0: *default
QuarterCarMotor-v0: *default
QuarterCarSharp-v0: *default
HalfCarMR-v0: *default
HalfCarSharp-v0: *default
FullCarMR-v0: *default
FullCarSharp-v0: *default
