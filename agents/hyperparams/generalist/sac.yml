# The generalist SAC recipe per env id (rl-baselines3-zoo's format with env_kwargs, as
# generalist/ppo.yml, whose conditions and env keywords it shares).  The algorithm's
# settings are the start of the SAC search on HalfCarMR-v0's validation seeds
# (agents/hyperparams/search/HalfCarMR-v0-sac.yml, docs/agents.md "PPO against SAC"),
# where no candidate learns much.  Every other id was searched from them
# (search/QuarterCarMotor-v0-sac.yml, and search/sac.yml for the other five; 150 k
# steps each over these conditions).  A candidate replaces them only where it beats
# them by more than the spread of three training seeds at one recipe (2.6 points of a_w
# against passive on HalfCarMR-v0's SAC generalists, 2.2 on QuarterCarMotor-v0's), and
# none does: the lower entropy's lead on QuarterCarMotor-v0 at 150 k steps is gone at
# 300 k, and the largest lead elsewhere is 2.1 points.  So every id keeps them, and the
# search tables in docs/agents.md are the record.  The update budget: with n_envs
# cars, each train_freq step (per car) gives gradient_steps updates of batch_size
# transitions.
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
