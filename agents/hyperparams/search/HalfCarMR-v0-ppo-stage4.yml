# Stage 4 of the PPO search on HalfCarMR-v0 (docs/agents.md): late PPO checkpoints
# drifted back by a point or two with the constant learning rate, so try rl-zoo's
# linear schedules on the pretrained recipe (python -m agents.search --space <this>,
# with agents/hyperparams/ppo.yml; 3 M steps, seed 0; the constant-rate reference is the
# pretrained HalfCarMR-v0/ppo-c20-s0, validation a_w 0.456).
default:
  candidates:
    lr_lin3e-4:
      hyperparams: {learning_rate: lin_3e-4}
      env_kwargs: {reward_weights: {pitch: 0.25}}
    lr_lin1e-3:
      hyperparams: {learning_rate: lin_1e-3}
      env_kwargs: {reward_weights: {pitch: 0.25}}
