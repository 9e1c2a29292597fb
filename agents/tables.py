"""Markdown tables of the experiments' results: the benchmark's summary, the bar, the
aggregate over training seeds, the sweep's and the search's records, and the closing
table of ``train.py`` at the corner plants.  They format what ``agents.protocol`` and
``agents.stats`` computed.
"""

from __future__ import annotations

import numpy as np

from .policy import load_policy
from .protocol import ROAD, SECONDS, SEEDS, SPEED, corner_scores


def aggregate_markdown(agg: list[dict]) -> str:
    """The benchmark's ``aggregate.md``: each configuration's a_w change over its
    training seeds (``agents.stats.aggregate``), with its interval."""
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


def benchmark_markdown(summary: list[dict], reference: str = "passive") -> str:
    """The benchmark's ``summary.md``: a_w and the side metrics per policy, road, speed
    and plant group."""
    lines = ["| policy | road | speed [m/s] | plants | episodes | a_w [m/s^2] | vs passive | "
             "pitch acc [rad/s^2] | travel peak [mm] | working space exceeded [% of steps] | "
             "dynamic tire load ratio | terminated [share] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary:
        lines.append(
            f"| {r['policy']} | {r['road']} | {r['speed']:g} | {r['plants']} | "
            f"{r['episodes']} | {r['a_w']:.3f} +- {r['a_w_ci95']:.3f} | "
            f"{r[f'a_w_vs_{reference}_pct']:+.1f} % | {r['pitch_acc_rms']:.3f} | "
            f"{1e3 * r['travel_peak']:.1f} | "
            f"{100 * r['working_space_exceed_fraction']:.2f} | "
            f"{r['dynamic_tire_load_ratio']:.3f} | {r['terminated']:.2f} |")
    return "\n".join(lines) + "\n"



def sweep_markdown(rows: list[dict]) -> str:
    """The sweep's closing table (``agents.stats.seed_summary``'s rows)."""
    lines = ["| env | algorithm | seeds | final evaluation return | 95 % CI | per seed |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['env_id']} | {r['algo']} | {r['seeds']} | "
                     f"{r['final_eval_mean']:.1f} | +- {r['ci95_half_width']:.1f} | "
                     + ", ".join(f"{x:.1f}" for x in r["per_seed"]) + " |")
    return "\n".join(lines) + "\n"



def search_markdown(record: dict) -> str:
    """The record as a table: one row per candidate (means over its seeds), the reference
    baselines first."""
    refs = record["references"]
    passive = refs.get("passive", {}).get("a_w")

    def vs(a_w):
        return f"{100 * (a_w / passive - 1):+.1f} %" if passive else ""

    def mean(scores, key: str, scale: float = 1.0, digits: int = 3) -> str:
        """The mean of a metric over ``scores``; "-" where a record lacks it (validated
        before the metric was recorded under this name)."""
        values = [s[key] for s in scores if key in s]
        return f"{scale * np.mean(values):.{digits}f}" if len(values) == len(scores) else "-"

    def side(scores) -> str:
        return (f"{mean(scores, 'pitch_acc_rms')} | {mean(scores, 'dynamic_tire_load_ratio')} "
                f"| {mean(scores, 'working_space_exceed_fraction', 100, 2)} | "
                f"{mean(scores, 'travel_rms', 1e3, 1)}")
    lines = [f"{record['algo'].upper()} on {record['env_id']}, {record['timesteps']} steps "
             f"per run, training seeds {record['seeds']}, validation: "
             f"{record['validation']['corners']} corners x "
             f"{record['validation']['seeds_per_corner']} road seeds x "
             f"{record['validation']['seconds']:g} s, class C at 20 m/s; "
             f"{record['wall_seconds'] / 60:.0f} min of training in all.", "",
             "| candidate | changes | a_w [m/s^2] | vs passive | spread over seeds | "
             "pitch acc [rad/s^2] | dynamic tire load ratio | working space exceeded [% of "
             "steps] | travel r.m.s. [mm] | wall per run [s] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in refs.items():
        lines.append(f"| *{name}* | baseline | {s['a_w']:.3f} | {vs(s['a_w'])} | | "
                     f"{side([s])} | |")
    for name, cand in record["space"].items():
        runs = [r for r in record["runs"] if r["candidate"] == name]
        a_w = [r["a_w"] for r in runs]
        changes = ", ".join([f"{k}={v}" for k, v in cand["hyperparams"].items()]
                            + [f"{k}={v}" for k, v in cand["env_kwargs"].items()]) or "-"
        spread = f"{min(a_w):.3f}-{max(a_w):.3f}" if len(a_w) > 1 else ""
        lines.append(f"| {name} | {changes} | {np.mean(a_w):.3f} | {vs(np.mean(a_w))} | "
                     f"{spread} | {side(runs)} | "
                     f"{np.mean([r['wall_seconds'] for r in runs]):.0f} |")
    return "\n".join(lines) + "\n"



def corner_table(run_dir: str, baselines_: tuple = ("passive", "skyhook"),
                 seeds: int = SEEDS) -> str:
    """Markdown: the agent of ``run_dir`` against ``baselines_`` at every corner."""
    import baselines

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



__all__ = ["aggregate_markdown", "bar_markdown", "benchmark_markdown", "corner_table",
           "search_markdown", "sweep_markdown"]
