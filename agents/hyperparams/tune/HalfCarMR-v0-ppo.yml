# Ray Tune search space (python -m agents.tuning) over agents/hyperparams/ppo.yml's
# HalfCarMR-v0 block: the keys the hand search of docs/agents.md varied, around its
# winner.  The other keys of the block stay.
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
