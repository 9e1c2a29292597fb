"""Convert a run directory between Stable-Baselines3's pickle format and the safe one.

``python -m agents.convert DIR [DIR ...] --trust``: a run directory written before the
safe format (``model.zip`` and ``vecnormalize.pkl``, for the final and the best model)
becomes a safe one (``policy.safetensors``, ``normalize.json``, format 2 ``run.json``:
``agents.runs``).  Reading the old files unpickles them, which runs whatever code they
carry, so the command refuses without ``--trust``: give it only for directories you
trust (ones you trained yourself).  The converted agent is checked against the
original: both act on the same observations (a deterministic episode of the original on
its env, LSTM state carried), the actions must agree to ``ACTION_TOLERANCE``, and the
observations with the original's actions are kept in ``conversion.npz`` so that the
check can be repeated without the pickles (tests/test_agents.py does).  The pickle files
(and the old format's checkpoints, which the safe format cannot resume) are then
removed, or moved to ``sb3/`` with ``--keep-sb3``.

``python -m agents.convert DIR --export-sb3``: the other way, for users who load agents
with Stable-Baselines3 (``PPO.load``): a safe run's final model as SB3's own
``sb3/model.zip`` and ``sb3/vecnormalize.pkl``.  Nothing is unpickled to do that.
"""

from __future__ import annotations

import argparse
import os
import shutil
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from suspension_env.command_line import description

from . import runs
from .config import algo_class, sb3_keywords

#: the largest action difference a conversion may show
if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecEnv, VecNormalize

    from .policy import AgentPolicy

#: a policy as a function: ``act(obs, state, episode_start) -> (action, state)``
Actor = Callable[[np.ndarray, object, np.ndarray], tuple[np.ndarray, object]]

ACTION_TOLERANCE = 1e-6
#: control steps of the probe episode that the conversion check replays
PROBE_STEPS = 256


def probe(act: Actor, env_id: str, env_kwargs: dict, steps: int = PROBE_STEPS,
          seed: int = 0) -> dict[str, np.ndarray]:
    """A deterministic rollout of ``act(obs, state, episode_start) -> (action, state)`` on
    one env: the observations, the episode-start flags and the actions."""
    import gymnasium as gym

    import suspension_env  # noqa: F401  (registers the env ids)
    env = gym.make(env_id, **env_kwargs)
    obs, _ = env.reset(seed=seed)
    state, start = None, True
    observations, starts, actions = [], [], []
    for _ in range(steps):
        action, state = act(obs[None], state, np.array([start]))
        observations.append(obs)
        starts.append(start)
        actions.append(np.asarray(action)[0])
        obs, _, term, trunc, _ = env.step(np.asarray(action)[0])
        start = bool(term or trunc)
        if start:
            obs, _ = env.reset()
    env.close()
    return {"observations": np.asarray(observations, dtype=np.float32),
            "episode_starts": np.asarray(starts), "actions": np.asarray(actions)}


def replay(act: Actor, observations: np.ndarray, episode_starts: np.ndarray) -> np.ndarray:
    """The actions of ``act`` on a probe's observations, its state carried as there."""
    state, out = None, []
    for obs, start in zip(observations, episode_starts, strict=True):
        action, state = act(obs[None], state, np.array([start]))
        out.append(np.asarray(action)[0])
    return np.asarray(out)


def agent_actor(agent: AgentPolicy) -> Actor:
    """``act`` (see :func:`probe`) of a loaded ``AgentPolicy``."""
    return lambda obs, state, start: agent.predict(obs, state, start, deterministic=True)


