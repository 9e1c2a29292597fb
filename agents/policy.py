"""A trained agent as a fixed policy with the baselines' interface, loaded without
running any code from its directory.

``load_policy(run_dir)`` reads what :func:`agents.training.train` wrote (``run.json``,
``policy.safetensors``, ``normalize.json``; the layout is ``agents.runs``') and returns
an :class:`AgentPolicy`: Stable-Baselines3's ``predict(observation, state,
episode_start, deterministic)`` on the env's raw observations (the saved normalisation
is applied inside), ``reset()``, and the ``env_id`` and ``env_kwargs`` the agent was
trained with, so an evaluation treats agents and baselines alike
(``baselines.base.Policy``).

What loading trusts: the network is built from the record's literal hyperparameters
(algorithm, policy name and whitelisted ``policy_kwargs``: ``agents.config``) on the
spaces of the env the record names, then the weights are copied in from safetensors
(tensors only) and must fit it exactly; the normalisation is numbers from JSON.  No
file is unpickled: a directory in Stable-Baselines3's pickle format is refused
(``agents.runs.LegacyRunError``, with the command that converts it), and an rl-zoo
experiment directory is read by ``agents.zoo``, which builds no object its pickle names.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from . import runs, zoo
from .config import algo_class, check_policy, sb3_keywords

if TYPE_CHECKING:
    from stable_baselines3.common.policies import BasePolicy

# (the run directory's names, here for the callers that import them from this module)
RUN_FILE, WEIGHTS_FILE, NORMALIZE_FILE = runs.RUN_FILE, runs.WEIGHTS_FILE, runs.NORMALIZE_FILE


class AgentPolicy:
    """A Stable-Baselines3 policy network with its observation normalisation."""

    privileged = False

    def __init__(self, network: BasePolicy, normalizer: runs.ObsNormalizer | None, env_id: str,
                 env_kwargs: dict, name: str, run: dict | None = None,
                 which: str = "final"):
        self.network = network  #: the SB3 policy (``stable_baselines3...BasePolicy``)
        self.normalizer = normalizer  #: observation normalisation, or None
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs)
        self.name = name
        self.run = dict(run or {})
        self.which = which  #: the run's model it holds: "final", "best" or a checkpoint
        self.description = (f"{self.run.get('algo', 'agent').upper()} trained on {env_id} "
                            f"({self.run.get('timesteps', '?')} steps, seed "
                            f"{self.run.get('seed', '?')})")

    def predict(self, observation: np.ndarray, state: tuple | None = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True,
                ) -> tuple[np.ndarray, tuple | None]:
        """Stable-Baselines3's ``predict`` on the env's raw observations (one, or a batch
        of them): ``(action, state)``, the state a recurrent policy's (None for a
        feed-forward one); the saved normalisation is applied first."""
        obs = np.asarray(observation, dtype=np.float32)
        if self.normalizer is not None:
            obs = self.normalizer(obs).astype(np.float32)
        return self.network.predict(obs, state=state, episode_start=episode_start,
                                    deterministic=deterministic)

    def reset(self) -> None:
        """A feed-forward agent keeps no state (a recurrent one keeps it in ``state``)."""

    def __repr__(self):
        return f"AgentPolicy({self.name!r} on {self.env_id})"


def read_run(path: str) -> dict:
    """A run directory's record (``run.json``); a clear error for any other directory
    and for one in the pickle format."""
    runs.refuse_legacy(path)
    run_path = os.path.join(path, RUN_FILE)
    if not os.path.exists(run_path):
        raise FileNotFoundError(f"{path} is not a training run (no {RUN_FILE})")
    run = runs.read_json(run_path)
    if not isinstance(run, dict) or run.get("format") != runs.FORMAT:
        raise runs.LegacyRunError(
            f"{run_path} is not a run record of format {runs.FORMAT} (format "
            f"{run.get('format') if isinstance(run, dict) else None!r}); "
            + runs.CONVERT_HINT.format(path=path))
    return run


def finished(path: str) -> bool:
    """Whether ``path`` holds a finished run (``train`` writes ``run.json`` last)."""
    return os.path.exists(os.path.join(path, RUN_FILE))


def run_name(path: str, run: dict | None = None) -> str:
    """The label of a run directory's agent: ``run.json``'s ``name``, else the path as
    given (so two runs in directories of the same name never share a label)."""
    run = read_run(path) if run is None else run
    return run.get("name") or os.path.normpath(path)


def build_network(run: dict) -> BasePolicy:
    """An untrained policy network of the record's algorithm, policy and
    ``policy_kwargs`` (whitelisted literals, ``agents.config``) on the spaces of the env
    the record names: what a saved agent's weights are loaded into."""
    import gymnasium as gym

    import suspension_env  # noqa: F401  (registers the env ids)
    algo = run["algo"]
    cls = algo_class(algo)
    kw, settings = sb3_keywords(run["hyperparams"])
    policy_class = cls.policy_aliases[check_policy(algo, settings["policy"])]
    env = gym.make(run["env_id"], **run.get("env_kwargs", {}))
    spaces = env.observation_space, env.action_space
    env.close()
    extra = {} if algo == "td3" else {"use_sde": bool(kw.get("use_sde", False))}
    # (the learning rate only sizes the optimiser, which inference does not use)
    network = policy_class(*spaces, lambda _: 0.0, **extra, **kw.get("policy_kwargs", {}))
    network.set_training_mode(False)
    return network


