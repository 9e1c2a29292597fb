"""Train a Stable-Baselines3 agent on one of the envs: :func:`train` (one run into a
fresh directory, or resumed) and :func:`run_or_resume` (make sure a run is finished,
whatever an earlier attempt left: the unit of work of ``train.py --resume``, the Ray
sweep, the search and the Tune search).

The agent collects on the batched vector env (``SB3VecEnv``, ``n_envs`` cars), wrapped
in ``VecNormalize`` when the hyperparameters say ``normalize`` (its statistics are saved
with the model), evaluated every ``eval_freq`` steps on held-out seeds
(``EvalCallback``; the best model and its statistics go to ``best/``), checkpointed
every ``checkpoint_freq`` steps, with TensorBoard logs (SB3's scalars, and the
episodes' physical metrics: ``agents.episode_logging``) and a progress bar, on the CPU.
Its cars' seeds are ``agents.seeds.train_seed`` and ``eval_seed``.
"""

from __future__ import annotations

import os
import shlex
import shutil
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

from suspension_env.validation import check_integer

from . import runs
from .config import algo_class, sb3_keywords
from .policy import read_run
from .runs import ON_MISMATCH, RunPlan, RunSpec
from .seeds import eval_seed, train_seed

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecNormalize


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


#: what a training is told after each evaluation: ``(steps, mean return)``
AfterEval = Callable[[int, float], None]


def train(env_id: str = "HalfCarMR-v0", algo: str = "ppo", timesteps: int | None = None,
          seed: int = 0, out: str = "runs/default", n_envs: int | None = None,
          hyperparams: str | None = None, env_kwargs: dict | None = None,
          overrides: dict | None = None,
          eval_freq: int = 50_000, eval_episodes: int = 8, checkpoint_freq: int = 100_000,
          resume: bool = False, force: bool = False, progress_bar: bool = True,
          tensorboard: bool = True, verbose: int = 0, command: str | None = None,
          after_eval: AfterEval | None = None, name: str | None = None,
          export_sb3: bool = False) -> dict:
    """Train ``algo`` on ``env_id`` into the run directory ``out``; returns the run
    record (also ``out/run.json``).  The keywords that say what is trained are the
    fields of ``agents.runs.RunSpec``.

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
    (:func:`run_or_resume` with another configuration's run refused: a finished run is
    left as it is, an unfinished one continues from its newest whole checkpoint) or
    ``force`` (remove the run there first).  A second process training into ``out`` at
    the same time is refused (``runs.run_lock``).
    """
    spec = RunSpec(env_id, algo, out, seed, timesteps, n_envs, hyperparams,
                   dict(overrides or {}), dict(env_kwargs or {}), eval_freq, eval_episodes,
                   checkpoint_freq, tensorboard, name, export_sb3)
    if resume and force:
        raise ValueError("resume and force contradict each other: --resume continues the "
                         "run in --out, --force replaces it")
    if resume:
        if not os.path.isdir(out):
            raise FileNotFoundError(f"--resume: {out} does not exist (no checkpoint to "
                                    "resume)")
        return run_or_resume(spec, "refuse", progress_bar=progress_bar, verbose=verbose,
                             command=command, after_eval=after_eval)
    plan = spec.plan()
    runs.check_writable(out)
    with runs.run_lock(out):
        if force:
            runs.refuse_legacy(out)
            runs.clear(out)
        else:
            found = runs.state(out, plan.digest)
            if found.record is not None:
                raise runs.RunDirectoryError(
                    f"{out} holds a finished run"
                    + ("" if found.kind == "finished" else " of another configuration "
                       f"(config digest {found.record.get('config_digest')}, this one's "
                       f"{plan.digest})")
                    + ": one run per directory; choose another --out, --resume to keep "
                    "it, or --force to replace it")
            if found.kind != "empty":
                raise runs.RunDirectoryError(
                    f"{out} is not empty ({', '.join(runs.used_entries(out))}): one run per "
                    "directory; --resume continues the run there, --force replaces it, or "
                    "choose another --out")
        return _train(plan, spec, None, progress_bar, verbose, command, after_eval)


