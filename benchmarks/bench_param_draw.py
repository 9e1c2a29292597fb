"""Cost of a new parameter draw: sample the uncertain parameters, build plant + actuator,
discretise it exactly (ZOH).  Target: at most 200 us for the seed-000 half car.

Run: ``python benchmarks/bench_param_draw.py [--reps 5000] [--dt 0.001]``

For context it also times the same model through python-control (``ct.ss`` +
``StateSpace.sample``) and a bare ``scipy.linalg.expm`` of the ZOH block, and a draw
that misses the mass-scaling cache (stiffnesses change too, as in seed 001).
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np
from scipy.linalg import expm

from agents.tables import markdown_table
from suspension_env.command_line import description
from suspension_env.physics import get_parameter_set, zoh
from suspension_env.physics.model import _MASS_CACHE


def timeit(fn, reps: int) -> np.ndarray:
    for _ in range(min(200, reps)):
        fn()
    out = np.empty(reps)
    for i in range(reps):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out * 1e6


def table(timings: list[tuple[str, np.ndarray]]) -> str:
    """``[(what, times [us])]`` as a table: the median, 10th and 90th percentile of each."""
    return markdown_table([[label, f"{np.median(us):.1f}", f"{np.percentile(us, 10):.1f}",
                            f"{np.percentile(us, 90):.1f}"] for label, us in timings],
                          ["what (times in microseconds)", "median", "p10", "p90"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--reps", type=int, default=5000,
                    help="parameter draws per plant (default 5000)")
    ap.add_argument("--dt", type=float, default=1e-3, help="physics step [s]")
    args = ap.parse_args(argv)
    import control as ct

    rng = np.random.default_rng(0)
    print(f"python {platform.python_version()}, numpy {np.__version__}, "
          f"control {ct.__version__}, {platform.machine()}, dt = {args.dt} s")
    timings = []  # (what, times [us]): the table's rows
    for name in ("seed000_halfcar_mr", "seed002_halfcar_sharp", "seed002_fullcar_sharp",
                 "seed001_quarter_motor"):
        pset = get_parameter_set(name)

        def draw(pset=pset):
            m = pset.linear_model(pset.sample(rng))
            return zoh(m.A, m.B, args.dt)

        tag = "TARGET <= 200 us: " if name == "seed000_halfcar_mr" else ""
        timings.append((f"{tag}{name}: sample + build + ZOH", timeit(draw, args.reps)))

    pset = get_parameter_set("seed000_halfcar_mr")
    v = pset.sample(rng)
    m = pset.linear_model(v)
    timings.append(("  of which: sample the uncertain parameters",
                    timeit(lambda: pset.sample(rng), args.reps)))
    timings.append(("  of which: sample + build plant + actuator (no ZOH)",
                    timeit(lambda: pset.linear_model(pset.sample(rng)), args.reps)))
    timings.append(("  of which: exact ZOH (scipy expm of the block)",
                    timeit(lambda: zoh(m.A, m.B, args.dt), args.reps)))

    def miss():  # k_f changes too: the mass-scaling cache cannot help
        vals = pset.sample(rng)
        vals["k_f"] = float(rng.uniform(20000, 28000))
        mm = pset.linear_model(vals)
        return zoh(mm.A, mm.B, args.dt)

    timings.append(("seed000 draw that also changes k_f (cache miss)",
                    timeit(miss, args.reps)))
    _MASS_CACHE.clear()
    n, k = m.B.shape
    blk = np.zeros((n + k, n + k))
    blk[:n, :n], blk[:n, n:] = m.A * args.dt, m.B * args.dt
    timings.append(("reference: bare scipy.linalg.expm of the 16x16 ZOH block",
                    timeit(lambda: expm(blk), args.reps)))
    reps = max(50, args.reps // 20)
    timings.append(("reference: python-control ct.ss(named) + .sample(dt, 'zoh')",
                    timeit(lambda: m.to_statespace().sample(args.dt, "zoh"), reps)))
    print(table(timings))


if __name__ == "__main__":
    main()
