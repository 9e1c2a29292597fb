# Does RecurrentPPO earn its place? (docs/agents.md, "Recurrent PPO").  Each candidate
# is trained twice, with --algo ppo (agents/hyperparams/ppo.yml) and --algo ppo_lstm
# (agents/hyperparams/ppo_lstm.yml), 500 k steps, seed 0 (RecurrentPPO trains at about
# a sixth of PPO's speed here):
# - sensors: the default observation (accelerations, body velocities above the struts,
#   deflections and their rates, damper forces): nearly the state, but not the plant's
#   parameters, which a memory could identify;
# - accel_defl: only the two accelerometers and the two deflection sensors (no
#   velocities, no damper force), so a feed-forward policy cannot know the state.
default:
  candidates:
    sensors:
      env_kwargs: {reward_weights: {pitch: 0.25}}
    accel_defl:
      env_kwargs: {observation: [z_acc, pitch_acc, defl1, defl2], reward_weights: {pitch: 0.25}}
