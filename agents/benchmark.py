"""One evaluation protocol for baselines and agents: identical episodes on the batched
vector env, one ``predict`` interface.

``python -m agents.benchmark --env HalfCarMR-v0 --policies passive skyhook qft runs/x
--plants nominal corners random:8 --roads iso:B iso:C iso:D bump --speeds 10 20 30
--seeds 5 --seconds 30 --out results/``

* ``--policies``: baseline names (``baselines.available``) and run directories
  (``agents.load_policy``); each runs with its own env keywords
  (``baselines.env_kwargs``, or the agent's training keywords) on the same episodes.
* ``--plants``: ``nominal``, ``corners`` (the uncertainty box's vertices), ``random:N``
  (``N`` draws from the parameter set with a generator seeded ``TEST_SEED_BASE``, apart
  from the training envs' own draws).
* ``--roads``, ``--speeds``: every combination; ``--seeds``: road seeds per plant,
  ``TEST_SEED_BASE + k`` (above every training and evaluation seed of
  ``agents.training``); ``--seconds``: episode length after the run-in.
* Each (road, speed) block runs all its (plant, seed) episodes as one vector env of
  that many cars, with one batched ``predict`` per step (``--batch`` caps the cars).

Metrics per episode (from the env's ``episode_metrics`` and its per-step signals):
``a_w`` (ISO 2631-1 Wk r.m.s. heave acceleration), ``vdv``, ``pitch_acc_rms``,
``roll_acc_rms``, ``travel_rms`` and ``travel_peak`` (worst corner), ``ws_violations``
(excursions beyond the working space, counted per corner and summed),
``tyre_load_ratio`` (worst wheel), ``force_rms`` and ``force_peak`` (worst actuator),
``power`` (mean mechanical power the actuators deliver, ``sum_i Fa_i defl_i'``; negative
is dissipated), and ``ended`` (the bump stop or the observation bound ended it).

Outputs in ``--out``: ``episodes.csv`` (one row per policy and episode), ``summary.csv``
and ``summary.json`` (per policy, road, speed and plant group: mean, 95 % confidence
half-width over the episodes (Student t), and the mean of the paired per-episode change
against ``passive`` in percent) and ``summary.md`` (the a_w table).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time

import numpy as np

import suspension_env  # noqa: F401  (registers the env ids)

from .training import TEST_SEED_BASE

MARK = "<!-- benchmark -->"  #: the markers of ``--write``
METRICS = ("a_w", "vdv", "pitch_acc_rms", "roll_acc_rms", "travel_rms", "travel_peak",
           "ws_violations", "tyre_load_ratio", "force_rms", "force_peak", "power", "ended")


def resolve_policy(spec: str, env_id: str):
    """``(label, make(env), env_kwargs)`` for a baseline name or a run directory."""
    import baselines
    if os.path.isdir(spec):
        from .policy import load_policy
        agent = load_policy(spec)
        if agent.env_id != env_id:
            raise ValueError(f"{spec} was trained on {agent.env_id}, not {env_id}")
        return agent.name, (lambda env: agent), agent.env_kwargs
    if spec not in baselines.available(env_id):
        raise ValueError(f"{spec!r} is neither a run directory nor a baseline for {env_id} "
                         f"(baselines there: {baselines.available(env_id)})")
    return spec, (lambda env: baselines.make(spec, env)), baselines.env_kwargs(spec, env_id)


def plant_set(env_id: str, plants) -> list[tuple[str, dict]]:
    """``[(label, params)]`` for the ``--plants`` entries."""
    import gymnasium as gym
    uw = gym.make(env_id).unwrapped
    out = []
    for p in plants:
        if p == "nominal":
            out.append(("nominal", dict(uw.nominal_params)))
        elif p == "corners":
            out += [(f"corner{k}", c) for k, c in enumerate(uw.corner_params())]
        elif p.startswith("random:"):
            n = p.split(":", 1)[1]
            if not n.isdigit() or int(n) < 1:
                raise ValueError(f"random:N needs a positive integer N, got {p!r}")
            rng = np.random.default_rng(TEST_SEED_BASE)
            out += [(f"random{k}", uw.parameter_set.sample(rng)) for k in range(int(n))]
        else:
            raise ValueError(f"unknown plant set {p!r}; use nominal, corners or random:N")
    return out


def run_block(make_policy, env_kwargs, env_id, road, speed, episodes, seconds, batch=64):
    """Run ``episodes`` (``[(plant label, params, seed)]``) on one road and speed; one
    row of metrics per episode."""
    from suspension_env.envs.vector import SuspensionVectorEnv
    rows = []
    for start in range(0, len(episodes), batch):
        chunk = episodes[start:start + batch]
        kw = {"road": road, "speed": speed, "episode_seconds": seconds, "randomize": False,
              **{k: v for k, v in env_kwargs.items() if k not in ("road", "speed")}}
        venv = SuspensionVectorEnv(env_id, len(chunk), **kw)
        car = venv.cars[0]
        n = car.n_actuators
        obs = np.stack([venv.reset_car(i, seed=s, options={"params": p})[0]
                        for i, (_, p, s) in enumerate(chunk)])
        policy = make_policy(gym_single(env_id, kw))
        policy.reset()
        alive = np.ones(len(chunk), dtype=bool)
        ws = np.asarray(car.working_space, dtype=float)
        outside = np.zeros((len(chunk), n), dtype=bool)
        stats = {"viol": np.zeros(len(chunk)), "fpeak": np.zeros(len(chunk)),
                 "power": np.zeros(len(chunk)), "steps": np.zeros(len(chunk))}
        metrics, ended = [None] * len(chunk), np.zeros(len(chunk), dtype=bool)
        state = None
        episode_start = np.ones(len(chunk), dtype=bool)
        while alive.any():
            action, state = policy.predict(obs, state=state, episode_start=episode_start,
                                           deterministic=True)
            episode_start[:] = False
            obs, _, term, trunc, info = venv.step(np.asarray(action).reshape(len(chunk), -1))
            defl = np.stack([info[f"defl{i + 1}"] for i in range(n)], axis=1)
            vel = np.stack([info[f"defl{i + 1}_vel"] for i in range(n)], axis=1)
            force = np.stack([info[f"Fa{i + 1}"] for i in range(n)], axis=1)
            now = np.abs(defl) > ws
            a = alive[:, None]
            stats["viol"] += np.sum(now & ~outside & a, axis=1)
            outside = now
            stats["fpeak"] = np.where(alive, np.maximum(stats["fpeak"],
                                                        np.abs(force).max(axis=1)),
                                      stats["fpeak"])
            stats["power"] += np.where(alive, np.sum(force * vel, axis=1), 0.0)
            stats["steps"] += alive
            for i in np.flatnonzero((term | trunc) & alive):
                em = info["episode_metrics"]
                metrics[i] = {k: v[i] for k, v in em.items() if not k.startswith("_")}
                ended[i] = bool(term[i])
                alive[i] = False
        venv.close()
        for i, (label, _, s) in enumerate(chunk):
            m = metrics[i]
            rows.append({"plant": label, "seed": s, "road": road, "speed": speed,
                         "a_w": float(m["a_w"]), "vdv": float(m["vdv"]),
                         "pitch_acc_rms": float(m.get("pitch_acc_rms", np.nan)),
                         "roll_acc_rms": float(m.get("roll_acc_rms", np.nan)),
                         "travel_rms": float(np.max(m["travel_rms"])),
                         "travel_peak": float(np.max(m["travel_peak"])),
                         "ws_violations": int(stats["viol"][i]),
                         "tyre_load_ratio": float(np.max(m["dynamic_tire_load_ratio"])),
                         "force_rms": float(np.max(m["actuator_force_rms"])),
                         "force_peak": float(stats["fpeak"][i]),
                         "power": float(stats["power"][i] / max(stats["steps"][i], 1)),
                         "ended": bool(ended[i])})
    return rows


def gym_single(env_id, kw):
    """A single env with the block's keywords, for a baseline's design."""
    import gymnasium as gym
    return gym.make(env_id, **kw)


def benchmark(env_id: str, policies, plants=("nominal",), roads=("iso:C",), speeds=(20.0,),
              seeds: int = 5, seconds: float = 60.0, batch: int = 64) -> list[dict]:
    """All episode rows: every policy on the same (road, speed, plant, seed) grid."""
    plist = plant_set(env_id, plants)
    episodes = [(label, params, TEST_SEED_BASE + k)
                for label, params in plist for k in range(seeds)]
    rows = []
    for spec in policies:
        label, make_policy, kw = resolve_policy(spec, env_id)
        for road in roads:
            for speed in speeds:
                for r in run_block(make_policy, kw, env_id, road, float(speed), episodes,
                                   seconds, batch):
                    rows.append({"policy": label, **r})
    return rows


def summarize(rows: list[dict], reference: str = "passive") -> list[dict]:
    """Per policy, road, speed and plant group (nominal / corners / random): mean and 95 %
    half-width of each metric over its episodes, and the mean paired change against
    ``reference`` in percent (``nan`` when the reference was not run)."""
    from scipy import stats

    def group(label):
        return label.rstrip("0123456789")

    keyed = {}
    for r in rows:
        keyed.setdefault((r["policy"], r["road"], r["speed"], group(r["plant"])), []).append(r)
    ref = {(r["road"], r["speed"], r["plant"], r["seed"]): r for r in rows
           if r["policy"] == reference}
    out = []
    for (pol, road, speed, grp), rs in keyed.items():
        row = {"policy": pol, "road": road, "speed": speed, "plants": grp, "episodes": len(rs)}
        for m in METRICS:
            x = np.array([float(r[m]) for r in rs])
            mean = float(np.mean(x))
            half = (float(stats.t.ppf(0.975, len(x) - 1) * np.std(x, ddof=1) / np.sqrt(len(x)))
                    if len(x) > 1 else float("nan"))
            row[m], row[f"{m}_ci95"] = mean, half
            pairs = [(float(r[m]), float(ref[(r["road"], r["speed"], r["plant"], r["seed"])][m]))
                     for r in rs if (r["road"], r["speed"], r["plant"], r["seed"]) in ref]
            ch = [100 * (a / b - 1) for a, b in pairs if b not in (0.0,) and np.isfinite(b)]
            row[f"{m}_vs_{reference}_pct"] = float(np.mean(ch)) if ch else float("nan")
        out.append(row)
    return out


def markdown(summary: list[dict], reference: str = "passive") -> str:
    lines = ["| policy | road | speed [m/s] | plants | episodes | a_w [m/s^2] | vs passive | "
             "pitch acc [rad/s^2] | travel peak [mm] | ws violations | tyre load ratio | "
             "ended |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary:
        lines.append(
            f"| {r['policy']} | {r['road']} | {r['speed']:g} | {r['plants']} | "
            f"{r['episodes']} | {r['a_w']:.3f} +- {r['a_w_ci95']:.3f} | "
            f"{r[f'a_w_vs_{reference}_pct']:+.1f} % | {r['pitch_acc_rms']:.3f} | "
            f"{1e3 * r['travel_peak']:.1f} | {r['ws_violations']:.2f} | "
            f"{r['tyre_load_ratio']:.3f} | {r['ended']:.2f} |")
    return "\n".join(lines) + "\n"


def write(rows, summary, out: str) -> None:
    os.makedirs(out, exist_ok=True)
    for name, table in (("episodes.csv", rows), ("summary.csv", summary)):
        with open(os.path.join(out, name), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(table[0]))
            w.writeheader()
            w.writerows(table)
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write(markdown(summary))


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m agents.benchmark",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="HalfCarMR-v0")
    ap.add_argument("--policies", nargs="+", default=["passive", "skyhook"])
    ap.add_argument("--plants", nargs="+", default=["nominal", "corners"])
    ap.add_argument("--roads", nargs="+", default=["iso:C"])
    ap.add_argument("--speeds", nargs="+", type=float, default=[20.0])
    ap.add_argument("--seeds", type=int, default=5,
                    help="road seeds per plant (default 5; docs/agents.md, episode length)")
    ap.add_argument("--seconds", type=float, default=60.0,
                    help="episode length after the run-in (default 60 s)")
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--out", default="results")
    ap.add_argument("--write", default=None, metavar="FILE",
                    help="also replace the table between the <!-- benchmark --> markers "
                    "of FILE (a Markdown document) with summary.md")
    return ap


def main(argv=None):
    args = parser().parse_args(argv)
    t0 = time.perf_counter()
    rows = benchmark(args.env, args.policies, args.plants, args.roads, args.speeds,
                     args.seeds, args.seconds, args.batch)
    summary = summarize(rows)
    write(rows, summary, args.out)
    text = markdown(summary)
    print(text)
    print(f"{len(rows)} episodes in {time.perf_counter() - t0:.0f} s; written to {args.out}")
    if args.write:
        from baselines.markdown import write_between_markers
        cmd = "python -m agents.benchmark " + " ".join(argv if argv is not None
                                                       else sys.argv[1:])
        write_between_markers(args.write, MARK, text, cmd)


if __name__ == "__main__":
    main()


__all__ = ["METRICS", "benchmark", "main", "markdown", "plant_set", "resolve_policy",
           "run_block", "summarize", "write"]
