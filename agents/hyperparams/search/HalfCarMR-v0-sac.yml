# The SAC search on HalfCarMR-v0 behind agents/hyperparams/generalist/sac.yml
# (docs/agents.md): the update budget, the entropy target and gSDE,
# each candidate trained over the generalist conditions with that file
# (python -m agents.search --env HalfCarMR-v0 --algo sac --space <this>
#  --conf-file agents/hyperparams/generalist/sac.yml --timesteps 200000 --seeds 0),
# scored on the validation seeds (corner plants, class C at 20 m/s).
default:
  candidates:
    start: {}
    updates1to8:
      hyperparams: {gradient_steps: 1}
    entropy-4:
      hyperparams: {target_entropy: -4.0}
    sde:
      hyperparams: {use_sde: true, policy_kwargs: "dict(log_std_init=-3, net_arch=[64, 64])"}
