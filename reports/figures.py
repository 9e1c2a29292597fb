"""The comparison figures: passive, baselines and agents side by side (matplotlib,
headless, the style of ``reports.style``).

``python -m reports.figures --env HalfCarMR-v0 --policies passive skyhook qft runs/x
[--training runs/x-s0 runs/x-s1 runs/x-s2] [--baselines skyhook lqr] --out figures/``
(moved from ``python -m agents.figures``) writes:

* ``psd.png``: power spectral density of the body heave (and pitch) acceleration on an
  ISO road (seed 000, Fig. 10), Welch's method on one long episode per policy, the same
  road for all, ISO 2631-1's most sensitive band of Wk (4-8 Hz) shaded;
* ``transmissibility.png``: road-to-body transmissibility ``|z / zr_1|`` over frequency
  (Fig. 9), estimated from the same episodes (H1: cross spectrum over the road's
  spectrum), so it applies to nonlinear policies and agents alike;
* ``bump.png``: the bump of seed 000 (Fig. 7-8): heave and pitch acceleration and the
  first actuator's force over time, one row of panels per policy, each over the passive
  car (grey), so the controllers can be told apart;
* ``load_steps.png`` (the envs with body loads, seed 002's Sharp cars): the body's
  response to the load steps of ``baselines.smith_wang_checks.SCENARIOS`` (payload,
  braking, cornering) standing still on a flat road (seed 002 Fig. 5-6, 13, 16);
* ``training.png``: the evaluation return over training steps (``eval/evaluations.npz``:
  the mean return of the evaluation episodes, what every run records) of the
  ``--training`` run directories (default: the run directories among ``--policies``),
  the runs of one configuration (``<name>-s<seed>``) drawn as their mean over the
  training seeds with the min-max band; the horizontal line is the best of the
  ``--baselines`` (default: the baselines among ``--policies``) on the runs' first
  evaluation episodes (the same env keywords, plants and roads: seeds
  ``agents.seeds.eval_seed(seed, car)``).

Every axis names its quantity and unit (``reports.style.quantity``); every shaded band
has a legend entry.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import gymnasium as gym
import numpy as np

import suspension_env  # noqa: F401  (registers the env ids)
from agents.policy import read_run
from agents.protocol import resolve_policy
from agents.runs import EVAL_DIR, EVAL_FILE
from agents.seeds import TEST_SEED_BASE, eval_seed
from agents.stats import seed_groups
from suspension_env.command_line import description

from . import style

if TYPE_CHECKING:
    from matplotlib.figure import Figure

PROG = "python -m reports.figures"
#: the bump figure's signals (those an env records)
BUMP_SIGNALS = ("z_acc", "pitch_acc", "Fa1")
#: the speed [m/s] and length [s] of the bump episodes
BUMP_SPEED, BUMP_SECONDS = 10.0, 3.0
#: at most this many evaluation cars per run (``agents.training``: ``min(episodes, 8)``)
EVAL_CARS = 8


# -- the data: episodes of each policy ------------------------------------------------

def _episode(spec, env_id, road, speed, seconds, record, record_road=False, load=None):
    from baselines import rollout
    label, make, kw = resolve_policy(spec, env_id)
    env = gym.make(env_id, **{**kw, "road": road, "speed": speed, "episode_seconds": seconds,
                              "randomize": False, "record_road": record_road, "load": load})
    pol = make(env)
    r = rollout(pol, env, seed=TEST_SEED_BASE, record=record)
    road_signal = env.unwrapped.road_signal()[1][0] if record_road else None
    return label, r, env.unwrapped.control_dt, road_signal, env.unwrapped.physics_dt


def _has_pitch(env_id: str) -> bool:
    return "pitch_acc" in gym.make(env_id).unwrapped.signal_names


def spectra(env_id: str, policies: Sequence[str], road: str = "iso:C", speed: float = 20.0,
            seconds: float = 120.0) -> dict[str, dict]:
    """Per policy: ``f`` [Hz], the heave (and pitch) acceleration PSDs and the
    transmissibility estimate ``|P_zr,z / P_zr|`` from one episode on the same road."""
    from scipy import signal
    out = {}
    record = ("z", "z_acc") + (("pitch_acc",) if _has_pitch(env_id) else ())
    for spec in policies:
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


def bump_responses(env_id: str, policies: Sequence[str], speed: float = BUMP_SPEED,
                   seconds: float = BUMP_SECONDS) -> dict[str, dict]:
    """Per policy: time, heave and pitch acceleration and the first actuator force on the
    ``"bump"`` road."""
    signals = tuple(s for s in BUMP_SIGNALS if s != "pitch_acc" or _has_pitch(env_id))
    out = {}
    for spec in policies:
        label, r, *_ = _episode(spec, env_id, "bump", speed, seconds, ("t", *signals))
        out[label] = r
    return out


def load_steps(env_id: str, policies: Sequence[str], seconds: float = 4.0) -> dict:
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


def _evaluations(run_dir: str) -> tuple[np.ndarray, np.ndarray] | None:
    path = os.path.join(run_dir, EVAL_DIR, EVAL_FILE)
    if not os.path.exists(path):
        return None
    with np.load(path, allow_pickle=False) as f:
        return np.asarray(f["timesteps"]), np.asarray(f["results"])


def training_curves(run_dirs: Sequence[str]) -> dict[str, dict]:
    """Per configuration (the runs whose names differ only in ``-s<seed>``, one group
    per run otherwise): ``steps`` and the per-seed mean evaluation returns ``returns``
    (seeds x evaluations, on the steps all its runs reached), the ``runs``' names, and
    their directories ``dirs``.  Runs without evaluations are left out."""
    found = {}
    for d in run_dirs:
        ev = _evaluations(d)
        if ev is not None and len(ev[0]):
            found[os.path.basename(os.path.normpath(d))] = (d, ev)
    groups = seed_groups(list(found))
    grouped = {name for members in groups.values() for name in members}
    groups.update({name: [name] for name in found if name not in grouped})
    out = {}
    for config, names in groups.items():
        n = min(len(found[name][1][0]) for name in names)
        steps = found[names[0]][1][0][:n]
        for name in names:
            if not np.array_equal(found[name][1][0][:n], steps):
                raise ValueError(f"{config}: the runs {names} were evaluated at different "
                                 "steps; draw them separately (--training one run each)")
        out[config] = {"steps": steps, "runs": names, "dirs": [found[k][0] for k in names],
                       "returns": np.array([found[k][1][1][:n].mean(axis=1) for k in names])}
    return out


def baseline_eval_returns(run_dirs: Sequence[str], names: Sequence[str]) -> dict[str, float]:
    """Per baseline of ``names`` that applies to the runs' env: its mean return on the
    runs' first evaluation episodes (each run's env keywords and training seed: cars
    ``eval_seed(seed, i)``), averaged over the runs: the level an agent's evaluation
    return is drawn against.  (An evaluation after the first draws fresh roads from the
    same distribution, so the level is what the baseline scores there on average.)"""
    import baselines
    out = {}
    records = [(read_run(d), _evaluations(d)) for d in run_dirs]
    records = [(run, ev) for run, ev in records if ev is not None]
    if not records:
        return out
    env_ids = {run["env_id"] for run, _ in records}
    if len(env_ids) != 1:
        raise ValueError(f"the runs are on several envs {sorted(env_ids)}; one training "
                         "figure draws the runs of one env")
    (env_id,) = env_ids
    for name in names:
        if name not in baselines.available(env_id):
            continue
        returns = []
        for run, ev in records:
            cars = min(ev[1].shape[1], EVAL_CARS)
            env = gym.make(env_id, **{**run.get("env_kwargs", {}),
                                      **baselines.env_kwargs(name, env_id)})
            policy = baselines.make(name, env)
            returns += [baselines.rollout(policy, env, seed=eval_seed(run["seed"], i))["return"]
                        for i in range(cars)]
        out[name] = float(np.mean(returns))
    return out


# -- the figures -----------------------------------------------------------------------

def _colours(labels: Sequence[str]) -> dict[str, str]:
    """One colour per policy across the figures (passive in the reference grey)."""
    out, k = {}, 0
    for label in labels:
        if label == "passive":
            out[label] = style.REFERENCE["color"]
        else:
            out[label] = f"C{k % 10}"
            k += 1
    return out


def _line_style(label: str, colours: dict[str, str]) -> dict:
    return dict(style.REFERENCE) if label == "passive" else {"color": colours[label]}


def _wk_band(ax) -> None:
    lo, hi = style.WK_BAND_HZ
    ax.axvspan(lo, hi, color="0.6", label=f"{lo:g}-{hi:g} Hz: Wk's most sensitive band "
               "(ISO 2631-1)", **style.BAND)


def psd_figure(sp: dict[str, dict], env_id: str, road: str = "ISO class C at 20 m/s"
               ) -> Figure:
    """The PSDs of :func:`spectra`, one panel per acceleration."""
    plt = style.pyplot()
    keys = ["z_acc"] + (["pitch_acc"] if any("pitch_acc" in v for v in sp.values()) else [])
    colours = _colours(list(sp))
    fig, axes = plt.subplots(1, len(keys), figsize=(6 * len(keys), 4), squeeze=False)
    for ax, key in zip(axes[0], keys):
        for label, r in sp.items():
            ax.loglog(r["f"][1:], r[key][1:], label=label, **_line_style(label, colours))
        _wk_band(ax)
        ax.set(xlabel="frequency f [Hz]",
               ylabel=f"PSD of {style.quantity(key).label} {key} [{style.psd_unit(key)}]",
               title=f"{env_id}, {road}")
        ax.legend()
    fig.tight_layout()
    return fig


def transmissibility_figure(sp: dict[str, dict], env_id: str) -> Figure:
    """The road-to-body transmissibility estimates of :func:`spectra`."""
    plt = style.pyplot()
    colours = _colours(list(sp))
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, r in sp.items():
        ax.loglog(r["f"][1:], r["transmissibility"][1:], label=label,
                  **_line_style(label, colours))
    _wk_band(ax)
    ax.set(xlabel="frequency f [Hz]", xlim=(0.3, 30),
           ylabel="body heave / road height |z / zr1|, H1 estimate [m/m]",
           title=f"{env_id}: road-to-body transmissibility")
    ax.legend()
    fig.tight_layout()
    return fig


def bump_figure(bumps: dict[str, dict], env_id: str, speed: float = BUMP_SPEED) -> Figure:
    """The bump responses of :func:`bump_responses` as panels: one row per policy other
    than passive (each drawn over the passive car in grey), one column per signal, the
    rows sharing each column's scale."""
    plt = style.pyplot()
    cols = [s for s in BUMP_SIGNALS if any(s in r for r in bumps.values())]
    rows = [label for label in bumps if label != "passive"] or list(bumps)
    colours = _colours(list(bumps))
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(4.2 * len(cols), 2.1 * len(rows)
                                                            + 0.6),
                             squeeze=False, sharex=True, sharey="col")
    for i, label in enumerate(rows):
        for j, key in enumerate(cols):
            ax = axes[i][j]
            q = style.quantity(key)
            if "passive" in bumps and label != "passive":
                r = bumps["passive"]
                ax.plot(r["t"], q.factor * r[key], label="passive", **style.REFERENCE)
            r = bumps[label]
            ax.plot(r["t"], q.factor * r[key], label=label, **_line_style(label, colours))
            ax.set(xlabel=style.axis_label("t"), ylabel=f"{key} [{q.shown}]")
            if i == 0:
                ax.set_title(f"{q.label} {key}")
            if j == 0:
                ax.legend(loc="upper right")
    fig.suptitle(f"{env_id}: seed 000's bump at {speed:g} m/s")
    style.caption(fig, "One row per controller (colour) over the passive car (grey); "
                  "the columns share their scale.")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.4 / fig.get_figheight()))  # (room for the title)
    return fig


