"""A run directory: its layout, its files in plain formats, and the rules that keep one
run in one directory.

What a run directory holds (``agents.training.train`` writes it, ``agents.load_policy``
reads it; docs/agents.md, "The run directory"):

* ``run.json``: the record, JSON: env id and keywords, algorithm, literal hyperparameters,
  seed, steps trained, the configuration and its digest (:func:`config_digest`).
  Written last: a directory with a ``run.json`` holds a finished run.
* ``policy.safetensors``: the policy network's weights (safetensors: tensors and their
  names, nothing executable), and ``normalize.json``: the observation normalisation
  (``VecNormalize``'s statistics: mean, var, count, clip, epsilon, gamma).
* ``best/``: the same two files for the evaluation callback's best model, and
  ``best.json`` (the steps and mean return of the evaluation that chose it).
* ``eval/evaluations.npz``: the evaluation history (numbers only, read without pickle).
* ``checkpoints/ckpt_<steps>.zip``: one zip per checkpoint, with ``checkpoint.json``
  (steps, digest, the evaluation state), ``parameters.pt`` (the policy's and optimisers'
  state dicts, read with ``torch.load(weights_only=True)``), ``variables.pt`` (SAC's
  entropy coefficient) and ``normalize.json``.
* ``tb/`` (TensorBoard), ``trial.json`` (a Ray sweep's attempts), ``run.lock`` (held by
  the process training into the directory), ``sb3/`` (an explicit export to
  Stable-Baselines3's own pickle-based format, never read here).

Loading trusts nothing but the weights and the literal record: the network is rebuilt
from whitelisted hyperparameters (``agents.config``), then the tensors are copied in.
Every file is written to a temporary name in the same directory and moved into place
with ``os.replace``, so a reader never sees a partial file.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import shlex
import shutil
import socket
import tempfile
import time
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING

import numpy as np

from suspension_env.validation import check_integer

from .config import ALGOS, check_keywords, count, load_hyperparams, recipe_env_kwargs, sb3_keywords
from .seeds import MAX_TRAINING_SEED, SEED_SPACING

if TYPE_CHECKING:
    import torch
    from stable_baselines3.common.vec_env import VecNormalize

#: the run directory format (1: Stable-Baselines3's pickles, refused; 2: this module's)
FORMAT = 2
RUN_FILE = "run.json"
WEIGHTS_FILE = "policy.safetensors"
NORMALIZE_FILE = "normalize.json"
BEST_DIR = "best"
BEST_FILE = "best.json"
EVAL_DIR = "eval"
EVAL_FILE = "evaluations.npz"
CHECKPOINT_DIR = "checkpoints"
TENSORBOARD_DIR = "tb"
TRIAL_FILE = "trial.json"
LOCK_FILE = "run.lock"
SB3_EXPORT_DIR = "sb3"
#: a converted run's record of the conversion check (``agents.convert``): observations
#: and the actions the original pickled model gave for them
CONVERSION_FILE = "conversion.npz"
#: Stable-Baselines3's pickle-based files of format 1 (``model.zip`` unpickles
#: cloudpickled entries of its ``data``; ``vecnormalize.pkl`` is a pickle)
LEGACY_FILES = ("model.zip", "vecnormalize.pkl", os.path.join(BEST_DIR, "best_model.zip"),
                os.path.join(BEST_DIR, "vecnormalize.pkl"))
#: every name a run writes at the top of its directory (``--force`` removes these only)
RUN_ENTRIES = (RUN_FILE, WEIGHTS_FILE, NORMALIZE_FILE, BEST_DIR, EVAL_DIR, CHECKPOINT_DIR,
               TENSORBOARD_DIR, TRIAL_FILE, LOCK_FILE, SB3_EXPORT_DIR, BEST_DIR + ".new",
               BEST_DIR + ".old", CONVERSION_FILE, ".convert-backup", "model.zip",
               "vecnormalize.pkl")
#: entries that do not make a directory "used": the lock and a Ray trial's attempt log
#: (written by the cluster for the run about to start)
NEUTRAL_ENTRIES = (LOCK_FILE, TRIAL_FILE)

CONVERT_HINT = ("convert it with `python -m agents.convert {path} --trust` (it unpickles the "
                "old files once; only do that for a directory you trust, such as one you "
                "trained yourself)")


class LegacyRunError(ValueError):
    """A run directory in Stable-Baselines3's pickle format, refused unread."""


