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
import sys
import time

from .config import ALGOS, load_hyperparams, sb3_keywords
from .policy import MODEL_FILE, NORMALIZE_FILE, RUN_FILE

SEED_SPACING = 100_000
EVAL_SEED_BASE = 10**8
TEST_SEED_BASE = 2 * 10**8


def algo_class(algo: str):
    import stable_baselines3 as sb3
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; available: {list(ALGOS)}")
    if algo == "ppo_lstm":
        from sb3_contrib import RecurrentPPO
        return RecurrentPPO
    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]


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


def checkpoints(out) -> list[tuple[int, str]]:
    """``(steps, model path)`` of the run's whole checkpoints, newest first.  A model file
    that is not a whole zip (a process killed while saving it) is left out."""
    import zipfile
    ckpt = os.path.join(out, "checkpoints")
    if not os.path.isdir(ckpt):
        return []
    found = []
    for f in os.listdir(ckpt):
        if f.startswith("rl_model_") and f.endswith("_steps.zip"):
            path = os.path.join(ckpt, f)
            if zipfile.is_zipfile(path):
                found.append((int(f.rsplit("_", 2)[-2]), path))
    return sorted(found, reverse=True)


def last_checkpoint(out):
    """The newest whole checkpoint ``(steps, model path)``, or None."""
    found = checkpoints(out)
    return found[0] if found else None


def checkpoint_stats_file(model_path: str) -> str:
    """The VecNormalize statistics saved beside a checkpoint's model."""
    return model_path.replace("rl_model_", "rl_model_vecnormalize_").replace(".zip", ".pkl")


