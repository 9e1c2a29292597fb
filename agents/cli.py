"""``train.py``'s command line: one run (``agents.training``), or a Ray sweep of runs
(``--ray``, ``agents.cluster``), then a table against the baselines at the corner
plants (``agents.tables.corner_table``)."""

from __future__ import annotations

import argparse
import ast
import sys
from collections.abc import Sequence
from dataclasses import replace

from .cluster import sweep, sweep_summary
from .config import ALGOS
from .episode_logging import write_text
from .protocol import validate
from .runs import ON_MISMATCH, RunSpec, run_dir
from .tables import corner_table, sweep_markdown
from .training import train


def parser() -> argparse.ArgumentParser:
    """``train.py``'s argument parser."""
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
    ap.add_argument("--seed", type=int, default=0, help="the training seed (default 0): "
                    "its cars' env seeds are agents.seeds.train_seed and eval_seed")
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
    ap.add_argument("--eval-freq", type=int, default=50_000,
                    help="training steps between evaluations (default 50000)")
    ap.add_argument("--eval-episodes", type=int, default=8,
                    help="episodes per evaluation (default 8)")
    ap.add_argument("--checkpoint-freq", type=int, default=100_000,
                    help="training steps between checkpoints (default 100000)")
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
    ap.add_argument("--no-tensorboard", action="store_true",
                    help="no TensorBoard logs (<out>/tb/)")
    ap.add_argument("--select", action="store_true",
                    help="score the final and the best model on the validation episodes "
                    "(agents.protocol.validate) and record the better one as the run's "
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
    ray.add_argument("--cpus-per-trial", type=int, default=1,
                     help="with --ray: CPUs (and torch threads) per run (default 1)")
    ray.add_argument("--on-mismatch", choices=ON_MISMATCH, default="retrain",
                     help="with --ray: a run directory holding a run of another "
                     "configuration (its digest differs) is retrained (default) or refused")
    ray.add_argument("--max-retries", type=int, default=3,
                     help="with --ray: retries of a trial whose worker dies or which "
                     "raises; a retry resumes from the trial's last checkpoint")
    return ap


def key_values(items: Sequence[str], option: str) -> dict:
    """``["a:1", "b:'x'", "c:dict(d=2)"]`` as ``{"a": 1, "b": "x", "c": "dict(d=2)"}``: the
    values are Python literals; anything else (``dict(...)`` strings for ``policy_kwargs``,
    bare words) stays a string, as rl-zoo's ``StoreDict`` would pass it on."""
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


#: the closing table's baselines: passive and skyhook, and the clipped LQR and the LQG,
#: the strongest (those that do not apply to an env are left out)
TABLE_BASELINES = ("passive", "skyhook", "lqr", "lqg")


def spec_from_args(args: argparse.Namespace, env_id: str, algo: str, seed: int,
                   out: str) -> RunSpec:
    """The run ``train.py``'s arguments describe (for one env id, algorithm and seed:
    ``--ray`` makes one per combination).  ``RunSpec.argv`` is its inverse."""
    return RunSpec(env_id, algo, out, seed, args.timesteps, args.n_envs, args.conf_file,
                   key_values(args.hyperparams, "--hyperparams"),
                   key_values(args.env_kwargs, "--env-kwargs"), args.eval_freq,
                   args.eval_episodes, args.checkpoint_freq, not args.no_tensorboard,
                   args.name, args.export_sb3)


def ray_main(args: argparse.Namespace) -> list[dict]:
    """``train.py --ray``: every (env, algo, seed) as a run of the sweep
    (``agents.cluster.sweep``), then the final evaluations over seeds."""
    if args.resume or args.force or args.name is not None:
        raise SystemExit("train.py --ray: --resume, --force and --name are for one run; a "
                         "sweep resumes its runs itself (--on-mismatch says what happens to "
                         "another configuration's run)")
    out = args.out or "runs"  # (the sweep hands the workers its paths absolute)
    seeds = args.seeds if args.seeds is not None else [args.seed]
    specs = [spec_from_args(args, e, a, s, run_dir(out, e, a, s))
             for e in args.env for a in args.algo for s in seeds]
    records = sweep(specs, cpus_per_trial=args.cpus_per_trial, max_retries=args.max_retries,
                    address=args.address, on_mismatch=args.on_mismatch)
    print(sweep_markdown(sweep_summary(specs)))
    return records


def main(argv: list[str] | None = None) -> dict | list[dict]:
    """``train.py``: returns the run record (the sweep's records with ``--ray``)."""
    args = parser().parse_args(argv)
    if args.ray:
        return ray_main(args)
    ray_only = [f"--{k.replace('_', '-')}" for k in ("seeds", "address")
                if getattr(args, k) is not None]
    if len(args.env) > 1 or len(args.algo) > 1 or ray_only:
        raise SystemExit("train.py: several --env or --algo values, --seeds and --address "
                         "need --ray")
    env_id, algo = args.env[0], args.algo[0]
    quick = (argv is None and len(sys.argv) == 1) or argv == []
    out = args.out or run_dir("runs", env_id, algo, args.seed)
    spec = spec_from_args(args, env_id, algo, args.seed, out)
    if quick:  # (no arguments at all: the main job's budget and reward weights)
        spec = replace(spec, timesteps=QUICK_TIMESTEPS, env_kwargs=dict(QUICK_ENV_KWARGS))
        print(f"the main job: {algo} on {env_id} for {spec.timesteps} steps with env "
              f"keywords {spec.env_kwargs}, then a table at the corner plants")
    # (--resume: agents.training.run_or_resume, another configuration's run refused)
    run = train(**spec.keywords(), resume=args.resume, force=args.force,
                progress_bar=not args.no_progress)
    print(f"{algo} on {env_id}: {run['timesteps']} steps trained in "
          f"{run['wall_seconds']:.0f} s ({100 * (run['env_share'] or 0):.0f} % in the env); "
          f"the run is in {out}")
    if args.select:
        chosen = validate(out)
        score = (f"a_w {chosen['score']:.3f} m/s^2 over the corners"
                 if chosen["objective"] == "a_w" else
                 f"a_w {chosen['score']:+.1f} % against passive over the grid's cells")
        print(f"selected the {chosen['selected']} model on validation seeds ({score})")
    if not args.no_eval_table:
        table = corner_table(out, TABLE_BASELINES)
        print(table)
        if spec.tensorboard:  # (beside the run's scalars: TensorBoard's text tab)
            write_text(out, "closing_table", table, run["timesteps"])
    return run


__all__ = ["QUICK_ENV_KWARGS", "QUICK_TIMESTEPS", "TABLE_BASELINES", "key_values", "main",
           "parser", "ray_main", "spec_from_args"]
