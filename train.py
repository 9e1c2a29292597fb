"""Train a Stable-Baselines3 agent on a suspension env (``python train.py --help``).

A thin entry point: the command line is ``agents.cli``, the training ``agents.training``.
With no arguments it trains PPO on HalfCarMR-v0 for a few minutes and prints a table of
the agent against passive, skyhook, the clipped LQR and the LQG at the 8 corner plants.
"""

from agents.cli import main

if __name__ == "__main__":
    main()
