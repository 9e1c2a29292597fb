# The SAC search on QuarterCarMotor-v0, the active car (docs/agents.md, "PPO against
# SAC"): the candidates of HalfCarMR-v0-sac.yml but the combination (the entropy
# target twice SB3's, minus the action dimension, is -2 here), each trained over
# the generalist conditions of agents/hyperparams/generalist/sac.yml
# (python -m agents.search --env QuarterCarMotor-v0 --algo sac --space <this>
#  --conf-file agents/hyperparams/generalist/sac.yml --timesteps 150000 --seeds 0
#  --jobs 2 --out runs/search-QuarterCarMotor-v0-sac),
# scored on the validation seeds over the grid's road cells.
default:
  candidates:
    start: {}
    updates-1to1:
      hyperparams: {gradient_steps: 8}
    entropy-0.01:
      hyperparams: {ent_coef: "auto_0.01"}
    sde:
      hyperparams: {use_sde: true, policy_kwargs: "dict(log_std_init=-3, net_arch=[64, 64])"}
    entropy-target-x2:
      hyperparams: {target_entropy: -2.0}
    cars-4:
      hyperparams: {n_envs: 4, gradient_steps: 1}