def run_or_resume(spec: RunSpec, on_mismatch: str = "retrain", *,
                  on_start: Callable[[str], None] | None = None, progress_bar: bool = False,
                  verbose: int = 0, command: str | None = None,
                  after_eval: AfterEval | None = None) -> dict:
    """Make sure the run ``spec`` describes is finished in its directory, whatever an
    earlier attempt left there; returns its record.  The run of this configuration,
    finished, is read, not trained; an unfinished one is resumed from its newest whole
    checkpoint (a damaged newer one is passed over, and said so); an attempt killed
    before its first checkpoint is cleared and started afresh; another configuration's
    run is retrained (``on_mismatch="retrain"``) or refused (``"refuse"``).
    ``on_start(out)`` is called before training (the Ray sweep records its attempt).
    ``command``: the command line in ``run.json`` (default ``spec.command()``, the
    ``train.py`` command of the same run)."""
    if on_mismatch not in ON_MISMATCH:
        raise ValueError(f"on_mismatch must be one of {ON_MISMATCH}, got {on_mismatch!r}")
    plan = spec.plan()
    out = spec.out
    runs.check_writable(out)
    with runs.run_lock(out):
        found = runs.state(out, plan.digest)
        if found.kind == "finished":
            print(f"{out}: the run is finished ({found.record.get('timesteps')} steps); "
                  "nothing to train")
            return read_run(out)
        for reason in found.skipped:
            print(f"{out}: resuming past {reason}", file=sys.stderr)
        if found.kind == "other":
            if on_mismatch == "refuse":
                what = ("a finished run" if found.record is not None else
                        f"checkpoint {found.checkpoint.path}")
                digest = (found.record or found.checkpoint.meta).get("config_digest")
                raise runs.RunDirectoryError(
                    f"{out} holds {what} of another configuration (digest {digest}, this "
                    f"one's {plan.digest}): resume it with its own settings (run.json's or "
                    "the checkpoint's command), or --force to start this configuration "
                    "afresh")
            runs.clear(out)
        elif found.kind == "partial":
            print(f"{out}: no whole checkpoint to resume from; starting afresh",
                  file=sys.stderr)
            runs.clear(out)
        checkpoint = found.checkpoint if found.kind == "resumable" else None
        if on_start is not None:
            on_start(out)
        return _train(plan, spec, checkpoint, progress_bar, verbose,
                      command or spec.command(), after_eval)


def _train(plan: RunPlan, spec: RunSpec, checkpoint: runs.Checkpoint | None,
           progress_bar: bool, verbose: int, command: str | None,
           after_eval: AfterEval | None) -> dict:
    """The training itself, in a run directory ``train`` or ``run_or_resume`` has locked
    and checked."""
    out, eval_freq, eval_episodes = spec.out, spec.eval_freq, spec.eval_episodes
    checkpoint_freq, name = spec.checkpoint_freq, spec.name
    import numpy as np
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.save_util import recursive_getattr
    from stable_baselines3.common.vec_env import VecNormalize

    from suspension_env.envs.sb3 import SB3VecEnv

    from .episode_logging import EpisodeMetricsCallback, MetricsEvalCallback

    kw, settings = sb3_keywords(plan.hyperparams)
    n_envs, seed = plan.n_envs, plan.seed
    set_torch_threads("auto")
    Timed = _timed_vec_env()
    # (no VecMonitor: the adapter itself reports each episode's return and length as
    # SB3's Monitor does, for the logs and the evaluation callback, and says so)
    venv = timed = Timed(SB3VecEnv(plan.env_id, n_envs, **plan.env_kwargs))
    venv.seed(train_seed(seed))
    # (wrapped like the training env: SB3 syncs VecNormalize along parallel wrapper chains)
    eval_env = Timed(SB3VecEnv(plan.env_id, min(eval_episodes, 8), **plan.env_kwargs))
    eval_env.seed(eval_seed(seed))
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
    tb = os.path.join(out, runs.TENSORBOARD_DIR) if spec.tensorboard else None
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
    # (the evaluations' and the training episodes' physical metrics go to TensorBoard
    # beside SB3's scalars: agents.episode_logging)
    evaluator = MetricsEvalCallback(eval_env, n_eval_episodes=eval_episodes,
                                    eval_freq=max(eval_freq // n_envs, 1),
                                    log_path=eval_dir, deterministic=True, verbose=0)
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
    callbacks = [evaluator, SaveCheckpoint(max(checkpoint_freq // n_envs, 1)),
                 EpisodeMetricsCallback()]
    remaining = max(plan.timesteps - done_steps, 0)
    model.learn(remaining, callback=CallbackList(callbacks), progress_bar=progress_bar,
                reset_num_timesteps=checkpoint is None, tb_log_name=plan.algo)
    segment = time.perf_counter() - t0
    save_model(out)
    if spec.export_sb3:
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
           "train_seeds": [train_seed(seed), train_seed(seed, n_envs - 1)],
           "eval_seed_base": eval_seed(seed),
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


def export_sb3_files(model: BaseAlgorithm, normalizer: VecNormalize | None,
                     folder: str) -> None:
    """Stable-Baselines3's own files (``model.zip``, ``vecnormalize.pkl``) in ``folder``,
    for users who load agents with SB3 (``PPO.load``): an explicit export, never read by
    this package (both unpickle when loaded)."""
    import pickle
    runs.atomic_write(os.path.join(folder, "model.zip"), model.save)
    if normalizer is not None:
        runs.atomic_write(os.path.join(folder, "vecnormalize.pkl"),
                          lambda f: pickle.dump(normalizer, f))


__all__ = ["AfterEval", "export_sb3_files", "run_or_resume", "set_torch_threads", "train"]
