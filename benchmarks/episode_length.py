"""How long must benchmark episodes be for stable ratios?

For each episode length, runs passive and skyhook on ``HalfCarMR-v0`` (class C, 20 m/s,
the nominal plant) over ``--seeds`` road seeds on the batched benchmark, and reports the
spread of the skyhook/passive ratio of ``a_w`` between single episodes and between the
means of pairs of episodes (0.84 and 0.93 were measured for two pairs of 10-s
episodes).

Run: ``python benchmarks/episode_length.py [--lengths 10 30 60] [--seeds 16]
[--write docs/agents.md]`` (``--write`` replaces the table between the
``<!-- episode_length -->`` markers).
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from agents import protocol
from agents.seeds import TEST_SEED_BASE
from agents.tables import markdown_table
from reports.markdown import invocation, write_between_markers
from suspension_env.command_line import description

MARK = "<!-- episode_length -->"


def ratios(seconds: float, seeds: int, env_id: str = "HalfCarMR-v0") -> np.ndarray:
    plants = protocol.plant_set(env_id, ["nominal"])
    episodes = [(plants[0][0], plants[0][1], TEST_SEED_BASE + k) for k in range(seeds)]
    aw = {}
    for name in ("passive", "skyhook"):
        _, make, kw = protocol.resolve_policy(name, env_id)
        rows = protocol.run_block(make, kw, env_id, "iso:C", 20.0, episodes, seconds)
        aw[name] = np.array([r["a_w"] for r in rows])
    return aw["skyhook"] / aw["passive"]


def table(results: list[tuple[float, np.ndarray]], seeds: int) -> str:
    """``[(episode length [s], ratios(...))]`` over ``seeds`` road seeds each: the ratio's
    mean, its spread between single episodes and between the means of pairs, and the
    95 % interval of the mean."""
    rows = []
    for s, r in results:
        pairs = r[: len(r) // 2 * 2].reshape(-1, 2).mean(axis=1)
        ci = 1.96 * r.std(ddof=1) / np.sqrt(len(r))
        rows.append([f"{s:g}", f"{r.mean():.3f}", f"{r.std(ddof=1):.3f}",
                     f"{pairs.min():.3f}-{pairs.max():.3f}", f"+-{ci:.3f}"])
    return markdown_table(rows, ["episode [s]", "ratio mean", "std, single episodes",
                                 "range over pairs",
                                 f"95 % CI of the mean over the {seeds} seeds"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--lengths", nargs="+", type=float, default=[10.0, 30.0, 60.0],
                    help="episode lengths to compare [s] (default 10 30 60)")
    ap.add_argument("--seeds", type=int, default=16, help="road seeds per length (default 16)")
    ap.add_argument("--write", type=pathlib.Path, default=None,
                    help="Markdown file whose marker block gets the table")
    args = ap.parse_args(argv)
    text = table([(s, ratios(s, args.seeds)) for s in args.lengths], args.seeds)
    print(text)
    if args.write is not None:
        write_between_markers(args.write, MARK, text,
                              invocation("python benchmarks/episode_length.py", argv))


if __name__ == "__main__":
    main()
