"""Hyperparameters per algorithm and env id, from YAML files in rl-baselines3-zoo's format
(``agents/hyperparams/<algo>.yml``), turned into Stable-Baselines3 keywords.

The zoo's keys handled here: ``n_envs``, ``n_timesteps``, ``policy``, ``normalize``
(``VecNormalize``: ``true``, or a dict of its keywords as a string), ``policy_kwargs`` (a
string such as ``"dict(log_std_init=-1.5, net_arch=[64, 64])"``), ``noise_type`` /
``noise_std`` (TD3's action noise), ``lin_<value>`` schedules for ``learning_rate``
and ``clip_range``; every other key goes to the algorithm as a keyword.
One key is the project's own: ``env_kwargs``, the env keywords of the recipe (road,
speed and load ranges, observation, reward weights), since the zoo's files have no place
for them (the zoo takes them on its command line only).  A run takes them as its env
keywords, under those given on the command line (``recipe_env_kwargs``), and records
them in ``run.json``'s ``env_kwargs``, not among its hyperparameters.
The zoo evaluates ``policy_kwargs`` with ``eval``; we parse it as a literal ``dict(...)``
call (no code runs), which is what the files here use, with the keys of
``POLICY_KWARGS`` only; ``activation_fn`` is a name (``nn.ReLU``, as the zoo writes it, or
``"relu"``) from ``ACTIVATIONS``.  These literal values are all a saved agent's network is
rebuilt from (``agents.policy``), so nothing in a shared run directory is code.
"""

from __future__ import annotations

import ast
import numbers
import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

HYPERPARAMS = os.path.join(os.path.dirname(__file__), "hyperparams")
#: the algorithms, by rl-zoo's names (``ppo_lstm``: sb3-contrib's RecurrentPPO)
ALGOS = ("ppo", "sac", "td3", "ppo_lstm")
#: the zoo keys that are not algorithm keywords
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "policy_kwargs", "noise_type",
            "noise_std")


#: the policies each algorithm may use (Stable-Baselines3's names for the MLP policies)
POLICIES = {"ppo": ("MlpPolicy",), "sac": ("MlpPolicy",), "td3": ("MlpPolicy",),
            "ppo_lstm": ("MlpLstmPolicy",)}
#: the ``policy_kwargs`` keys a run may set: literal settings of the MLP (and LSTM)
#: policies; anything else (a feature-extractor class, an optimiser class) would be code
POLICY_KWARGS = ("net_arch", "log_std_init", "ortho_init", "activation_fn", "squash_output",
                 "full_std", "use_expln", "share_features_extractor", "n_critics",
                 "lstm_hidden_size", "n_lstm_layers", "shared_lstm", "enable_critic_lstm",
                 "optimizer_kwargs", "clip_mean", "normalize_images")
#: ``activation_fn`` by name: torch.nn's class names (as the zoo's ``nn.ReLU``)
ACTIVATIONS = ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU")


def algo_class(algo: str) -> type[BaseAlgorithm]:
    """The Stable-Baselines3 (or sb3-contrib) class of an algorithm name of ``ALGOS``."""
    import stable_baselines3 as sb3
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {list(ALGOS)}")
    if algo == "ppo_lstm":
        from sb3_contrib import RecurrentPPO
        return RecurrentPPO
    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]


#: the algorithm keywords a run does not take from its hyperparameters as such (the
#: training sets them: the env, the seed, the device, the logs, the action noise from
#: ``noise_type``; ``policy_kwargs`` is a zoo key, checked by ``policy_keywords``)
SET_BY_TRAINING = ("self", "policy", "env", "seed", "device", "verbose", "tensorboard_log",
                   "_init_setup_model", "action_noise", "policy_kwargs",
                   # (classes: code, which a run's record cannot carry)
                   "rollout_buffer_class", "replay_buffer_class")
#: rl-zoo keys a run refuses, and why (the rest of the zoo's keys are algorithm keywords)
UNSUPPORTED_ZOO_KEYS = {
    "env_wrapper": "a wrapper class to import is code, and a run's record must rebuild its "
                   "agent from literals; the env's own keywords (env_kwargs) cover "
                   "observation, preview and reward",
    "vec_env_wrapper": "a wrapper class to import is code",
    "callback": "a callback class to import is code",
    "frame_stack": "not implemented; the env's preview and its sensors' history are "
                   "keywords of the env instead",
}