def convert(path: str, trust: bool = False, keep_sb3: bool = False) -> dict:
    """Convert the pickle-format run in ``path`` to the safe format (see the module
    docstring); returns the conversion check ``{which: max action difference}``."""
    if not trust:
        raise PermissionError(
            f"converting {path} unpickles its files, which runs any code they carry: pass "
            "--trust (trust=True) only for a directory you trust")
    legacy = runs.legacy_files(path)
    if not legacy:
        raise ValueError(f"{path} holds no pickle-format files ({list(runs.LEGACY_FILES)})")
    run_file = os.path.join(path, runs.RUN_FILE)
    if not os.path.exists(run_file):
        raise FileNotFoundError(f"{path} has no {runs.RUN_FILE}: only a finished run can "
                                "be converted")
    import pickle

    from .policy import load_policy
    from .runs import RunPlan
    old = runs.read_json(run_file)
    cls = algo_class(old["algo"])
    models = {"final": ("model.zip", "vecnormalize.pkl"),
              "best": (os.path.join(runs.BEST_DIR, "best_model.zip"),
                       os.path.join(runs.BEST_DIR, "vecnormalize.pkl"))}
    originals, trained = {}, None
    for which, (model_file, stats_file) in models.items():
        if not os.path.exists(os.path.join(path, model_file)):
            continue
        model = cls.load(os.path.join(path, model_file), device="cpu")  # (unpickles)
        vn = None
        if os.path.exists(os.path.join(path, stats_file)):
            with open(os.path.join(path, stats_file), "rb") as f:
                vn = pickle.load(f)  # (trusted: see above)
        folder = path if which == "final" else os.path.join(path, runs.BEST_DIR)
        runs.save_weights(model.policy, os.path.join(folder, runs.WEIGHTS_FILE))
        if vn is not None:
            runs.atomic_json(os.path.join(folder, runs.NORMALIZE_FILE),
                             runs.vecnormalize_state(vn))

        def act(obs, state, start, model=model, vn=vn):
            x = vn.normalize_obs(obs).astype(np.float32) if vn is not None else obs
            return model.predict(x, state=state, episode_start=start, deterministic=True)
        originals[which] = act
        if which == "final":
            trained = int(model.num_timesteps)
    hp = dict(old["hyperparams"])
    requested = int(old.get("timesteps_requested", old["timesteps"]))
    hp.update(n_envs=int(old["n_envs"]), n_timesteps=requested)
    sb3_keywords(hp)  # (the record must pass the checks a new run's does)
    plan = RunPlan(old["env_id"], old["algo"], int(old["seed"]), requested, int(old["n_envs"]),
                   hp, dict(old.get("env_kwargs", {})))
    record = {**old, "format": runs.FORMAT,
              "name": old.get("name") or os.path.basename(os.path.normpath(path)),
              "timesteps": trained if trained is not None else old["timesteps"],
              "timesteps_requested": requested, "hyperparams": hp, "config": plan.config,
              "config_digest": plan.digest,
              "converted_from": "Stable-Baselines3 pickles (agents.convert)"}
    # the check: the original's episode, replayed through the safe loader with the
    # pickles moved aside (the loader refuses a directory that holds them)
    refs = {which: probe(act, plan.env_id, plan.env_kwargs) for which, act in originals.items()}
    backup = os.path.join(path, ".convert-backup")
    moved = []
    runs.atomic_json(run_file, record)
    try:
        for rel in legacy:
            os.makedirs(os.path.dirname(os.path.join(backup, rel)), exist_ok=True)
            os.replace(os.path.join(path, rel), os.path.join(backup, rel))
            moved.append(rel)
        checks = {}
        for which, ref in refs.items():
            new = replay(agent_actor(load_policy(path, which=which)), ref["observations"],
                         ref["episode_starts"])
            checks[which] = float(np.max(np.abs(new - ref["actions"])))
            if checks[which] > ACTION_TOLERANCE:
                raise RuntimeError(f"{path}: the converted {which} model's actions differ "
                                   f"from the original's by {checks[which]:.3g}")
    except BaseException:
        for rel in moved:  # (leave the directory as it was)
            os.replace(os.path.join(backup, rel), os.path.join(path, rel))
        runs.atomic_json(run_file, old)
        shutil.rmtree(backup, ignore_errors=True)
        raise
    runs.atomic_write(os.path.join(path, runs.CONVERSION_FILE), lambda f: np.savez(
        f, **{f"{which}_{k}": v for which, ref in refs.items() for k, v in ref.items()}))
    if keep_sb3:
        for rel in ("model.zip", "vecnormalize.pkl"):
            if os.path.exists(os.path.join(backup, rel)):
                os.makedirs(os.path.join(path, runs.SB3_EXPORT_DIR), exist_ok=True)
                os.replace(os.path.join(backup, rel),
                           os.path.join(path, runs.SB3_EXPORT_DIR, rel))
    shutil.rmtree(backup)
    return checks


