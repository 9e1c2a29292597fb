# RecurrentPPO (sb3-contrib) per env id, in rl-baselines3-zoo's format (--algo ppo_lstm).
# The PPO block of ppo.yml with an LSTM in front of the actor and the critic: for
# observations that do not determine the state (docs/agents.md, "Recurrent PPO").
default: &default
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
  normalize: true
  n_steps: 256
  batch_size: 1024
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-1.5, lstm_hidden_size=64, net_arch=dict(pi=[64], vf=[64]))"

QuarterCarMR-v0: *default
QuarterCarMotor-v0: *default
QuarterCarSharp-v0: *default
HalfCarMR-v0: *default
HalfCarSharp-v0: *default
FullCarMR-v0: *default
FullCarSharp-v0: *default
