"""A trained agent as a fixed policy with the baselines' interface.

``load_policy(run_dir)`` reads what :func:`agents.training.train` wrote (``model.zip``,
``vecnormalize.pkl`` when the run normalised observations, ``run.json``) and returns an
:class:`AgentPolicy`: Stable-Baselines3's ``predict(observation, state, episode_start,
deterministic)`` on the env's raw observations (the saved normalisation is applied
inside), ``reset()``, and the ``env_id`` and ``env_kwargs`` the agent was trained with,
so an evaluation treats agents and baselines alike (``baselines.base.Policy``).
"""

from __future__ import annotations

import json
import os
import pickle

import numpy as np

RUN_FILE = "run.json"
MODEL_FILE = "model.zip"
NORMALIZE_FILE = "vecnormalize.pkl"


class AgentPolicy:
    """A Stable-Baselines3 model with its observation normalisation."""

    privileged = False

    def __init__(self, model, normalizer, env_id: str, env_kwargs: dict, name: str,
                 run: dict | None = None, which: str = "final"):
        self.model = model
        self.normalizer = normalizer  #: a VecNormalize without its env (or None)
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.name = name
        self.run = dict(run or {})
        self.which = which  #: the run's model it holds: "final" or "best"
        self.description = (f"{self.run.get('algo', 'agent').upper()} trained on {env_id} "
                            f"({self.run.get('timesteps', '?')} steps, seed "
                            f"{self.run.get('seed', '?')})")

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs).astype(np.float32)
        return self.model.predict(obs, state=state, episode_start=episode_start,
                                  deterministic=deterministic)

    def reset(self):
        """A feed-forward agent keeps no state."""

    def __repr__(self):
        return f"AgentPolicy({self.name!r} on {self.env_id})"


def load_policy(path: str, which: str | None = None) -> AgentPolicy:
    """The agent of a run directory: ``which="final"`` (``model.zip``) or ``"best"``
    (``best/best_model.zip``, chosen by the evaluation callback on held-out seeds); by
    default the one ``run.json`` names as ``"selected"`` (``agents.search`` picks it on
    validation seeds), else the final model."""
    run = read_run(path)
    which = which or run.get("selected", "final")
    if which not in ("final", "best"):
        raise ValueError(f"which must be 'final' or 'best', got {which!r}")
    model_path = os.path.join(path, MODEL_FILE if which == "final"
                              else os.path.join("best", "best_model.zip"))
    norm_path = os.path.join(path, NORMALIZE_FILE if which == "final"
                             else os.path.join("best", NORMALIZE_FILE))
    return policy_from_files(run, model_path,
                             norm_path if os.path.exists(norm_path) else None,
                             run_name(path, run), which)


def read_run(path: str) -> dict:
    """A run directory's record (``run.json``); a clear error for any other directory."""
    run_path = os.path.join(path, RUN_FILE)
    if not os.path.exists(run_path):
        raise FileNotFoundError(f"{path} is not a training run (no {RUN_FILE})")
    with open(run_path) as f:
        return json.load(f)


def finished(path: str) -> bool:
    """Whether the training run in ``path`` completed (``train`` writes ``run.json``
    last)."""
    return os.path.exists(os.path.join(path, RUN_FILE))


def run_name(path: str, run: dict | None = None) -> str:
    """The label of a run directory's agent (``run.json``'s ``name``, else the
    directory's name), without loading its model."""
    run = read_run(path) if run is None else run
    return run.get("name") or os.path.basename(os.path.normpath(path))


def policy_from_files(run: dict, model_path: str, norm_path: str | None, name: str,
                      which: str = "final") -> AgentPolicy:
    """An agent from a saved model and (optionally) its ``VecNormalize`` statistics, with
    the run record ``run`` (``run.json``'s content) that says its algorithm and env; for
    a run's final or best model use :func:`load_policy`, for a checkpoint this."""
    from .training import algo_class
    model = algo_class(run["algo"]).load(model_path, device="cpu")
    normalizer = None
    if norm_path is not None:
        with open(norm_path, "rb") as f:
            normalizer = pickle.load(f)  # VecNormalize's own format, its env detached
        normalizer.training = False
    return AgentPolicy(model, normalizer, run["env_id"], run.get("env_kwargs", {}), name, run,
                       which)


__all__ = ["MODEL_FILE", "NORMALIZE_FILE", "RUN_FILE", "AgentPolicy", "finished",
           "load_policy", "policy_from_files", "read_run", "run_name"]
