"""Train a Stable-Baselines3 agent on one of the envs: ``train(...)`` and the command line
of ``train.py``.

The agent collects on the batched vector env (``SB3VecEnv``, ``n_envs`` cars), wrapped
in ``VecNormalize`` when the hyperparameters say ``normalize`` (its statistics are saved
with the model), evaluated every ``eval_freq`` steps on held-out seeds
(``EvalCallback``; the best model and its statistics go to ``best/``), checkpointed
every ``checkpoint_freq`` steps (``--resume`` continues from the last checkpoint), with
TensorBoard logs and a progress bar, on the CPU.

Seeds: a run with ``--seed s`` seeds car ``i`` of its training env with
``s * SEED_SPACING + i`` and its evaluation cars with ``EVAL_SEED_BASE + s *
SEED_SPACING + i``, so runs with different seeds never share an env stream and
evaluation never sees a training stream; the benchmark's test seeds lie above
``TEST_SEED_BASE``.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

from suspension_env.validation import check_integer

from . import runs
from .config import ALGOS, algo_class, count, load_hyperparams, sb3_keywords

SEED_SPACING = 100_000
EVAL_SEED_BASE = 10**8
TEST_SEED_BASE = 2 * 10**8


def set_torch_threads(threads: int | str | None = "auto") -> None:
    """torch's intra-op thread count for training (process-wide: the training entry
    points call it, never the envs).  ``"auto"``: one thread, unless ``OMP_NUM_THREADS``
    says otherwise; ``k``: ``k`` threads; ``None``: torch as it is.

    Why one: the policies trained here are small MLPs on small batches, for which
    torch's second thread buys nothing, and with any other busy process on 2 cores it
    made PPO on 8 cars 3.5x slower (``benchmarks/bench_threads.py``)."""
    if threads == "auto":
        threads = None if "OMP_NUM_THREADS" in os.environ else 1
    elif threads is not None:
        threads = check_integer("", "torch threads", threads, 1)
    if threads is not None:
        import torch  # (stable-baselines3's own dependency)
        torch.set_num_threads(threads)


def _timed_vec_env():
    """A VecEnv wrapper that adds up the wall time spent stepping the env."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class Timed(VecEnvWrapper):
        def __init__(self, venv):
            super().__init__(venv)
            self.env_seconds = 0.0

        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            t = time.perf_counter()
            out = self.venv.step_wait()
            self.env_seconds += time.perf_counter() - t
            return out
    return Timed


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
        return runs.config_digest(self.config)


