# PPO hyperparameters per env id, in rl-baselines3-zoo's format (rl_zoo3.train --algo ppo
# --env <id> --gym-packages suspension_env -conf agents/hyperparams/ppo.yml).  The
# `default` block is the winner of the search on HalfCarMR-v0 (python -m agents.search,
# agents/hyperparams/search/, docs/agents.md); the other ids inherit it (YAML merge
# key) without a search of their own, overriding only the budget.  Reward weights are
# env keywords, not hyperparameters: the pretrained agents' run.json files record them.
default: &default
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 256
  batch_size: 1024
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

QuarterCarMR-v0: *default
QuarterCarMotor-v0: *default
QuarterCarSharp-v0: *default
HalfCarMR-v0:
  <<: *default
  n_timesteps: !!float 3e6
HalfCarSharp-v0: *default
FullCarMR-v0:
  <<: *default
  n_timesteps: !!float 3e6
FullCarSharp-v0:
  <<: *default
  n_timesteps: !!float 2e6
