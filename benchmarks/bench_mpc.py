"""Control steps per second of ``mpc`` against ``lqr`` in the same run, per car on one
core: the real-time target of ``mpc`` (at least 2,000 steps per second on
``HalfCarMR-v0`` at its default horizon) and the QP solver choice (DAQP against OSQP).

The observations are recorded once from an episode (class C at 20 m/s, the nominal
plant, the policy itself driving) and replayed to each policy, so that only ``predict`` is
timed (not the env); one car (``predict`` on a single observation) and a batch of
``--batch`` cars (one batched ``predict`` per step, the benchmark's way); blocks of the
policies interleaved, the median over ``--blocks`` blocks.  BLAS and numba on one
thread (``threadpoolctl``), as a benchmark worker runs.

Run: ``python benchmarks/bench_mpc.py [--envs HalfCarMR-v0 ...] [--steps 1000]
[--blocks 5] [--batch 16] [--write docs/baselines.md]`` (``--write`` replaces the text
between the ``<!-- bench mpc -->`` markers).
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium as gym
import numpy as np
from threadpoolctl import threadpool_limits

import baselines
import suspension_env  # noqa: F401  (registers the ids)
from agents.tables import markdown_table
from reports.markdown import invocation, write_between_markers
from suspension_env.command_line import description

#: (label, baseline, options): the rows of the table
POLICIES = (("lqr", "lqr", {}), ("mpc (DAQP, default horizon)", "mpc", {}),
            ("mpc (DAQP, horizon 40)", "mpc", {"horizon": 40}),
            ("mpc (OSQP, default horizon)", "mpc", {"solver": "osqp"}),
            ("mpc_kalman (DAQP)", "mpc_kalman", {}),
            ("mpc_kalman_preview (DAQP)", "mpc_kalman_preview", {}))


def recorded_observations(env_id: str, name: str, steps: int) -> np.ndarray:
    """The observations of one closed-loop episode of baseline ``name`` (its own env
    keywords; class C at 20 m/s, nominal plant, seed 1)."""
    env = gym.make(env_id, road="iso:C", speed=20.0, randomize=False,
                   max_episode_steps=steps, **baselines.env_kwargs(name, env_id))
    policy = baselines.make(name, env)
    o, _ = env.reset(seed=1)
    out = []
    for k in range(steps):
        out.append(o)
        a, _ = policy.predict(o, episode_start=np.array([k == 0]))
        o, *_ = env.step(a)
    return np.array(out)


def steps_per_second(env_id: str, name: str, options: dict, obs: np.ndarray,
                     batch: int) -> tuple[float, float]:
    """``(one car, batch)``: control steps per second per car."""
    env = gym.make(env_id, road="iso:C", speed=20.0, randomize=False,
                   **baselines.env_kwargs(name, env_id))
    policy = baselines.make(name, env, **options)
    t0 = time.perf_counter()
    for k, o in enumerate(obs):
        policy.predict(o, episode_start=np.array([k == 0]))
    single = len(obs) / (time.perf_counter() - t0)
    rows = np.repeat(obs[:, None, :], batch, axis=1)
    rows += 1e-3 * np.random.default_rng(0).standard_normal(rows.shape)  # (distinct cars)
    policy.reset()
    start = np.ones(batch, dtype=bool)
    t0 = time.perf_counter()
    for o in rows:
        policy.predict(o, episode_start=start)
        start[:] = False
    batched = len(obs) * batch / (time.perf_counter() - t0)
    return single, batched


def table(rows: list[dict], batch: int) -> str:
    """The rates per env and policy (``env``, ``policy``: its label, ``one`` and ``many``:
    steps per second of one car and per car of a batch of ``batch``)."""
    return markdown_table([[r["env"], r["policy"], f"{r['one']:,.0f}", f"{r['many']:,.0f}"]
                           for r in rows],
                          ["env", "policy", "steps/s, one car",
                           f"steps/s per car, batch of {batch}"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--envs", nargs="*", default=["HalfCarMR-v0"],
                    help="env ids to time (default HalfCarMR-v0)")
    ap.add_argument("--steps", type=int, default=1000,
                    help="control steps per measured block (default 1000)")
    ap.add_argument("--blocks", type=int, default=5, help="measured blocks per policy (default 5)")
    ap.add_argument("--batch", type=int, default=16, help="cars per batched predict (default 16)")
    ap.add_argument("--write", default=None, metavar="FILE",
                    help="Markdown file whose <!-- bench mpc --> block gets the table")
    args = ap.parse_args(argv)
    rows = []
    with threadpool_limits(1):
        import numba
        numba.set_num_threads(1)
        for env_id in args.envs:
            pols = [p for p in POLICIES if p[1] in baselines.available(env_id)]
            obs = {name: recorded_observations(env_id, name, args.steps)
                   for _, name, _ in pols}
            times = {label: [] for label, _, _ in pols}
            for _ in range(args.blocks):
                for label, name, options in pols:
                    times[label].append(steps_per_second(env_id, name, options, obs[name],
                                                         args.batch))
            for label, _, _ in pols:
                one, many = np.median(np.array(times[label]), axis=0)
                rows.append({"env": env_id, "policy": label, "one": one, "many": many})
                print(f"{env_id}, {label}: {one:,.0f} steps/s one car, {many:,.0f} per car "
                      f"in a batch", file=sys.stderr, flush=True)
    text = table(rows, args.batch)
    print(text)
    if args.write:
        write_between_markers(args.write, "<!-- bench mpc -->", text,
                              invocation("python benchmarks/bench_mpc.py", argv))


if __name__ == "__main__":
    main()