class RunDirectoryError(ValueError):
    """A run directory that cannot take this run: used by another run, another
    configuration, locked by another process, or not writable."""


# ------------------------------------------------------------------ atomic files
def atomic_write(path: str, write: Callable[[io.BufferedWriter], None]) -> None:
    """Write a file through ``write(f)`` into a temporary name beside ``path``, flush it
    to disk and move it into place: the file at ``path`` is always either the old one or
    the whole new one, whatever kills the process."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp",
                               dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


def atomic_json(path: str, obj: object) -> None:
    """``obj`` as indented JSON at ``path``, atomically (:func:`atomic_write`)."""
    data = (json.dumps(obj, indent=2, default=_json_default) + "\n").encode()
    atomic_write(path, lambda f: f.write(data))


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{value!r} ({type(value).__name__}) is not a JSON value")


def read_json(path: str) -> dict:
    """The JSON document at ``path``."""
    with open(path) as f:
        return json.load(f)


# ------------------------------------------------------------------ configuration
def config_digest(config: dict) -> str:
    """The SHA-256 of a run's configuration as canonical JSON (sorted keys): two runs
    with the same digest trained the same env, algorithm, hyperparameters and seed."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), default=_json_default)
    return hashlib.sha256(text.encode()).hexdigest()


# ------------------------------------------------------------------ the directory
def legacy_files(path: str) -> list[str]:
    """The pickle-format files of ``path`` (empty for a safe run directory)."""
    found = [f for f in LEGACY_FILES if os.path.exists(os.path.join(path, f))]
    ckpt = os.path.join(path, CHECKPOINT_DIR)
    if os.path.isdir(ckpt):
        found += [os.path.join(CHECKPOINT_DIR, f) for f in sorted(os.listdir(ckpt))
                  if f.startswith("rl_model_")]
    return found


def refuse_legacy(path: str) -> None:
    """Raise :class:`LegacyRunError` when ``path`` holds a run in the pickle format."""
    found = legacy_files(path)
    if found:
        raise LegacyRunError(
            f"{path} holds a run in Stable-Baselines3's pickle format ({', '.join(found)}): "
            "loading it would unpickle files that can run any code, so it is not read; "
            + CONVERT_HINT.format(path=path))


def used_entries(path: str) -> list[str]:
    """The entries of ``path`` that belong to some run (all but the lock and the trial
    log); empty when the directory is missing or fresh."""
    if not os.path.isdir(path):
        return []
    return sorted(e for e in os.listdir(path) if e not in NEUTRAL_ENTRIES)


def clear(path: str) -> None:
    """Remove a run from ``path`` (``--force``): only the entries a run writes
    (``RUN_ENTRIES``); a directory holding anything else is refused, so that ``--force``
    never deletes a user's other files."""
    foreign = [e for e in used_entries(path) if e not in RUN_ENTRIES]
    if foreign:
        raise RunDirectoryError(f"--force clears run directories only; {path} also holds "
                                f"{foreign}, which no run writes: choose another --out")
    for entry in used_entries(path):
        target = os.path.join(path, entry)
        if os.path.isdir(target) and not os.path.islink(target):
            shutil.rmtree(target)
        else:
            os.remove(target)


def replace_dir(new: str, target: str) -> None:
    """Put the directory ``new`` (written whole) in the place of ``target``: a reader
    sees the old directory or the new one, and after a crash between the two renames,
    ``target.old`` (still whole) is taken back by the next call."""
    old = target + ".old"
    if os.path.isdir(old):
        if os.path.isdir(target):
            shutil.rmtree(old)
        else:
            os.replace(old, target)
    if os.path.isdir(target):
        os.replace(target, old)
    os.replace(new, target)
    if os.path.isdir(old):
        shutil.rmtree(old)


