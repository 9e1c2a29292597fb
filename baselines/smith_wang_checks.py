"""Seed 002's controllers, checked, as data: load step responses (Fig. 5-6, 13, 16),
their peaks and steady states in the env, the static compliances, a road step under one
wheel (Fig. 17), the road invariance in the env and off the nominal plant.

The parts: :func:`load_step_table`, :func:`compliance_table`, :func:`warp_road_step`,
:func:`road_invariance_in_the_env`, :func:`invariance_off_nominal`, and
:func:`load_step_responses` (the linear closed loops' step responses).  The load
scenarios per env (:data:`SCENARIOS`) are also what ``reports.figures`` runs the agents
on.  The tables and the figure in docs/baselines.md: ``python -m reports.smith_wang``.
"""

from __future__ import annotations

import control as ct
import gymnasium as gym
import numpy as np

from suspension_env.physics.loads import braking, cornering, step_load
from suspension_env.physics.model import G_ACC

from .base import closed_loop, rollout

CG_HEIGHT = 0.5  #: [m] for the braking and cornering moments (not in seed 002)
#: per env: (scenario label, LoadScenario, the body coordinate it moves)
SCENARIOS = {
    "QuarterCarSharp-v0": [("payload 50 kg", step_load("Fs", -50 * G_ACC, 0.5), "z")],
    "HalfCarSharp-v0": [("payload 200 kg", step_load("Fs", -200 * G_ACC, 0.5), "z"),
                        ("braking 6 m/s^2", braking(1600.0, 6.0, CG_HEIGHT), "pitch")],
    "FullCarSharp-v0": [("payload 200 kg", step_load("Fs", -200 * G_ACC, 0.5), "z"),
                        ("braking 6 m/s^2", braking(1600.0, 6.0, CG_HEIGHT), "pitch"),
                        ("cornering 4 m/s^2", cornering(1600.0, 4.0, CG_HEIGHT), "roll")],
}
#: the controllers compared per env: (label, baseline options)
CONTROLLERS = {"QuarterCarSharp-v0": [("smith_wang q1", {"design": "q1"}),
                                      ("smith_wang hinf", {"design": "hinf"}),
                                      ("smith_wang hinf recomputed", {"recompute": True})],
               "HalfCarSharp-v0": [("smith_wang", {}),
                                   ("smith_wang recomputed", {"recompute": True})],
               "FullCarSharp-v0": [("smith_wang", {}),
                                   ("smith_wang recomputed", {"recompute": True})]}
#: the static compliances per env: (output, load input) pairs
COMPLIANCES = {"QuarterCarSharp-v0": [("z", "Fs")],
               "HalfCarSharp-v0": [("z", "Fs"), ("pitch", "T_pitch")],
               "FullCarSharp-v0": [("z", "Fs"), ("pitch", "T_pitch"), ("roll", "T_roll")]}
SECONDS = 4.0
#: the step responses of the paper's Fig. 5-6, 13 and 16: (env, load input, body
#: coordinate, [(label, smith_wang options)])
STEP_CASES = (("QuarterCarSharp-v0", "Fs", "z", (("q1", {"design": "q1"}),
                                                 ("hinf", {"design": "hinf"}))),
              ("HalfCarSharp-v0", "Fs", "z", (("", {}),)),
              ("HalfCarSharp-v0", "T_pitch", "pitch", (("", {}),)),
              ("FullCarSharp-v0", "Fs", "z", (("", {}),)),
              ("FullCarSharp-v0", "T_pitch", "pitch", (("", {}),)),
              ("FullCarSharp-v0", "T_roll", "roll", (("", {}),)))


def _run(env_id, scenario, name, options, record):
    from . import make
    env = gym.make(env_id, speed=0.0, road="flat", load=scenario, randomize=False,
                   episode_seconds=SECONDS)
    return rollout(make(name, env, **options), env, seed=0, record=record)


def load_step_table(env_id: str) -> list[dict]:
    """Per load scenario and controller: the ``peak`` and the ``steady`` state (mean of
    the last 0.5 s) of the body coordinate the load moves [m or rad], simulated in the
    env standing still on a flat road, the passive car beside."""
    rows = []
    for label, scenario, coord in SCENARIOS[env_id]:
        runs = {"passive": _run(env_id, scenario, "passive", {}, (coord,))}
        for clabel, opts in CONTROLLERS[env_id]:
            runs[clabel] = _run(env_id, scenario, "smith_wang", opts, (coord,))
        for clabel, r in runs.items():
            x = r[coord]
            n = int(round(0.5 / (SECONDS / len(x))))
            rows.append({"env": env_id, "load": label, "coord": coord, "controller": clabel,
                         "peak": float(x[np.argmax(np.abs(x))]),
                         "steady": float(np.mean(x[-n:]))})
    return rows


def _gain(sys_, out, inp):
    return float(sys_[list(sys_.output_labels).index(out),
                      list(sys_.input_labels).index(inp)].dcgain())