def train(env_id: str = "HalfCarMR-v0", algo: str = "ppo", timesteps: int | None = None,
          seed: int = 0, out: str = "runs/default", n_envs: int | None = None,
          hyperparams: str | None = None, env_kwargs: dict | None = None,
          overrides: dict | None = None,
          eval_freq: int = 50_000, eval_episodes: int = 8, checkpoint_freq: int = 100_000,
          resume: bool = False, progress_bar: bool = True, tensorboard: bool = True,
          verbose: int = 0, command: str | None = None, after_eval=None) -> dict:
    """Train ``algo`` on ``env_id`` and write the run to ``out``; returns the run record
    (also in ``out/run.json``).

    ``hyperparams`` is a YAML file in rl-zoo's format (default
    ``agents/hyperparams/<algo>.yml``); ``overrides`` replaces keys of its block (the zoo's
    ``--hyperparams key:value``); ``env_kwargs`` go to every car (training and evaluation).
    ``command``: the command line recorded in ``run.json`` (default: this process's).
    ``after_eval(steps, mean_return)`` is called after each evaluation (Ray Tune reports
    through it, ``agents.tuning``).
    """
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from suspension_env.envs.sb3 import SB3VecEnv

    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    hp = load_hyperparams(algo, env_id, hyperparams)
    if overrides:
        if not isinstance(overrides, dict):
            raise ValueError(f"overrides must be a dict of hyperparameters, got {overrides!r}")
        hp.update(overrides)
    kw, settings = sb3_keywords(hp)
    n_envs = n_envs or settings["n_envs"]
    timesteps = int(timesteps if timesteps is not None else settings["n_timesteps"])
    if timesteps < 1:
        raise ValueError(f"timesteps must be >= 1, got {timesteps!r}")
    env_kwargs = dict(env_kwargs or {})
    os.makedirs(out, exist_ok=True)
    Timed = _timed_vec_env()
    # VecMonitor: episode returns and lengths for the logs and the evaluation callback
    timed = Timed(SB3VecEnv(env_id, n_envs, **env_kwargs))
    venv = VecMonitor(timed)
    venv.seed(seed * SEED_SPACING)
    # (wrapped like the training env: SB3 syncs VecNormalize along parallel wrapper chains)
    eval_env = VecMonitor(Timed(SB3VecEnv(env_id, min(eval_episodes, 8), **env_kwargs)))
    eval_env.seed(EVAL_SEED_BASE + seed * SEED_SPACING)
    norm = settings["normalize"]
    if norm is not None:
        gamma = kw.get("gamma", 0.99)
        venv = VecNormalize(venv, gamma=gamma, **norm)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False, gamma=gamma,
                                **{k: v for k, v in norm.items() if k != "norm_reward"})
    cls = algo_class(algo)
    if settings["action_noise"] is not None:
        import numpy as np
        kind, std = settings["action_noise"]
        if kind != "normal":
            raise ValueError(f"noise_type {kind!r} is not supported (only 'normal')")
        n = venv.action_space.shape[0]
        kw["action_noise"] = NormalActionNoise(np.zeros(n), float(std) * np.ones(n))
    tb = os.path.join(out, "tb") if tensorboard else None
    done_steps = 0
    found = checkpoints(out) if resume else []
    if resume and not found:
        raise FileNotFoundError(f"--resume: no checkpoint under {out}/checkpoints")
    if found:
        if norm is not None:  # the newest checkpoint whose statistics were saved whole
            import pickle
            for candidate in found:
                try:
                    venv = VecNormalize.load(checkpoint_stats_file(candidate[1]), venv.venv)
                except (FileNotFoundError, EOFError, pickle.UnpicklingError):
                    continue  # (killed between the model and its statistics)
                done_steps, path = candidate
                break
            else:
                raise FileNotFoundError(f"--resume: no checkpoint under {out}/checkpoints "
                                        "has its VecNormalize statistics")
        else:
            done_steps, path = found[0]
        model = cls.load(path, env=venv, device="cpu", tensorboard_log=tb)
    else:
        model = cls(settings["policy"], venv, seed=seed, device="cpu", verbose=verbose,
                    tensorboard_log=tb, **kw)

    class SaveNormOnBest(BaseCallback):
        def _on_step(self):
            if isinstance(venv, VecNormalize):
                venv.save(os.path.join(out, "best", NORMALIZE_FILE))
            return True

    class AfterEval(BaseCallback):
        def _on_step(self):
            after_eval(self.num_timesteps, float(self.parent.last_mean_reward))
            return True

    callbacks = [EvalCallback(eval_env, n_eval_episodes=eval_episodes,
                              eval_freq=max(eval_freq // n_envs, 1),
                              best_model_save_path=os.path.join(out, "best"),
                              log_path=os.path.join(out, "eval"), deterministic=True,
                              callback_on_new_best=SaveNormOnBest(),
                              callback_after_eval=AfterEval() if after_eval else None,
                              verbose=0),
                 CheckpointCallback(max(checkpoint_freq // n_envs, 1),
                                    os.path.join(out, "checkpoints"),
                                    save_vecnormalize=norm is not None)]
    t0 = time.perf_counter()
    remaining = max(timesteps - done_steps, 0)
    model.learn(remaining, callback=CallbackList(callbacks), progress_bar=progress_bar,
                reset_num_timesteps=not found, tb_log_name=algo)
    wall = time.perf_counter() - t0
    model.save(os.path.join(out, MODEL_FILE))
    if isinstance(venv, VecNormalize):
        venv.save(os.path.join(out, NORMALIZE_FILE))
    run = {"env_id": env_id, "algo": algo, "seed": seed, "timesteps": timesteps,
           "n_envs": n_envs, "env_kwargs": env_kwargs, "hyperparams": hp,
           "wall_seconds": round(wall, 2),
           "env_share": round(timed.env_seconds / wall, 3) if wall > 0 else None,
           "resumed_from": done_steps or None,
           "command": command or " ".join(shlex.quote(a) for a in
                                          [os.path.basename(sys.argv[0])] + sys.argv[1:]),
           "train_seeds": [seed * SEED_SPACING, seed * SEED_SPACING + n_envs - 1],
           "eval_seed_base": EVAL_SEED_BASE + seed * SEED_SPACING}
    with open(os.path.join(out, RUN_FILE), "w") as f:
        json.dump(run, f, indent=2, default=str)
    venv.close()
    eval_env.close()
    return run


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
    ap.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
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
    runs = sweep(args.env, args.algo, seeds, out, args.timesteps, args.conf_file,
                 key_values(args.hyperparams, "--hyperparams"),
                 key_values(args.env_kwargs, "--env-kwargs"),
                 cpus_per_trial=args.cpus_per_trial, max_retries=args.max_retries,
                 address=args.address, train_kwargs=train_kwargs)
    print(summary_markdown(summary(runs, out)))
    return runs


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
                checkpoint_freq=args.checkpoint_freq, resume=args.resume,
                progress_bar=not args.no_progress)
    print(f"trained {args.algo} on {args.env}: {run['timesteps']} steps in "
          f"{run['wall_seconds']:.0f} s ({100 * (run['env_share'] or 0):.0f} % in the env); "
          f"saved to {out}")
    if args.select:
        from .search import validate
        chosen = validate(out)
        print(f"selected the {chosen['selected']} model on validation seeds "
              f"(a_w {chosen['a_w']:.3f} m/s^2 over the corners)")
    if not args.no_eval_table:
        from .evaluation import corner_table
        print(corner_table(out, TABLE_BASELINES))
    return run


__all__ = ["EVAL_SEED_BASE", "QUICK_ENV_KWARGS", "QUICK_TIMESTEPS", "SEED_SPACING",
           "TABLE_BASELINES", "TEST_SEED_BASE", "algo_class", "checkpoint_stats_file",
           "checkpoints", "key_values", "last_checkpoint", "main", "parser", "ray_main",
           "train"]
