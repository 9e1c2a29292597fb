# PPO hyperparameters per env id, in rl-baselines3-zoo's format (rl_zoo3.train --algo ppo
# --env <id> --gym-packages suspension_env -conf agents/hyperparams/ppo.yml).  The
# `default` block is this project's; each env id inherits it (YAML merge key) and
# overrides what differs.  How these were found: docs/agents.md.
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

QuarterCarMR-v0: *default
QuarterCarMotor-v0: *default
QuarterCarSharp-v0: *default
HalfCarMR-v0: *default
HalfCarSharp-v0: *default
FullCarMR-v0: *default
FullCarSharp-v0: *default
