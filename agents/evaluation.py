"""A first evaluation: a trained agent against baselines at the corner plants of its env
on held-out road seeds (the closing table of ``python train.py``).  The full protocol
(roads, speeds, random plants, confidence intervals) is ``agents.benchmark`` (to come).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from .training import TEST_SEED_BASE

#: the closing table's episodes: class C at 20 m/s, 20 s after the run-in, 2 road seeds
ROAD, SPEED, SECONDS, SEEDS = "iso:C", 20.0, 20.0, 2


def _make_env(env_id, kwargs):
    base = {"road": ROAD, "speed": SPEED, "episode_seconds": SECONDS, "randomize": False}
    return gym.make(env_id, **{**base, **kwargs})


def corner_scores(policy, env_id: str, env_kwargs: dict, seeds: int = SEEDS) -> list[dict]:
    """Mean ``a_w`` and r.m.s. pitch acceleration over ``seeds`` test seeds at each
    corner plant (the same seeds and plants for every policy)."""
    from baselines import rollout
    env = _make_env(env_id, env_kwargs)
    rows = []
    for k, corner in enumerate(env.unwrapped.corner_params()):
        aw, pitch = [], []
        for s in range(seeds):
            m = rollout(policy, env, seed=TEST_SEED_BASE + 1000 * k + s,
                        options={"params": corner})["metrics"]
            aw.append(m["a_w"])
            pitch.append(m.get("pitch_acc_rms", np.nan))
        rows.append({"corner": corner, "a_w": float(np.mean(aw)),
                     "pitch": float(np.mean(pitch))})
    return rows


def corner_table(run_dir: str, baselines_: tuple = ("passive", "skyhook"),
                 seeds: int = SEEDS) -> str:
    """Markdown: the agent of ``run_dir`` against ``baselines_`` at every corner."""
    import baselines

    from .policy import load_policy
    agent = load_policy(run_dir)
    env_id = agent.env_id
    names = [b for b in baselines_ if b in baselines.available(env_id)]
    scores = {}
    for name in names:
        kw = baselines.env_kwargs(name, env_id)
        scores[name] = corner_scores(baselines.make(name, _make_env(env_id, kw)), env_id,
                                     kw, seeds)
    scores["agent"] = corner_scores(agent, env_id, agent.env_kwargs, seeds)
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


__all__ = ["corner_scores", "corner_table"]
