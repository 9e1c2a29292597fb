# Ray Tune search spaces (python -m agents.tuning --space agents/hyperparams/tune/ppo.yml)
# over agents/hyperparams/ppo.yml, one block per env id as in the hyperparameter files
# (a `default` block, inherited by a YAML merge key).  The keys the hand search of
# docs/agents.md varied, around its winner; the other keys of each env's block stay.
default: &default
  learning_rate: {loguniform: [1.0e-4, 1.0e-3]}
  gamma: {choice: [0.99, 0.995, 0.999]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  n_epochs: {choice: [5, 10, 20]}
  batch_size: {choice: [512, 1024, 2048]}
  clip_range: {uniform: [0.1, 0.3]}
  policy_kwargs:
    choice:
      - "dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
      - "dict(log_std_init=-2.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
      - "dict(log_std_init=-1.5, net_arch=dict(pi=[128, 128], vf=[128, 128]))"

QuarterCarMR-v0: *default
QuarterCarMotor-v0: *default
QuarterCarSharp-v0: *default
HalfCarMR-v0: *default
HalfCarSharp-v0: *default
FullCarMR-v0:
  <<: *default
  # the full car's first agents plateaued with the half car's block: wider networks too
  policy_kwargs:
    choice:
      - "dict(log_std_init=-1.5, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
      - "dict(log_std_init=-1.5, net_arch=dict(pi=[128, 128], vf=[128, 128]))"
      - "dict(log_std_init=-1.5, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
FullCarSharp-v0: *default
