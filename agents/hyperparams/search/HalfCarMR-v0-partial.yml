# Does RecurrentPPO earn its place under partial observation? (docs/agents.md,
# "Recurrent PPO").  The same candidate trained with --algo ppo and --algo ppo_lstm:
# the agent sees only the two accelerometers and the two deflection sensors (no
# velocities, no damper force), so a feed-forward policy cannot know the state.
accel_defl:
  env_kwargs: {observation: [z_acc, pitch_acc, defl1, defl2], reward_weights: {pitch: 0.25}}
