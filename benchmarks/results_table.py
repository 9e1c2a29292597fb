"""The results tables (docs/results.md) and the README's short table: every pretrained
agent against every baseline that applies to its env, on the benchmark's identical
episodes.

For each env id with agents under ``agents/pretrained/<env id>/``, runs
``agents.benchmark`` at the corner plants (class C, 20 m/s, ``--seeds`` test seeds of
``--seconds`` per corner) with the baselines of ``baselines.available`` (less
``EXCLUDED``) and the agents, writes the benchmark's files to ``--out/<env id>/``, and
builds one table: per policy the mean ``a_w`` change against passive (agents of one
configuration: rliable's IQM over training seeds and corners with its 95 % interval),
pitch, roll, tire load and the working space exceeded, and whether the agent meets the bar
(``agents.stats.bar_check``) at every corner; then each agent configuration against
the MPC baselines (``agents.stats.change_against``).  The preview baselines run
only where an agent reads the road ahead, and count in the bar of those agents only.

Run: ``python benchmarks/results_table.py [--envs HalfCarMR-v0 ...] [--seeds 5]
[--seconds 60] [--out results/table] [--write docs/results.md] [--headline README.md]
[--runs docs/agents.md] [--ray [--address HOST:PORT]]``
(``--write`` replaces the text between the ``<!-- results -->`` markers, ``--headline``
the short table between the ``<!-- headline -->`` markers, ``--runs`` the pretrained
agents' records between the ``<!-- pretrained -->`` markers).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from agents import benchmark, metrics, protocol, stats
from agents.policy import read_run, run_name
from agents.tables import markdown_table
from reports.markdown import invocation, write_between_markers
from suspension_env.command_line import description

MARK = "<!-- results -->"
HEADLINE_MARK = "<!-- headline -->"
ROOT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "agents",
                    "pretrained")
#: baselines left out of the bar, with the reason
EXCLUDED = {"qft_active": "runs the MR car as an active actuator (semi_active=False)"}
#: the baselines that read the road ahead: run where an agent does, and in the bar of
#: the agents that read it only
PREVIEW_BASELINES = ("lqr_preview", "mpc_preview", "mpc_kalman_preview")
#: the references of the MPC comparison: privileged (the constrained and, on the MR cars,
#: the clipped form) and sensor-level, without and with preview
MPC_REFERENCES = ("mpc", "mpc_clipped", "mpc_kalman")
MPC_PREVIEW_REFERENCES = ("mpc_preview", "mpc_kalman_preview")
SENSOR_MPC = ("mpc_kalman", "mpc_kalman_preview")
#: the headers of an env's table: one row per baseline and per agent configuration
#: the side metrics of an env's table, in its column order
SIDE_METRICS = ("pitch_acc_rms", "roll_acc_rms", "dynamic_tire_load_ratio",
                "working_space_exceed_fraction")
POLICY_COLUMNS = ["policy", "a_w vs passive", *(metrics.header(k) for k in SIDE_METRICS),
                  "meets the bar at"]
#: the headers of the README's short table: one row per env id
HEADLINE_COLUMNS = ["env", "best baseline", "MPC, privileged", "MPC, sensors", "best agent",
                    "agent vs MPC, privileged", "agent vs MPC, sensors"]
#: the headers of the pretrained agents' records
RUNS_COLUMNS = ["agent", "algorithm", "steps", "wall [s]", "in the env", "env keywords",
                "selected (validation score)", "size [kB]"]


def reads_preview(agent_dir: str) -> bool:
    return bool((read_run(agent_dir).get("env_kwargs") or {}).get("preview"))


def agent_dirs(env_id: str) -> list[str]:
    d = os.path.join(ROOT, env_id)
    if not os.path.isdir(d):
        return []
    return sorted(os.path.join(d, r) for r in os.listdir(d)
                  if os.path.exists(os.path.join(d, r, "run.json")))


#: episodes per policy the table aims at (corners x seeds); an env with many corners
#: (QuarterCarMotor-v0: 128) gets fewer seeds per corner, at least one
EPISODES = 64
#: the bar on the active cars: beat lqg, come within this of full-state lqr
ACTIVE_LQR_MARGIN = 0.05


def seeds_for(env_id: str, seeds: int) -> int:
    import gymnasium as gym
    corners = len(gym.make(env_id).unwrapped.corner_params())
    return max(1, min(seeds, round(EPISODES / corners)))


def active_bar(rows, members) -> str:
    """On an active car: at how many (seed, corner) the agent beats lqg on mean a_w and
    comes within ``ACTIVE_LQR_MARGIN`` of lqr."""
    def mean(pol, plant):
        return np.mean([r["a_w"] for r in rows if r["policy"] == pol and r["plant"] == plant])
    plants = list(dict.fromkeys(r["plant"] for r in rows))
    cells = [(mean(m, p), mean("lqg", p), mean("lqr", p)) for m in members for p in plants]
    lqg = sum(a < g for a, g, _ in cells)
    lqr = sum(a <= (1 + ACTIVE_LQR_MARGIN) * q for a, _, q in cells)
    both = sum(a < g and a <= (1 + ACTIVE_LQR_MARGIN) * q for a, g, q in cells)
    return (f"beats lqg at {lqg}, within 5 % of lqr at {lqr}, both at {both} of "
            f"{len(cells)} (seed, corner)")


def env_table(env_id: str, seeds: int, seconds: float, out: str, ray: bool = False,
              address: str | None = None) -> tuple[str, float, list[str]]:
    import gymnasium as gym

    import baselines
    agents = agent_dirs(env_id)
    preview_agents = {run_name(a) for a in agents if reads_preview(a)}
    bases = [b for b in baselines.available(env_id) if b not in EXCLUDED
             and (preview_agents or b not in PREVIEW_BASELINES)]
    plain_bases = [b for b in bases if b not in PREVIEW_BASELINES]
    semi_active = gym.make(env_id).unwrapped.is_semi_active
    seeds = seeds_for(env_id, seeds)
    t0 = time.perf_counter()
    rows = protocol.benchmark(env_id, bases + agents, plants=["corners"], roads=["iso:C"],
                        speeds=[20.0], seeds=seeds, seconds=seconds, ray=ray,
                        address=address)
    wall = time.perf_counter() - t0
    summary = stats.summarize(rows)
    labels = [run_name(a) for a in agents]
    agg = {a["policy"]: a for a in stats.aggregate(rows)}
    # (an agent without preview against the baselines without it; one with, against all)
    checks = (stats.bar_check(rows, [x for x in labels if x not in preview_agents], plain_bases)
              + stats.bar_check(rows, [x for x in labels if x in preview_agents], bases))
    benchmark.write(rows, summary, os.path.join(out, env_id), list(agg.values()))
    by = {r["policy"]: r for r in summary}
    n_plants = len({r["plant"] for r in rows})
    privileged = {b for b in bases if baselines.is_privileged(b, env_id)}
    table = []

    def cells(r):
        return [metrics.cell(k, r[k]) for k in SIDE_METRICS]
    for b in bases:
        r = by[b]
        label = f"{b} (privileged)" if b in privileged else b
        table.append([label, f"{r['a_w_vs_passive_pct']:+.1f} %", *cells(r), ""])
    groups = stats.seed_groups(labels)
    shown = set()
    for label in labels:
        config = next((g for g, members in groups.items() if label in members), None)
        if config in shown:
            continue
        members = groups[config] if config else [label]
        shown.add(config)
        mine = [c for c in checks if c["policy"] in members]
        met = sum(c["beats_all"] and not c["side_metrics_worse"] for c in mine)
        worse = sorted({k for c in mine for k in c["side_metrics_worse"]})
        lost = sum(not c["beats_all"] for c in mine)
        note = f"{met} of {len(mine)} (seed, corner)" + (
            f"; loses on a_w at {lost}" if lost else "") + (
            f"; {', '.join(worse)} > +10 %" if worse else "")
        if not semi_active:
            note += "; the active-car bar: " + active_bar(rows, members)
        rs = [by[m] for m in members]
        mean = {k: float(np.mean([r[k] for r in rs])) for k in SIDE_METRICS}
        if config:
            a = agg[config]
            aw = (f"{a['a_w_change_pct']:+.1f} % (IQM of {len(members)} seeds, "
                  f"{a['ci95_low']:+.1f} to {a['ci95_high']:+.1f})")
            name = f"{config}-s*"
        else:
            aw, name = f"{by[label]['a_w_vs_passive_pct']:+.1f} %", label
        table.append([f"**{name}**", aw, *cells(mean), note])
    lines = [f"**{env_id}** ({n_plants} corners x {seeds} seeds = "
             f"{len(rows) // (len(bases) + len(agents))} episodes per policy, {wall:.0f} s)",
             "", markdown_table(table, POLICY_COLUMNS),
             "", "Against MPC on identical episodes (a_w change; negative: the agent is "
             "better):", "", mpc_table(rows, labels, groups, preview_agents, bases)]
    text = "\n".join(lines) + "\n" + "\n" + corner_table(env_id, checks, groups, labels)
    return text, wall, headline(env_id, rows, by, agg, labels, groups, preview_agents, bases)


def headline(env_id, rows, by, agg, labels, groups, preview_agents, bases) -> list[str]:
    """One row of the README's short table: the best baseline (of those the agent may be
    compared with: with preview only if it reads the road ahead), the best privileged and
    the sensor-level MPC against passive, the best agent configuration, and it against
    those two MPCs (their preview forms if it reads the road ahead)."""
    configs = stats.configurations(labels)

    def agent_change(name, members):  # (a configuration's IQM, a single run's mean)
        return (agg[name]["a_w_change_pct"] if len(members) > 1
                else by[members[0]]["a_w_vs_passive_pct"])

    def vs(b):
        return f"{b} {by[b]['a_w_vs_passive_pct']:+.1f} %"
    name, members = min(configs.items(), key=lambda kv: agent_change(*kv))
    preview = members[0] in preview_agents
    best_base = min((b for b in bases if b != "passive"
                     and (preview or b not in PREVIEW_BASELINES)),
                    key=lambda b: by[b]["a_w_vs_passive_pct"])
    refs = [b for b in (MPC_PREVIEW_REFERENCES if preview else MPC_REFERENCES) if b in bases]
    privileged = min((b for b in refs if b not in SENSOR_MPC),
                     key=lambda b: by[b]["a_w_vs_passive_pct"])
    sensors = next(b for b in refs if b in SENSOR_MPC)
    cells = [env_id, vs(best_base), vs(privileged), vs(sensors),
             f"{name}{'-s*' if len(members) > 1 else ''} "
             f"{agent_change(name, members):+.1f} %"]
    road, speed = rows[0]["road"], rows[0]["speed"]
    for b in (privileged, sensors):
        c = stats.change_against(rows, members, b, road, speed)
        cells.append(f"{c['a_w_change_pct']:+.1f} % ({c['ci95_low']:+.1f} to "
                     f"{c['ci95_high']:+.1f})")
    return cells


def mpc_table(rows, labels, groups, preview_agents, bases) -> str:
    """Each agent configuration's a_w change against the MPC baselines on identical
    episodes (``agents.stats.change_against``: IQM over training seeds x corners
    with a 95 % stratified-bootstrap interval, or, for a single run, the mean over
    corners with a t-interval); negative: the agent is better."""
    configs = stats.configurations(labels)
    road, speed = rows[0]["road"], rows[0]["speed"]
    refs = [b for b in MPC_REFERENCES + MPC_PREVIEW_REFERENCES if b in bases]
    out = []
    for name, members in configs.items():
        cells = []
        for b in refs:
            if b in MPC_PREVIEW_REFERENCES and members[0] not in preview_agents:
                cells.append("(reads no preview)")
                continue
            c = stats.change_against(rows, members, b, road, speed)
            cells.append(f"{c['a_w_change_pct']:+.1f} % ({c['statistic']}, "
                         f"{c['ci95_low']:+.1f} to {c['ci95_high']:+.1f})")
        label = f"{name}-s*" if len(members) > 1 else name
        out.append([label, *cells])
    return markdown_table(out, ["agent", *(f"a_w vs {b}" for b in refs)]) + "\n"


def corner_table(env_id, checks, groups, labels) -> str:
    """Per corner plant: its parameters, the best baseline there and its a_w, and each
    agent configuration's a_w (mean over its training seeds) against it."""
    import gymnasium as gym
    corners = gym.make(env_id).unwrapped.corner_params()
    configs = stats.configurations(labels)
    table = []
    for k, corner in enumerate(corners):
        mine = [c for c in checks if c["plant"] == f"corner{k}"]
        if not mine:
            continue
        cells = []
        for members in configs.values():
            a = np.mean([c["a_w"] for c in mine if c["policy"] in members])
            cells.append(f"{a:.3f} ({100 * (a / mine[0]['best_baseline_a_w'] - 1):+.1f} %)")
        params = ", ".join(f"{n}={v:g}" for n, v in corner.items())
        table.append([params, mine[0]["best_baseline"], f"{mine[0]['best_baseline_a_w']:.3f}",
                      *cells])
    columns = ["corner", "best baseline", "its a_w", *(f"{c} a_w (vs best)" for c in configs)]
    return (f"<details><summary>{env_id} per corner</summary>\n\n"
            + markdown_table(table, columns) + "\n\n</details>\n")


