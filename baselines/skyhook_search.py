"""The skyhook gain search behind ``baselines.semi_active.C_SKY_DEFAULT``.

Run: ``python -m baselines.skyhook_search`` (about 5 s): the Wk-weighted r.m.s. heave
acceleration of skyhook (law "eq27") per gain on every MR env, ISO class C at 20 m/s,
nominal plant, 3 seeds of 10 s, as a Markdown table, and the best gain of each env.
"""

from __future__ import annotations

from suspension_env.envs import ENV_SPECS

from .semi_active import C_SKY_SEED000, skyhook_gain_search


def main() -> None:
    """Print the skyhook gain search of every MR env as a Markdown table."""
    ids = [i for i, s in ENV_SPECS.items() if s.pset.actuator.kind == "mr"]
    results = {i: skyhook_gain_search(i) for i in ids}
    gains = list(next(iter(results.values())))
    print("| c_sky [N s/m] | " + " | ".join(ids) + " |")
    print("|---" * (len(ids) + 1) + "|")
    for c in gains:
        label = "0 (passive)" if c == 0 else f"{c:g}" + (" (seed 000)" if c == C_SKY_SEED000
                                                         else "")
        print(f"| {label} | " + " | ".join(f"{results[i][c]:.4f}" for i in ids) + " |")
    best = {i: min((c for c in gains if c > 0), key=results[i].get) for i in ids}
    print("| optimum | " + " | ".join(f"{best[i]:g}" for i in ids) + " |")


if __name__ == "__main__":
    main()
