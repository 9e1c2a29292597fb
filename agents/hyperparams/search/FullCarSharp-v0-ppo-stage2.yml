# Stage 2 on FullCarSharp-v0 (docs/agents.md): stage 1 found the deflection weight 5 and
# the pitch and roll weights 0.25 each better than the defaults; combine them, and try
# more of each.  Same hyperparameters, 2 M steps, seed 0.
default:
  candidates:
    deflection5-weights0.25:
      env_kwargs: {reward_weights: {deflection: 5.0, pitch: 0.25, roll: 0.25}}
    deflection5-weights0.1:
      env_kwargs: {reward_weights: {deflection: 5.0, pitch: 0.1, roll: 0.1}}
    deflection20-weights0.25:
      env_kwargs: {reward_weights: {deflection: 20.0, pitch: 0.25, roll: 0.25}}
    deflection20-weights0.1:
      env_kwargs: {reward_weights: {deflection: 20.0, pitch: 0.1, roll: 0.1}}