def load_steps_figure(steps: dict, env_id: str) -> Figure:
    """The load steps of :func:`load_steps`, one panel per load scenario."""
    plt = style.pyplot()
    names = list(dict.fromkeys(n for _, runs in steps.values() for n in runs))
    colours = _colours(names)
    fig, axes = plt.subplots(1, len(steps), figsize=(5 * len(steps), 3.8), squeeze=False)
    for ax, (label, (coord, runs)) in zip(axes[0], steps.items()):
        q = style.quantity(coord)
        for name, (t, x) in runs.items():
            ax.plot(t, q.factor * x, label=name, **_line_style(name, colours))
        ax.set(xlabel=style.axis_label("t"), ylabel=style.axis_label(coord),
               title=f"{env_id}: {label}")
        ax.legend()
    style.caption(fig, "Standing still on a flat road, nominal plant; the load from 0.5 s.")
    fig.tight_layout()
    return fig


def training_figure(curves: dict[str, dict], levels: dict[str, float] | None = None,
                    episodes: int | None = None, env_id: str = "") -> Figure:
    """The training curves of :func:`training_curves`: per configuration the mean over
    its training seeds and the min-max band (a single run: its line), and a dashed line
    at the best baseline's evaluation return (``levels``: :func:`baseline_eval_returns`)."""
    plt = style.pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for k, (config, c) in enumerate(curves.items()):
        ret, colour = c["returns"], f"C{k % 10}"
        n = len(ret)
        ax.plot(c["steps"], ret.mean(axis=0), color=colour,
                label=f"{config}, mean over {n} seeds" if n > 1 else config)
        if n > 1:
            ax.fill_between(c["steps"], ret.min(axis=0), ret.max(axis=0), color=colour,
                            label=f"{config}, min-max over the seeds", **style.BAND)
    if levels:
        best = max(levels, key=levels.get)
        ax.axhline(levels[best], label=f"best baseline: {best} ({levels[best]:.0f})",
                   **style.LEVEL)
    per = f", {episodes} episodes" if episodes else ""
    ax.set(xlabel="training steps [env steps]",
           ylabel=f"mean evaluation return{per} [1]",
           title=f"{env_id}: evaluation during training".lstrip(": "))
    ax.legend()
    fig.tight_layout()
    return fig