def plan_run(env_id: str, algo: str, timesteps: int | None = None, seed: int = 0,
             n_envs: int | None = None, hyperparams: str | None = None,
             env_kwargs: dict | None = None, overrides: dict | None = None) -> RunPlan:
    """Resolve and check a run's configuration (the YAML block, the overrides, the
    counts, the env id and its keywords): every error here comes before any file or
    directory is made."""
    import gymnasium as gym

    import suspension_env  # noqa: F401  (registers the env ids)
    seed = check_integer("", "seed", seed, 0)
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {list(ALGOS)}")
    if env_id not in gym.registry:
        ours = sorted(k for k in gym.registry if k.startswith(("Quarter", "Half", "Full")))
        raise ValueError(f"unknown env id {env_id!r}; the suspension envs are {ours}")
    hp = load_hyperparams(algo, env_id, hyperparams)
    if overrides:
        if not isinstance(overrides, dict):
            raise ValueError(f"overrides must be a dict of hyperparameters, got {overrides!r}")
        hp.update(overrides)
    _, settings = sb3_keywords(hp)  # (checks every value it reads)
    n_envs = settings["n_envs"] if n_envs is None else count("n_envs", n_envs)
    if timesteps is None:
        timesteps = settings["n_timesteps"]
    else:
        timesteps = check_integer("", "timesteps", timesteps, 1)
    hp = {**hp, "n_envs": n_envs, "n_timesteps": int(timesteps)}
    try:
        json.dumps(hp, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ValueError(f"hyperparameters must be plain literals (JSON): {e}") from None
    env_kwargs = dict(env_kwargs or {})
    try:  # (unknown or bad env keywords raise here, before any file is made)
        gym.make(env_id, **env_kwargs).close()
    except TypeError as e:
        raise ValueError(f"env_kwargs {env_kwargs}: {e}") from None
    return RunPlan(env_id, algo, seed, int(timesteps), n_envs, hp, env_kwargs)


def train(env_id: str = "HalfCarMR-v0", algo: str = "ppo", timesteps: int | None = None,
          seed: int = 0, out: str = "runs/default", n_envs: int | None = None,
          hyperparams: str | None = None, env_kwargs: dict | None = None,
          overrides: dict | None = None,
          eval_freq: int = 50_000, eval_episodes: int = 8, checkpoint_freq: int = 100_000,
          resume: bool = False, force: bool = False, progress_bar: bool = True,
          tensorboard: bool = True, verbose: int = 0, command: str | None = None,
          after_eval: Callable[[int, float], None] | None = None, name: str | None = None,
          export_sb3: bool = False) -> dict:
    """Train ``algo`` on ``env_id`` into the run directory ``out``; returns the run
    record (also ``out/run.json``).

    ``hyperparams`` is a YAML file in rl-zoo's format (default
    ``agents/hyperparams/<algo>.yml``); ``overrides`` replaces keys of its block (the zoo's
    ``--hyperparams key:value``); ``env_kwargs`` go to every car (training and evaluation).
    ``command``: the command line recorded in ``run.json`` (default: this process's).
    ``after_eval(steps, mean_return)`` is called after each evaluation (Ray Tune reports
    through it, ``agents.tuning``).  ``name``: the agent's label in tables (default: its
    directory's path).  ``export_sb3``: also write Stable-Baselines3's own
    ``model.zip`` and ``vecnormalize.pkl`` to ``out/sb3/`` (pickle-based; for users who
    load with SB3, never read here).

    One run per directory: ``out`` must be empty or missing, unless ``resume``
    (continue the same configuration from its newest whole checkpoint; a finished run is
    left as it is) or ``force`` (remove the run there first).  A second process training
    into ``out`` at the same time is refused (``runs.run_lock``).
    """
    plan = plan_run(env_id, algo, timesteps, seed, n_envs, hyperparams, env_kwargs,
                    overrides)
    eval_freq = count("eval_freq", eval_freq)
    eval_episodes = count("eval_episodes", eval_episodes)
    checkpoint_freq = count("checkpoint_freq", checkpoint_freq)
    if resume and force:
        raise ValueError("resume and force contradict each other: --resume continues the "
                         "run in --out, --force replaces it")
    if resume and not os.path.isdir(out):
        raise FileNotFoundError(f"--resume: {out} does not exist (no checkpoint to resume)")
    runs.check_writable(out)
    with runs.run_lock(out):
        checkpoint = None
        if force:
            runs.refuse_legacy(out)
            runs.clear(out)
        else:
            found = runs.state(out, plan.digest)
            if found.kind == "finished" and resume:
                print(f"{out}: the run is finished ({found.record.get('timesteps')} steps); "
                      "--resume does nothing")
                return found.record
            if found.record is not None:
                raise runs.RunDirectoryError(
                    f"{out} holds a finished run"
                    + ("" if found.kind == "finished" else " of another configuration "
                       f"(config digest {found.record.get('config_digest')}, this one's "
                       f"{plan.digest})")
                    + ": one run per directory; choose another --out, or --force to "
                    "replace it")
            if resume:
                for reason in found.skipped:
                    print(f"--resume: skipping {reason}", file=sys.stderr)
                checkpoint = found.checkpoint
                if checkpoint is None:
                    raise FileNotFoundError(f"--resume: no whole checkpoint under "
                                            f"{out}/{runs.CHECKPOINT_DIR}")
                if found.kind == "other":
                    raise runs.RunDirectoryError(
                        f"--resume: {checkpoint.path} was written by another configuration "
                        f"(digest {checkpoint.meta.get('config_digest')}, this one's "
                        f"{plan.digest}); resume it with its own settings (run.json's "
                        "command), or --force to start this configuration afresh")
            elif found.kind != "empty":
                raise runs.RunDirectoryError(
                    f"{out} is not empty ({', '.join(runs.used_entries(out))}): one run per "
                    "directory; --resume continues the run there, --force replaces it, or "
                    "choose another --out")
        return _train(plan, out, checkpoint, eval_freq, eval_episodes, checkpoint_freq,
                      progress_bar, tensorboard, verbose, command, after_eval, name,
                      export_sb3)


#: what a sweep does with a run directory holding another configuration's run
ON_MISMATCH = ("retrain", "refuse")


def run_or_resume(job: dict, on_mismatch: str = "retrain",
                  on_start: Callable[[str], None] | None = None) -> dict:
    """Make sure the run ``job`` describes (``train``'s keywords, ``out`` included) is
    finished in its directory, whatever an earlier attempt left there: the run of this
    configuration, finished, is read, not trained; its newest whole checkpoint is
    resumed; an attempt killed before its first checkpoint is cleared and started
    afresh; another configuration's run is retrained (``on_mismatch="retrain"``) or
    refused (``"refuse"``).  ``on_start(out)`` is called before training (the cluster
    records its attempt).  A sweep's, a search's and a Tune trial's unit of work."""
    from .policy import read_run
    if on_mismatch not in ON_MISMATCH:
        raise ValueError(f"on_mismatch must be one of {ON_MISMATCH}, got {on_mismatch!r}")
    out = job["out"]
    plan = plan_run(job["env_id"], job["algo"], job.get("timesteps"), job.get("seed", 0),
                    job.get("n_envs"), job.get("hyperparams"), job.get("env_kwargs"),
                    job.get("overrides"))
    found = runs.state(out, plan.digest).kind
    if found == "finished":
        return read_run(out)
    if found == "other" and on_mismatch == "refuse":
        raise runs.RunDirectoryError(f"{out} holds a run of another configuration than "
                                     f"this one (digest {plan.digest}); refused")
    if found in ("other", "partial"):  # (cleared before on_start records the attempt)
        with runs.run_lock(out):
            runs.clear(out)
    if on_start is not None:
        on_start(out)
    return train(**job, resume=found == "resumable")


def _train(plan: RunPlan, out: str, checkpoint: runs.Checkpoint | None, eval_freq: int,
           eval_episodes: int, checkpoint_freq: int, progress_bar: bool, tensorboard: bool,
           verbose: int, command: str | None, after_eval, name: str | None,
           export_sb3: bool) -> dict:
    """The training itself, in a run directory ``train`` has locked and checked."""
    import numpy as np
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.save_util import recursive_getattr
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from suspension_env.envs.sb3 import SB3VecEnv

    kw, settings = sb3_keywords(plan.hyperparams)
    n_envs, seed = plan.n_envs, plan.seed
    set_torch_threads("auto")
    Timed = _timed_vec_env()
    # VecMonitor: episode returns and lengths for the logs and the evaluation callback
    timed = Timed(SB3VecEnv(plan.env_id, n_envs, **plan.env_kwargs))
    venv = VecMonitor(timed)
    venv.seed(seed * SEED_SPACING)
    # (wrapped like the training env: SB3 syncs VecNormalize along parallel wrapper chains)
    eval_env = VecMonitor(Timed(SB3VecEnv(plan.env_id, min(eval_episodes, 8),
                                          **plan.env_kwargs)))
    eval_env.seed(EVAL_SEED_BASE + seed * SEED_SPACING)
    norm = settings["normalize"]
    if norm is not None:
        gamma = kw.get("gamma", 0.99)
        venv = VecNormalize(venv, gamma=gamma, **norm)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False, gamma=gamma,
                                **{k: v for k, v in norm.items() if k != "norm_reward"})
    cls = algo_class(plan.algo)
    if settings["action_noise"] is not None:
        kind, std = settings["action_noise"]
        if kind != "normal":
            raise ValueError(f"noise_type {kind!r} is not supported (only 'normal')")
        n = venv.action_space.shape[0]
        kw["action_noise"] = NormalActionNoise(np.zeros(n), float(std) * np.ones(n))
    tb = os.path.join(out, runs.TENSORBOARD_DIR) if tensorboard else None
    model = cls(settings["policy"], venv, seed=seed, device="cpu", verbose=verbose,
                tensorboard_log=tb, **kw)
    variable_names = model._get_torch_save_params()[1]
    done_steps, wall_before = 0, 0.0
    if checkpoint is not None:  # (tensors only: weights_only loads, runs.read_checkpoint)
        model.set_parameters(checkpoint.parameters, exact_match=True, device="cpu")
        for var in variable_names:
            recursive_getattr(model, var).data.copy_(checkpoint.variables[var])
        model.num_timesteps = done_steps = checkpoint.steps
        model._n_updates = int(checkpoint.meta.get("n_updates", 0))
        wall_before = float(checkpoint.meta.get("wall_seconds", 0.0))
        if isinstance(venv, VecNormalize):
            runs.restore_vecnormalize(venv, checkpoint.normalize)

    def normalize_state():
        return runs.vecnormalize_state(venv) if isinstance(venv, VecNormalize) else None

    def save_model(folder: str) -> None:
        runs.save_weights(model.policy, os.path.join(folder, runs.WEIGHTS_FILE))
        state = normalize_state()
        if state is not None:
            runs.atomic_json(os.path.join(folder, runs.NORMALIZE_FILE), state)

    eval_dir = os.path.join(out, runs.EVAL_DIR)
    eval_file = os.path.join(eval_dir, runs.EVAL_FILE)
    eval_tmp = os.path.join(eval_dir, ".evaluations.tmp")  # (np.savez adds ".npz")
    best_dir = os.path.join(out, runs.BEST_DIR)
    evaluator = EvalCallback(eval_env, n_eval_episodes=eval_episodes,
                             eval_freq=max(eval_freq // n_envs, 1), log_path=eval_dir,
                             deterministic=True, verbose=0)
    evaluator.log_path = eval_tmp  # written whole, then moved into place (AfterEval)
    if checkpoint is not None:
        _restore_evaluations(evaluator, eval_file, checkpoint, best_dir)
    t0 = time.perf_counter()

    class SaveBest(BaseCallback):
        """The new best model: written whole into ``best.new/``, then swapped in."""

        def _on_step(self):
            new = best_dir + ".new"
            if os.path.isdir(new):
                shutil.rmtree(new)
            save_model(new)
            runs.atomic_json(os.path.join(new, runs.BEST_FILE),
                             {"steps": int(self.num_timesteps),
                              "mean_reward": float(evaluator.best_mean_reward)})
            runs.replace_dir(new, best_dir)
            return True

    class AfterEval(BaseCallback):
        def _on_step(self):
            os.replace(eval_tmp + ".npz", eval_file)
            if after_eval is not None:
                after_eval(self.num_timesteps, float(evaluator.last_mean_reward))
            return True

    class SaveCheckpoint(BaseCallback):
        """Every ``checkpoint_freq`` steps: one zip, written atomically
        (``runs.write_checkpoint``), with what a resume needs to go on."""

        def __init__(self, every: int):
            super().__init__()
            self.every = every

        def _on_step(self):
            if self.n_calls % self.every == 0:
                best = evaluator.best_mean_reward
                meta = {"format": runs.FORMAT, "steps": int(self.num_timesteps),
                        "config_digest": plan.digest, "n_updates": int(model._n_updates),
                        "wall_seconds": wall_before + time.perf_counter() - t0,
                        "best_mean_reward": float(best) if np.isfinite(best) else None,
                        "evaluations": len(evaluator.evaluations_timesteps)}
                runs.write_checkpoint(
                    runs.checkpoint_path(out, self.num_timesteps), meta,
                    model.get_parameters(),
                    {v: recursive_getattr(model, v).detach() for v in variable_names},
                    normalize_state())
            return True

    evaluator.callback_on_new_best = SaveBest()
    evaluator.callback_on_new_best.parent = evaluator
    evaluator.callback = AfterEval()
    evaluator.callback.parent = evaluator
    callbacks = [evaluator, SaveCheckpoint(max(checkpoint_freq // n_envs, 1))]
    remaining = max(plan.timesteps - done_steps, 0)
    model.learn(remaining, callback=CallbackList(callbacks), progress_bar=progress_bar,
                reset_num_timesteps=checkpoint is None, tb_log_name=plan.algo)
    segment = time.perf_counter() - t0
    save_model(out)
    if export_sb3:
        export_sb3_files(model, venv if isinstance(venv, VecNormalize) else None,
                         os.path.join(out, runs.SB3_EXPORT_DIR))
    import stable_baselines3
    import torch
    run = {"format": runs.FORMAT, "name": name, "env_id": plan.env_id, "algo": plan.algo,
           "seed": seed, "timesteps": int(model.num_timesteps),
           "timesteps_requested": plan.timesteps, "n_envs": n_envs,
           "env_kwargs": plan.env_kwargs, "hyperparams": plan.hyperparams,
           "config": plan.config, "config_digest": plan.digest,
           "wall_seconds": round(wall_before + segment, 2),
           "env_share": round(timed.env_seconds / segment, 3) if segment > 0 else None,
           "resumed_from": done_steps or None,
           "command": command or " ".join(shlex.quote(a) for a in
                                          [os.path.basename(sys.argv[0])] + sys.argv[1:]),
           "train_seeds": [seed * SEED_SPACING, seed * SEED_SPACING + n_envs - 1],
           "eval_seed_base": EVAL_SEED_BASE + seed * SEED_SPACING,
           "software": {"stable_baselines3": stable_baselines3.__version__,
                        "torch": torch.__version__}}
    if name is None:
        del run["name"]
    runs.atomic_json(os.path.join(out, runs.RUN_FILE), run)  # (last: the run is finished)
    venv.close()
    eval_env.close()
    return run


def _restore_evaluations(evaluator, eval_file: str, checkpoint: runs.Checkpoint,
                         best_dir: str) -> None:
    """A resume keeps the evaluation history up to the checkpoint (the branch the run
    continues) and the best-model selection: the threshold is the best mean return when
    the checkpoint was written, or that of ``best/`` if an evaluation after the
    checkpoint (on a branch a crash cut off) saved it, so ``best/`` stays the best of
    every evaluation this run made (``best/best.json`` names its steps)."""
    import numpy as np
    if os.path.exists(eval_file):
        with np.load(eval_file, allow_pickle=False) as data:
            keep = data["timesteps"] <= checkpoint.steps
            evaluator.evaluations_timesteps = [int(t) for t in data["timesteps"][keep]]
            evaluator.evaluations_results = [list(r) for r in data["results"][keep]]
            evaluator.evaluations_length = [list(r) for r in data["ep_lengths"][keep]]
        runs.atomic_write(eval_file, lambda f: np.savez(
            f, timesteps=evaluator.evaluations_timesteps,
            results=evaluator.evaluations_results, ep_lengths=evaluator.evaluations_length))
    best = checkpoint.meta.get("best_mean_reward")
    thresholds = [best] if best is not None else []
    best_file = os.path.join(best_dir, runs.BEST_FILE)
    if os.path.exists(best_file):
        saved = runs.read_json(best_file)
        if saved["steps"] > checkpoint.steps:
            thresholds.append(float(saved["mean_reward"]))
    if thresholds:
        evaluator.best_mean_reward = max(thresholds)


def export_sb3_files(model, normalizer, folder: str) -> None:
    """Stable-Baselines3's own files (``model.zip``, ``vecnormalize.pkl``) in ``folder``,
    for users who load agents with SB3 (``PPO.load``): an explicit export, never read by
    this package (both unpickle when loaded)."""
    import pickle
    runs.atomic_write(os.path.join(folder, "model.zip"), model.save)
    if normalizer is not None:
        runs.atomic_write(os.path.join(folder, "vecnormalize.pkl"),
                          lambda f: pickle.dump(normalizer, f))


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="train.py", description="Train a Stable-Baselines3 agent on a suspension env. "
        "With no arguments: PPO on HalfCarMR-v0 for a few minutes, then a table against "
        "passive, skyhook, the clipped LQR and the LQG at the 8 corner plants (class C, "
        "20 m/s).")
    ap.add_argument("--env", nargs="+", default=["HalfCarMR-v0"],
                    help="env id (default HalfCarMR-v0); several with --ray")
    ap.add_argument("--algo", nargs="+", default=["ppo"], choices=ALGOS,
                    help="algorithm (default ppo); several with --ray")
    ap.add_argument("--timesteps", type=int, default=None,
                    help="training steps (default: the YAML's n_timesteps; the no-argument "
                    "job uses QUICK_TIMESTEPS)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None, help="run directory (default runs/<env>-<algo>-"
                    "s<seed>)")
    ap.add_argument("--n-envs", type=int, default=None, help="cars in the vector env")
    ap.add_argument("-conf", "--conf-file", default=None, help="a hyperparameter YAML file in "
                    "rl-zoo's format (default agents/hyperparams/<algo>.yml)")
    ap.add_argument("-params", "--hyperparams", nargs="+", default=[], metavar="KEY:VALUE",
                    help="override hyperparameters of the YAML block, as rl-zoo's "
                    "(e.g. learning_rate:1e-4 n_envs:16 policy_kwargs:\"dict(log_std_init=-2)\")")
    ap.add_argument("--env-kwargs", nargs="+", default=[], metavar="KEY:VALUE",
                    help="env keywords for every car (e.g. preview:10 "
                    "reward_weights:\"{'pitch': 1.0}\"), recorded with the agent")
    ap.add_argument("--eval-freq", type=int, default=50_000)
    ap.add_argument("--eval-episodes", type=int, default=8)
    ap.add_argument("--checkpoint-freq", type=int, default=100_000)
    ap.add_argument("--resume", action="store_true",
                    help="continue the run in --out from its newest whole checkpoint (the "
                    "same configuration only; a finished run is left as it is)")
    ap.add_argument("--force", action="store_true",
                    help="replace the run in --out (one run per directory: without --resume "
                    "or --force, a non-empty --out is refused)")
    ap.add_argument("--name", default=None,
                    help="the agent's label in tables (recorded in run.json; default: the "
                    "run directory's path)")
    ap.add_argument("--export-sb3", action="store_true",
                    help="also write Stable-Baselines3's own model.zip and vecnormalize.pkl "
                    "to <out>/sb3/ (pickle-based, for PPO.load and friends; this package "
                    "never reads them)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--select", action="store_true",
                    help="score the final and the best model on the validation episodes "
                    "(agents.search.validate) and record the better one as the run's "
                    "selected model, which load_policy loads")
    ap.add_argument("--no-eval-table", action="store_true",
                    help="skip the closing table against the baselines")
    ray = ap.add_argument_group("Ray (the 'cluster' extra; docs/cluster.md)")
    ray.add_argument("--ray", action="store_true",
                     help="run every (env, algo, seed) of --env, --algo and --seeds as a Ray "
                     "task, each into <out>/<env>-<algo>-s<seed>, on a local Ray (127.0.0.1 "
                     "only) unless --address or RAY_ADDRESS names a cluster; then a table "
                     "of the final evaluations over seeds")
    ray.add_argument("--seeds", nargs="+", type=int, default=None,
                     help="with --ray: the seeds (default: --seed)")
    ray.add_argument("--address", default=None, help="with --ray: the cluster's address "
                     "(default $RAY_ADDRESS, else a local Ray)")
    ray.add_argument("--cpus-per-trial", type=int, default=1)
    ray.add_argument("--on-mismatch", choices=ON_MISMATCH, default="retrain",
                     help="with --ray: a run directory holding a run of another "
                     "configuration (its digest differs) is retrained (default) or refused")
    ray.add_argument("--max-retries", type=int, default=3,
                     help="with --ray: retries of a trial whose worker dies or which "
                     "raises; a retry resumes from the trial's last checkpoint")
    return ap


def key_values(items, option: str) -> dict:
    """``["a:1", "b:'x'", "c:dict(d=2)"]`` as ``{"a": 1, "b": "x", "c": "dict(d=2)"}``: the
    values are Python literals; anything else (``dict(...)`` strings for ``policy_kwargs``,
    bare words) stays a string, as rl-zoo's ``StoreDict`` would pass it on."""
    import ast
    out = {}
    for item in items:
        key, sep, value = item.partition(":")
        if not sep or not key.isidentifier():
            raise ValueError(f"{option}: {item!r} is not KEY:VALUE")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out


#: the no-argument job: PPO on HalfCarMR-v0 for this many steps (about 3 minutes on 2
#: cores), with the pretrained HalfCarMR-v0 agents' reward weights (docs/agents.md)
QUICK_TIMESTEPS = 2_000_000
QUICK_ENV_KWARGS = {"reward_weights": {"pitch": 0.25}}


#: the closing table's baselines: the issue's passive and skyhook, and the clipped LQR and
#: the LQG, the strongest (those that do not apply to an env are left out)
TABLE_BASELINES = ("passive", "skyhook", "lqr", "lqg")


def ray_main(args) -> list[dict]:
    """``train.py --ray``: the sweep (``agents.cluster.sweep``) and its summary."""
    from .cluster import summary, summary_markdown, sweep
    out = args.out or "runs"
    seeds = args.seeds if args.seeds is not None else [args.seed]
    train_kwargs = {"eval_freq": args.eval_freq, "eval_episodes": args.eval_episodes,
                    "checkpoint_freq": args.checkpoint_freq}
    if args.n_envs is not None:
        train_kwargs["n_envs"] = args.n_envs
    records = sweep(args.env, args.algo, seeds, out, args.timesteps, args.conf_file,
                    key_values(args.hyperparams, "--hyperparams"),
                    key_values(args.env_kwargs, "--env-kwargs"),
                    cpus_per_trial=args.cpus_per_trial, max_retries=args.max_retries,
                    address=args.address, train_kwargs=train_kwargs,
                    on_mismatch=args.on_mismatch)
    print(summary_markdown(summary(records, out)))
    return records


def main(argv=None) -> dict:
    args = parser().parse_args(argv)
    if args.ray:
        return ray_main(args)
    ray_only = [f"--{k.replace('_', '-')}" for k in ("seeds", "address")
                if getattr(args, k) is not None]
    if len(args.env) > 1 or len(args.algo) > 1 or ray_only:
        raise SystemExit("train.py: several --env or --algo values, --seeds and --address "
                         "need --ray")
    args.env, args.algo = args.env[0], args.algo[0]
    quick = (argv is None and len(sys.argv) == 1) or argv == []
    timesteps = args.timesteps if args.timesteps is not None else (
        QUICK_TIMESTEPS if quick else None)
    from .cluster import run_dir
    out = args.out or run_dir("runs", args.env, args.algo, args.seed)
    env_kwargs = QUICK_ENV_KWARGS if quick else key_values(args.env_kwargs, "--env-kwargs")
    if quick:
        print(f"the main job: {args.algo} on {args.env} for {timesteps} steps with env "
              f"keywords {env_kwargs}, then a table at the corner plants")
    run = train(args.env, args.algo, timesteps, args.seed, out, args.n_envs,
                args.conf_file, env_kwargs=env_kwargs,
                overrides=key_values(args.hyperparams, "--hyperparams"),
                eval_freq=args.eval_freq, eval_episodes=args.eval_episodes,
                checkpoint_freq=args.checkpoint_freq, resume=args.resume, force=args.force,
                progress_bar=not args.no_progress, name=args.name,
                export_sb3=args.export_sb3)
    print(f"{args.algo} on {args.env}: {run['timesteps']} steps trained in "
          f"{run['wall_seconds']:.0f} s ({100 * (run['env_share'] or 0):.0f} % in the env); "
          f"the run is in {out}")
    if args.select:
        from .search import validate
        chosen = validate(out)
        print(f"selected the {chosen['selected']} model on validation seeds "
              f"(a_w {chosen['a_w']:.3f} m/s^2 over the corners)")
    if not args.no_eval_table:
        from .evaluation import corner_table
        print(corner_table(out, TABLE_BASELINES))
    return run


__all__ = ["EVAL_SEED_BASE", "ON_MISMATCH", "QUICK_ENV_KWARGS", "QUICK_TIMESTEPS",
           "SEED_SPACING", "TABLE_BASELINES", "TEST_SEED_BASE", "RunPlan", "algo_class",
           "export_sb3_files", "key_values", "main", "parser", "plan_run", "ray_main",
           "run_or_resume", "train"]
