# A first search stage on FullCarMR-v0 (docs/agents.md): its agents plateau 2-8 % behind
# the lqg with the half car's recipe (pitch and roll weights 0.25), so try the default
# weights (0.5) and 0.1 with the same hyperparameters (agents/hyperparams/ppo.yml),
# 3 M steps, seed 0.
default:
  candidates:
    weights0.5: {}
    weights0.1:
      env_kwargs: {reward_weights: {pitch: 0.1, roll: 0.1}}