def render(env_id: str, policies: Sequence[str], out: str, seconds: float = 120.0,
           training: Sequence[str] | None = None,
           reference: Sequence[str] | None = None) -> list[str]:
    """Write the figures for ``policies`` on ``env_id`` into ``out``; ``training``: the
    run directories of ``training.png`` (default: those among ``policies``),
    ``reference``: the baselines whose best evaluation return it draws (default: the
    baselines among ``policies``).  Returns the paths written."""
    import baselines
    os.makedirs(out, exist_ok=True)
    paths = []
    sp = spectra(env_id, policies, seconds=seconds)
    paths.append(style.save(psd_figure(sp, env_id), os.path.join(out, "psd.png")))
    paths.append(style.save(transmissibility_figure(sp, env_id),
                            os.path.join(out, "transmissibility.png")))
    paths.append(style.save(bump_figure(bump_responses(env_id, policies), env_id),
                            os.path.join(out, "bump.png")))
    steps = load_steps(env_id, policies)
    if steps:
        paths.append(style.save(load_steps_figure(steps, env_id),
                                os.path.join(out, "load_steps.png")))
    runs = [p for p in policies if os.path.isdir(p)] if training is None else list(training)
    curves = training_curves(runs)
    if curves:
        names = ([p for p in policies if p in baselines.available(env_id)]
                 if reference is None else list(reference))
        dirs = [d for c in curves.values() for d in c["dirs"]]
        episodes = {_evaluations(d)[1].shape[1] for d in dirs}
        levels = baseline_eval_returns(dirs, names)
        fig = training_figure(curves, levels, episodes.pop() if len(episodes) == 1 else None,
                              env_id)
        paths.append(style.save(fig, os.path.join(out, "training.png")))
    return paths