def check_writable(path: str) -> None:
    """Raise :class:`RunDirectoryError` unless ``path`` (or the directory that would hold
    it) can be written by this process: checked before any work starts."""
    probe = os.path.abspath(path)
    while not os.path.exists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    if not os.path.isdir(probe):
        raise RunDirectoryError(f"cannot write {path}: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise RunDirectoryError(f"cannot write {path}: {probe} is not writable")


@contextlib.contextmanager
def run_lock(path: str) -> Iterator[None]:
    """Hold ``path/run.lock`` for the block: a second process training into the same
    directory gets :class:`RunDirectoryError` at once.  The lock is the kernel's
    (``fcntl.flock``), so a killed process never leaves a stale one."""
    import fcntl
    os.makedirs(path, exist_ok=True)
    lock = os.path.join(path, LOCK_FILE)
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = read_json(lock)
            except (OSError, ValueError):
                holder = {}
            raise RunDirectoryError(
                f"{path} is in use by another training process ({holder or 'unknown'}); "
                "one run per directory: wait for it or choose another --out") from None
        # (the file may have been unlinked by a holder finishing just now: lock the
        # path's file, not an orphan)
        if os.fstat(fd).st_ino != os.stat(lock).st_ino:
            raise RunDirectoryError(f"{path}: the lock changed hands while taking it; retry")
        info = json.dumps({"host": socket.gethostname(), "pid": os.getpid(),
                           "since": time.time()}).encode()
        os.ftruncate(fd, 0)
        os.pwrite(fd, info, 0)
        yield
        with contextlib.suppress(FileNotFoundError):
            os.remove(lock)
    finally:
        os.close(fd)


# ------------------------------------------------------------------ normalisation
@dataclass(frozen=True)
class ObsNormalizer:
    """``VecNormalize``'s observation normalisation as plain numbers:
    ``clip((obs - mean) / sqrt(var + epsilon), -clip_obs, clip_obs)``."""

    mean: np.ndarray
    var: np.ndarray
    clip_obs: float
    epsilon: float

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - self.mean) / np.sqrt(self.var + self.epsilon), -self.clip_obs,
                       self.clip_obs)


def _rms_state(rms) -> dict:
    return {"mean": np.asarray(rms.mean, float).tolist(),
            "var": np.asarray(rms.var, float).tolist(), "count": float(rms.count)}


def vecnormalize_state(vn: VecNormalize) -> dict:
    """A ``VecNormalize``'s statistics and settings as JSON-ready data (the running
    means and variances as float64 lists: JSON round-trips them exactly)."""
    if isinstance(vn.obs_rms, dict):
        raise ValueError("dict observation spaces are not supported")
    return {"format": FORMAT, "obs_rms": _rms_state(vn.obs_rms),
            "ret_rms": _rms_state(vn.ret_rms), "clip_obs": float(vn.clip_obs),
            "clip_reward": float(vn.clip_reward), "gamma": float(vn.gamma),
            "epsilon": float(vn.epsilon), "norm_obs": bool(vn.norm_obs),
            "norm_reward": bool(vn.norm_reward)}


def restore_vecnormalize(vn: VecNormalize, state: dict) -> None:
    """Put saved statistics into a ``VecNormalize`` built with the run's settings."""
    for name in ("obs_rms", "ret_rms"):
        rms, saved = getattr(vn, name), state[name]
        mean = np.asarray(saved["mean"], dtype=np.float64)
        if mean.shape != np.shape(rms.mean):
            raise ValueError(f"saved {name} has shape {mean.shape}, the env's "
                             f"{np.shape(rms.mean)}")
        rms.mean, rms.var = mean, np.asarray(saved["var"], dtype=np.float64)
        rms.count = float(saved["count"])
    for key in ("clip_obs", "clip_reward", "gamma", "epsilon"):
        setattr(vn, key, float(state[key]))
    vn.norm_obs, vn.norm_reward = bool(state["norm_obs"]), bool(state["norm_reward"])