def load_network(run: dict, weights: dict) -> BasePolicy:
    """:func:`build_network` with ``weights`` (a state dict) loaded; every tensor must
    fit (names and shapes), or ``ValueError`` says what differs."""
    network = build_network(run)
    try:
        network.load_state_dict(weights, strict=True)
    except RuntimeError as e:
        raise ValueError(f"the saved weights do not fit the network the record describes: "
                         f"{e}") from None
    return network


def load_policy(path: str, which: str | None = None) -> AgentPolicy:
    """The agent of a run directory: ``which="final"`` (``policy.safetensors``) or
    ``"best"`` (``best/``, chosen by the evaluation callback on held-out seeds); by
    default the one ``run.json`` names as ``"selected"`` (model selection picks it on
    validation seeds, ``agents.protocol.validate``), else the final model.

    An rl-baselines3-zoo experiment directory (``<folder>/<algo>/<env id>_<k>``, as
    ``rl_zoo3.train`` or ``python -m agents.export --zoo`` write it) loads too, read
    without running its files' code (``agents.zoo``)."""
    if not finished(path) and zoo.find_env_id(path) is not None:
        record, weights, normalizer = zoo.read_experiment(path, which or "final")
        return AgentPolicy(load_network(record, weights), normalizer, record["env_id"],
                           record["env_kwargs"], os.path.normpath(path), record,
                           which or "final")
    run = read_run(path)
    which = which or run.get("selected", "final")
    if which not in ("final", "best"):
        raise ValueError(f"which must be 'final' or 'best', got {which!r}")
    folder = path if which == "final" else os.path.join(path, runs.BEST_DIR)
    weights_path = os.path.join(folder, WEIGHTS_FILE)
    if not os.path.exists(weights_path):
        raise FileNotFoundError(f"{path}: no {which} model ({weights_path} is missing)")
    norm_path = os.path.join(folder, NORMALIZE_FILE)
    normalizer = (runs.normalizer_from_state(runs.read_json(norm_path))
                  if os.path.exists(norm_path) else None)
    return AgentPolicy(load_network(run, runs.load_weights(weights_path)), normalizer,
                       run["env_id"], run.get("env_kwargs", {}), run_name(path, run), run,
                       which)


def policy_from_checkpoint(path: str, checkpoint: runs.Checkpoint,
                           name: str | None = None) -> AgentPolicy:
    """The agent of one checkpoint of the run in ``path`` (``agents.runs``' checkpoint
    zip: its policy's state dict and normalisation statistics)."""
    run = read_run(path)
    normalizer = (runs.normalizer_from_state(checkpoint.normalize)
                  if checkpoint.normalize is not None else None)
    return AgentPolicy(load_network(run, checkpoint.parameters["policy"]), normalizer,
                       run["env_id"], run.get("env_kwargs", {}),
                       name or f"{run_name(path, run)}@{checkpoint.steps}", run,
                       f"checkpoint {checkpoint.steps}")


__all__ = ["NORMALIZE_FILE", "RUN_FILE", "WEIGHTS_FILE", "AgentPolicy", "build_network",
           "finished", "load_network", "load_policy", "policy_from_checkpoint", "read_run",
           "run_name"]