def parser() -> argparse.ArgumentParser:
    """The command line's options."""
    ap = argparse.ArgumentParser(prog=PROG, description=description(__doc__))
    ap.add_argument("--env", default="HalfCarMR-v0", help="env id (default HalfCarMR-v0)")
    ap.add_argument("--policies", nargs="+", default=["passive", "skyhook"],
                    help="baseline names and run directories drawn in every figure "
                    "(default: passive skyhook)")
    ap.add_argument("--training", nargs="+", default=None, metavar="RUN",
                    help="the run directories of training.png, the -s<seed> runs of one "
                    "configuration drawn as mean and min-max band (default: the run "
                    "directories among --policies)")
    ap.add_argument("--baselines", nargs="+", default=None, metavar="NAME",
                    help="the baselines whose best evaluation return training.png draws "
                    "as a line (default: the baselines among --policies)")
    ap.add_argument("--seconds", type=float, default=120.0,
                    help="the random-road episode behind the spectra [s] (default 120)")
    ap.add_argument("--out", default="figures", help="the folder of the figures "
                    "(default figures)")
    return ap


def main(argv: Sequence[str] | None = None) -> list[str]:
    """Draw the figures; returns (and prints) their paths."""
    args = parser().parse_args(argv)
    paths = render(args.env, args.policies, args.out, args.seconds, args.training,
                   args.baselines)
    for p in paths:
        print(p)
    return paths


if __name__ == "__main__":
    main()


__all__ = ["BUMP_SIGNALS", "PROG", "baseline_eval_returns", "bump_figure", "bump_responses",
           "load_steps", "load_steps_figure", "main", "parser", "psd_figure", "render",
           "spectra", "training_curves", "training_figure", "transmissibility_figure"]