def normalizer_from_state(state: dict) -> ObsNormalizer | None:
    """The observation normalisation a policy sees (None when the run did not
    normalise observations)."""
    if not state["norm_obs"]:
        return None
    return ObsNormalizer(np.asarray(state["obs_rms"]["mean"], dtype=np.float64),
                         np.asarray(state["obs_rms"]["var"], dtype=np.float64),
                         float(state["clip_obs"]), float(state["epsilon"]))


# ------------------------------------------------------------------ weights
def save_weights(policy: torch.nn.Module, path: str) -> None:
    """A policy network's state dict as safetensors, atomically (tensors are cloned:
    safetensors refuses tensors that share memory, as shared feature extractors do)."""
    from safetensors.torch import save
    tensors = {k: v.detach().cpu().clone().contiguous()
               for k, v in policy.state_dict().items()}
    data = save(tensors, metadata={"format": str(FORMAT)})
    atomic_write(path, lambda f: f.write(data))


def load_weights(path: str) -> dict:
    """The tensors of a safetensors file (its format has no code to run)."""
    from safetensors.torch import load_file
    return load_file(path, device="cpu")


# ------------------------------------------------------------------ checkpoints
CHECKPOINT_PREFIX, CHECKPOINT_SUFFIX = "ckpt_", ".zip"
CHECKPOINT_META = "checkpoint.json"
PARAMETERS_MEMBER = "parameters.pt"
VARIABLES_MEMBER = "variables.pt"


def checkpoint_path(out: str, steps: int) -> str:
    """The file of the checkpoint at ``steps`` in the run directory ``out``."""
    return os.path.join(out, CHECKPOINT_DIR, f"{CHECKPOINT_PREFIX}{steps:012d}"
                        f"{CHECKPOINT_SUFFIX}")


def write_checkpoint(path: str, meta: dict, parameters: dict, variables: dict,
                     normalize: dict | None) -> None:
    """One checkpoint zip, atomically: the metadata, the state dicts (``torch.save``, to
    be read with ``weights_only=True``) and the normalisation statistics."""
    import torch

    def tensors(obj) -> bytes:
        buf = io.BytesIO()
        torch.save(obj, buf)
        return buf.getvalue()

    def write(f):
        with zipfile.ZipFile(f, "w", zipfile.ZIP_STORED) as z:
            z.writestr(CHECKPOINT_META, json.dumps(meta, default=_json_default))
            z.writestr(PARAMETERS_MEMBER, tensors(parameters))
            z.writestr(VARIABLES_MEMBER, tensors(variables))
            if normalize is not None:
                z.writestr(NORMALIZE_FILE, json.dumps(normalize))
    atomic_write(path, write)


@dataclass(frozen=True)
class Checkpoint:
    """A verified checkpoint: its steps, path and contents."""

    steps: int
    path: str
    meta: dict
    parameters: dict
    variables: dict
    normalize: dict | None


def read_checkpoint(path: str) -> Checkpoint:
    """Open and verify a checkpoint: the zip's CRCs (``testzip``), its metadata and a
    whole load of its tensors (``weights_only``: no code runs).  Any damage raises
    ``ValueError`` naming the file."""
    import torch
    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()
            if bad is not None:
                raise ValueError(f"member {bad} fails its CRC")
            meta = json.loads(z.read(CHECKPOINT_META))
            parameters = torch.load(io.BytesIO(z.read(PARAMETERS_MEMBER)), map_location="cpu",
                                    weights_only=True)
            variables = torch.load(io.BytesIO(z.read(VARIABLES_MEMBER)), map_location="cpu",
                                   weights_only=True)
            normalize = (json.loads(z.read(NORMALIZE_FILE)) if NORMALIZE_FILE in z.namelist()
                         else None)
    except Exception as e:  # (zipfile, json, torch: every way a damaged file fails)
        raise ValueError(f"checkpoint {path} is damaged: {type(e).__name__}: {e}") from None
    if not isinstance(meta, dict) or not isinstance(meta.get("steps"), int):
        raise ValueError(f"checkpoint {path} has no step count")
    return Checkpoint(meta["steps"], path, meta, parameters, variables, normalize)