def sb3_model(path: str, which: str = "final",
              ) -> tuple[BaseAlgorithm, VecNormalize | None, VecEnv]:
    """``(model, vecnormalize or None, venv)``: the run's ``which`` model ("final" or
    "best") as a Stable-Baselines3 model on a one-car env, built from the safe files
    (the record's literal hyperparameters, safetensors weights, JSON statistics)."""
    from stable_baselines3.common.vec_env import VecNormalize

    from suspension_env.envs.sb3 import SB3VecEnv

    from .policy import read_run
    if which not in ("final", "best"):
        raise ValueError(f"which must be 'final' or 'best', got {which!r}")
    run = read_run(path)
    folder = path if which == "final" else os.path.join(path, runs.BEST_DIR)
    weights = os.path.join(folder, runs.WEIGHTS_FILE)
    if not os.path.exists(weights):
        raise FileNotFoundError(f"{path}: no {which} model ({weights} is missing)")
    kw, settings = sb3_keywords(run["hyperparams"])
    if run["algo"] in ("sac", "td3"):
        kw["buffer_size"] = 1  # (the replay buffer is not exported; do not allocate it)
    venv = SB3VecEnv(run["env_id"], 1, **run.get("env_kwargs", {}))
    norm_file = os.path.join(folder, runs.NORMALIZE_FILE)
    vn = None
    if os.path.exists(norm_file):
        state = runs.read_json(norm_file)
        vn = VecNormalize(venv, gamma=state["gamma"])
        runs.restore_vecnormalize(vn, state)
        venv = vn
    with warnings.catch_warnings():  # (PPO's batch size against one car's rollout: moot)
        warnings.filterwarnings("ignore", "You have specified a mini-batch size")
        model = algo_class(run["algo"])(settings["policy"], venv, device="cpu", **kw)
    model.policy.load_state_dict(runs.load_weights(weights))
    model.num_timesteps = int(run["timesteps"])
    return model, vn, venv


def export_sb3(path: str, folder: str | None = None) -> str:
    """A safe run's final model in Stable-Baselines3's own format (``model.zip``, and
    ``vecnormalize.pkl`` when it normalised), in ``folder`` (default ``path/sb3``)."""
    from .training import export_sb3_files
    model, vn, venv = sb3_model(path)
    folder = folder or os.path.join(path, runs.SB3_EXPORT_DIR)
    export_sb3_files(model, vn, folder)
    venv.close()
    return folder


def main(argv: list[str] | None = None) -> None:
    """``python -m agents.convert``."""
    ap = argparse.ArgumentParser(prog="python -m agents.convert",
                                 description=description(__doc__))
    ap.add_argument("dirs", nargs="+", metavar="DIR", help="run directories")
    ap.add_argument("--trust", action="store_true",
                    help="unpickle the old files (runs any code they carry: only for "
                    "directories you trust)")
    ap.add_argument("--keep-sb3", action="store_true",
                    help="move the old model.zip and vecnormalize.pkl to DIR/sb3/ instead "
                    "of removing them")
    ap.add_argument("--export-sb3", action="store_true",
                    help="write a safe run's final model in Stable-Baselines3's format to "
                    "DIR/sb3/ (no unpickling)")
    args = ap.parse_args(argv)
    for d in args.dirs:
        if args.export_sb3:
            print(f"{d}: exported to {export_sb3(d)}")
            continue
        try:
            checks = convert(d, trust=args.trust, keep_sb3=args.keep_sb3)
        except PermissionError as e:
            raise SystemExit(str(e)) from None
        print(f"{d}: converted; largest action difference "
              + ", ".join(f"{w} {v:.2g}" for w, v in checks.items()))


if __name__ == "__main__":
    main()


__all__ = ["ACTION_TOLERANCE", "PROBE_STEPS", "agent_actor", "convert", "export_sb3",
           "main", "probe", "replay", "sb3_model"]
