"""Thread settings, side by side in one run: PPO on ``SB3VecEnv`` and the raw vector env.

Why: on 2 cores PPO on ``SB3VecEnv("HalfCarMR-v0", num_envs=8)``
ran ~30x slower with the default thread settings than with ``NUMBA_NUM_THREADS=1
OMP_NUM_THREADS=1`` (numba's pool and torch's fought for the cores).  This script checks
that the defaults are now within 10 % of the best explicit setting, and whether
``PARALLEL_MIN_CARS`` (from that many cars on, the vector env uses numba's pool) is a
sensible threshold on the machine it runs on.

Run (from the repository root)::

    python benchmarks/bench_threads.py            # full run, ~4-5 minutes on 2 cores
    python benchmarks/bench_threads.py --quick    # ~1 minute, coarser
    python benchmarks/bench_threads.py --skip-vector        # only the PPO table
    python benchmarks/bench_threads.py --settings a,b,f     # a subset (letters below)
    python benchmarks/bench_threads.py --quick --background-load 1  # one core kept busy

Part 1, PPO training throughput: env steps per second of ``model.learn`` with
``PPO("MlpPolicy", SB3VecEnv("HalfCarMR-v0", num_envs=8), n_steps=256, batch_size=256,
n_epochs=4, device="cpu", seed=0)``.  Every measurement is a fresh subprocess (thread
settings only take effect before numba and torch are imported); it does a warm-up
``learn`` of one rollout (numba's cached kernels load, torch starts up), then times
``learn(total_timesteps=--timesteps)``; a callback stops it at the first rollout
boundary after ``--max-seconds`` so a slow setting cannot eat the time budget (the rate
is then over the rollouts done, each with its training phase).  Settings:

    a  defaults: no thread variables; the training code's
       ``agents.training.set_torch_threads("auto")`` gives torch one thread
    b  ``NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1``
    c  ``torch.set_num_threads(1)`` by the user (right after ``import torch``)
    d  ``OMP_NUM_THREADS=1`` only
    e  the old defaults: the env on numba's pool (``num_threads=2``) and torch's own
       thread count
    g  torch's own thread count, the env on one thread: what
       ``set_torch_threads("auto")`` avoids
    f  ``NUMBA_NUM_THREADS=1`` only (not in the default list)

The settings run in interleaved rounds (a, b, c, d, e, g, a, b, ...), so a busy machine
(another process on a core) hurts all of them alike; the table gives the median over
the rounds, the range, the background CPU use (cores busy with other processes during
the timed part, from ``/proc/stat``) and the thread counts each child ended up with.
The default / best ratio is given both from the medians and as the median of the
per-round ratios (paired, so less sensitive to load that changes between rounds).

Part 2, the raw ``SB3VecEnv.step`` (and the vector env's own ``step`` under it) without
a learner: car-steps/s for batch sizes 8 ... 4096 with the env's default thread choice,
``num_threads=1`` and ``num_threads=2``, interleaved block by block on one env per
batch size (switched by setting the vector env's ``num_threads`` attribute, which its
``step`` dispatches on; the trajectory does not depend on the thread count, so every
setting steps the same states; a block is a whole number of road-window refill periods,
and episodes are long enough that no car resets during the measurement).  Each round
is marked quiet or loaded by the other processes' CPU use during its blocks.
It runs in a subprocess with no thread variables, i.e. numba's default pool size.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

# (every process of the benchmark, the measuring children too, parses its command line;
# importing the package loads numba's module, not its thread pool)
from suspension_env.command_line import description

HERE = os.path.abspath(__file__)
ENV_ID = "HalfCarMR-v0"
NUM_ENVS = 8
PPO_KW = {"n_steps": 256, "batch_size": 256, "n_epochs": 4}
THREAD_VARS = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
               "OPENBLAS_NUM_THREADS")

#: letter -> (label, environment variables, what the child gives
#: ``agents.training.set_torch_threads`` before anything else: "auto", k, or None for
#: torch as it is, SB3VecEnv keywords)
SETTINGS = {
    "a": ("defaults", {}, "auto", {}),
    "b": ("NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1",
          {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}, "auto", {}),
    "c": ("torch.set_num_threads(1)", {}, 1, {}),
    "d": ("OMP_NUM_THREADS=1", {"OMP_NUM_THREADS": "1"}, "auto", {}),
    "e": ("old defaults: env num_threads=2, torch's own threads", {}, None,
          {"num_threads": 2}),
    "f": ("NUMBA_NUM_THREADS=1", {"NUMBA_NUM_THREADS": "1"}, "auto", {}),
    "g": ("torch's own threads", {}, None, {}),
}
EXPLICIT = "bcdf"  # the user-made thread settings the default is compared with


# --------------------------------------------------------------------- CPU accounting
class CpuMeter:
    """Wall time, this process's CPU time and the whole machine's busy CPU time (Linux
    ``/proc/stat``; elsewhere the background figure is None)."""

    def __init__(self):
        self.tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100

    def _busy(self):
        try:
            with open("/proc/stat") as f:
                v = [int(x) for x in f.readline().split()[1:]]
        except (OSError, ValueError):
            return None
        idle = v[3] + (v[4] if len(v) > 4 else 0)
        busy = sum(v[:8]) - idle  # user nice system idle iowait irq softirq steal
        return busy / self.tick

    def start(self):
        t = os.times()
        self._t0, self._own0, self._busy0 = time.perf_counter(), t.user + t.system, self._busy()

    def stop(self) -> dict:
        wall = time.perf_counter() - self._t0
        t = os.times()
        own = t.user + t.system - self._own0
        busy = self._busy()
        others = (None if busy is None or self._busy0 is None
                  else max(0.0, (busy - self._busy0 - own) / wall))
        return {"wall": wall, "own_cores": own / wall, "others_cores": others}


# --------------------------------------------------------------------- PPO child
def child_ppo(letter: str, timesteps: int, max_seconds: float) -> dict:
    _, _, torch_threads, env_kw = SETTINGS[letter]
    t_start = time.perf_counter()
    import torch

    from agents.training import set_torch_threads
    set_torch_threads(torch_threads)
    import numba
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from suspension_env.envs.sb3 import SB3VecEnv

    venv = SB3VecEnv(ENV_ID, num_envs=NUM_ENVS, **env_kw)
    model = PPO("MlpPolicy", venv, **PPO_KW, device="cpu", seed=0, verbose=0)
    rollout = PPO_KW["n_steps"] * NUM_ENVS
    t0 = time.perf_counter()
    model.learn(total_timesteps=rollout)  # warm-up: kernels load, torch starts up
    warm = time.perf_counter() - t0

    class StopAfter(BaseCallback):
        """Stops at the first step of a rollout once ``max_seconds`` have passed (so the
        timed part is whole rollouts, each with its training phase, plus one env step)."""

        def _on_training_start(self):
            self.t0 = time.perf_counter()

        def _on_step(self):
            first = (self.n_calls - 1) % PPO_KW["n_steps"] == 0
            return not (first and self.n_calls > 1
                        and time.perf_counter() - self.t0 > max_seconds)

    n0 = model.num_timesteps
    meter = CpuMeter()
    meter.start()
    model.learn(total_timesteps=timesteps, reset_num_timesteps=False, callback=StopAfter())
    m = meter.stop()
    steps = model.num_timesteps - n0
    torch_threads = torch.get_num_threads()
    try:
        layer = numba.threading_layer()
    except ValueError:  # numba's pool never started
        layer = "not started"
    # (numba.get_num_threads() would start the pool; with the 'omp' layer that also sets
    # the OpenMP thread count torch reads, so only the configured size is read here)
    return {"letter": letter, "steps": steps, "rate": steps / m["wall"], **m,
            "capped": steps < timesteps, "warmup_s": warm,
            "startup_s": t0 - t_start, "torch_threads": torch_threads,
            "numba_threads": numba.config.NUMBA_NUM_THREADS, "layer": layer,
            "env_threads": venv.venv.num_threads}


def run_child(letter: str, args) -> dict:
    _, env_vars, _, _ = SETTINGS[letter]
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    env.update(env_vars)
    cmd = [sys.executable, HERE, "--child-ppo", letter, "--timesteps", str(args.timesteps),
           "--max-seconds", str(args.max_seconds)]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        sys.exit(f"setting {letter} failed (exit {p.returncode}):\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def fmt_range(xs):
    return f"{min(xs):,.0f} - {max(xs):,.0f}"


def _markdown_table(rows, columns) -> str:
    """``agents.tables.markdown_table``, imported where a table is made (in the parent
    only): the module is also the children that measure, which import torch, ``agents``
    and stable-baselines3 themselves, inside the time they report."""
    from agents.tables import markdown_table
    return markdown_table(rows, columns)


def ppo_table(res: dict[str, list[dict]]) -> str:
    """Part 1's table: one row per setting letter of ``res`` (its children's results,
    ``child_ppo``, one per round): the median rate, its range and spread over the rounds,
    the steps timed, the warm-up, the CPU use and the thread counts of the last round."""
    rows = []
    for k, outs in res.items():
        rs = [o["rate"] for o in outs]
        med = statistics.median(rs)
        oth = [o["others_cores"] for o in outs if o["others_cores"] is not None]
        last = outs[-1]
        steps = sorted({o["steps"] for o in outs})
        steps_s = (str(steps[0]) if len(steps) == 1 else f"{steps[0]}-{steps[-1]}") + (
            " (capped)" if any(o["capped"] for o in outs) else "")
        rows.append([f"({k}) {SETTINGS[k][0]}", f"{med:,.0f}", fmt_range(rs),
                     f"{(max(rs) - min(rs)) / med:.0%}", steps_s,
                     f"{statistics.median(o['warmup_s'] for o in outs):.1f}",
                     f"{statistics.median(o['own_cores'] for o in outs):.2f}",
                     f"{(statistics.median(oth) if oth else float('nan')):.2f}",
                     f"{last['torch_threads']}", f"{last['numba_threads']}", f"{last['layer']}",
                     f"{last['env_threads']}"])
    return _markdown_table(rows, ["setting", "steps/s, median", "range over rounds", "spread",
                                  "steps timed", "warm-up [s]", "own CPU [cores]",
                                  "others' CPU [cores]", "torch threads", "numba threads",
                                  "numba layer", "env num_threads"])


def rounds_table(res: dict[str, list[dict]], rounds: int) -> str:
    """Part 1 per round: each setting's rate (and the others' CPU use) in each of the
    ``rounds`` rounds."""
    rows = [[f"({k})", *(f"{o['rate']:,.0f} ({o['others_cores']:.2f})"
                         if o["others_cores"] is not None else f"{o['rate']:,.0f}"
                         for o in outs)] for k, outs in res.items()]
    return _markdown_table(rows, ["setting", *(f"round {r + 1}" for r in range(rounds))])


def ppo_part(args):
    letters = args.settings
    print(f"## PPO on SB3VecEnv(\"{ENV_ID}\", num_envs={NUM_ENVS}), env steps/s of "
          f"model.learn\n")
    print(f"PPO(\"MlpPolicy\", n_steps={PPO_KW['n_steps']}, batch_size={PPO_KW['batch_size']}"
          f", n_epochs={PPO_KW['n_epochs']}, device=\"cpu\", seed=0); timed learn of "
          f"{args.timesteps} steps (stopped at a rollout boundary after "
          f"{args.max_seconds:g} s) after a one-rollout warm-up; {args.rounds} interleaved "
          f"rounds, one fresh process per measurement.\n", flush=True)
    res = {k: [] for k in letters}
    t0 = time.perf_counter()
    for r in range(args.rounds):
        for k in letters:
            out = run_child(k, args)
            res[k].append(out)
            if args.verbose:
                print(f"  round {r + 1} {k}: {out['rate']:,.0f} steps/s "
                      f"({out['steps']} steps, others {out['others_cores']}, "
                      f"warm-up {out['warmup_s']:.1f} s)", file=sys.stderr, flush=True)
    print(ppo_table(res))
    med = {k: statistics.median(o["rate"] for o in res[k]) for k in letters}
    print("\nper round, steps/s (others' CPU [cores] during the timed learn):\n")
    print(rounds_table(res, args.rounds))
    explicit = [k for k in letters if k in EXPLICIT]
    if "a" in letters and explicit:
        best = max(explicit, key=med.get)
        ratio = med["a"] / med[best]
        paired = statistics.median(
            res["a"][r]["rate"] / max(res[k][r]["rate"] for k in explicit)
            for r in range(args.rounds))
        verdict = "within" if ratio >= 0.9 else "NOT within"
        print(f"\ndefault / best explicit setting ({best}: {SETTINGS[best][0]}): "
              f"{ratio:.2f} from the medians, {paired:.2f} as the median of the per-round "
              f"ratios; the default is {verdict} 10 % of the best (target >= 0.90).")
    for k in "eg":
        if k in letters and "a" in letters:
            print(f"default / ({k}) {SETTINGS[k][0]}: {med['a'] / med[k]:.2f}x")
    print(f"\n(part 1 took {time.perf_counter() - t0:.0f} s)\n", flush=True)
    return res


# --------------------------------------------------------------------- vector child
def child_vector(sizes, rounds: int, block_s: float) -> dict:
    import numba
    import numpy as np

    from suspension_env.envs.sb3 import SB3VecEnv
    from suspension_env.envs.vector import PARALLEL_MIN_CARS

    meter = CpuMeter()
    pool = min(2, numba.config.NUMBA_NUM_THREADS)
    out = {"numba_threads": numba.get_num_threads(), "pool": pool,
           "parallel_min_cars": PARALLEL_MIN_CARS, "rows": []}
    for N in sizes:
        t0 = time.perf_counter()
        venv = SB3VecEnv(ENV_ID, num_envs=N, max_episode_steps=10**7)  # no resets
        venv.seed(0)
        venv.reset()
        make_s = time.perf_counter() - t0
        inner = venv.venv
        default = inner.num_threads
        a = np.random.default_rng(0).uniform(-1, 1, (N, *venv.action_space.shape))
        modes = {"default": default, "1": 1, "2": pool}
        # calibrate: steps per block, about block_s long and a multiple of the
        # road-window refill period (all cars refill on the same step, a Python loop over
        # the cars), so that every block holds the same number of refills
        for nt in (1, pool):
            inner.num_threads = nt
            for _ in range(8):
                venv.step(a)
        inner.num_threads = 1
        t = time.perf_counter()
        for _ in range(32):
            venv.step(a)
        per_step = (time.perf_counter() - t) / 32
        period = inner.ROAD_CHUNK_STEPS
        steps = max(1, round(block_s / per_step / period)) * period
        rates = {f"{w}/{m}": [] for w in ("adapter", "vector") for m in modes}
        others = {k: [] for k in rates}  # per block: cores busy with other processes
        dones = 0
        for _ in range(rounds):
            for m, nt in modes.items():
                inner.num_threads = nt  # the attribute step() dispatches on
                for w, stepper in (("adapter", venv.step), ("vector", inner.step)):
                    meter.start()
                    for _ in range(steps):
                        dones += stepper(a)[2].sum()
                    c = meter.stop()
                    rates[f"{w}/{m}"].append(N * steps / c["wall"])
                    others[f"{w}/{m}"].append(c["others_cores"])
        inner.num_threads = default
        venv.close()
        out["rows"].append({"N": N, "default": default, "steps": steps, "make_s": make_s,
                            "dones": int(dones), "rates": rates, "others": others})
    return out


def _vector_stats(row: dict, w: str, quiet: float) -> tuple[dict, dict]:
    """One batch size of ``child_vector``'s rows, stepper ``w`` ("adapter" or "vector"):
    the median rate per mode (``{"default", "1", "2"}``) and the per-round ratios of the
    pool's block to the calling thread's, split into quiet and loaded rounds (quiet: other
    processes kept fewer than ``quiet`` cores busy during both blocks)."""
    R, O = row["rates"], row["others"]
    m = {k: statistics.median(R[f"{w}/{k}"]) for k in ("default", "1", "2")}
    # paired per round: the pool's block against the calling thread's block, the
    # round counted as quiet if neither block saw another process busy
    split = {"quiet": [], "loaded": []}
    for r1, r2, o1, o2 in zip(R[f"{w}/1"], R[f"{w}/2"], O[f"{w}/1"], O[f"{w}/2"]):
        load = max(o1 or 0.0, o2 or 0.0)
        split["quiet" if load < quiet else "loaded"].append(r2 / r1)
    return m, split


def vector_table(rows: list[dict], w: str, quiet: float) -> str:
    """Part 2's table of stepper ``w`` ("adapter" or "vector"): one row per batch size of
    ``child_vector``'s ``rows``."""
    cells = []
    for row in rows:
        m, split = _vector_stats(row, w, quiet)
        cell = {k: (f"{statistics.median(v):.2f} (n={len(v)})" if v else "-")
                for k, v in split.items()}
        cells.append([f"{row['N']}", f"{row['default']}", f"{m['default']:,.0f}",
                      f"{m['1']:,.0f}", f"{m['2']:,.0f}", f"{m['2'] / m['1']:.2f}",
                      cell["quiet"], cell["loaded"], fmt_range(row["rates"][f"{w}/1"]),
                      fmt_range(row["rates"][f"{w}/2"])])
    return _markdown_table(cells, ["cars", "default uses", "default", "num_threads=1",
                                   "num_threads=2", "2 / 1", "2 / 1, quiet rounds",
                                   "2 / 1, loaded rounds", "range 1", "range 2"])


