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
against ``passive`` in percent) and ``summary.md`` (the a_w table); with agents and
baselines both run, ``bar.json`` (per agent and plant: does it beat every baseline,
``bar_check``); with several training
seeds of one configuration (labels ``<name>-s<seed>``), ``aggregate.json`` and
``aggregate.md`` (rliable's interquartile mean over training seeds and plants, with
stratified-bootstrap intervals, ``aggregate``).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import os
import time

import numpy as np

import suspension_env  # noqa: F401  (registers the env ids)

from .training import TEST_SEED_BASE

METRICS = ("a_w", "vdv", "pitch_acc_rms", "roll_acc_rms", "travel_rms", "travel_peak",
           "ws_violations", "tyre_load_ratio", "force_rms", "force_peak", "power", "ended")


def resolve_policy(spec: str, env_id: str):
    """``(label, make(env), env_kwargs)`` for a baseline name, a run directory or a
    loaded ``AgentPolicy``."""
    import baselines

    from .policy import AgentPolicy, load_policy
    if isinstance(spec, AgentPolicy) or (isinstance(spec, str) and os.path.isdir(spec)):
        agent = spec if isinstance(spec, AgentPolicy) else load_policy(spec)
        if agent.env_id != env_id:
            raise ValueError(f"{spec} was trained on {agent.env_id}, not {env_id}")
        return agent.name, (lambda env: agent), agent.env_kwargs
    if spec not in baselines.available(env_id):
        raise ValueError(f"{spec!r} is neither a run directory nor a baseline for {env_id} "
                         f"(baselines there: {baselines.available(env_id)})")
    return spec, (lambda env: baselines.make(spec, env)), baselines.env_kwargs(spec, env_id)


def policy_label(spec) -> str:
    """The row label of a ``--policies`` entry: a baseline's name, a run's name
    (``run.json``'s ``name``, else its path: ``agents.policy.run_name``)."""
    from .policy import AgentPolicy, run_name
    if isinstance(spec, AgentPolicy):
        return spec.name
    if isinstance(spec, str) and os.path.isdir(spec):
        return run_name(spec)
    return spec


def unique_labels(policies) -> list[str]:
    """The policies' labels, refusing duplicates: two entries with one label would be
    merged into one row, with a falsely narrow interval."""
    labels = [policy_label(p) for p in policies]
    repeated = sorted({x for x in labels if labels.count(x) > 1})
    if repeated:
        raise ValueError(f"--policies: {repeated} named more than once (a run's label is "
                         "its run.json 'name', else its path); give each policy once")
    return labels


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


def policy_block(spec, env_id: str, road, speed: float, episodes, seconds: float,
                 batch: int = 64) -> list[dict]:
    """The rows of one policy on one road and speed: the unit of work the benchmark
    splits into (a Ray task each with ``--ray``)."""
    label, make_policy, kw = resolve_policy(spec, env_id)
    with _one_torch_thread():
        return [{"policy": label, **r}
                for r in run_block(make_policy, kw, env_id, road, float(speed), episodes,
                                   seconds, batch)]


@contextlib.contextmanager
def _one_torch_thread():
    """A block's policy network on one torch thread (restored after): a batched matmul's
    rounding depends on how it is split over threads, and a Ray task runs on one
    (``agents.cluster.hold_threads``), so the local and the Ray benchmark give the same
    numbers to the last digit."""
    try:
        import torch
    except ImportError:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def benchmark(env_id: str, policies, plants=("nominal",), roads=("iso:C",), speeds=(20.0,),
              seeds: int = 5, seconds: float = 60.0, batch: int = 64, ray: bool = False,
              address: str | None = None) -> list[dict]:
    """All episode rows: every policy on the same (road, speed, plant, seed) grid.  With
    ``ray``, each (policy, road, speed) block is a Ray task (``agents.cluster``), on the
    cluster at ``address`` or a local Ray; the rows are the same, in the same order."""
    from .config import count
    seeds, batch = count("--seeds", seeds), count("--batch", batch)
    if not float(seconds) > 0:
        raise ValueError(f"--seconds must be > 0, got {seconds!r}")
    unique_labels(policies)
    plist = plant_set(env_id, plants)
    episodes = [(label, params, TEST_SEED_BASE + k)
                for label, params in plist for k in range(seeds)]
    if ray:  # (a run directory as an absolute path: a worker's working directory is its own)
        policies = [os.path.abspath(p) if isinstance(p, str) and os.path.isdir(p) else p
                    for p in policies]
    jobs = [(spec, env_id, road, float(speed), episodes, seconds, batch)
            for spec in policies for road in roads for speed in speeds]
    if ray:
        from .cluster import map_tasks
        blocks = map_tasks(policy_block, jobs, address=address)
    else:
        blocks = [policy_block(*job) for job in jobs]
    return [r for rows in blocks for r in rows]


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


