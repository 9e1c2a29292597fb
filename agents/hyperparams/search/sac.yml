# The SAC search on the five env ids without a search file of their own (docs/agents.md,
# "PPO against SAC"): the candidates of HalfCarMR-v0-sac.yml and
# QuarterCarMotor-v0-sac.yml but one update per transition (four to five times the
# wall time, and best on neither car), each trained over the generalist conditions of
# agents/hyperparams/generalist/sac.yml
# (python -m agents.search --env <id> --algo sac --space <this> --name <id>-sac
#  --conf-file agents/hyperparams/generalist/sac.yml --timesteps 150000 --seeds 0
#  --jobs 2 --out runs/search-<id>-sac),
# scored on the validation seeds over the grid's road cells.  The entropy target is
# twice SB3's default (which is minus the action dimension): -2 with one action (the
# quarter cars), -4 with two (the half car), -8 with four (the full cars).
default:
  candidates: &candidates
    start: {}
    entropy-0.01:
      hyperparams: {ent_coef: "auto_0.01"}
    sde:
      hyperparams: {use_sde: true, policy_kwargs: "dict(log_std_init=-3, net_arch=[64, 64])"}
    cars-4:
      hyperparams: {n_envs: 4, gradient_steps: 1}
QuarterCarMR-v0: &one-action
  candidates:
    <<: *candidates
    entropy-target-x2:
      hyperparams: {target_entropy: -2.0}
QuarterCarSharp-v0: *one-action
HalfCarSharp-v0:
  candidates:
    <<: *candidates
    entropy-target-x2:
      hyperparams: {target_entropy: -4.0}
FullCarMR-v0: &four-actions
  candidates:
    <<: *candidates
    entropy-target-x2:
      hyperparams: {target_entropy: -8.0}
FullCarSharp-v0: *four-actions
