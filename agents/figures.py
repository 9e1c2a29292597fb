"""The comparison figures, passive, baselines and agents on one plot each (matplotlib,
headless): ``python -m agents.figures --env HalfCarMR-v0 --policies passive skyhook qft
runs/x --out figures/``.

* ``psd.png``: power spectral density of the body heave (and pitch) acceleration on an
  ISO road (seed 000, Fig. 10), Welch's method on one long episode per policy, the same
  road for all;
* ``transmissibility.png``: road-to-body transmissibility ``|z / zr_1|`` over frequency
  (Fig. 9), estimated from the same episodes (H1: cross spectrum over the road's
  spectrum), so it applies to nonlinear policies and agents alike;
* ``bump.png``: the bump of seed 000 (Fig. 7-8): heave and pitch acceleration and the
  first actuator's force over time;
* ``load_steps.png`` (the envs with body loads, seed 002's Sharp cars): the body's
  response to the load steps of ``baselines.smith_wang_checks.SCENARIOS`` (payload,
  braking, cornering) standing still on a flat road (seed 002 Fig. 5-6, 13, 16);
* ``training.png``: the evaluation return over training steps of each run directory
  (``eval/evaluations.npz``).
"""

from __future__ import annotations

import argparse
import os

import gymnasium as gym
import numpy as np

import suspension_env  # noqa: F401  (registers the env ids)

from .protocol import resolve_policy
from .seeds import TEST_SEED_BASE


def _episode(spec, env_id, road, speed, seconds, record, record_road=False, load=None):
    from baselines import rollout
    label, make, kw = resolve_policy(spec, env_id)
    env = gym.make(env_id, **{**kw, "road": road, "speed": speed, "episode_seconds": seconds,
                              "randomize": False, "record_road": record_road, "load": load})
    pol = make(env)
    r = rollout(pol, env, seed=TEST_SEED_BASE, record=record)
    road_signal = env.unwrapped.road_signal()[1][0] if record_road else None
    return label, r, env.unwrapped.control_dt, road_signal, env.unwrapped.physics_dt