def seed_groups(policies) -> dict[str, list[str]]:
    """Policy labels that differ only in a trailing ``-s<training seed>`` (the runs of one
    configuration), as ``{configuration: [labels]}``; groups of two or more only."""
    import re
    groups = {}
    for p in dict.fromkeys(policies):
        m = re.fullmatch(r"(.+)-s\d+", p)
        if m:
            groups.setdefault(m.group(1), []).append(p)
    return {k: v for k, v in groups.items() if len(v) > 1}


def aggregate(rows: list[dict], reference: str = "passive", reps: int = 2000,
              seed: int = 0) -> list[dict]:
    """The field's summary of a learned configuration over its training seeds (rliable,
    Agarwal et al. 2021): per configuration (``seed_groups``), road and speed, the
    interquartile mean over (training seed x plant) of the ``a_w`` change against
    ``reference`` in percent (each plant's change averaged over its road seeds) and its
    95 % stratified-bootstrap interval (plants are the strata); the per-seed means
    beside it (:func:`change_against`)."""
    groups = seed_groups([r["policy"] for r in rows])
    out = []
    for config, members in groups.items():
        for road, speed in dict.fromkeys((r["road"], r["speed"]) for r in rows):
            res = change_against(rows, members, reference, road, speed, reps, seed)
            if res is not None:
                out.append({"policy": config, **res})
    return out


def change_against(rows: list[dict], members, reference: str, road, speed,
                   reps: int = 2000, seed: int = 0) -> dict | None:
    """The ``a_w`` change of the policies ``members`` (one configuration's training
    seeds, or a single policy) against ``reference`` on identical episodes, in percent:
    each plant's paired change averaged over its road seeds; with two or more members
    the interquartile mean over (member x plant) and its 95 % stratified-bootstrap
    interval (rliable; plants the strata), with one the mean over plants and its 95 %
    t-interval.  ``None`` when ``reference`` or a member was not run on every plant."""
    from scipy import stats
    ref = {(r["road"], r["speed"], r["plant"], r["seed"]): r["a_w"] for r in rows
           if r["policy"] == reference}
    plants = list(dict.fromkeys(r["plant"] for r in rows if r["policy"] == members[0]
                                and r["road"] == road and r["speed"] == speed))
    scores = np.full((len(members), len(plants)), np.nan)
    for i, pol in enumerate(members):
        for j, plant in enumerate(plants):
            ch = [100 * (r["a_w"] / ref[(road, speed, plant, r["seed"])] - 1)
                  for r in rows if r["policy"] == pol and r["road"] == road
                  and r["speed"] == speed and r["plant"] == plant
                  and (road, speed, plant, r["seed"]) in ref]
            scores[i, j] = np.mean(ch) if ch else np.nan
    if not plants or not np.isfinite(scores).all():
        return None
    if len(members) > 1:
        from rliable import library as rly
        from rliable import metrics
        point, interval = rly.get_interval_estimates(
            {"x": scores}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps,
            random_state=np.random.RandomState(seed))
        est, lo, hi = float(point["x"][0]), float(interval["x"][0, 0]), \
            float(interval["x"][1, 0])
    else:
        x = scores[0]
        est = float(np.mean(x))
        half = (float(stats.t.ppf(0.975, len(x) - 1) * np.std(x, ddof=1) / np.sqrt(len(x)))
                if len(x) > 1 else float("nan"))
        lo, hi = est - half, est + half
    return {"road": road, "speed": speed, "reference": reference,
            "training_seeds": len(members), "plants": len(plants),
            "a_w_change_pct": est, "ci95_low": lo, "ci95_high": hi,
            "statistic": "IQM" if len(members) > 1 else "mean",
            "per_seed_pct": [float(v) for v in scores.mean(axis=1)]}


