"""Stable-Baselines3 agents for the suspension envs: training (``agents.training``,
``python train.py``), hyperparameters in rl-baselines3-zoo's YAML format
(``agents/hyperparams``), and ``load_policy``, which returns a trained agent with the
baselines' ``predict`` interface without running any code from its directory
(``agents.runs``: the run directory's safe formats).  Needs the ``train`` extra."""

from .config import ALGOS, load_hyperparams
from .policy import AgentPolicy, load_policy

__all__ = ["ALGOS", "AgentPolicy", "load_hyperparams", "load_policy"]
