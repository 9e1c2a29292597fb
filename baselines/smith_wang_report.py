"""Seed 002's controllers, checked: load step responses (Fig. 5-6, 13, 16), their peaks
and steady states in the env, the road invariance in the env and off the nominal plant.

``python -m baselines.smith_wang_report [--figure docs/seed002_load_steps.png]
[--write docs/baselines.md]`` prints the tables (``--write`` replaces them between the
``<!-- smith_wang_report -->`` markers).  The parts: :func:`load_step_table`,
:func:`road_invariance_in_the_env`, :func:`invariance_off_nominal`.
"""

from __future__ import annotations

import argparse
import pathlib

import control as ct
import gymnasium as gym
import numpy as np

from suspension_env.physics.loads import braking, cornering, step_load

from .base import closed_loop, rollout
from .markdown import write_between_markers

MARK = "<!-- smith_wang_report -->"
G = 9.81
CG_HEIGHT = 0.5  #: [m] for the braking and cornering moments (not in seed 002)
#: per env: (scenario label, LoadScenario, the body coordinate it moves)
SCENARIOS = {
    "QuarterCarSharp-v0": [("payload 50 kg", step_load("Fs", -50 * G, 0.5), "z")],
    "HalfCarSharp-v0": [("payload 200 kg", step_load("Fs", -200 * G, 0.5), "z"),
                        ("braking 6 m/s^2", braking(1600.0, 6.0, CG_HEIGHT), "pitch")],
    "FullCarSharp-v0": [("payload 200 kg", step_load("Fs", -200 * G, 0.5), "z"),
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


def _run(env_id, scenario, name, options, record):
    from . import make
    env = gym.make(env_id, speed=0.0, road="flat", load=scenario, randomize=False,
                   episode_seconds=SECONDS)
    return rollout(make(name, env, **options), env, seed=0, record=record)


def load_step_table(env_id: str) -> list[dict]:
    """Per load scenario and controller: the peak and the steady state (mean of the last
    0.5 s) of the body coordinate the load moves, simulated in the env standing still
    on a flat road, the passive car beside."""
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
    """The static compliances (load to body motion at DC) of the passive car and of each
    controller, from the linear closed loops."""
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
    it (full car, linear closed loop): ``t``, passive and smith_wang ``zu1``."""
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


def road_invariance_in_the_env(env_id: str, seconds: float = 20.0, seed: int = 5) -> dict:
    """The same ISO class C road (20 m/s, nominal plant, no load) for passive and
    smith_wang: the r.m.s. difference of the body motions over the passive r.m.s."""
    from . import make
    env = gym.make(env_id, road="iso:C", speed=20.0, randomize=False, episode_seconds=seconds)
    coords = [c for c in ("z", "pitch", "roll") if c in env.unwrapped.signal_names]
    runs = {n: rollout(make(n, env), env, seed=seed, record=tuple(coords))
            for n in ("passive", "smith_wang")}
    return {c: float(np.sqrt(np.mean((runs["smith_wang"][c] - runs["passive"][c]) ** 2))
                     / np.sqrt(np.mean(runs["passive"][c] ** 2))) for c in coords}


#: the frequencies of the off-nominal check [rad/s]
OMEGA = np.logspace(-1, 2.5, 200)


def invariance_off_nominal(env_id: str, omega=OMEGA) -> float:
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


def figure(path: pathlib.Path) -> None:
    """Load step responses like the paper's Fig. 5-6 (quarter car, unit F_s step),
    Fig. 13 (half car, F_s and T_pitch) and Fig. 16 (full car, F_s, T_pitch, T_roll),
    from the linear closed loops (passive solid, smith_wang dashed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import make
    cases = [("QuarterCarSharp-v0", "Fs", "z", [("q1", {"design": "q1"}),
                                                ("hinf", {"design": "hinf"})]),
             ("HalfCarSharp-v0", "Fs", "z", [("", {})]),
             ("HalfCarSharp-v0", "T_pitch", "pitch", [("", {})]),
             ("FullCarSharp-v0", "Fs", "z", [("", {})]),
             ("FullCarSharp-v0", "T_pitch", "pitch", [("", {})]),
             ("FullCarSharp-v0", "T_roll", "roll", [("", {})])]
    fig, axes = plt.subplots(2, 4, figsize=(16, 6.5))
    t = np.linspace(0, 3, 1500)
    for ax, (env_id, inp, out, ctrls) in zip(axes.flat, cases):
        env = gym.make(env_id)
        G = env.unwrapped.linear_model()
        ax.plot(t, ct.step_response(G[list(G.output_labels).index(out),
                                      list(G.input_labels).index(inp)], t).outputs,
                "k-", label="passive")
        for label, opts in ctrls:
            K = make("smith_wang", env, **opts).linear_controller()
            cl = ct.interconnect([G, K], inplist=[inp], outlist=[out], check_unused=False)
            ax.plot(t, ct.step_response(cl, t).outputs.squeeze(), "--",
                    label=f"smith_wang {label}".strip())
        ax.set(title=f"{env_id}: {inp} -> {out} (unit step)", xlabel="t [s]")
        ax.legend(fontsize=7)
    ws = warp_road_step()
    for ax in axes.flat[len(cases):]:
        ax.plot(ws["t"], 1e3 * ws["passive"], "k-", label="passive")
        ax.plot(ws["t"], 1e3 * ws["smith_wang"], "--", label="smith_wang")
        ax.set(title="FullCarSharp-v0: zu1 [mm], 1 cm step at zr1 (Fig. 17)", xlabel="t [s]")
        ax.legend(fontsize=7)
        break
    for ax in axes.flat[len(cases) + 1:]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def markdown() -> str:
    lines = ["**Load steps in the env** (standing still on a flat road, nominal plant, "
             "the load from 0.5 s: the payload as a step, the braking and cornering "
             f"moments as 0.3 s and 0.5 s ramps, cg height {CG_HEIGHT} m; "
             "peak and steady state of the body coordinate the load moves, mm or mrad)",
             "", "| env | load | coordinate | controller | peak | steady state |",
             "|---|---|---|---|---|---|"]
    for env_id in SCENARIOS:
        for r in load_step_table(env_id):
            unit = 1e3
            lines.append(f"| {r['env']} | {r['load']} | {r['coord']} | {r['controller']} | "
                         f"{unit * r['peak']:+.2f} | {unit * r['steady']:+.2f} |")
    lines += ["", "**Static compliances** (load to body motion at DC, from the linear closed "
              "loops; the paper: heave 1.36e-5 -> 1.32e-6, pitch 8.64e-6 -> 8.39e-7, roll "
              "2.4e-5 -> 2.33e-6 with the printed controllers; quarter car (k_s + k_t)/"
              "(k_s k_t) = 9e-5 passive, 0 with q1)", "",
              "| env | response | controller | compliance |", "|---|---|---|---|"]
    for env_id in COMPLIANCES:
        for r in compliance_table(env_id):
            lines.append(f"| {r['env']} | {r['response']} | {r['controller']} | "
                         f"{r['gain']:.3g} |")
    ws = warp_road_step()
    lines += ["", "**A road step under one wheel** (Fig. 17: full car, 1 cm at the front "
              "left): peak of the wheel's motion and its value after 1 s, mm (the warp "
              "part is treated differently under control, the bounce, pitch and roll "
              "parts are passive)", "", "| controller | peak | at 1 s |", "|---|---|---|"]
    for label in ("passive", "smith_wang"):
        x = ws[label]
        lines.append(f"| {label} | {1e3 * x.max():.2f} | {1e3 * x[-1]:.2f} |")
    lines += ["", "**Road invariance in the env** (the same ISO class C road at 20 m/s for "
              "passive and smith_wang, 20 s, sampled controller at 10 ms): r.m.s. of the "
              "difference over the passive r.m.s.", "",
              "| env | heave | pitch | roll |", "|---|---|---|---|"]
    for env_id in SCENARIOS:
        d = road_invariance_in_the_env(env_id)
        cells = " | ".join(f"{100 * d[c]:.2f} %" if c in d else "-"
                           for c in ("z", "pitch", "roll"))
        lines.append(f"| {env_id} | {cells} |")
    lines += ["", "**Off the nominal plant** (the corners of the project's +-20 % mass and "
              "inertia box, the controller designed at the nominal plant): the largest "
              "deviation of a road-to-body response from the passive car's at the same "
              "corner, relative to its largest value", "", "| env | deviation |",
              "|---|---|"]
    for env_id in SCENARIOS:
        lines.append(f"| {env_id} | {100 * invariance_off_nominal(env_id):.1f} % |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", type=pathlib.Path, default=None)
    ap.add_argument("--write", type=pathlib.Path, default=None)
    args = ap.parse_args(argv)
    text = markdown()
    print(text)
    if args.figure is not None:
        figure(args.figure)
    if args.write is not None:
        write_between_markers(args.write, MARK, text, "python -m baselines.smith_wang_report")


if __name__ == "__main__":
    main()


__all__ = ["compliance_table", "figure", "invariance_off_nominal", "load_step_table",
           "markdown", "road_invariance_in_the_env", "warp_road_step"]
