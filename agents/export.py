"""Export a run to rl-baselines3-zoo's experiment layout, so that the zoo's own tools
load it::

    python -m agents.export RUN_DIR --zoo OUT [--which final|best]
    python -m rl_zoo3.enjoy --algo ppo --env HalfCarMR-v0 -f OUT \
        --gym-packages suspension_env --no-render

The export writes ``OUT/<algo>/<env id>_<k>/`` (``k`` one above the experiments
already there, so ``enjoy`` loads it as the latest): ``<env id>.zip`` (the model, in
Stable-Baselines3's format), and ``<env id>/`` with ``vecnormalize.pkl`` (when the run
normalised observations), ``config.yml`` (the run's hyperparameters) and ``args.yml``
(its env keywords, algorithm and seed), as ``rl_zoo3.train`` writes them.  The model is
the run's selected one by default (``load_policy``'s), with its own normalisation:
the zoo keeps one ``vecnormalize.pkl`` per experiment, so a run's best and final models
(each with its statistics) are exported one at a time.

The files are made from the run's safe files (no unpickling here); they are pickles
and zips in the zoo's format for the zoo's tools.  ``rl_zoo3.enjoy`` imports only the
env packages it knows, hence ``--gym-packages suspension_env``.  ``agents.load_policy``
reads such a directory back without unpickling (``agents.zoo``).
"""

from __future__ import annotations

import argparse
import glob
import os
import shutil
import tempfile

from . import runs, zoo
from .convert import sb3_model
from .policy import read_run
from .training import export_sb3_files


def next_experiment(folder: str, algo: str, env_id: str) -> str:
    """``<folder>/<algo>/<env id>_<k>`` with ``k`` one above the highest there (the
    zoo's numbering: ``rl_zoo3.enjoy`` loads the highest)."""
    taken = [0]
    for path in glob.glob(os.path.join(folder, algo, f"{env_id}_*")):
        tail = path.rsplit("_", 1)[1]
        if tail.isdigit():
            taken.append(int(tail))
    return os.path.join(folder, algo, f"{env_id}_{max(taken) + 1}")


def export_zoo(path: str, folder: str, which: str | None = None) -> str:
    """Write the run in ``path`` as a new zoo experiment under ``folder``; returns its
    directory.  ``which``: "final" or "best" (default: the run's selected model)."""
    import yaml
    run = read_run(path)
    which = which or run.get("selected", "final")
    algo, env_id = run["algo"], run["env_id"]
    model, vn, venv = sb3_model(path, which)
    target = next_experiment(folder, algo, env_id)
    os.makedirs(os.path.dirname(target), exist_ok=True)
    # (built whole in a temporary directory beside it, then renamed into place)
    tmp = tempfile.mkdtemp(prefix=f".{os.path.basename(target)}.", dir=os.path.dirname(target))
    try:
        export_sb3_files(model, vn, tmp)
        stats = os.path.join(tmp, env_id)
        os.makedirs(stats)
        os.replace(os.path.join(tmp, "model.zip"), os.path.join(tmp, f"{env_id}.zip"))
        if vn is not None:
            os.replace(os.path.join(tmp, "vecnormalize.pkl"),
                       os.path.join(stats, zoo.VECNORMALIZE_FILE))
        hyperparams = {**run["hyperparams"], "normalize": vn is not None and
                       run["hyperparams"].get("normalize", False)}
        args = {"algo": algo, "env": env_id, "env_kwargs": dict(run.get("env_kwargs", {})),
                "seed": run["seed"], "n_timesteps": run["timesteps"],
                "exported_from": os.path.abspath(path), "model": which}
        for name, data in ((zoo.CONFIG_FILE, hyperparams), (zoo.ARGS_FILE, args)):
            text = yaml.safe_dump(data, sort_keys=False)
            runs.atomic_write(os.path.join(stats, name), lambda f, t=text: f.write(t.encode()))
        os.rename(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        venv.close()
    return target


def parser() -> argparse.ArgumentParser:
    """``python -m agents.export``'s argument parser."""
    ap = argparse.ArgumentParser(
        prog="python -m agents.export", description="Export a run directory to "
        "rl-baselines3-zoo's experiment layout (rl_zoo3.enjoy and rl_zoo3's loaders read "
        "it).")
    ap.add_argument("run", metavar="RUN_DIR", help="a run directory (train.py's)")
    ap.add_argument("--zoo", required=True, metavar="OUT",
                    help="the zoo's log folder: the experiment goes to "
                    "OUT/<algo>/<env id>_<k>/")
    ap.add_argument("--which", choices=("final", "best"), default=None,
                    help="the model to export (default: the run's selected model)")
    return ap


def main(argv: list[str] | None = None) -> str:
    """``python -m agents.export``: returns the experiment directory written."""
    args = parser().parse_args(argv)
    target = export_zoo(args.run, args.zoo, args.which)
    run = read_run(args.run)
    print(f"{args.run} -> {target}\nrun it with: python -m rl_zoo3.enjoy --algo "
          f"{run['algo']} --env {run['env_id']} -f {args.zoo} --gym-packages "
          "suspension_env --no-render")
    return target


if __name__ == "__main__":
    main()


__all__ = ["export_zoo", "main", "next_experiment", "parser"]