def aggregate_markdown(agg: list[dict]) -> str:
    lines = ["| configuration | road | speed [m/s] | training seeds x plants | a_w vs the "
             "reference, IQM | 95 % CI (stratified bootstrap) | per training seed |",
             "|---|---|---|---|---|---|---|"]
    for r in agg:
        lines.append(f"| {r['policy']} | {r['road']} | {r['speed']:g} | "
                     f"{r['training_seeds']} x {r['plants']} | "
                     f"{r['a_w_change_pct']:+.1f} % vs {r['reference']} | "
                     f"{r['ci95_low']:+.1f} to {r['ci95_high']:+.1f} % | "
                     + ", ".join(f"{x:+.1f}" for x in r["per_seed_pct"]) + " % |")
    return "\n".join(lines) + "\n"


#: the issue's bar: the side metrics of an agent may be at most this factor worse than
#: those of the baseline with the lowest a_w at the same plant
BAR_SIDE_FACTOR = 1.10
BAR_SIDE_METRICS = ("pitch_acc_rms", "roll_acc_rms", "ws_violations", "tyre_load_ratio")


def bar_check(rows: list[dict], agents, baselines_) -> list[dict]:
    """Per agent, road, speed and plant: does it beat every baseline on mean ``a_w``
    (over the road seeds), with each of ``BAR_SIDE_METRICS`` no more than
    ``BAR_SIDE_FACTOR`` times the best (lowest-``a_w``) baseline's?"""
    mean = {}
    for r in rows:
        mean.setdefault((r["policy"], r["road"], r["speed"], r["plant"]), []).append(r)
    out = []
    for agent in agents:
        for (pol, road, speed, plant), rs in mean.items():
            if pol != agent:
                continue
            m = {k: np.mean([float(r[k]) for r in rs]) for k in ("a_w",) + BAR_SIDE_METRICS}
            base = {b: {k: np.mean([float(r[k]) for r in mean[(b, road, speed, plant)]])
                        for k in ("a_w",) + BAR_SIDE_METRICS}
                    for b in baselines_ if (b, road, speed, plant) in mean}
            best = min(base, key=lambda b: base[b]["a_w"])
            worse = [k for k in BAR_SIDE_METRICS if np.isfinite(m[k])
                     and m[k] > BAR_SIDE_FACTOR * base[best][k] + (1e-9 if k ==
                                                                  "ws_violations" else 0)]
            out.append({"policy": agent, "road": road, "speed": speed, "plant": plant,
                        "a_w": m["a_w"], "best_baseline": best,
                        "best_baseline_a_w": base[best]["a_w"],
                        "vs_best_pct": 100 * (m["a_w"] / base[best]["a_w"] - 1),
                        "beats_all": bool(m["a_w"] < base[best]["a_w"]),
                        "side_metrics_worse": worse})
    return out


def bar_markdown(checks: list[dict]) -> str:
    """One line per agent, road and speed: at how many plants it meets the bar."""
    lines = ["| agent | road | speed [m/s] | best baseline per plant | a_w vs best baseline, "
             "per plant | beats every baseline | side metrics within 10 % | meets the bar |",
             "|---|---|---|---|---|---|---|---|"]
    keyed = {}
    for c in checks:
        keyed.setdefault((c["policy"], c["road"], c["speed"]), []).append(c)
    for (pol, road, speed), cs in keyed.items():
        n = len(cs)
        beats = sum(c["beats_all"] for c in cs)
        side = sum(not c["side_metrics_worse"] for c in cs)
        both = sum(c["beats_all"] and not c["side_metrics_worse"] for c in cs)
        worst = sorted({k for c in cs for k in c["side_metrics_worse"]})
        lines.append(f"| {pol} | {road} | {speed:g} | "
                     f"{', '.join(sorted({c['best_baseline'] for c in cs}))} | "
                     f"{min(c['vs_best_pct'] for c in cs):+.1f} to "
                     f"{max(c['vs_best_pct'] for c in cs):+.1f} % | {beats} of {n} | "
                     f"{side} of {n}{' (' + ', '.join(worst) + ')' if worst else ''} | "
                     f"{both} of {n} |")
    return "\n".join(lines) + "\n"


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


