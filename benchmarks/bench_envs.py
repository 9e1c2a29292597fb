"""Environment speed, side by side with gymnasium's Pendulum-v1 in the same run.

Targets (:data:`TARGETS`): a single env at least as many steps/s as Pendulum-v1 on
every id, each step including its share of the resets (one per 1000-step episode);
``reset()`` with a new parameter draw on an ISO road at most 0.5 ms on every id; the
vector env at N = 4096 on ``HalfCarMR-v0`` at least 0.5 M car-steps/s over 300 steps
(road refills included) and at least 0.4 M with the autoresets of 10-s episodes (the
measured rate with one car reset per 1000 car-steps added at the measured per-car
reset time).

Run: ``python benchmarks/bench_envs.py [--steps 3000] [--blocks 5] [--num-envs 4096]
[--vector-steps 300] [--skip-single] [--write docs/envs.md] [--details docs/envs.md]``
(``--write`` replaces the summary between the ``<!-- bench envs -->`` markers,
``--details`` the full tables between the ``<!-- bench envs details -->`` markers).

Each measurement alternates blocks of the env under test and of Pendulum-v1 (both made
with ``gymnasium.make``, so both carry the standard wrappers) and reports medians over
the blocks, which keeps a busy machine from favouring either side; the resets are
timed in a block of 20 after each pair, and the figure is the median of the blocks'
medians.
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium as gym
import numpy as np

import suspension_env  # noqa: F401  (registers the ids)
from agents.tables import markdown_table
from reports.markdown import invocation, write_between_markers
from suspension_env.command_line import description
from suspension_env.envs import ENV_SPECS

#: the targets: single env / Pendulum-v1, reset [ms], vector env car-steps/s (refills;
#: autoresets)
TARGETS = {"ratio": 1.0, "reset_ms": 0.5, "vector": 0.5e6, "vector_resets": 0.4e6}


def steps_per_second(env, actions) -> float:
    t0 = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return len(actions) / (time.perf_counter() - t0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--steps", type=int, default=3000,
                    help="steps per measured block (default 3000)")
    ap.add_argument("--blocks", type=int, default=5,
                    help="interleaved blocks per env and Pendulum-v1 (default 5)")
    ap.add_argument("--num-envs", type=int, default=4096,
                    help="cars in the vector env (default 4096)")
    ap.add_argument("--vector-steps", type=int, default=300,
                    help="vector env steps per measurement (one run, mean rate)")
    ap.add_argument("--episode-steps", type=int, default=1000,
                    help="episode length for the steady-state vector figure")
    ap.add_argument("--skip-single", action="store_true", help="only the vector env")
    ap.add_argument("--write", help="Markdown file whose <!-- bench envs --> block gets "
                    "the summary")
    ap.add_argument("--details", help="Markdown file whose <!-- bench envs details --> "
                    "block gets the full tables")
    args = ap.parse_args(argv)
    ratios, resets_ms, vector = {}, {}, {}
    single, batched = [], []  # the rows of the two tables (each measurement on stderr)
    pend = gym.make("Pendulum-v1")
    pend.reset(seed=0)
    pa = [pend.action_space.sample() for _ in range(args.steps)]
    for env_id in () if args.skip_single else ENV_SPECS:
        env = gym.make(env_id)
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        shape = env.action_space.shape
        for label, acts in (("zero", [np.zeros(shape, np.float32)] * args.steps),
                            ("random", list(rng.uniform(-1, 1, (args.steps,) + shape)
                                            .astype(np.float32)))):
            e_rates, p_rates, resets = [], [], []
            for _ in range(args.blocks):
                e_rates.append(steps_per_second(env, acts))
                p_rates.append(steps_per_second(pend, pa))
                # 20 resets after each pair of step blocks, their median per block: a
                # slow spell of the machine then moves one block's figure, not all
                block = []
                for _ in range(20):
                    t0 = time.perf_counter()
                    env.reset()
                    block.append(time.perf_counter() - t0)
                resets.append(np.median(block))
            e, p, reset = np.median(e_rates), np.median(p_rates), np.median(resets)
            single.append({"env": env_id, "actions": label, "rate": float(e),
                           "pendulum": float(p), "reset_s": float(reset)})
            print(f"{env_id}, {label} actions: {e:,.0f} steps/s (Pendulum-v1 {p:,.0f}), "
                  f"reset {reset * 1e6:.0f} us", file=sys.stderr, flush=True)
            ratios[env_id] = min(ratios.get(env_id, np.inf), e / p)
            resets_ms[env_id] = max(resets_ms.get(env_id, 0.0), reset * 1e3)
    print(single_table(single) + "\n", flush=True)
    N = args.num_envs
    # the last row: one physics step per action (physics_dt = control_dt = 10 ms), to
    # show how much of the cost is the 10 physics steps of the default
    for env_id, kw in (("HalfCarMR-v0", {}), ("HalfCarSharp-v0", {}),
                       ("HalfCarMR-v0", {"physics_dt": 0.01})):
        venv = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **kw)
        t0 = time.perf_counter()
        venv.reset(seed=0)
        t_reset = time.perf_counter() - t0
        rng = np.random.default_rng(0)
        shape = venv.action_space.shape
        for label, act in (("zero", np.zeros(shape)), ("random", rng.uniform(-1, 1, shape))):
            venv.step(act)
            # one long run: it includes the cars' road-window refills (every
            # SuspensionVectorEnv.ROAD_CHUNK_STEPS steps), which a short one misses
            t0 = time.perf_counter()
            for _ in range(args.vector_steps):
                venv.step(act)
            rate = N * args.vector_steps / (time.perf_counter() - t0)
            u = venv.unwrapped
            t0 = time.perf_counter()
            for i in range(min(N, 200)):  # an autoreset of one car, as the step does it
                u.reset_car(i)
            t_car = (time.perf_counter() - t0) / min(N, 200)
            # steady state: each car resets once per episode
            both = 1.0 / (1.0 / rate + t_car / args.episode_steps)
            name = env_id + "".join(f", {k}={v}" for k, v in kw.items())
            batched.append({"env": name, "actions": label, "rate": rate, "car_reset_s": t_car,
                            "both": both, "reset_s": t_reset})
            print(f"{name}, {label} actions: {rate:,.0f} car-steps/s, {both:,.0f} with the "
                  f"resets", file=sys.stderr, flush=True)
            if env_id == "HalfCarMR-v0" and not kw:
                old = vector.get("rate", (np.inf, np.inf))
                vector["rate"] = (min(old[0], rate), min(old[1], both))
    vector_text = vector_table(batched, N, args.episode_steps)
    print(vector_text, flush=True)
    command = invocation("python benchmarks/bench_envs.py", argv)
    if args.details:
        write_between_markers(args.details, "<!-- bench envs details -->",
                              single_table(single) + "\n\n" + vector_text, command)
    if args.write:
        write_between_markers(args.write, "<!-- bench envs -->",
                              summary(ratios, resets_ms, vector, N), command)


def single_table(rows: list[dict]) -> str:
    """The single env against Pendulum-v1: one row per env id and actions (``env``,
    ``actions``, ``rate`` and ``pendulum`` [steps/s], ``reset_s``: the median reset)."""
    return markdown_table(
        [[r["env"], r["actions"], f"{r['rate']:,.0f}", f"{r['pendulum']:,.0f}",
          f"{r['rate'] / r['pendulum']:.2f}", f"{r['reset_s'] * 1e6:.0f}"] for r in rows],
        ["env", "actions", "env steps/s", "Pendulum-v1 steps/s", "ratio", "reset [us]"])


def vector_table(rows: list[dict], n: int, episode_steps: int) -> str:
    """The vector env of ``n`` cars: one row per env (its keywords in ``env``) and actions
    (``rate`` [car-steps/s], ``car_reset_s``: one car's reset, ``both``: the rate with one
    reset per car and ``episode_steps`` steps, ``reset_s``: the vector env's reset)."""
    return markdown_table(
        [[r["env"], r["actions"], f"{r['rate']:,.0f}", f"{r['car_reset_s'] * 1e6:.0f}",
          f"{r['both']:,.0f}", f"{r['reset_s']:.2f}"] for r in rows],
        [f"vector env, N = {n}", "actions", "car-steps/s (no autoresets)",
         "per-car reset [us]", f"car-steps/s incl. resets, {episode_steps}-step episodes",
         "vector reset [s]"])


def summary(ratios: dict, resets_ms: dict, vector: dict, n: int) -> str:
    """The targets against the measured figures (worst over the actions), one row each."""
    def met(ok: bool) -> str:
        return "met" if ok else "**not met**"

    rows = []
    if ratios:
        lo = min(ratios, key=ratios.get)
        rows.append(["single env steps/s / Pendulum-v1, every id (resets included)",
                     f">= {TARGETS['ratio']:.1f}",
                     ", ".join(f"{k.removesuffix('-v0')} {v:.2f}" for k, v in ratios.items()),
                     met(ratios[lo] >= TARGETS['ratio'])])
        hi = max(resets_ms, key=resets_ms.get)
        rows.append(["`reset()`, new parameter draw, ISO road [ms]",
                     f"<= {TARGETS['reset_ms']}",
                     ", ".join(f"{k.removesuffix('-v0')} {v:.2f}"
                               for k, v in resets_ms.items()),
                     met(resets_ms[hi] <= TARGETS['reset_ms'])])
    if vector:
        rate, both = vector["rate"]
        rows.append([f"vector env, N = {n}, `HalfCarMR-v0`, 300 steps with refills",
                     f">= {TARGETS['vector'] / 1e6:.1f} M car-steps/s", f"{rate / 1e6:.2f} M",
                     met(rate >= TARGETS['vector'])])
        rows.append(["the same with the autoresets of 10-s episodes",
                     f">= {TARGETS['vector_resets'] / 1e6:.1f} M car-steps/s",
                     f"{both / 1e6:.2f} M", met(both >= TARGETS['vector_resets'])])
    return markdown_table(rows, ["measure", "target",
                                 "measured (worst over zero and random actions)", ""])


if __name__ == "__main__":
    main()
