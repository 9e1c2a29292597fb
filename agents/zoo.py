"""rl-baselines3-zoo's experiment directories, read without running any of their code.

The zoo (``python -m rl_zoo3.train``, and ``python -m agents.export RUN --zoo OUT``
here) writes an experiment as::

    <folder>/<algo>/<env id>_<exp id>/
        <env id>.zip          Stable-Baselines3's model: ``policy.pth`` (torch tensors),
                              ``data`` (JSON, some entries cloudpickled), ...
        best_model.zip        the evaluation callback's best model (when it ran)
        <env id>/config.yml   the hyperparameters (YAML with Python tags)
        <env id>/args.yml     the command line, ``env_kwargs`` among it (the same)
        <env id>/vecnormalize.pkl   the observation normalisation (a pickle)

:func:`read_experiment` turns such a directory into the record ``agents.policy``
rebuilds an agent from: the hyperparameters and the env keywords are read with a YAML
loader that builds plain mappings and refuses every Python tag but the zoo's own
(``OrderedDict``, its ``EnvironmentName`` string); the weights come from ``policy.pth``
with ``torch.load(weights_only=True)`` (tensors only); the normalisation statistics from
``vecnormalize.pkl`` with an unpickler that builds numpy arrays and records the state
of the few classes such a file names (``VecNormalize``, ``RunningMeanStd``, gymnasium's
``Box`` and its numpy random generator) without importing them, and refuses any
other.  So loading a zoo agent runs no code from its files; ``data``'s cloudpickled
entries are never read.
"""

from __future__ import annotations

import io
import os
import pickle
import zipfile

import numpy as np

from .runs import ObsNormalizer

#: the file in a model zip that holds the policy's state dict
POLICY_MEMBER = "policy.pth"
#: the classes of the env name the zoo writes into ``args.yml`` (a ``str`` subclass;
#: ``rl_zoo3.utils`` imports it from ``huggingface_sb3``)
ENVIRONMENT_NAME_CLASSES = ("huggingface_sb3.naming_schemes.EnvironmentName",
                            "rl_zoo3.utils.EnvironmentName")
#: the zoo's names of a model's files, inside an experiment directory
BEST_MODEL = "best_model.zip"
CONFIG_FILE, ARGS_FILE, VECNORMALIZE_FILE = "config.yml", "args.yml", "vecnormalize.pkl"

#: the classes a ``vecnormalize.pkl`` names, whose state is recorded, never built
_RECORDED = {("stable_baselines3.common.vec_env.vec_normalize", "VecNormalize"),
             ("stable_baselines3.common.running_mean_std", "RunningMeanStd"),
             ("gymnasium.spaces.box", "Box")}
#: numpy's array and dtype constructors (numpy's own code, no other)
_NUMPY = {("numpy", "dtype"), ("numpy", "ndarray"), ("numpy._core.multiarray", "_reconstruct"),
          ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "scalar"),
          ("numpy.core.multiarray", "scalar"), ("collections", "OrderedDict")}
#: a space's random generator (numpy.random's pickled state): recorded, never built
_RECORDED_MODULES = ("numpy.random",)


class _Recorded:
    """The state of an object a pickle names, kept as data (its class is not imported)."""

    def __init__(self, *args):
        self.args = args
        self.state = {}

    def __setstate__(self, state):
        self.state = state if isinstance(state, dict) else {"state": state}


class _RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str):
        if (module, name) in _RECORDED or module.startswith(_RECORDED_MODULES):
            return type(name, (_Recorded,), {})
        if (module, name) in _NUMPY:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(
            f"{module}.{name} is not among the classes a vecnormalize.pkl holds; the file "
            "is not read (it could run code)")


def read_vecnormalize(path: str) -> ObsNormalizer | None:
    """The observation normalisation of a zoo ``vecnormalize.pkl`` (None when it did
    not normalise observations), read by the restricted unpickler."""
    with open(path, "rb") as f:
        vn = _RestrictedUnpickler(f).load()
    state = getattr(vn, "state", None)
    if not isinstance(state, dict) or "obs_rms" not in state:
        raise ValueError(f"{path} does not hold a VecNormalize")
    if not state.get("norm_obs", True):
        return None
    rms = state["obs_rms"].state
    return ObsNormalizer(np.asarray(rms["mean"], dtype=np.float64),
                         np.asarray(rms["var"], dtype=np.float64),
                         float(state["clip_obs"]), float(state["epsilon"]))


