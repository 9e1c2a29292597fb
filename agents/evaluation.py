"""A first evaluation: a trained agent against baselines at the corner plants of its env
on held-out road seeds (the closing table of ``python train.py``).  The full protocol
(roads, speeds, random plants, confidence intervals) is ``agents.benchmark``, whose
batched episodes these are.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from . import benchmark as bm
from .training import EVAL_SEED_BASE, TEST_SEED_BASE

#: road seeds of the hyperparameter search's validation episodes: above every training
#: run's own evaluation seeds (``EVAL_SEED_BASE + s * SEED_SPACING + i`` for s < 500) and
#: below the test seeds
VALIDATION_SEED_BASE = EVAL_SEED_BASE + 5 * 10**7

#: the closing table's episodes: class C at 20 m/s, 20 s after the run-in, 2 road seeds
ROAD, SPEED, SECONDS, SEEDS = "iso:C", 20.0, 20.0, 2


#: the per-corner means ``corner_scores`` reports (benchmark metric names)
CORNER_METRICS = ("a_w", "pitch_acc_rms", "roll_acc_rms", "tyre_load_ratio", "ws_violations",
                  "travel_rms")


def corner_scores(spec, env_id: str, seeds: int = SEEDS, seed_base: int = TEST_SEED_BASE,
                  seconds: float = SECONDS) -> list[dict]:
    """The means of ``CORNER_METRICS`` over ``seeds`` road seeds at each corner plant for
    a baseline name, a run directory or a loaded policy (the same seeds and plants for
    every policy), run by the benchmark's batched episodes.  ``seed_base``: the test
    seeds by default, ``VALIDATION_SEED_BASE`` for model selection."""
    _, make, kw = bm.resolve_policy(spec, env_id)
    corners = gym.make(env_id).unwrapped.corner_params()
    episodes = [(f"corner{k}", c, seed_base + 1000 * k + s)
                for k, c in enumerate(corners) for s in range(seeds)]
    rows = bm.run_block(make, kw, env_id, ROAD, SPEED, episodes, seconds)
    return [{"corner": c, **{m: float(np.mean([r[m] for r in rows[k * seeds:(k + 1) * seeds]]))
                             for m in CORNER_METRICS}}
            for k, c in enumerate(corners)]


def corner_table(run_dir: str, baselines_: tuple = ("passive", "skyhook"),
                 seeds: int = SEEDS) -> str:
    """Markdown: the agent of ``run_dir`` against ``baselines_`` at every corner."""
    import baselines

    from .policy import load_policy
    env_id = load_policy(run_dir).env_id
    names = [b for b in baselines_ if b in baselines.available(env_id)]
    scores = {name: corner_scores(name, env_id, seeds) for name in names}
    scores["agent"] = corner_scores(run_dir, env_id, seeds)
    head = " | ".join(f"{n} a_w" for n in names)
    lines = [f"{env_id}, {ROAD} at {SPEED:g} m/s, {seeds} test seeds x {SECONDS:g} s per "
             f"corner (Wk-weighted r.m.s. body acceleration [m/s^2])", "",
             f"| corner | {head} | agent a_w | agent vs best baseline |",
             "|---|" + "---|" * (len(names) + 2)]
    wins = 0
    for i, row in enumerate(scores["agent"]):
        corner = ", ".join(f"{k}={v:g}" for k, v in row["corner"].items())
        best = min(scores[n][i]["a_w"] for n in names)
        wins += row["a_w"] < best
        cells = " | ".join(f"{scores[n][i]['a_w']:.3f}" for n in names)
        lines.append(f"| {corner} | {cells} | {row['a_w']:.3f} | "
                     f"{100 * (row['a_w'] / best - 1):+.1f} % |")
    lines.append("")
    lines.append(f"The agent beats the best of {', '.join(names)} at {wins} of "
                 f"{len(scores['agent'])} corners.")
    return "\n".join(lines)


__all__ = ["CORNER_METRICS", "VALIDATION_SEED_BASE", "corner_scores", "corner_table"]
