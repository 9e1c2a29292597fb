"""The recorded search behind the defaults of ``lqr``/``lqg`` (``comfort``, the effort
scale) and ``mpc`` (effort scale, travel weight, horizon, the semi-active form), on
validation episodes only.

Every candidate runs the same episodes: ``--seeds`` plants drawn from the env's
uncertainty set and ``--corners`` of its corner plants (both with a generator seeded
``agents.seeds.VALIDATION_SEED_BASE``), each with its own road seed
``VALIDATION_SEED_BASE + k`` (the agents' validation seeds, never the benchmark's test
seeds), ISO class C at 20 m/s, ``--seconds`` episodes, all cars of
a candidate in one vector env with one batched ``predict`` per step.  The score is the
mean episode return under the env's default reward (the cost both designs weight),
with ``a_w`` beside it.  A robustness screen runs every candidate on every corner plant
of the box on two roads for 10 s as well; a candidate with an episode that ended early there or in
the validation episodes (at the bump stop, or a loop that diverged) ranks below every
one without.

Stages per env id:

1. ``lqr`` and ``lqg`` with ``comfort`` "wk" and "heave" at effort scales 1, 100, 1e4;
2. ``mpc`` (horizon 20) at effort scales 1, 10, ..., 1e5 and travel weights 0.1,
   1, 10; then horizons 10, 20, 40 at the best of those, on class D (where the
   working space binds; on class C the three are level), the shortest within 0.2 % of
   the best return;
3. on the MR cars, at the chosen weights: the semi-active constraint in the problem
   (1, 2 and 3 SQP passes) against the clipped form.

Run: ``python benchmarks/design_search.py [--envs ...] [--seeds 6] [--corners 4]
[--seconds 10] [--write docs/baselines.md]`` (``--write`` replaces the text between the
``<!-- design search -->`` markers).  About 6 minutes for every env id on one core.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import baselines
import suspension_env  # noqa: F401  (registers the ids)
from agents.seeds import VALIDATION_SEED_BASE
from agents.tables import markdown_table
from reports.markdown import invocation, write_between_markers
from suspension_env.command_line import description
from suspension_env.envs import ENV_SPECS
from suspension_env.envs.vector import SuspensionVectorEnv

MARK = "<!-- design search -->"
EFFORT_LQR = (1.0, 100.0, 1e4)
EFFORT_MPC = (1.0, 10.0, 100.0, 1e3, 1e4, 1e5)
TRAVEL_MPC = (0.1, 1.0, 10.0)
HORIZONS = (10, 20, 40)
HORIZON_TOLERANCE = 0.002  #: a return within 0.2 % of the best counts as level
SCREEN_SECONDS = 10.0  #: the episodes of the robustness screen at every corner plant
SCREEN_ROADS = 2  #: road seeds per corner plant in the screen
SCREEN_SEED_SPACING = 1000  #: between the screen's road seeds of one corner
SQP = (1, 2, 3)


def episodes(env_id: str, seeds: int, corners: int) -> list[tuple[dict, int]]:
    """``[(params, road seed)]``: ``seeds`` plants drawn from the uncertainty set with the
    validation generator and ``corners`` of its corner plants picked by it (a design that
    ends an episode at a corner of the box is not a robust one), one validation road
    seed each."""
    import gymnasium as gym
    uw = gym.make(env_id).unwrapped
    rng = np.random.default_rng(VALIDATION_SEED_BASE)
    plants = [uw.parameter_set.sample(rng) for _ in range(seeds)]
    box = uw.corner_params()
    plants += [box[i] for i in rng.choice(len(box), size=min(corners, len(box)),
                                          replace=False)]
    return [(p, VALIDATION_SEED_BASE + k) for k, p in enumerate(plants)]


def score(env_id: str, name: str, options: dict, eps, seconds: float,
          road: str = "iso:C") -> dict:
    """Mean return and ``a_w`` of baseline ``name`` with ``options`` over ``eps``."""
    import gymnasium as gym
    kw = {"road": road, "speed": 20.0, "episode_seconds": seconds, "randomize": False,
          **baselines.env_kwargs(name, env_id)}
    venv = SuspensionVectorEnv(env_id, len(eps), **kw)
    obs = np.stack([venv.reset_car(i, seed=s, options={"params": p})[0]
                    for i, (p, s) in enumerate(eps)])
    policy = baselines.make(name, gym.make(env_id, **kw), **options)
    policy.reset()
    total = np.zeros(len(eps))
    alive = np.ones(len(eps), dtype=bool)
    aw = np.zeros(len(eps))
    start = np.ones(len(eps), dtype=bool)
    t0 = time.perf_counter()
    ended = np.zeros(len(eps), dtype=bool)
    while alive.any():
        action, _ = policy.predict(obs, episode_start=start)
        # (a car whose episode ended drives on, autoreset, with a fresh controller: its
        # actions are not scored, and a loop that diverged must not stop the others)
        action = np.where(alive[:, None], np.asarray(action).reshape(len(eps), -1), 0.0)
        diverged = alive & ~np.isfinite(action).all(axis=1)  # (the controller's own state)
        if diverged.any():
            ended[diverged], alive[diverged] = True, False
            aw[diverged] = np.inf
            action[diverged] = 0.0
        obs, reward, term, trunc, info = venv.step(action)
        total += np.where(alive, reward, 0.0)
        start = term | trunc
        for i in np.flatnonzero((term | trunc) & alive):
            aw[i] = info["episode_metrics"]["a_w"][i]
            ended[i] = term[i]
            alive[i] = False
    venv.close()
    return {"return": float(total.mean()), "a_w": float(aw.mean()),
            "ended": int(ended.sum()), "seconds": time.perf_counter() - t0}


def _fmt(options: dict) -> str:
    return ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                     for k, v in options.items())


def search(env_id: str, seeds: int, corners: int, seconds: float,
           log=print) -> tuple[list, dict]:
    """The rows ``(baseline, options, score)`` of every stage and the chosen options."""
    eps = episodes(env_id, seeds, corners)
    import gymnasium as gym
    box = gym.make(env_id).unwrapped.corner_params()
    screen_eps = [(c, VALIDATION_SEED_BASE + SCREEN_SEED_SPACING * r + k)
                  for r in range(SCREEN_ROADS) for k, c in enumerate(box)]
    rows, chosen = [], {}

    def run(name, options, road="iso:C"):
        """The candidate's rank: episodes ended early (at the bump stop, or diverged)
        first, then the return (an episode cut short sums fewer rewards)."""
        s = score(env_id, name, options, eps, seconds, road)
        # (the screen: every corner of the box, SCREEN_SECONDS on the same road)
        s["screen_ended"] = score(env_id, name, options, screen_eps, SCREEN_SECONDS,
                                  road)["ended"]
        rows.append((name, {**options, "road": road} if road != "iso:C" else options, s))
        log(f"{env_id} {name} {_fmt(options)} on {road}: return {s['return']:.2f}, a_w "
            f"{s['a_w']:.4f}, ended {s['ended']}, at the corners {s['screen_ended']} "
            f"({s['seconds']:.0f} s)")
        return (-s["screen_ended"] - s["ended"], s["return"])

    for name in ("lqr", "lqg"):
        best = max(((c, e) for c in ("wk", "heave") for e in EFFORT_LQR),
                   key=lambda ce: run(name, {"comfort": ce[0], "effort_scale": ce[1]}))
        chosen[name] = {"comfort": best[0], "effort_scale": best[1]}
    fixed = {"semi_active": "clipped"} if ENV_SPECS[env_id].pset.actuator.kind == "mr" else {}
    # (stage 2 on the MR cars in the clipped form: the cheaper QP; stage 3 compares)
    best = max(((e, t) for e in EFFORT_MPC for t in TRAVEL_MPC),
               key=lambda et: run("mpc", {**fixed, "effort_scale": et[0],
                                          "travel_weight": et[1]}))
    weights = {"effort_scale": best[0], "travel_weight": best[1]}
    # the horizon matters where the working space binds: on class D; the shortest within
    # HORIZON_TOLERANCE of the best (a longer horizon costs time at every step)
    by_horizon = {h: run("mpc", {**fixed, **weights, "horizon": h}, "iso:D") for h in HORIZONS}
    top = max(by_horizon.values())
    horizon = min(h for h, v in by_horizon.items()
                  if v[0] == top[0] and v[1] >= top[1] - HORIZON_TOLERANCE * abs(top[1]))
    chosen["mpc"] = {**weights, "horizon": horizon}
    if fixed:
        forms = {("constrained", p): run("mpc", {**chosen["mpc"], "sqp_passes": p})
                 for p in SQP}
        forms[("clipped", 0)] = run("mpc", {**fixed, **chosen["mpc"]})
        form, passes = max(forms, key=forms.get)
        chosen["mpc"]["semi_active"] = form
        if form == "constrained":
            chosen["mpc"]["sqp_passes"] = passes
    return rows, chosen


def table(rows: list[tuple[str, dict, dict]]) -> str:
    """One env's candidates (``search``'s rows ``(baseline, options, score)``), one row
    each: the return, ``a_w`` and the episodes ended early there and in the screen."""
    return markdown_table([[n, _fmt(o), f"{s['return']:.2f}", f"{s['a_w']:.4f}",
                            f"{s['ended']}", f"{s['screen_ended']}"] for n, o, s in rows],
                          ["baseline", "options", "return", "a_w", "ended",
                           "ended at the corners"])


def markdown(results: dict, seeds: int, corners: int, seconds: float) -> str:
    """Every env's search (``{env_id: search(...)}``): the validation episodes, then per
    env its chosen options and, folded, the table of its candidates."""
    lines = [f"Validation episodes: {seeds} plants drawn from each env's uncertainty set and "
             f"{corners} of its corner plants, with validation road seeds, ISO class C (the "
             f"horizons: D) at 20 m/s, {seconds:g} s; mean return under the default reward "
             "(higher is better), a_w [m/s^2], the episodes ended early, and those ended "
             "early in "
             f"the screen ({SCREEN_SECONDS:g} s at every corner plant on {SCREEN_ROADS} "
             "roads).", ""]
    for env_id, (rows, chosen) in results.items():
        lines += [f"<details><summary>{env_id}: " + "; ".join(
            f"{k} {_fmt(v)}" for k, v in chosen.items()) + "</summary>", "",
            table(rows), "", "</details>", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--envs", nargs="*", default=sorted(ENV_SPECS),
                    help="env ids to search (default: all seven)")
    ap.add_argument("--seeds", type=int, default=6,
                    help="validation road seeds per plant (default 6)")
    ap.add_argument("--corners", type=int, default=4,
                    help="corner plants in the screen (default 4)")
    ap.add_argument("--seconds", type=float, default=10.0,
                    help="episode length after the run-in [s] (default 10)")
    ap.add_argument("--write", default=None, help="Markdown file whose marker block gets the table")
    args = ap.parse_args(argv)
    results = {env_id: search(env_id, args.seeds, args.corners, args.seconds)
               for env_id in args.envs}
    text = markdown(results, args.seeds, args.corners, args.seconds)
    print(text)
    for env_id, (_, chosen) in results.items():
        print(env_id, chosen)
    if args.write:
        write_between_markers(args.write, MARK, text,
                              invocation("python benchmarks/design_search.py", argv))


if __name__ == "__main__":
    main()