def compliance_table(env_id: str) -> list[dict]:
    """The static compliances (load to body motion at DC, ``gain``) of the passive car
    and of each controller, from the linear closed loops."""
    from . import make
    env = gym.make(env_id)
    systems = {"passive": env.unwrapped.linear_model()}
    for label, opts in CONTROLLERS[env_id]:
        systems[label] = closed_loop(env, make("smith_wang", env, **opts).linear_controller())
    return [{"env": env_id, "response": f"{inp} -> {out}", "controller": label,
             "gain": _gain(sys_, out, inp)}
            for out, inp in COMPLIANCES[env_id] for label, sys_ in systems.items()]


def warp_road_step(seconds: float = 1.0, height: float = 0.01) -> dict:
    """Fig. 17: the front-left wheel's response to a ``height`` step of the road under
    it (full car, linear closed loop): ``t`` [s], passive and smith_wang ``zu1`` [m]."""
    from . import make
    env = gym.make("FullCarSharp-v0")
    G = env.unwrapped.linear_model()
    cl = closed_loop(env, make("smith_wang", env).linear_controller())
    t = np.linspace(0.0, seconds, 1000)
    out = {"t": t}
    for label, sys_ in (("passive", G), ("smith_wang", cl)):
        sub = sys_[list(sys_.output_labels).index("zu1"), list(sys_.input_labels).index("zr1")]
        out[label] = height * np.squeeze(ct.step_response(sub, t).outputs)
    return out


def load_step_responses(seconds: float = 3.0, points: int = 1500) -> list[dict]:
    """The unit load steps of :data:`STEP_CASES` through the linear closed loops (Fig.
    5-6, 13, 16): per case its ``env``, load ``input``, body ``output``, ``t`` [s] and
    per controller (``passive`` first) the response to a 1 N (or 1 N m) step [m or
    rad]."""
    from . import make
    t = np.linspace(0.0, seconds, points)
    out = []
    for env_id, inp, coord, ctrls in STEP_CASES:
        env = gym.make(env_id)
        G = env.unwrapped.linear_model()
        passive = G[list(G.output_labels).index(coord), list(G.input_labels).index(inp)]
        responses = {"passive": np.squeeze(ct.step_response(passive, t).outputs)}
        for label, opts in ctrls:
            K = make("smith_wang", env, **opts).linear_controller()
            cl = ct.interconnect([G, K], inplist=[inp], outlist=[coord], check_unused=False)
            responses[f"smith_wang {label}".strip()] = np.squeeze(
                ct.step_response(cl, t).outputs)
        out.append({"env": env_id, "input": inp, "output": coord, "t": t,
                    "responses": responses})
    return out


def road_invariance_in_the_env(env_id: str, seconds: float = 20.0, seed: int = 5) -> dict:
    """The same ISO class C road (20 m/s, nominal plant, no load) for passive and
    smith_wang: per body coordinate the r.m.s. difference of the motions over the
    passive r.m.s."""
    from . import make
    env = gym.make(env_id, road="iso:C", speed=20.0, randomize=False, episode_seconds=seconds)
    coords = [c for c in ("z", "pitch", "roll") if c in env.unwrapped.signal_names]
    runs = {n: rollout(make(n, env), env, seed=seed, record=tuple(coords))
            for n in ("passive", "smith_wang")}
    return {c: float(np.sqrt(np.mean((runs["smith_wang"][c] - runs["passive"][c]) ** 2))
                     / np.sqrt(np.mean(runs["passive"][c] ** 2))) for c in coords}


#: the frequencies of the off-nominal check [rad/s]
OMEGA = np.logspace(-1, 2.5, 200)


def invariance_off_nominal(env_id: str, omega: np.ndarray = OMEGA) -> float:
    """The largest deviation, over the corners of the uncertainty box and the body
    coordinates, of the closed loop's road response from the passive car's at the same
    corner (controller designed at the nominal plant), relative to the largest passive
    response: 0 at the nominal plant."""
    from . import make
    env = gym.make(env_id)
    uw = env.unwrapped
    K = make("smith_wang", env).linear_controller()
    worst = 0.0
    for corner in uw.corner_params():
        Gc = uw.linear_model(corner)
        cl = closed_loop(env, K, corner)
        ins, outs = list(cl.input_labels), list(cl.output_labels)
        roads = [ins.index(i) for i in ins if i.startswith("zr")]
        for c in ("z", "pitch", "roll"):
            if c not in outs:
                continue
            a = cl[outs.index(c), roads](1j * omega)
            b = Gc[outs.index(c), [list(Gc.input_labels).index(ins[r]) for r in roads]](
                1j * omega)
            worst = max(worst, float(np.max(np.abs(a - b)) / np.max(np.abs(b))))
    return worst


__all__ = ["CG_HEIGHT", "COMPLIANCES", "CONTROLLERS", "OMEGA", "SCENARIOS", "SECONDS",
           "STEP_CASES", "compliance_table", "invariance_off_nominal", "load_step_responses",
           "load_step_table", "road_invariance_in_the_env", "warp_road_step"]