def algorithm_keywords(algo: str) -> tuple[str, ...]:
    """The keywords of ``algo``'s class that a hyperparameter block may set."""
    import inspect
    params = inspect.signature(algo_class(algo).__init__).parameters
    return tuple(k for k in params if k not in SET_BY_TRAINING)


def check_keywords(algo: str, kw: dict) -> None:
    """Refuse the algorithm keywords of ``kw`` (``sb3_keywords``'s first result) that
    ``algo`` does not take, naming each and listing the keys that are supported."""
    known = algorithm_keywords(algo)
    unknown = [k for k in kw if k not in known and k != "policy_kwargs"]
    if not unknown:
        return
    why = "; ".join(f"{k}: {UNSUPPORTED_ZOO_KEYS[k]}" for k in unknown
                    if k in UNSUPPORTED_ZOO_KEYS)
    raise ValueError(f"hyperparameters {unknown} are not supported for {algo}"
                     + (f" ({why})" if why else "") + f"; supported: the zoo keys "
                     f"{list(ZOO_KEYS)} and {algo}'s keywords {list(known)}")


def count(name: str, value: object, minimum: int = 1) -> int:
    """``value`` as an int when it is a whole number >= ``minimum`` (an integral float
    such as YAML's ``1e6`` included); otherwise ``ValueError`` naming it."""
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            pass
    if (not isinstance(value, bool) and isinstance(value, numbers.Real)
            and float(value).is_integer() and value >= minimum):
        return int(value)
    raise ValueError(f"{name} must be a whole number >= {minimum}, got {value!r}")


def _literal_call(text: str, key: str):
    """``dict(a=1, b=[2, 3])`` (nested) as a Python dict, with literals only (and
    ``nn.<name>`` for an activation of ``ACTIVATIONS``, kept as its name)."""
    def conv(node):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id == "dict" and not node.args:
            return {kw.arg: conv(kw.value) for kw in node.keywords}
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and \
                node.value.id == "nn" and node.attr in ACTIVATIONS:
            return node.attr
        return ast.literal_eval(node)
    try:
        return conv(ast.parse(text, mode="eval").body)
    except (ValueError, SyntaxError) as err:
        raise ValueError(f"{key}: {text!r} is not a literal dict(...) ({err})") from None


#: the block key of a recipe's env keywords (not a zoo key: the zoo has no such key)
ENV_KWARGS_KEY = "env_kwargs"


def recipe_env_kwargs(block: dict) -> tuple[dict, dict]:
    """``(hyperparameters, env keywords)`` of a hyperparameter block: its
    ``env_kwargs`` mapping (empty without one) split off the rest."""
    hp = dict(block)
    env_kwargs = hp.pop(ENV_KWARGS_KEY, None) or {}
    if not isinstance(env_kwargs, dict) or not all(isinstance(k, str) for k in env_kwargs):
        raise ValueError(f"{ENV_KWARGS_KEY} must be a mapping of env keywords, got "
                         f"{env_kwargs!r}")
    return hp, dict(env_kwargs)


def load_hyperparams(algo: str, env_id: str, path: str | None = None) -> dict:
    """The hyperparameters of ``algo`` for ``env_id`` (its block, else ``default``)."""
    import yaml
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {list(ALGOS)}")
    path = path or os.path.join(HYPERPARAMS, f"{algo}.yml")
    with open(path) as f:
        try:
            table = yaml.safe_load(f)
        except yaml.YAMLError as e:
            raise ValueError(f"{path} is not valid YAML: {e}") from None
    if table is None:
        raise ValueError(f"{path} is empty: expected a mapping of env ids (or 'default') "
                         "to hyperparameter blocks")
    if not isinstance(table, dict):
        raise ValueError(f"{path}: expected a mapping of env ids to hyperparameter blocks, "
                         f"got {type(table).__name__} {table!r}")
    if env_id not in table and "default" not in table:
        raise ValueError(f"{path} has no block for {env_id} and no default block")
    name = env_id if env_id in table else "default"
    block = table[name]
    if not isinstance(block, dict):
        raise ValueError(f"{path}: block {name!r} must be a mapping of hyperparameters, "
                         f"got {block!r}")
    return dict(block)


