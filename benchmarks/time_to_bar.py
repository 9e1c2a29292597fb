"""How long does training take (on 2 cores, 24 GiB) to reach an agent that beats the best
baseline?

Scores every checkpoint of a training run (``<run>/checkpoints/ckpt_<steps>.zip``, its
policy and normalisation statistics; ``agents.runs``) at the 8 corner plants of its env,
class C at 20 m/s, on test seeds, against the baselines (the same episodes for all), and
reports the first checkpoint that beats every baseline on mean ``a_w`` at every corner,
with the training wall time it took (``run.json``'s wall time, prorated by steps: the
run's throughput).

Run: ``python benchmarks/time_to_bar.py RUN_DIR [--baselines passive skyhook lqr lqg qft]
[--seeds 2] [--seconds 30] [--write docs/agents.md]`` (``--write`` replaces the table
between the ``<!-- time_to_bar -->`` markers, or those named by ``--mark``).

On the grid: ``--roads iso:B iso:C iso:D --speeds 10 20 30`` scores each checkpoint by
its mean ``a_w`` change against passive over those cells (``agents.curves``, the corner
plants, test seeds) and reports the first checkpoint below the best baseline's change
(the baselines designed for each cell; name the sensor-level ones for the sensor-level
bar).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

from agents import curves
from agents.policy import policy_from_checkpoint, read_run
from agents.protocol import corner_scores
from agents.runs import checkpoint_files, read_checkpoint
from agents.tables import markdown_table
from reports.markdown import invocation, write_between_markers
from suspension_env.command_line import description


def checkpoints(run_dir: str) -> list[tuple[int, str]]:
    """``[(steps, path)]`` of the run's checkpoints (``agents.runs.checkpoint_files``), in
    order of steps."""
    return sorted(checkpoint_files(run_dir))


def seeds_text(seeds: int) -> str:
    """``"1 test seed"``, ``"3 test seeds"``."""
    return f"{seeds} test seed" + ("s" if seeds != 1 else "")


def table(rows: list[dict], overall: str) -> str:
    """One row per checkpoint scored: ``steps``, ``wall_s`` (its training wall time),
    ``ratio`` (its a_w against the best baseline per corner [%]), ``won`` of ``corners``
    and ``mean_ratio`` (its mean a_w over the corners against ``overall``'s [%])."""
    return markdown_table([[f"{r['steps']}", f"{r['wall_s']:.0f}",
                            f"{r['ratio'].min():+.1f} to {r['ratio'].max():+.1f} %",
                            f"{r['won']} of {r['corners']}", f"{r['mean_ratio']:+.1f} %"]
                           for r in rows],
                          ["steps", "training wall time [s]",
                           "a_w vs best baseline, per corner", "corners won",
                           f"mean a_w vs {overall}"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("run_dir", help="a run directory with checkpoints")
    ap.add_argument("--baselines", nargs="+",
                    default=["passive", "skyhook", "hybrid", "add", "sh_add", "lqr", "lqg",
                             "qft"], help="the baselines the checkpoints are held to")
    ap.add_argument("--seeds", type=int, default=2, help="test road seeds per corner (default 2)")
    ap.add_argument("--seconds", type=float, default=30.0,
                    help="episode length after the run-in [s] (default 30)")
    ap.add_argument("--every", type=int, default=1, help="score every n-th checkpoint")
    ap.add_argument("--write", default=None, metavar="FILE",
                    help="Markdown file whose marker block gets the table")
    ap.add_argument("--mark", default="time_to_bar", help="the markers' name for --write")
    ap.add_argument("--roads", nargs="+", default=["iso:C"],
                    help="roads of the cells (default iso:C; more cells: the grid mode)")
    ap.add_argument("--speeds", nargs="+", type=float, default=[20.0],
                    help="speeds of the cells [m/s] (default 20)")
    args = ap.parse_args(argv)
    run = read_run(args.run_dir)
    env_id = run["env_id"]
    cells = [(r, float(v)) for r in args.roads for v in args.speeds]
    if len(cells) > 1:
        return grid_mode(args, run, cells, argv)
    rate = run["wall_seconds"] / max(run["timesteps"], 1)  # (the whole run's wall time)
    base = {b: [r["a_w"] for r in corner_scores(b, env_id, args.seeds, seconds=args.seconds)]
            for b in args.baselines}
    best = np.min(np.array(list(base.values())), axis=0)  # per corner
    best_name = [min(base, key=lambda b: base[b][k]) for k in range(len(best))]
    overall = min(base, key=lambda b: np.mean(base[b]))  # the best on the corners' mean
    rows = []
    first = first_mean = None
    for i, (steps, path) in enumerate(checkpoints(args.run_dir)):
        if i % args.every:
            continue
        try:
            ckpt = read_checkpoint(path)
        except ValueError as e:  # (a damaged file: say so, score the others)
            print(f"skipped: {e}", flush=True)
            continue
        agent = policy_from_checkpoint(args.run_dir, ckpt)
        aw = np.array([r["a_w"] for r in corner_scores(agent, env_id, args.seeds,
                                                       seconds=args.seconds)])
        ratio = 100 * (aw / best - 1)
        won = int(np.sum(aw < best))
        mean_ratio = 100 * (np.mean(aw) / np.mean(base[overall]) - 1)
        rows.append({"steps": steps, "wall_s": rate * steps, "ratio": ratio, "won": won,
                     "corners": len(best), "mean_ratio": mean_ratio})
        print(f"{steps} steps: {ratio.min():+.1f} to {ratio.max():+.1f} % vs the best "
              f"baseline per corner, {won} of {len(best)} corners won", file=sys.stderr,
              flush=True)
        if won == len(best) and first is None:
            first = (steps, rate * steps)
        if mean_ratio < 0 and first_mean is None:
            first_mean = (steps, rate * steps)
    summary = (f"{env_id}, run `{os.path.basename(os.path.normpath(args.run_dir))}` "
               f"({run['algo'].upper()}, seed {run['seed']}; {run['wall_seconds']:.0f} s for "
               f"{run['timesteps']} steps as trained), {seeds_text(args.seeds)} x "
               f"{args.seconds:g} s per corner; best baseline per corner: "
               f"{', '.join(sorted(set(best_name)))}.  ")
    summary += (f"First checkpoint that beats every baseline at every corner: {first[0]} "
                f"steps, {first[1] / 60:.1f} min of training.  " if first else
                "No checkpoint beats every baseline at every corner.  ")
    summary += (f"First checkpoint whose mean a_w over the corners beats the best baseline "
                f"on that mean ({overall}): {first_mean[0]} steps, {first_mean[1] / 60:.1f} "
                "min of training." if first_mean else
                f"No checkpoint beats {overall} on the corners' mean a_w.")
    text = summary + "\n\n" + table(rows, overall) + "\n"
    print(text)
    if args.write:
        write_between_markers(args.write, f"<!-- {args.mark} -->", text,
                              invocation("python benchmarks/time_to_bar.py", argv))


def grid_mode(args: argparse.Namespace, run: dict, cells: list, argv) -> str:
    """The time to the bar on the grid: the first checkpoint whose mean ``a_w`` change
    against passive over ``cells`` is below the best baseline's."""
    env_id = run["env_id"]
    episodes = curves.episodes(env_id, args.seeds, test=True)
    passive, levels = curves.baseline_levels(env_id, cells, episodes, args.seconds,
                                             [b for b in args.baselines if b != "passive"])
    best = min(levels, key=levels.get)
    curve = curves.checkpoint_curve(args.run_dir, cells, args.seeds, args.seconds,
                                    args.every, test=True, passive=passive)
    first = curves.first_below(curve, levels[best])
    where = ", ".join(f"{r} at {v:g} m/s" for r, v in cells)
    summary = (f"{env_id}, run `{os.path.basename(os.path.normpath(args.run_dir))}` "
               f"({run['algo'].upper()}, seed {run['seed']}; {run['wall_seconds']:.0f} s for "
               f"{run['timesteps']} steps as trained), the grid of {len(cells)} cells "
               f"({where}), {seeds_text(args.seeds)} x {args.seconds:g} s per corner.  "
               "The baselines' mean a_w change against passive over the cells: "
               + ", ".join(f"{b} {v:+.1f} %" for b, v in levels.items()) + ".  ")
    summary += (f"First checkpoint below {best}: {first['steps']} steps, "
                f"{first['wall_s'] / 60:.1f} min of training." if first else
                f"No checkpoint gets below {best}.")
    text = summary + "\n\n" + markdown_table(
        [[f"{p['steps']}", f"{p['wall_s']:.0f}", f"{p['a_w_change_pct']:+.1f} %"]
         for p in curve],
        ["steps", "training wall time [s]", "a_w vs passive, mean over the cells"]) + "\n"
    print(text)
    if args.write:
        write_between_markers(args.write, f"<!-- {args.mark} -->", text,
                              invocation("python benchmarks/time_to_bar.py", argv))
    return text


if __name__ == "__main__":
    main()
