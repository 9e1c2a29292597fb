"""Hyperparameters per algorithm and env id, from YAML files in rl-baselines3-zoo's format
(``agents/hyperparams/<algo>.yml``), turned into Stable-Baselines3 keywords.

The zoo's keys handled here: ``n_envs``, ``n_timesteps``, ``policy``, ``normalize``
(``VecNormalize``: ``true``, or a dict of its keywords as a string), ``policy_kwargs`` (a
string such as ``"dict(log_std_init=-1.5, net_arch=[64, 64])"``), ``noise_type`` /
``noise_std`` (TD3's action noise), ``lin_<value>`` schedules for ``learning_rate``
and ``clip_range``; every other key goes to the algorithm as a keyword.
The zoo evaluates ``policy_kwargs`` with ``eval``; we parse it as a literal ``dict(...)``
call (no code runs), which is what the files here use.
"""

from __future__ import annotations

import ast
import os

HYPERPARAMS = os.path.join(os.path.dirname(__file__), "hyperparams")
#: the algorithms, by rl-zoo's names (``ppo_lstm``: sb3-contrib's RecurrentPPO)
ALGOS = ("ppo", "sac", "td3", "ppo_lstm")
#: the zoo keys that are not algorithm keywords
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "policy_kwargs", "noise_type",
            "noise_std")


def _literal_call(text: str, key: str):
    """``dict(a=1, b=[2, 3])`` (nested) as a Python dict, with literals only."""
    def conv(node):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id == "dict" and not node.args:
            return {kw.arg: conv(kw.value) for kw in node.keywords}
        return ast.literal_eval(node)
    try:
        return conv(ast.parse(text, mode="eval").body)
    except (ValueError, SyntaxError) as err:
        raise ValueError(f"{key}: {text!r} is not a literal dict(...) ({err})") from None


def load_hyperparams(algo: str, env_id: str, path: str | None = None) -> dict:
    """The hyperparameters of ``algo`` for ``env_id`` (its block, else ``default``)."""
    import yaml
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {list(ALGOS)}")
    path = path or os.path.join(HYPERPARAMS, f"{algo}.yml")
    with open(path) as f:
        table = yaml.safe_load(f)
    if env_id not in table and "default" not in table:
        raise ValueError(f"{path} has no block for {env_id} and no default block")
    return dict(table.get(env_id, table.get("default")))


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
    settings = {"n_envs": int(hp.pop("n_envs", 1)),
                "n_timesteps": int(float(hp.pop("n_timesteps", 1e5))),
                "policy": hp.pop("policy", "MlpPolicy")}
    norm = hp.pop("normalize", False)
    if isinstance(norm, str):
        norm = _literal_call(norm, "normalize")
    settings["normalize"] = {} if norm is True else (dict(norm) if norm else None)
    kw = {}
    if "policy_kwargs" in hp:
        pk = hp.pop("policy_kwargs")
        kw["policy_kwargs"] = _literal_call(pk, "policy_kwargs") if isinstance(pk, str) else pk
    noise_type, noise_std = hp.pop("noise_type", None), hp.pop("noise_std", None)
    settings["action_noise"] = (noise_type, noise_std) if noise_type else None
    kw.update({k: _schedule(k, v) if k in SCHEDULED else v for k, v in hp.items()})
    return kw, settings


__all__ = ["ALGOS", "HYPERPARAMS", "SCHEDULED", "ZOO_KEYS", "LinearSchedule",
           "load_hyperparams", "sb3_keywords"]