def write(rows, summary, out: str, agg: list[dict] | None = None) -> None:
    """The benchmark's files in ``out``, each written whole (``agents.runs.atomic_write``)."""
    import io

    from .runs import atomic_write

    def put(name: str, text: str) -> None:
        atomic_write(os.path.join(out, name), lambda f: f.write(text.encode()))

    for name, table in (("episodes.csv", rows), ("summary.csv", summary)):
        buf = io.StringIO(newline="")
        w = csv.DictWriter(buf, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
        put(name, buf.getvalue())
    put("summary.json", json.dumps(summary, indent=1))
    put("summary.md", markdown(summary))
    if agg:
        put("aggregate.json", json.dumps(agg, indent=1))
        put("aggregate.md", aggregate_markdown(agg))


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
    ap.add_argument("--mark", default="benchmark", help="the markers' name for --write "
                    "(<!-- NAME -->; default benchmark)")
    ap.add_argument("--ray", action="store_true", help="run each (policy, road, speed) "
                    "block as a Ray task (the 'cluster' extra; docs/cluster.md): the same "
                    "files as without it")
    ap.add_argument("--address", default=None, help="with --ray: the cluster's address "
                    "(default $RAY_ADDRESS, else a local Ray on 127.0.0.1)")
    return ap


def main(argv=None):
    args = parser().parse_args(argv)
    t0, cpu0 = time.perf_counter(), time.process_time()
    from .runs import check_writable
    if args.address and not args.ray:
        raise SystemExit("--address needs --ray")
    check_writable(args.out)  # (before the episodes run, not after)
    agent_labels = {policy_label(p) for p in args.policies if os.path.isdir(p)}
    rows = benchmark(args.env, args.policies, args.plants, args.roads, args.speeds,
                     args.seeds, args.seconds, args.batch, ray=args.ray,
                     address=args.address)
    summary = summarize(rows)
    agg = aggregate(rows) if seed_groups([r["policy"] for r in rows]) else []
    write(rows, summary, args.out, agg)
    text = markdown(summary)
    agents = [p for p in dict.fromkeys(r["policy"] for r in rows) if p in agent_labels]
    bases = [p for p in dict.fromkeys(r["policy"] for r in rows) if p not in agent_labels]
    if agents and bases:
        checks = bar_check(rows, agents, bases)
        from .runs import atomic_json
        atomic_json(os.path.join(args.out, "bar.json"), checks)
        text += ("\nThe bar (beat every baseline run here on mean a_w at each plant, "
                 "pitch, roll, working-space violations and tyre load no more than 10 % "
                 "worse than the best baseline's there):\n\n" + bar_markdown(checks))
    if agg:
        text += ("\nOver training seeds (rliable's interquartile mean and 95 % stratified "
                 "bootstrap interval):\n\n" + aggregate_markdown(agg))
    print(text)
    # (CPU seconds beside the wall time: the run is single-threaded, so they are what it
    # takes on a free core even when other jobs share the machine)
    print(f"{len(rows)} episodes in {time.perf_counter() - t0:.0f} s wall, "
          f"{time.process_time() - cpu0:.0f} s CPU; written to {args.out}")
    if args.write:
        from baselines.markdown import invocation, write_between_markers
        write_between_markers(args.write, f"<!-- {args.mark} -->", text,
                              invocation("python -m agents.benchmark", argv))


if __name__ == "__main__":
    main()


__all__ = ["METRICS", "aggregate", "aggregate_markdown", "bar_check", "bar_markdown",
           "benchmark", "main", "markdown", "plant_set", "policy_block", "policy_label",
           "resolve_policy", "run_block", "seed_groups", "summarize", "unique_labels",
           "write"]