class LinearSchedule:
    """rl-zoo's ``lin_<value>``: ``value`` at the start, falling linearly to 0 at the end
    (Stable-Baselines3 calls it with the remaining progress, 1 -> 0)."""

    def __init__(self, initial: float):
        self.initial = float(initial)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial

    def __repr__(self):
        return f"lin_{self.initial:g}"


#: the keywords that may be given as a ``lin_<value>`` schedule, as in rl-zoo
SCHEDULED = ("learning_rate", "clip_range")


def _schedule(key: str, value):
    if isinstance(value, str) and value.startswith("lin_"):
        try:
            return LinearSchedule(float(value[4:]))
        except ValueError:
            raise ValueError(f"{key}: {value!r} is not lin_<number>") from None
    return value


def sb3_keywords(hp: dict) -> tuple[dict, dict]:
    """``(algorithm keywords, run settings)`` from a hyperparameter block: the settings
    are ``n_envs``, ``n_timesteps``, ``policy``, ``normalize`` (a dict of
    ``VecNormalize`` keywords, or None)."""
    hp = dict(hp)
    settings = {"n_envs": count("n_envs", hp.pop("n_envs", 1)),
                "n_timesteps": count("n_timesteps", hp.pop("n_timesteps", 1e5)),
                "policy": hp.pop("policy", "MlpPolicy")}
    norm = hp.pop("normalize", False)
    if isinstance(norm, str):
        norm = _literal_call(norm, "normalize")
    settings["normalize"] = {} if norm is True else (dict(norm) if norm else None)
    kw = {}
    if "policy_kwargs" in hp:
        pk = hp.pop("policy_kwargs")
        pk = _literal_call(pk, "policy_kwargs") if isinstance(pk, str) else pk
        kw["policy_kwargs"] = policy_keywords(pk)
    noise_type, noise_std = hp.pop("noise_type", None), hp.pop("noise_std", None)
    settings["action_noise"] = (noise_type, noise_std) if noise_type else None
    kw.update({k: _schedule(k, v) if k in SCHEDULED else v for k, v in hp.items()})
    return kw, settings


def policy_keywords(pk: dict) -> dict:
    """``policy_kwargs`` checked against ``POLICY_KWARGS`` (literal values only), with
    ``activation_fn``'s name turned into its torch class."""
    if not isinstance(pk, dict):
        raise ValueError(f"policy_kwargs must be a dict, got {pk!r}")
    unknown = sorted(set(pk) - set(POLICY_KWARGS))
    if unknown:
        raise ValueError(f"policy_kwargs: {unknown} are not allowed (allowed: "
                         f"{list(POLICY_KWARGS)}); a saved agent is rebuilt from literal "
                         "settings only")
    out = dict(pk)
    if "activation_fn" in out:
        name = out["activation_fn"]
        by_lower = {a.lower(): a for a in ACTIVATIONS}
        if not isinstance(name, str) or name.lower() not in by_lower:
            raise ValueError(f"policy_kwargs: activation_fn must be one of "
                             f"{list(ACTIVATIONS)} (nn.<name> or a string), got {name!r}")
        from torch import nn
        out["activation_fn"] = getattr(nn, by_lower[name.lower()])
    return out


def check_policy(algo: str, policy: object) -> str:
    """The policy name of a run, when ``algo`` may use it (``POLICIES``)."""
    if policy not in POLICIES[algo]:
        raise ValueError(f"policy {policy!r} is not one of {list(POLICIES[algo])} for {algo}")
    return policy


__all__ = [
    "ACTIVATIONS",
    "ALGOS",
    "ENV_KWARGS_KEY",
    "HYPERPARAMS",
    "POLICIES",
    "POLICY_KWARGS",
    "SCHEDULED",
    "SET_BY_TRAINING",
    "UNSUPPORTED_ZOO_KEYS",
    "ZOO_KEYS",
    "LinearSchedule",
    "algo_class",
    "algorithm_keywords",
    "check_keywords",
    "check_policy",
    "count",
    "load_hyperparams",
    "policy_keywords",
    "recipe_env_kwargs",
    "sb3_keywords",
]
