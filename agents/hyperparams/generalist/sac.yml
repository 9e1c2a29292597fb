# The generalist SAC recipe per env id (rl-baselines3-zoo's format with env_kwargs, as
# generalist/ppo.yml, whose conditions and env keywords it shares).  The algorithm's
# settings are the winner of the SAC search on HalfCarMR-v0's validation seeds
# (agents/hyperparams/search/HalfCarMR-v0-sac.yml, docs/agents.md), where no candidate
# learns much; the other ids take them.  On QuarterCarMotor-v0, whose three pretrained
# SAC generalists were trained with them, its own search (QuarterCarMotor-v0-sac.yml)
# found a lower entropy better at 150 k steps (target_entropy -2: -41.6 %, ent_coef
# "auto_0.01": -41.5 %, against -35.0 %), not yet trained at full length.  The update budget: with n_envs cars, each
# train_freq step (per car) gives gradient_steps updates of batch_size transitions.
default: &default
  n_envs: 8
  n_timesteps: !!float 3e5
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
  env_kwargs: &conditions
    road: "iso:A-D"
    speed: [5.0, 35.0]
    load: {events: 2}
    observation: [sensors, speed]
    reward_scaling: road
    reward_scaling_floor: 0.5
    termination_penalty: 1.0

QuarterCarMR-v0: *default
QuarterCarMotor-v0:
  <<: *default
  env_kwargs: {<<: *conditions, termination_penalty: 6.0}
QuarterCarSharp-v0:
  <<: *default
  env_kwargs: {<<: *conditions, termination_penalty: 10.0, reward_weights: {deflection: 5.0}}
HalfCarMR-v0:
  <<: *default
  env_kwargs: {<<: *conditions, reward_weights: {pitch: 0.25}}
HalfCarSharp-v0:
  <<: *default
  env_kwargs: {<<: *conditions, termination_penalty: 10.0,
               reward_weights: {deflection: 5.0, pitch: 0.1}}
FullCarMR-v0:
  <<: *default
  env_kwargs: {<<: *conditions, reward_weights: {pitch: 0.1, roll: 0.1}}
FullCarSharp-v0:
  <<: *default
  env_kwargs: {<<: *conditions, termination_penalty: 10.0,
               reward_weights: {deflection: 5.0, pitch: 0.1, roll: 0.1}}