def vector_part(args):
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    cmd = [sys.executable, HERE, "--child-vector", ",".join(map(str, args.sizes)),
           "--vector-rounds", str(args.vector_rounds), "--block-seconds",
           str(args.block_seconds)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if p.returncode != 0:
        sys.exit(f"vector benchmark failed (exit {p.returncode}):\n{p.stderr}")
    out = json.loads(p.stdout.strip().splitlines()[-1])
    min_cars = out["parallel_min_cars"]
    print(f"## Raw env steps, car-steps/s (median of {args.vector_rounds} interleaved "
          f"blocks of ~{args.block_seconds:g} s; numba's pool: {out['numba_threads']} "
          f"threads; PARALLEL_MIN_CARS = {min_cars})\n")
    quiet = args.quiet_below
    pays = {}
    for w, title in (("adapter", "SB3VecEnv.step (the adapter: infos, same-step resets)"),
                     ("vector", "SuspensionVectorEnv.step (the batched env under it)")):
        print(f"### {title}\n")
        print(vector_table(out["rows"], w, quiet))
        pays[w] = {}
        for row in out["rows"]:
            m, split = _vector_stats(row, w, quiet)
            pays[w][row["N"]] = (statistics.median(split["quiet"]) if split["quiet"]
                                 else None, m["2"] / m["1"])
        print()
    print(f"(a round is quiet when other processes kept fewer than {quiet:g} cores busy "
          "during both of its blocks)\n")

    def from_on(ratios):  # smallest N from which on every measured size gains > 10 %
        Ns = sorted(n for n, r in ratios.items() if r is not None)
        ok = [n for n in Ns if all(ratios[k] > 1.1 for k in Ns if k >= n)]
        missing = sorted(n for n, r in ratios.items() if r is None)
        return ((f"{ok[0]} cars" if ok else "none of the sizes measured")
                + (f" (no data at {missing})" if missing else ""))

    print(f"smallest batch from which on numba's pool is > 10 % faster than the calling "
          f"thread (PARALLEL_MIN_CARS = {min_cars}):\n")
    for w in ("vector", "adapter"):
        print(f"- {w} step: quiet rounds: {from_on({n: q for n, (q, _) in pays[w].items()})};"
              f" medians of all blocks: {from_on({n: a for n, (_, a) in pays[w].items()})}")
    print()
    print("(steps per block, a multiple of the road-window refill period: "
          + ", ".join(f"{r['N']}: {r['steps']}" for r in out["rows"])
          + f"; car resets during the blocks: {sum(r['dones'] for r in out['rows'])}; "
          f"part 2 took {time.perf_counter() - t0:.0f} s)\n")


# --------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--quick", action="store_true",
                    help="~1 minute: 2 rounds of settings a, b, g, short runs, 3 sizes")
    ap.add_argument("--settings", default=None,
                    help="comma-separated letters (default a,b,c,d,e,g)")
    ap.add_argument("--rounds", type=int, default=None, help="PPO rounds (default 4)")
    ap.add_argument("--timesteps", type=int, default=None,
                    help="timed PPO env steps per measurement (default 49152)")
    ap.add_argument("--max-seconds", type=float, default=None,
                    help="stop a timed learn at the next rollout after this (default 8)")
    ap.add_argument("--sizes", default=None,
                    help="vector batch sizes (default 8,32,64,128,256,512,1024,4096)")
    ap.add_argument("--vector-rounds", type=int, default=None, help="default 5")
    ap.add_argument("--block-seconds", type=float, default=None, help="default 0.25")
    ap.add_argument("--quiet-below", type=float, default=0.25,
                    help="a vector round is 'quiet' below this many cores of other load")
    ap.add_argument("--background-load", type=int, default=0, metavar="K",
                    help="run K busy-loop processes alongside (a busy machine on purpose)")
    ap.add_argument("--skip-ppo", action="store_true", help="skip the PPO training measurements")
    ap.add_argument("--skip-vector", action="store_true", help="skip the vector-env measurements")
    ap.add_argument("-v", "--verbose", action="store_true",
                    help="each PPO measurement on stderr as it finishes")
    ap.add_argument("--child-ppo", help=argparse.SUPPRESS)
    ap.add_argument("--child-vector", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    q = args.quick
    for name, full, quick in (("settings", "a,b,c,d,e,g", "a,b,g"), ("rounds", 4, 2),
                              ("timesteps", 49152, 4096), ("max_seconds", 8.0, 1.0),
                              ("sizes", "8,32,64,128,256,512,1024,4096", "8,256,1024"),
                              ("vector_rounds", 5, 3), ("block_seconds", 0.25, 0.1)):
        if getattr(args, name) is None:
            setattr(args, name, quick if q else full)
    if args.child_ppo:
        print(json.dumps(child_ppo(args.child_ppo, args.timesteps, args.max_seconds)))
        return
    if args.child_vector:
        sizes = [int(s) for s in args.child_vector.split(",")]
        print(json.dumps(child_vector(sizes, args.vector_rounds, args.block_seconds)))
        return
    args.settings = [s.strip() for s in args.settings.split(",") if s.strip()]
    bad = [s for s in args.settings if s not in SETTINGS]
    if bad:
        ap.error(f"unknown settings {bad}; choose from {sorted(SETTINGS)}")
    args.sizes = [int(s) for s in str(args.sizes).split(",")]
    t0 = time.perf_counter()
    print(f"# Thread settings ({os.cpu_count()} CPUs, load average "
          f"{_loadavg()}; python {sys.version.split()[0]})\n")
    inherited = {k: os.environ[k] for k in THREAD_VARS if k in os.environ}
    if inherited:
        print(f"(removed from the children's environment: {inherited})\n")
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
            for _ in range(args.background_load)]
    if hogs:
        print(f"({len(hogs)} busy-loop process(es) run alongside, emulating a busy "
              "machine)\n")
    try:
        if not args.skip_ppo:
            ppo_part(args)
        if not args.skip_vector:
            vector_part(args)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    print(f"total {time.perf_counter() - t0:.0f} s; load average at the end {_loadavg()}")


def _loadavg():
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


if __name__ == "__main__":
    main()
