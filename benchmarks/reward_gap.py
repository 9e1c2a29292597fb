"""How far apart passive and good control are under the default reward.

For every registered id, on the nominal plant (``randomize=False``), ISO class C at
20 m/s, 10 s episodes over a few seeds: the mean episode return and its terms for the
baselines (``baselines.make``, the env's public interface only):

* ``passive``: zero action (MR dampers off: the cars' passive springs and dampers only;
  motor and Sharp actuators held at zero command);
* ``skyhook`` (MR cars): desired force ``-c_sky zs_i'`` at each corner
  (``c_sky = 2000 N s/m``, ``law="karnopp"``: whenever a damper can deliver it), made
  semi-active by the env;
* ``lqr``: the full-state LQR weighted by the reward's terms (``baselines.lqr``), the
  best of three effort scales (1, 100, 1e4) on these seeds (its defaults are chosen on
  validation episodes by ``benchmarks/design_search.py``).

Run: ``python benchmarks/reward_gap.py [--seeds 3] [--ids HalfCarMR-v0 ...]``
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import baselines
import suspension_env  # noqa: F401  (registers the ids)
from agents.tables import markdown_table
from suspension_env.command_line import description
from suspension_env.envs import ENV_SPECS

TERMS = ("comfort", "pitch", "roll", "travel", "tire", "effort")


def rollout(env, policy, seed: int):
    r = baselines.rollout(policy, env, seed)
    return r["return"], r["terms"]


def table(rows: list[dict]) -> str:
    """One row per env and controller (``env``, ``controller``, ``return`` and ``terms``:
    the mean return and the mean of each of :data:`TERMS`)."""
    return markdown_table([[r["env"], r["controller"], f"{r['return']:,.0f}",
                            *(f"{r['terms'][k]:,.0f}" for k in TERMS)] for r in rows],
                          ["env", "controller", "return", *TERMS])


def main(argv=None):
    ap = argparse.ArgumentParser(description=description(__doc__))
    ap.add_argument("--seeds", type=int, default=3, help="road seeds per env (default 3)")
    ap.add_argument("--ids", nargs="*", default=list(ENV_SPECS),
                    help="env ids (default: all seven)")
    args = ap.parse_args(argv)
    table_rows = []
    for env_id in args.ids:
        kw = {"road": "iso:C", "speed": 20.0, "randomize": False}
        env = gym.make(env_id, **kw)
        rows = [("passive", env, baselines.make("passive", env))]
        if env.unwrapped.is_semi_active:
            rows.append(("skyhook", env,
                         baselines.make("skyhook", env, c_sky=2000.0, law="karnopp")))
        full = gym.make(env_id, observation=baselines.observation("lqr", env_id), **kw)
        best = None
        for scale in (1.0, 100.0, 1e4):
            runs = [rollout(full, baselines.make("lqr", full, effort_scale=scale), s)
                    for s in range(args.seeds)]
            if best is None or np.mean([r for r, _ in runs]) > best[0]:
                best = (np.mean([r for r, _ in runs]), scale, runs)
        results = [(label, [rollout(e, p, s) for s in range(args.seeds)])
                   for label, e, p in rows] + [(f"lqr (x{best[1]:g})", best[2])]
        for label, runs in results:
            ret = np.mean([r for r, _ in runs])
            terms = {k: np.mean([t.get(k, 0.0) for _, t in runs]) for k in TERMS}
            table_rows.append({"env": env_id, "controller": label, "return": ret,
                               "terms": terms})
    print(table(table_rows))


if __name__ == "__main__":
    main()
