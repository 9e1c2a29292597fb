# A first search stage on FullCarSharp-v0 (docs/agents.md): with the default reward its
# agents drift the struts (travel r.m.s. 4-5 times the lqr's, beyond the working space)
# and stay 7-14 % behind the lqr.  The reward's new `deflection` term charges travel
# inside the working space, (defl_i / ws)^2, as the lqr's cost does with weight 1.
# Same hyperparameters (agents/hyperparams/ppo.yml), 2 M steps, seed 0.
default:
  candidates:
    deflection0: {}
    deflection1:
      env_kwargs: {reward_weights: {deflection: 1.0}}
    deflection5:
      env_kwargs: {reward_weights: {deflection: 5.0}}
    deflection1-weights0.25:
      env_kwargs: {reward_weights: {deflection: 1.0, pitch: 0.25, roll: 0.25}}