def _yaml_loader():
    """A YAML loader of plain data that also reads the zoo's two Python tags."""
    import yaml

    class ZooLoader(yaml.SafeLoader):
        pass

    def ordered_dict(loader, suffix, node):
        if suffix != "collections.OrderedDict":
            raise yaml.constructor.ConstructorError(
                None, None, f"Python tag {node.tag} refused (a zoo file holds only "
                "OrderedDict and EnvironmentName)", node.start_mark)
        (pairs,) = loader.construct_sequence(node, deep=True)
        return dict(pairs)

    def new_object(loader, suffix, node):
        if suffix not in ENVIRONMENT_NAME_CLASSES:
            raise yaml.constructor.ConstructorError(
                None, None, f"Python tag {node.tag} refused", node.start_mark)
        # (a str subclass: PyYAML writes its constructor's arguments as a sequence, or
        # as the mapping's "args" beside its "state")
        if isinstance(node, yaml.MappingNode):
            args = next((v for k, v in node.value if loader.construct_scalar(k) == "args"),
                        None)
            if args is None:
                raise yaml.constructor.ConstructorError(
                    None, None, f"{node.tag} without its args", node.start_mark)
            node = args
        return str(loader.construct_sequence(node, deep=True)[0])

    ZooLoader.add_multi_constructor("tag:yaml.org,2002:python/object/apply:", ordered_dict)
    ZooLoader.add_multi_constructor("tag:yaml.org,2002:python/object/new:", new_object)
    return ZooLoader


def read_yaml(path: str) -> object:
    """A zoo ``config.yml`` or ``args.yml`` as plain data (:func:`_yaml_loader`)."""
    import yaml
    with open(path) as f:
        return yaml.load(f, Loader=_yaml_loader())  # (a loader of plain data)


def find_env_id(path: str) -> str | None:
    """The env id of the zoo experiment directory ``path`` (``<env id>.zip`` beside an
    ``<env id>/`` folder), or None when ``path`` is not one."""
    if not os.path.isdir(path):
        return None
    for entry in sorted(os.listdir(path)):
        stem, ext = os.path.splitext(entry)
        if ext == ".zip" and os.path.isdir(os.path.join(path, stem)) and os.path.exists(
                os.path.join(path, stem, CONFIG_FILE)):
            return stem
    return None


def read_weights(model_zip: str) -> dict:
    """The policy's state dict from a Stable-Baselines3 model zip (``policy.pth``, read
    with ``weights_only=True``: tensors and plain containers only)."""
    import torch
    with zipfile.ZipFile(model_zip) as z:
        if POLICY_MEMBER not in z.namelist():
            raise ValueError(f"{model_zip} has no {POLICY_MEMBER}: not a Stable-Baselines3 "
                             "model")
        data = z.read(POLICY_MEMBER)
    return torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)


def read_experiment(path: str, which: str = "final") -> tuple[dict, dict, ObsNormalizer | None]:
    """``(record, weights, normalizer)`` of the zoo experiment in ``path``: the record
    has the keys ``agents.policy.build_network`` reads (``algo``, ``env_id``,
    ``env_kwargs``, ``hyperparams``); ``which`` is ``"final"`` (``<env id>.zip``) or
    ``"best"`` (``best_model.zip``)."""
    env_id = find_env_id(path)
    if env_id is None:
        raise FileNotFoundError(f"{path} is not an rl-zoo experiment directory (no <env "
                                f"id>.zip beside an <env id>/{CONFIG_FILE})")
    stats = os.path.join(path, env_id)
    hyperparams = dict(read_yaml(os.path.join(stats, CONFIG_FILE)) or {})
    args_file = os.path.join(stats, ARGS_FILE)
    args = dict(read_yaml(args_file) or {}) if os.path.exists(args_file) else {}
    algo = args.get("algo") or os.path.basename(os.path.dirname(os.path.abspath(path)))
    env_kwargs = dict(args.get("env_kwargs") or hyperparams.pop("env_kwargs", None) or {})
    hyperparams.pop("env_kwargs", None)
    wrapped = [k for k in ("env_wrapper", "vec_env_wrapper", "frame_stack")
               if hyperparams.get(k)]
    if wrapped:
        raise ValueError(f"{path} was trained with {wrapped}: the agent sees the env through "
                         "wrappers named as code, which load_policy does not import (it "
                         "builds the env from its keywords alone)")
    if which not in ("final", "best"):
        raise ValueError(f"which must be 'final' or 'best', got {which!r}")
    model = os.path.join(path, f"{env_id}.zip" if which == "final" else BEST_MODEL)
    if not os.path.exists(model):
        raise FileNotFoundError(f"{path}: no {which} model ({model} is missing)")
    norm_file = os.path.join(stats, VECNORMALIZE_FILE)
    normalizer = None
    if hyperparams.get("normalize"):
        if not os.path.exists(norm_file):
            raise FileNotFoundError(f"{path}: config.yml says normalize, but {norm_file} "
                                    "is missing")
        normalizer = read_vecnormalize(norm_file)
    record = {"algo": algo, "env_id": env_id, "env_kwargs": env_kwargs,
              "hyperparams": hyperparams, "zoo_experiment": os.path.abspath(path)}
    return record, read_weights(model), normalizer


__all__ = ["ARGS_FILE", "BEST_MODEL", "CONFIG_FILE", "ENVIRONMENT_NAME_CLASSES", "POLICY_MEMBER",
           "VECNORMALIZE_FILE", "find_env_id", "read_experiment", "read_vecnormalize",
           "read_weights", "read_yaml"]