def runs_table() -> str:
    """The pretrained agents' records (``run.json``): steps, wall time, the env's share of
    it, the env keywords, the selected model and its validation score (its ``a_w`` at
    class C and 20 m/s, or its mean ``a_w`` change against passive over the grid's road
    cells for an agent trained over drawn conditions: ``agents.protocol.validate``), the
    size."""
    table = []
    for env_id in sorted(e for e in os.listdir(ROOT) if agent_dirs(e)):
        for d in agent_dirs(env_id):
            run = read_run(d)
            size = sum(os.path.getsize(os.path.join(r, f)) for r, _, fs in os.walk(d)
                       for f in fs) / 1024
            sel = run.get("selected", "final")
            validation = run.get("validation", {})
            objective = validation.get("objective", "a_w")
            val = validation.get("scores", {}).get(sel, {}).get(objective)
            shown = (f" ({val:.3f})" if objective == "a_w" else f" ({val:+.1f} % on the grid)"
                     ) if val is not None else ""
            table.append([f"{env_id}/{os.path.basename(d)}", run["algo"],
                          str(run["timesteps"]), f"{run['wall_seconds']:.0f}",
                          f"{100 * (run.get('env_share') or 0):.0f} %",
                          str(run.get("env_kwargs") or "-"),
                          sel + shown, f"{size:.0f}"])
    return markdown_table(table, RUNS_COLUMNS) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--envs", nargs="+", default=None,
                    help="default: every env id with pretrained agents")
    ap.add_argument("--seeds", type=int, default=5, help="road seeds per corner plant (default 5)")
    ap.add_argument("--seconds", type=float, default=60.0,
                    help="episode length after the run-in [s] (default 60)")
    ap.add_argument("--out", default="results/table",
                    help="directory of the benchmark's files (default results/table)")
    ap.add_argument("--write", default=None, metavar="FILE", help="the full tables, between "
                    "the <!-- results --> markers of FILE (docs/results.md)")
    ap.add_argument("--headline", default=None, metavar="FILE", help="the short table, "
                    "between the <!-- headline --> markers of FILE (README.md)")
    ap.add_argument("--ray", action="store_true", help="each policy's episodes a Ray task "
                    "(agents.benchmark --ray; the same table)")
    ap.add_argument("--address", default=None, help="with --ray: the cluster's address")
    ap.add_argument("--runs", default=None, metavar="FILE", help="also write the pretrained "
                    "agents' records between the <!-- pretrained --> markers of FILE")
    args = ap.parse_args(argv)
    cmd = invocation("python benchmarks/results_table.py", argv)
    if args.runs:
        write_between_markers(args.runs, "<!-- pretrained -->", runs_table(), cmd)
    envs = args.envs or sorted(e for e in os.listdir(ROOT) if agent_dirs(e))
    parts, heads, total = [], [], 0.0
    for env_id in envs:
        text, wall, head = env_table(env_id, args.seeds, args.seconds, args.out, args.ray,
                                     args.address)
        parts.append(text)
        heads.append(head)
        total += wall
        print(text, flush=True)
    text = ("Corner plants, ISO class C at 20 m/s, test seeds, "
            f"{args.seconds:g}-s episodes; a_w: Wk-weighted r.m.s. body acceleration.  The "
            "bar: beat every baseline on a_w at each corner, with pitch, roll, tire load "
            "and the working space exceeded within 10 % of the best baseline's there; on "
            "the active cars (motor, Sharp) the bar asks for less: beat lqg, come within 5 % "
            "of the full-state lqr.  Left out: " + "; ".join(
                f"`{k}` ({v})" for k, v in EXCLUDED.items()) + ".\n\n" + "\n".join(parts))
    print(f"{total:.0f} s of benchmark episodes in all")
    if args.write:
        write_between_markers(args.write, MARK, text, cmd)
    head = ("Corner plants, ISO class C at 20 m/s, test seeds, "
            f"{args.seconds:g}-s episodes; a_w change against passive, and the best "
            "agent configuration's against the better privileged MPC (`mpc`, or on the MR "
            "cars `mpc_clipped` where it is better) and the sensor-level `mpc_kalman`, or "
            "their preview forms for an agent that reads the road ahead (IQM over "
            "training seeds x corners with a 95 % stratified-bootstrap interval; for a "
            "single run the mean over corners with a t-interval; negative: the agent is "
            "better).  The full tables: docs/results.md.\n\n"
            + markdown_table(heads, HEADLINE_COLUMNS))
    print(head)
    if args.headline:
        write_between_markers(args.headline, HEADLINE_MARK, head, cmd)


if __name__ == "__main__":
    main()
