"""How far apart passive and good control are under the default reward (issue 3).

For every registered id, on the nominal plant (``randomize=False``), ISO class C at
20 m/s, 10 s episodes over a few seeds: the mean episode return and its terms for

* ``passive``: zero action (MR dampers off: the cars' passive springs and dampers only;
  motor and Sharp actuators held at zero command);
* ``skyhook`` (MR cars): desired force ``-c_sky zs_i'`` at each corner from the body
  velocity above it (``c_sky = 2000 N s/m``), projected by the env: the classical
  continuous skyhook;
* ``lqr``: a full-state LQR designed on ``env.unwrapped.linear_model()`` with
  python-control (``ct.lqr`` with the cross term), its quadratic cost built from the
  reward's own signals (heave, pitch and roll acceleration, dynamic tyre load over
  static load, strut deflection over the working space, actuator force over its
  scale) plus a command penalty; applied through the env's action (clipped to [-1, 1];
  for MR dampers the env projects the command: the clipped-optimal semi-active law).
  The best of three command penalties (0.01, 1, 100 x effort weight) on these seeds.

The controller reads the plant state through the env's public interface
(``env.unwrapped.state``, the state of ``linear_model()``): this is a check of the
reward scale against a good full-information (privileged) controller, not a baseline.

Run: ``python benchmarks/reward_gap.py [--seeds 3] [--ids HalfCarMR-v0 ...]``
"""

from __future__ import annotations

import argparse

import control as ct
import gymnasium as gym
import numpy as np

import suspension_env  # noqa: F401  (registers the ids)
from suspension_env.envs import ENV_SPECS
from suspension_env.physics.metrics import static_tire_loads
from suspension_env.physics.model import mechanics


def lqr_gain(env, effort_weight: float = 0.01, travel_weight: float = 1.0) -> np.ndarray:
    """State feedback ``u = -K x`` on the plant + actuator model (env already reset)."""
    uw = env.unwrapped
    sys_ = uw.linear_model()
    names = list(sys_.output_labels)
    n = uw.n_actuators
    w = uw.reward_weights
    plant = uw.parameter_set.plant  # the nominal plant the design uses
    static = static_tire_loads(plant)
    kt = mechanics(plant).kt
    rows, weights = [], []
    for name, wt in (("z_acc", w.comfort), ("pitch_acc", w.pitch), ("roll_acc", w.roll)):
        if name in names:
            rows.append((names.index(name), 1.0))
            weights.append(wt)
    for i in range(n):
        rows.append((names.index(f"tire{i + 1}"), kt[i] / static[i]))
        weights.append(w.tire)
        rows.append((names.index(f"defl{i + 1}"), 1.0 / uw.working_space))
        weights.append(travel_weight)
        rows.append((names.index(f"Fa{i + 1}"), 1.0 / uw.force_scale))
        weights.append(effort_weight)
    Cy = np.array([sys_.C[j] * s for j, s in rows])
    Dy = np.array([sys_.D[j, :n] * s for j, s in rows])
    W = np.diag(weights)
    Q = Cy.T @ W @ Cy
    # the command itself costs too (for MR and motor actuators it reaches the force
    # only through the actuator's lag), at the effort weight over the command bound
    R = Dy.T @ W @ Dy + effort_weight * np.diag(1.0 / uw.command_limit**2)
    N = Cy.T @ W @ Dy
    B = sys_.B[:, :n]
    K, _, _ = ct.lqr(sys_.A, B, Q, R, N, method="scipy")
    return np.asarray(K)


C_SKY = 2000.0  #: skyhook gain [N s/m]


def rollout(env, seed: int, K=None, skyhook: bool = False):
    uw = env.unwrapped
    env.reset(seed=seed)
    total, terms = 0.0, {}
    done, info = False, None
    while not done:
        if K is not None:
            a = uw.command_to_action(-(K @ uw.state))
        elif skyhook and info is not None:
            a = uw.command_to_action(
                -C_SKY * np.array([info[f"zs{i + 1}_vel"] for i in range(uw.n_actuators)]))
        else:
            a = np.zeros(uw.n_actuators)
        _, r, term, trunc, info = env.step(np.clip(a, -1.0, 1.0))
        total += r
        for k, v in info["reward_terms"].items():
            terms[k] = terms.get(k, 0.0) + v
        done = term or trunc
    return total, terms


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--ids", nargs="*", default=list(ENV_SPECS))
    args = ap.parse_args(argv)
    print("| env | controller | return | " + " | ".join(
        ("comfort", "pitch", "roll", "travel", "tire", "effort")) + " |")
    print("|---|---|---|" + "---|" * 6)
    for env_id in args.ids:
        env = gym.make(env_id, road="iso:C", speed=20.0, randomize=False)
        env.reset(seed=0)
        candidates = [("passive", {})]
        if env.unwrapped.is_semi_active:
            candidates.append(("skyhook", {"skyhook": True}))
        best = None
        for ew in (0.01, 1.0, 100.0):
            K = lqr_gain(env, effort_weight=ew * env.unwrapped.reward_weights.effort / 0.01)
            runs = [rollout(env, s, K) for s in range(args.seeds)]
            if best is None or np.mean([r for r, _ in runs]) > best[0]:
                best = (np.mean([r for r, _ in runs]), ew, runs)
        for label, kw in candidates + [(f"lqr (x{best[1]:g})", None)]:
            runs = [rollout(env, s, **kw) for s in range(args.seeds)] if kw is not None \
                else best[2]
            ret = np.mean([r for r, _ in runs])
            terms = {k: np.mean([t.get(k, 0.0) for _, t in runs])
                     for k in ("comfort", "pitch", "roll", "travel", "tire", "effort")}
            print(f"| {env_id} | {label} | {ret:,.0f} | " + " | ".join(
                f"{terms[k]:,.0f}" for k in terms) + " |")


if __name__ == "__main__":
    main()