def checkpoint_files(out: str) -> list[tuple[int, str]]:
    """``(steps, path)`` of the checkpoint files in ``out/checkpoints``, newest first
    (unverified: :func:`latest_checkpoint` verifies)."""
    ckpt = os.path.join(out, CHECKPOINT_DIR)
    if not os.path.isdir(ckpt):
        return []
    found = []
    for f in os.listdir(ckpt):
        digits = f[len(CHECKPOINT_PREFIX):-len(CHECKPOINT_SUFFIX)]
        if f.startswith(CHECKPOINT_PREFIX) and f.endswith(CHECKPOINT_SUFFIX) and \
                digits.isdigit():
            found.append((int(digits), os.path.join(ckpt, f)))
    return sorted(found, reverse=True)


def latest_checkpoint(out: str) -> tuple[Checkpoint | None, list[str]]:
    """The newest checkpoint that verifies (:func:`read_checkpoint`), and the reasons the
    newer ones were passed over (a resume falls back past a damaged file)."""
    skipped = []
    for steps, path in checkpoint_files(out):
        try:
            ckpt = read_checkpoint(path)
        except ValueError as e:
            skipped.append(str(e))
            continue
        if ckpt.steps != steps:
            skipped.append(f"checkpoint {path} says {ckpt.steps} steps")
            continue
        return ckpt, skipped
    return None, skipped


@dataclass(frozen=True)
class RunState:
    """What a directory holds for a run of one configuration (:func:`state`)."""

    #: ``"empty"``; ``"finished"`` (its ``run.json`` has this digest); ``"resumable"``
    #: (unfinished, with a whole checkpoint of this digest); ``"other"`` (a finished run
    #: or a checkpoint of another configuration); ``"partial"`` (an unfinished run with no
    #: whole checkpoint: an attempt killed before its first)
    kind: str
    record: dict | None = None  #: ``run.json``, when the directory has one
    checkpoint: Checkpoint | None = None  #: the newest whole checkpoint, when unfinished
    skipped: tuple[str, ...] = ()  #: why newer checkpoints were passed over


def state(path: str, digest: str) -> RunState:
    """What ``path`` holds for a run of configuration ``digest`` (the one place that
    decides it: ``train``, ``run_or_resume`` and the sweep read it).  The pickle format
    raises :class:`LegacyRunError`."""
    refuse_legacy(path)
    if not used_entries(path):
        return RunState("empty")
    run_file = os.path.join(path, RUN_FILE)
    if os.path.exists(run_file):
        record = read_json(run_file)
        return RunState("finished" if record.get("config_digest") == digest else "other",
                        record)
    ckpt, skipped = latest_checkpoint(path)
    if ckpt is None:
        kind = "partial"
    else:
        kind = "resumable" if ckpt.meta.get("config_digest") == digest else "other"
    return RunState(kind, None, ckpt, tuple(skipped))


# ---------------------------------------------------------------- the run's configuration
#: what ``run_or_resume`` does with a run directory holding another configuration's run
ON_MISMATCH = ("retrain", "refuse")


def run_dir(out: str, env_id: str, algo: str, seed: int) -> str:
    """A run's directory by name: ``<out>/<env id>-<algo>-s<seed>`` (a sweep's runs, and
    ``train.py``'s default under ``runs/``)."""
    return os.path.join(out, f"{env_id}-{algo}-s{seed}")


@dataclass(frozen=True)
class RunPlan:
    """A run's configuration, resolved and checked before anything is created: the
    hyperparameter block as it will train (``n_envs`` and ``n_timesteps`` set to the
    run's), and the digest that says two runs are the same run."""

    env_id: str
    algo: str
    seed: int
    timesteps: int  #: the steps asked for (SB3 trains whole rollouts: at least these)
    n_envs: int
    hyperparams: dict
    env_kwargs: dict

    @property
    def config(self) -> dict:
        """What determines the training (``run.json``'s ``config``)."""
        return {"env_id": self.env_id, "env_kwargs": self.env_kwargs, "algo": self.algo,
                "hyperparams": self.hyperparams, "seed": self.seed}

    @property
    def digest(self) -> str:
        """The configuration's digest (:func:`config_digest`): equal digests, the same
        run."""
        return config_digest(self.config)