def spectra(env_id, policies, road="iso:C", speed=20.0, seconds=120.0):
    """Per policy: ``f``, the heave (and pitch) acceleration PSDs and the transmissibility
    estimate ``|P_zr,z / P_zr|`` from one episode on the same road."""
    from scipy import signal
    out = {}
    for spec in policies:
        record = ("z", "z_acc") + (("pitch_acc",) if "Half" in env_id or "Full" in env_id
                                   else ())
        label, r, dt, zr, pdt = _episode(spec, env_id, road, speed, seconds, record, True)
        step = int(round(dt / pdt))
        zr = zr[step::step][:len(r["z"])]  # the road at the control instants
        nper = min(4096, len(r["z"]) // 4)
        f, p_acc = signal.welch(r["z_acc"], fs=1 / dt, nperseg=nper)
        res = {"f": f, "z_acc": p_acc}
        if "pitch_acc" in r:
            res["pitch_acc"] = signal.welch(r["pitch_acc"], fs=1 / dt, nperseg=nper)[1]
        _, pxy = signal.csd(zr, r["z"], fs=1 / dt, nperseg=nper)
        _, pxx = signal.welch(zr, fs=1 / dt, nperseg=nper)
        res["transmissibility"] = np.abs(pxy) / np.maximum(pxx, 1e-300)
        out[label] = res
    return out


def bump_responses(env_id, policies, speed=10.0, seconds=3.0):
    """Per policy: time, heave and pitch acceleration and the first actuator force on the
    ``"bump"`` road."""
    out = {}
    for spec in policies:
        record = ("t", "z_acc", "Fa1") + (("pitch_acc",) if "Half" in env_id
                                          or "Full" in env_id else ())
        label, r, *_ = _episode(spec, env_id, "bump", speed, seconds, record)
        out[label] = r
    return out


def load_steps(env_id, policies, seconds=4.0):
    """``{scenario label: (body coordinate, {policy: (t, response)})}`` for the load
    steps of seed 002 (``baselines.smith_wang_checks.SCENARIOS``; empty for an env
    without body loads), each policy standing still on a flat road."""
    from baselines.smith_wang_checks import SCENARIOS
    out = {}
    for label, scenario, coord in SCENARIOS.get(env_id, []):
        runs = {}
        for spec in policies:
            name, r, *_ = _episode(spec, env_id, "flat", 0.0, seconds, ("t", coord),
                                   load=scenario)
            runs[name] = (r["t"], r[coord])
        out[label] = (coord, runs)
    return out


def training_curves(run_dirs):
    """Per run directory: (steps, mean evaluation return) from ``eval/evaluations.npz``."""
    out = {}
    for d in run_dirs:
        path = os.path.join(d, "eval", "evaluations.npz")
        if os.path.exists(path):
            with np.load(path) as f:
                out[os.path.basename(os.path.normpath(d))] = (f["timesteps"],
                                                              f["results"].mean(axis=1))
    return out


def render(env_id, policies, out, seconds=120.0):
    """Write the figures for ``policies`` on ``env_id`` into ``out``; returns the paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(out, exist_ok=True)
    paths = []
    sp = spectra(env_id, policies, seconds=seconds)
    keys = ["z_acc"] + (["pitch_acc"] if any("pitch_acc" in v for v in sp.values()) else [])
    fig, axes = plt.subplots(1, len(keys), figsize=(6 * len(keys), 4), squeeze=False)
    for ax, key in zip(axes[0], keys):
        for label, r in sp.items():
            ax.loglog(r["f"][1:], r[key][1:], label=label)
        ax.set(xlabel="f [Hz]", ylabel=f"PSD of {key}", title=f"{env_id}, ISO C at 20 m/s")
        ax.axvspan(4, 8, color="0.92")
        ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(os.path.join(out, "psd.png"))
    fig.savefig(paths[-1], dpi=100)
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, r in sp.items():
        ax.loglog(r["f"][1:], r["transmissibility"][1:], label=label)
    ax.set(xlabel="f [Hz]", ylabel="|z / zr1| (H1 estimate)", xlim=(0.3, 30),
           title=f"{env_id}: road-to-body transmissibility")
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(os.path.join(out, "transmissibility.png"))
    fig.savefig(paths[-1], dpi=100)
    bumps = bump_responses(env_id, policies)
    cols = ["z_acc"] + (["pitch_acc"] if any("pitch_acc" in v for v in bumps.values())
                        else []) + ["Fa1"]
    fig, axes = plt.subplots(1, len(cols), figsize=(5 * len(cols), 3.8), squeeze=False)
    for ax, key in zip(axes[0], cols):
        for label, r in bumps.items():
            ax.plot(r["t"], r[key], label=label)
        ax.set(xlabel="t [s]", ylabel=key, title=f"bump: {key}")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    paths.append(os.path.join(out, "bump.png"))
    fig.savefig(paths[-1], dpi=100)
    steps = load_steps(env_id, policies)
    if steps:
        fig, axes = plt.subplots(1, len(steps), figsize=(5 * len(steps), 3.8), squeeze=False)
        for ax, (label, (coord, runs)) in zip(axes[0], steps.items()):
            for name, (t, x) in runs.items():
                ax.plot(t, x, label=name)
            ax.set(xlabel="t [s]", ylabel=coord, title=f"{env_id}: {label}")
        axes[0][0].legend(fontsize=8)
        fig.tight_layout()
        paths.append(os.path.join(out, "load_steps.png"))
        fig.savefig(paths[-1], dpi=100)
    curves = training_curves([p for p in policies if os.path.isdir(p)])
    if curves:
        fig, ax = plt.subplots(figsize=(6, 4))
        for label, (steps, ret) in curves.items():
            ax.plot(steps, ret, label=label)
        ax.set(xlabel="steps", ylabel="mean evaluation return", title="training")
        ax.legend(fontsize=8)
        fig.tight_layout()
        paths.append(os.path.join(out, "training.png"))
        fig.savefig(paths[-1], dpi=100)
    plt.close("all")
    return paths


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m agents.figures",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="HalfCarMR-v0")
    ap.add_argument("--policies", nargs="+", default=["passive", "skyhook"])
    ap.add_argument("--seconds", type=float, default=120.0,
                    help="the random-road episode behind the spectra")
    ap.add_argument("--out", default="figures")
    args = ap.parse_args(argv)
    for p in render(args.env, args.policies, args.out, args.seconds):
        print(p)


if __name__ == "__main__":
    main()


__all__ = ["bump_responses", "load_steps", "main", "render", "spectra", "training_curves"]
