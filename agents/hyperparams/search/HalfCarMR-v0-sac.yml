# The SAC search on HalfCarMR-v0 behind agents/hyperparams/generalist/sac.yml
# (docs/agents.md): the update budget, the entropy coefficient's start and its target
# (twice SB3's, minus the action dimension), gSDE, and 4 cars instead of 8 at the same
# update budget (one update per 4 transitions), each
# candidate trained over the generalist conditions of that file
# (python -m agents.search --env HalfCarMR-v0 --algo sac --space <this>
#  --conf-file agents/hyperparams/generalist/sac.yml --timesteps 150000 --seeds 0
#  --jobs 2 --out runs/search-HalfCarMR-v0-sac),
# scored on the validation seeds over the grid's road cells (agents.protocol.validate:
# ISO B, C, D x 10, 20, 30 m/s at the corner plants).  With the file's 8 cars and
# train_freq 1, gradient_steps 2 is one update per 4 transitions, 8 one per transition
# (with 4 cars, gradient_steps 1 is one per 4).
default:
  candidates:
    start: {}
    updates-1to1:
      hyperparams: {gradient_steps: 8}
    entropy-0.01:
      hyperparams: {ent_coef: "auto_0.01"}
    updates-1to1-entropy-0.01:
      hyperparams: {gradient_steps: 8, ent_coef: "auto_0.01"}
    sde:
      hyperparams: {use_sde: true, policy_kwargs: "dict(log_std_init=-3, net_arch=[64, 64])"}
    entropy-target-x2:
      hyperparams: {target_entropy: -4.0}
    cars-4:
      hyperparams: {n_envs: 4, gradient_steps: 1}
