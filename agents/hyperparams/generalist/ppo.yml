# The generalist PPO recipe per env id (rl-baselines3-zoo's format, with the project's
# one extra key, env_kwargs: agents/config.py).  One agent per env id is trained over
# the conditions a car meets, drawn anew every episode: ISO 8608 classes A-D, speeds
# 5-35 m/s (observed: any car knows its speed), the parameter box (randomize, the env's
# default) and two of seed 002's load disturbances (payload steps, braking, turns) at
# random times.  Two env keywords make that training work (docs/agents.md, training
# over conditions): reward_scaling "road" divides each episode's reward by its road
# excitation (Gd(n0) V, against class C at 20 m/s: from class A at 5 m/s to class D at
# 35 m/s the raw rewards span a factor of 448, and the roughest roads would outweigh the
# rest; reward_scaling_floor 0.5, class C at 10 m/s, is the least it divides by: below
# it the agent's own exploration, which the road does not scale, is what the reward
# would multiply up), and termination_penalty charges each control step an episode had left when it
# ends at the bump stop (about twice the passive car's cost per step at class C and
# 20 m/s: without it, ending early is cheaper than driving on).  The algorithm's settings are ppo.yml's default block (the search's
# winner on HalfCarMR-v0, docs/agents.md); the reward weights are those of the
# single-condition agents of the same id.  Train one with
#   python train.py --env HalfCarMR-v0 -conf agents/hyperparams/generalist/ppo.yml \
#     --seed 0 --out runs/HalfCarMR-v0/ppo-gen-s0 --select
# (--env-kwargs given on the command line take the place of the recipe's keys).
default: &default
  n_envs: 16
  n_timesteps: !!float 2e6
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
  n_timesteps: !!float 3e6
  env_kwargs: {<<: *conditions, reward_weights: {pitch: 0.25}}
HalfCarSharp-v0:
  <<: *default
  n_timesteps: !!float 3e6
  env_kwargs: {<<: *conditions, termination_penalty: 10.0,
               reward_weights: {deflection: 5.0, pitch: 0.1}}
FullCarMR-v0:
  <<: *default
  n_timesteps: !!float 3e6
  env_kwargs: {<<: *conditions, reward_weights: {pitch: 0.1, roll: 0.1}}
FullCarSharp-v0:
  <<: *default
  n_timesteps: !!float 3e6
  env_kwargs: {<<: *conditions, termination_penalty: 10.0,
               reward_weights: {deflection: 5.0, pitch: 0.1, roll: 0.1}}