def plan_run(env_id: str, algo: str, timesteps: int | None = None, seed: int = 0,
             n_envs: int | None = None, hyperparams: str | None = None,
             env_kwargs: dict | None = None, overrides: dict | None = None) -> RunPlan:
    """Resolve and check a run's configuration (the YAML block, the overrides, the
    counts, the env id and its keywords): every error here comes before any file or
    directory is made.  The env keywords are the block's ``env_kwargs`` (the recipe's,
    ``agents.config.recipe_env_kwargs``) updated with ``env_kwargs``."""
    import gymnasium as gym

    import suspension_env  # noqa: F401  (registers the env ids)
    seed = check_integer("", "seed", seed, 0)
    if seed >= MAX_TRAINING_SEED:
        raise ValueError(f"seed must be below {MAX_TRAINING_SEED} (agents.seeds: the "
                         f"evaluation cars of larger seeds would reach the validation "
                         f"seeds), got {seed}")
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {list(ALGOS)}")
    if env_id not in gym.registry:
        ours = sorted(k for k in gym.registry if k.startswith(("Quarter", "Half", "Full")))
        raise ValueError(f"unknown env id {env_id!r}; the suspension envs are {ours}")
    hp, recipe_env = recipe_env_kwargs(load_hyperparams(algo, env_id, hyperparams))
    if overrides:
        if not isinstance(overrides, dict):
            raise ValueError(f"overrides must be a dict of hyperparameters, got {overrides!r}")
        hp.update(overrides)
    kw, settings = sb3_keywords(hp)  # (checks every value it reads)
    check_keywords(algo, kw)  # (and every key it passes on)
    n_envs = settings["n_envs"] if n_envs is None else count("n_envs", n_envs)
    if n_envs > SEED_SPACING:
        raise ValueError(f"n_envs must be at most {SEED_SPACING} (agents.seeds: the cars "
                         f"of one training seed), got {n_envs}")
    if timesteps is None:
        timesteps = settings["n_timesteps"]
    else:
        timesteps = check_integer("", "timesteps", timesteps, 1)
    hp = {**hp, "n_envs": n_envs, "n_timesteps": int(timesteps)}
    try:
        json.dumps(hp, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ValueError(f"hyperparameters must be plain literals (JSON): {e}") from None
    env_kwargs = {**recipe_env, **(env_kwargs or {})}
    try:  # (unknown or bad env keywords raise here, before any file is made)
        gym.make(env_id, **env_kwargs).close()
    except TypeError as e:
        raise ValueError(f"env_kwargs {env_kwargs}: {e}") from None
    return RunPlan(env_id, algo, seed, int(timesteps), n_envs, hp, env_kwargs)


@dataclass(frozen=True)
class RunSpec:
    """One run to make, as ``agents.training.train`` takes it (its fields are ``train``'s
    keywords of the same names): what is trained, how it is evaluated and checkpointed,
    and where (``out``).  Every entry point builds one (``train.py``, the Ray sweep, the
    searches) and hands it to ``agents.training.run_or_resume``; :meth:`argv` is the
    ``train.py`` command line that makes the same run (the run record's ``command``
    when a Ray worker or a search trained it; ``agents.cli.spec_from_args`` reads it
    back, and a test pins the two together)."""

    env_id: str
    algo: str
    out: str  #: the run directory
    seed: int = 0
    timesteps: int | None = None  #: None: the YAML block's ``n_timesteps``
    n_envs: int | None = None  #: None: the YAML block's ``n_envs``
    hyperparams: str | None = None  #: the YAML file (None: ``agents/hyperparams/<algo>.yml``)
    overrides: dict = field(default_factory=dict)  #: keys replacing the YAML block's
    env_kwargs: dict = field(default_factory=dict)  #: every car's env keywords
    eval_freq: int = 50_000  #: steps between evaluations
    eval_episodes: int = 8
    checkpoint_freq: int = 100_000  #: steps between checkpoints
    tensorboard: bool = True  #: TensorBoard logs in ``tb/``
    name: str | None = None  #: the agent's label in tables (None: the directory's path)
    export_sb3: bool = False  #: also write SB3's own pickle-based files to ``sb3/``

    def __post_init__(self):
        for key in ("eval_freq", "eval_episodes", "checkpoint_freq"):
            object.__setattr__(self, key, count(key, getattr(self, key)))
        for key in ("overrides", "env_kwargs"):
            value = getattr(self, key)
            if value is None:
                value = {}
            if not isinstance(value, dict):
                raise ValueError(f"{key} must be a dict, got {value!r}")
            object.__setattr__(self, key, dict(value))

    def keywords(self) -> dict:
        """The fields as ``train``'s keywords."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def plan(self) -> RunPlan:
        """The resolved, checked configuration (:func:`plan_run`)."""
        return plan_run(self.env_id, self.algo, self.timesteps, self.seed, self.n_envs,
                        self.hyperparams, self.env_kwargs, self.overrides)

    def argv(self) -> list[str]:
        """``train.py``'s arguments for this run."""
        args = ["--env", self.env_id, "--algo", self.algo, "--seed", str(self.seed),
                "--out", self.out]
        if self.timesteps is not None:
            args += ["--timesteps", str(self.timesteps)]
        if self.n_envs is not None:
            args += ["--n-envs", str(self.n_envs)]
        if self.hyperparams is not None:
            args += ["--conf-file", self.hyperparams]
        if self.overrides:
            args += ["--hyperparams", *[f"{k}:{v!r}" for k, v in self.overrides.items()]]
        if self.env_kwargs:
            args += ["--env-kwargs", *[f"{k}:{v!r}" for k, v in self.env_kwargs.items()]]
        args += ["--eval-freq", str(self.eval_freq), "--eval-episodes",
                 str(self.eval_episodes), "--checkpoint-freq", str(self.checkpoint_freq)]
        if not self.tensorboard:
            args.append("--no-tensorboard")
        if self.name is not None:
            args += ["--name", self.name]
        if self.export_sb3:
            args.append("--export-sb3")
        return args

    def for_worker(self) -> RunSpec:
        """This run with its paths absolute (the run directory and the hyperparameter
        file), as a Ray worker must be given it: a worker's working directory is its own,
        where a relative path names another place or nothing."""
        return replace(self, out=os.path.abspath(self.out),
                       hyperparams=(None if self.hyperparams is None
                                    else os.path.abspath(self.hyperparams)))

    def command(self) -> str:
        """:meth:`argv` as one shell command line."""
        return " ".join(shlex.quote(a) for a in ["train.py", *self.argv()])


def final_evaluation(path: str) -> float:
    """The mean return of the run's last evaluation (``eval/evaluations.npz``); nan for a
    run that made none (a budget below its evaluation interval)."""
    file = os.path.join(path, EVAL_DIR, EVAL_FILE)
    if not os.path.exists(file):
        return float("nan")
    with np.load(file, allow_pickle=False) as data:
        return float(np.mean(data["results"][-1])) if len(data["results"]) else float("nan")


__all__ = ["BEST_DIR", "BEST_FILE", "CHECKPOINT_DIR", "CONVERSION_FILE", "EVAL_DIR", "EVAL_FILE",
           "FORMAT", "LEGACY_FILES", "LOCK_FILE", "NORMALIZE_FILE", "ON_MISMATCH", "RUN_ENTRIES",
           "RUN_FILE", "SB3_EXPORT_DIR", "TENSORBOARD_DIR", "TRIAL_FILE", "WEIGHTS_FILE",
           "Checkpoint", "LegacyRunError", "ObsNormalizer", "RunDirectoryError", "RunPlan",
           "RunSpec", "RunState", "atomic_json", "atomic_write", "check_writable",
           "checkpoint_files", "checkpoint_path", "clear", "config_digest", "final_evaluation",
           "latest_checkpoint", "legacy_files", "load_weights", "normalizer_from_state",
           "plan_run", "read_checkpoint", "read_json", "refuse_legacy", "replace_dir",
           "restore_vecnormalize", "run_dir", "run_lock", "save_weights", "state", "used_entries",
           "vecnormalize_state", "write_checkpoint"]
