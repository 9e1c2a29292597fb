"""Seed 001's robust designs, analysed: mu bounds (Fig. 15-16), closed-loop frequency
responses (Fig. 12), r.m.s. on the paper's road (Fig. 14), corner stability.

``python -m baselines.mu_report [--figure-dir docs] [--write docs/baselines.md]
[--simulate SECONDS] [--synthesize] [--dk-variants]`` prints the tables (``--write`` replaces them
between the ``<!-- mu_report -->`` markers), saves the figures ``seed001_mu.png`` and
``seed001_response.png`` and, with ``--synthesize``, reruns the D-K iterations and
rewrites the committed controllers (``baselines/data/seed001_mu.npz``) first.  The
functions are the report's parts: :func:`mu_curves`, :func:`frequency_responses`,
:func:`rms_table`, :func:`simulated_rms`, :func:`corner_stability`.

The mu bounds are dkpy's upper bounds (``SsvLmiBisection``) with every block complex;
dkpy computes no lower bound.  For the real parametric uncertainty the corner plants
give the real picture: a controller unstable at a corner has real mu above 1 there.
"""

from __future__ import annotations

import argparse
import pathlib

import gymnasium as gym
import numpy as np

from .base import closed_loop, rollout
from .markdown import write_between_markers
from .mixed_mu import mixed_mu_curve
from .robust import (
    CONTROL_DT,
    MU_OMEGA,
    REFERENCE_OUTPUTS,
    SSV_JOBS,
    HInf,
    Mu,
    block_structure,
    design_mu,
    paper_passive_model,
    paper_passive_rms,
    sampled_loop_radius,
    save_designs,
    scale_uncertainty,
    stationary_rms,
    uncertainty_scales,
)
from .robust_plant import (
    PROJECT,
    UNCERTAINTY_CHANNELS,
    WEIGHT_SETS,
    MotorQuarterCar,
    generalized_plant,
)

MARK = "<!-- mu_report -->"
ENV_ID = "QuarterCarMotor-v0"


def mu_curves(policy, omega=MU_OMEGA, performance: bool = True, mixed: bool = False) -> dict:
    """Robust stability (``rs``) and, with ``performance=True``, robust performance
    (``rp``) mu upper bounds with every block complex (dkpy), and the nominal performance
    ``sigma_max(M22)`` (``np``), over ``omega`` for a seed-001 policy, on the uncertain
    generalized plant of its own design (plant and weights).  ``mixed=True`` adds the
    mixed bounds ``rs_mixed``, ``rp_mixed`` with the five parameters real
    (:mod:`baselines.mixed_mu`), the paper's structure."""
    import dkpy
    d = policy.design
    P = generalized_plant(policy.car, d.weights, d.plant, uncertain=True)
    Ps = scale_uncertainty(P, uncertainty_scales(P, d.K, omega))
    Nw = Ps.lft(d.K)(1j * np.asarray(omega))
    n = len(UNCERTAINTY_CHANNELS)
    blocks = block_structure()
    ssv = dkpy.SsvLmiBisection(n_jobs=SSV_JOBS)
    rs, *_ = ssv.compute_ssv(Nw[:n, :n, :], blocks[:n])
    rp = ssv.compute_ssv(Nw, blocks)[0] if performance else np.full(len(omega), np.nan)
    nominal = np.array([np.linalg.svd(Nw[n:, n:, k], compute_uv=False)[0]
                        for k in range(Nw.shape[2])])
    out = {"omega": np.asarray(omega), "rs": np.asarray(rs), "rp": np.asarray(rp),
           "np": nominal}
    if mixed:
        n_real = n - 1  # the five parameters; the motor block stays complex
        out["rs_mixed"] = mixed_mu_curve(Nw[:n, :n, :], n_real, 1)
        if performance:
            out["rp_mixed"] = mixed_mu_curve(Nw, n_real, 1, (Nw.shape[0] - n, Nw.shape[1] - n))
    return out


def real_vertex_margin(policy, k_max: float = 10.0, tol: float = 1e-3) -> float:
    """The smallest ``k <= k_max`` (``inf`` if none) for which the design's loop is
    unstable at a vertex of the real parameter box scaled by ``k`` (``m_b``, ``K_s``,
    ``K_t``, ``C_f``, ``Phi`` at ``k`` times their ranges, the motor nominal).  A
    destabilising real perturbation of size ``k`` exists there, so ``1/k`` is a lower
    bound on the (mixed) robust-stability mu; dkpy gives no lower bound."""
    from .robust_plant import ALPHA1, ALPHA2, close_uncertainty, uncertain_core
    d = policy.design
    core = uncertain_core(policy.car, d.plant)
    K = d.K
    Ak, Bk, Ck, Dk = (np.asarray(m, dtype=float) for m in (K.A, K.B, K.C, K.D))
    S = np.diag([ALPHA1, ALPHA2])
    signs = np.array(list(np.ndindex(*(2,) * 5))) * 2 - 1

    def unstable(k):
        for s in signs:
            G = close_uncertainty(core, k * s)
            A, B, C = (np.asarray(m, dtype=float) for m in (G.A, G.B, G.C))
            Bu, Cy = B[:, [1]], S @ C[:2]
            Acl = np.block([[A + Bu @ Dk @ Cy, Bu @ Ck], [Bk @ Cy, Ak]])
            if np.max(np.linalg.eigvals(Acl).real) >= 0:
                return True
        return False

    grid = np.geomspace(0.05, k_max, 40)
    hit = next((i for i, k in enumerate(grid) if unstable(k)), None)
    if hit is None:
        return float("inf")
    lo, hi = (grid[hit - 1] if hit else 0.0), grid[hit]
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return float(hi)


def corner_stability(env, policy) -> dict:
    """Closed-loop stability at the nominal plant and every corner of the env's
    uncertainty box, from ``linear_controller()`` and ``linear_model(corner)``."""
    K = policy.linear_controller()
    uw = env.unwrapped
    worst = [float(np.max(closed_loop(env, K, c).poles().real)) for c in uw.corner_params()]
    return {"nominal": float(np.max(closed_loop(env, K).poles().real)),
            "corners": len(worst), "unstable": int(np.sum(np.array(worst) >= 0)),
            "worst_real_part": max(worst)}


#: the project weights' targets (docs/baselines.md): the smallest BA cuts against the
#: paper's passive car (nominal; mu's at the worst corner against the passive car with
#: that corner's body, spring and tire), the largest DTD ratio to it, and the largest
#: relative difference of simulated and spectral r.m.s.; the SWS limit is the paper's
#: (``car.extras["sws_rms_limit"]``, 17.7 mm)
TARGETS = {"hinf_ba_cut": 0.40, "mu_ba_cut": 0.33, "mu_corner_ba_cut": 0.25,
           "dtd_ratio": 1.25, "simulated": 0.05}


def corner_rms(env, K) -> list[dict]:
    """At each corner of the env's uncertainty box: the corner's ``params``, the
    stationary r.m.s. of the loop closed with the controller ``K`` (a policy's
    ``linear_controller()``) on the paper's road (``None`` where the loop is unstable)
    and the r.m.s. of the paper's passive car with the corner's body mass, spring and
    tire (:func:`~baselines.robust.paper_passive_rms` with ``params``)."""
    car = MotorQuarterCar.from_env(env)
    rows = []
    for c in env.unwrapped.corner_params():
        cl = closed_loop(env, K, c)
        stable = float(np.max(cl.poles().real)) < 0
        rows.append({"params": c, "rms": stationary_rms(cl, car) if stable else None,
                     "passive": paper_passive_rms(car, params=c)})
    return rows


def nominal_figures(env, K) -> dict:
    """The nominal loop closed with the controller ``K`` (a ``linear_controller()``) on
    the paper's road against the paper's passive
    car: ``ba_cut`` (1 - BA/BA_Cp), ``sws`` [m], ``dtd_ratio`` (DTD/DTD_Cp)."""
    car = MotorQuarterCar.from_env(env)
    ref = paper_passive_rms(car)
    r = stationary_rms(closed_loop(env, K), car)
    return {"ba_cut": 1 - r["z_acc"] / ref["z_acc"], "sws": r["defl1"],
            "dtd_ratio": r["tire1"] / ref["tire1"]}


def corner_figures(env, K) -> dict:
    """Over the 128 corners (:func:`corner_rms`): how many loops are ``unstable``, the
    ``worst_ba_cut`` against each corner's own passive car and its ``worst_corner``, the
    largest ``sws`` [m] and ``dtd_ratio``, and the largest spectral radius of the loop
    the env runs at its ``control_dt`` (``sampled_radius``, below 1: stable)."""
    rows = corner_rms(env, K)
    ok = [r for r in rows if r["rms"] is not None]
    cuts = [1 - r["rms"]["z_acc"] / r["passive"]["z_acc"] for r in ok]
    radius = max(sampled_loop_radius(env, K, r["params"]) for r in rows)
    worst = int(np.argmin(cuts)) if ok else None
    return {"corners": len(rows), "unstable": len(rows) - len(ok),
            "worst_ba_cut": min(cuts) if ok else float("nan"),
            "worst_corner": ok[worst]["params"] if ok else None,
            "sws": max(r["rms"]["defl1"] for r in ok) if ok else float("nan"),
            "dtd_ratio": max(r["rms"]["tire1"] / r["passive"]["tire1"] for r in ok)
            if ok else float("nan"), "sampled_radius": radius}


def dtd_tradeoff(env, gains=(0.5, 0.75, 1.0, 1.5, 2.0, 3.0)) -> list[dict]:
    """The trade-off the project weights sit on: the nominal H-infinity design with the
    project's tire-deflection weight ``W_z3`` times each gain (the other weights as
    they are), its nominal figures (:func:`nominal_figures`) and gamma."""
    from .robust import design_hinf, runtime_controller
    car = MotorQuarterCar.from_env(env)
    num, den = PROJECT.W_z3
    rows = []
    for g in gains:
        w = PROJECT.replace(W_z3=(tuple(g * x for x in num), den))
        d = design_hinf(car, "paper", w)
        rows.append({"gain": g, "W_z3": g * num[0] / den[0], "gamma": d.gamma,
                     **nominal_figures(env, runtime_controller(d, car))})
    return rows


#: Fig. 12's frequency range [rad/s]
RESPONSE_OMEGA = np.logspace(0, 2.5, 300)


def frequency_responses(env, policies: dict, omega=RESPONSE_OMEGA) -> dict:
    """``|BA/x_g|``, ``|SWS/x_g|``, ``|DTD/x_g|`` of the paper's passive car and of each
    policy's nominal closed loop (Fig. 12)."""
    car = MotorQuarterCar.from_env(env)
    out = {"omega": omega}
    passive = paper_passive_model(car).to_statespace()
    systems = {"passive (C_p)": passive}
    systems.update({name: closed_loop(env, p.linear_controller())
                    for name, p in policies.items()})
    for name, sys_ in systems.items():
        sub = sys_[[list(sys_.output_labels).index(s) for s in REFERENCE_OUTPUTS],
                   list(sys_.input_labels).index("zr1")]
        out[name] = np.abs(sub(1j * omega)).reshape(len(REFERENCE_OUTPUTS), -1)
    return out


def rms_table(env, policies: dict) -> dict:
    """Stationary r.m.s. of BA, SWS, DTD on the paper's road (class C, 20 m/s, ISO 8608
    spectrum over its usual band) for the paper's passive car, the env's unpowered motor
    (the ``passive`` baseline) and each policy's nominal closed loop (Fig. 14)."""
    car = MotorQuarterCar.from_env(env)
    rows = {"passive (C_p, the paper's)": paper_passive_rms(car),
            "unpowered motor (env's passive)": stationary_rms(env.unwrapped.linear_model(),
                                                              car)}
    for name, p in policies.items():
        rows[name] = stationary_rms(closed_loop(env, p.linear_controller()), car)
    return rows


def simulated_rms(policy_name: str, seconds: float = 60.0, episodes: int = 2,
                  **options) -> dict:
    """BA, SWS, DTD r.m.s. of ``policy_name`` simulated in ``QuarterCarMotor-v0`` at the
    nominal plant on class C at 20 m/s (the env's shaping-filter road), ``episodes``
    episodes of ``seconds`` each, and the share of steps with the voltage clipped."""
    from . import env_kwargs, make
    env = gym.make(ENV_ID, road="iso:C", speed=20.0, randomize=False,
                   episode_seconds=seconds, **env_kwargs(policy_name, ENV_ID))
    pol = make(policy_name, env, **options)
    sums, clipped, steps = dict.fromkeys(REFERENCE_OUTPUTS, 0.0), 0, 0
    for ep in range(episodes):
        r = rollout(pol, env, seed=1000 + ep, record=REFERENCE_OUTPUTS + ("action_clipped",))
        for k in REFERENCE_OUTPUTS:
            sums[k] += float(np.sum(r[k] ** 2))
        clipped += int(np.count_nonzero(r["action_clipped"]))
        steps += r["steps"]
    out = {k: float(np.sqrt(v / steps)) for k, v in sums.items()}
    out["clipped"] = clipped / steps
    return out


def switch_on_transient(policy_name: str, episodes: int = 8, seconds: float = 30.0,
                        window: float = 10.0, **options) -> dict:
    """The SWS r.m.s. over the first ``window`` seconds of an episode (the controller
    switched on after the env's passive run-in, from a zero state) and over the rest,
    means over ``episodes`` episodes of ``seconds`` (nominal plant, class C, 20 m/s)."""
    from . import env_kwargs, make
    env = gym.make(ENV_ID, road="iso:C", speed=20.0, randomize=False,
                   episode_seconds=seconds, **env_kwargs(policy_name, ENV_ID))
    pol = make(policy_name, env, **options)
    n = int(round(window / env.unwrapped.control_dt))
    first, rest, ended = [], [], 0
    for ep in range(episodes):
        r = rollout(pol, env, seed=3000 + ep, record=("defl1",))
        if "termination" in r["info"]:  # the bump stop: left out of both means
            ended += 1
            continue
        first.append(np.sqrt(np.mean(r["defl1"][:n] ** 2)))
        rest.append(np.sqrt(np.mean(r["defl1"][n:] ** 2)))
    nan = float("nan")
    return {"first": float(np.mean(first)) if first else nan,
            "rest": float(np.mean(rest)) if rest else nan,
            "first_max": float(np.max(first)) if first else nan, "ended": ended}


def corner_episodes(policy_name: str, seconds: float = 10.0, **options) -> dict:
    """``policy_name`` simulated for ``seconds`` on class C at 20 m/s at every corner of
    the uncertainty box: how many episodes the bump stop ended, and the largest share of
    steps with the voltage clipped."""
    from . import env_kwargs, make
    env = gym.make(ENV_ID, road="iso:C", speed=20.0, episode_seconds=seconds,
                   **env_kwargs(policy_name, ENV_ID))
    pol = make(policy_name, env, **options)
    ended, clip = 0, 0.0
    for k, corner in enumerate(env.unwrapped.corner_params()):
        r = rollout(pol, env, seed=2000 + k, options={"params": corner},
                    record=("action_clipped",))
        ended += int(r["info"].get("termination") is not None)
        clip = max(clip, float(np.mean(r["action_clipped"] > 0)))
    return {"corners": len(env.unwrapped.corner_params()), "ended": ended, "clipped": clip}


def weight_scan(env, gains=(1.0, 10.0, 30.0, 100.0, 300.0, 1000.0)) -> list[dict]:
    """The nominal H-infinity design with ``W_z1`` times each gain, for the printed
    ``W_z1`` and the text's reading (:data:`~baselines.robust_plant.TEXT_READING`): BA,
    SWS, DTD r.m.s. on the paper's road against the paper's passive car, gamma, and the
    corners where the loop is unstable."""
    from .robust import design_hinf, runtime_controller
    from .robust_plant import PRINTED, TEXT_READING
    car = MotorQuarterCar.from_env(env)
    ref = paper_passive_rms(car)
    rows = []
    for reading, base in (("printed", PRINTED), ("text", TEXT_READING)):
        for g in gains:
            d = design_hinf(car, "paper", base.replace(ba_gain=g))
            K = runtime_controller(d, car)
            cl = closed_loop(env, K)
            unstable = sum(float(np.max(closed_loop(env, K, c).poles().real)) >= 0
                           for c in env.unwrapped.corner_params())
            stable = float(np.max(cl.poles().real)) < 0
            r = stationary_rms(cl, car) if stable else None
            rows.append({"reading": reading, "gain": g, "gamma": d.gamma, "unstable": unstable,
                         **({k: r[k] / ref[k] - 1 for k in REFERENCE_OUTPUTS} if r else {}),
                         "sws": r["defl1"] if r else float("nan")})
    return rows


def dk_variants(env, settings=((1, 4), (2, 4), (1, 8))) -> list[dict]:
    """The paper-plant mu design (printed weights) rerun with other D-scale fit orders
    and iteration counts ``(fit_order, n_iterations)``: its order, the D-K history's
    last mu peak, and BA and SWS on the paper's road."""
    from .robust import design_mu, runtime_controller
    car = MotorQuarterCar.from_env(env)
    ref = paper_passive_rms(car)
    rows = []
    for fit_order, n_iterations in settings:
        d = design_mu(car, "paper", WEIGHT_SETS["printed"], fit_order=fit_order,
                      n_iterations=n_iterations)
        r = stationary_rms(closed_loop(env, runtime_controller(d, car)), car)
        rows.append({"fit_order": fit_order, "n_iterations": n_iterations,
                     "order": d.K.nstates, "mu": d.history[-1][1],
                     "mu_min": min(m for _, m in d.history),
                     "ba": r["z_acc"] / ref["z_acc"] - 1, "sws": r["defl1"]})
    return rows


def _policies(env, plant: str, weights: str) -> dict:
    return {f"hinf ({plant}, {weights})": HInf(env, plant=plant, weights=weights),
            f"mu ({plant}, {weights})": Mu(env, plant=plant, weights=weights)}


def synthesize_cache():
    """Rerun the D-K iterations with the default settings, for both plants and both
    named weight sets, and rewrite the cache."""
    from .robust import DK_FIT_ORDER, DK_ITERATIONS, cache_key
    car = MotorQuarterCar.from_env(gym.make(ENV_ID))
    designs = {}
    for name, weights in WEIGHT_SETS.items():
        for plant in ("paper", "voltage"):
            d = design_mu(car, plant, weights)
            designs[cache_key(car, plant, DK_FIT_ORDER, DK_ITERATIONS, weights)] = d
            print(f"mu ({plant}, {name}): order {d.K.nstates}, history {d.history}")
    save_designs(designs)


def _pct(x, ref):
    return f"{100 * (x / ref - 1):+.1f} %"


def _met(ok: bool) -> str:
    return "yes" if ok else "**no**"


def targets_table(env, pols: dict, curves: dict, simulated: dict | None = None) -> list[str]:
    """The project weights' figures against :data:`TARGETS`, as markdown lines (``pols``
    and ``curves`` hold ``hinf (paper, project)`` and ``mu (paper, project)``;
    ``simulated``: label -> (simulated, predicted) r.m.s. where the report simulated)."""
    car = MotorQuarterCar.from_env(env)
    limit = car.extras["sws_rms_limit"]
    T = TARGETS
    lines = ["| controller | figure | target | here | met |", "|---|---|---|---|---|"]
    for name, cut in (("hinf (paper, project)", T["hinf_ba_cut"]),
                      ("mu (paper, project)", T["mu_ba_cut"])):
        f = nominal_figures(env, pols[name].linear_controller())
        lines += [f"| {name} | BA cut, nominal | >= {100 * cut:.0f} % | "
                  f"{100 * f['ba_cut']:.1f} % | {_met(f['ba_cut'] >= cut)} |",
                  f"| {name} | SWS r.m.s., nominal | <= {1e3 * limit:.1f} mm | "
                  f"{1e3 * f['sws']:.2f} mm | {_met(f['sws'] <= limit)} |",
                  f"| {name} | DTD / DTD_Cp, nominal | <= {T['dtd_ratio']:.2f} | "
                  f"{f['dtd_ratio']:.3f} | {_met(f['dtd_ratio'] <= T['dtd_ratio'])} |"]
    name = "mu (paper, project)"
    cf = corner_figures(env, pols[name].linear_controller())
    c = curves[name]
    rs, rp = float(np.max(c["rs_mixed"])), float(np.max(c["rp_mixed"]))
    lines += [f"| {name} | BA cut, worst of {cf['corners']} corners (each against its own "
              f"C_p car) | >= {100 * T['mu_corner_ba_cut']:.0f} % | "
              f"{100 * cf['worst_ba_cut']:.1f} % | "
              f"{_met(cf['worst_ba_cut'] >= T['mu_corner_ba_cut'])} |",
              f"| {name} | SWS r.m.s., largest at a corner | <= {1e3 * limit:.1f} mm | "
              f"{1e3 * cf['sws']:.2f} mm | {_met(cf['sws'] <= limit)} |",
              f"| {name} | unstable corners (continuous loop) | 0 | {cf['unstable']} | "
              f"{_met(cf['unstable'] == 0)} |",
              f"| {name} | sampled loop at {env.unwrapped.control_dt * 1e3:g} ms, largest "
              f"spectral radius over the corners | < 1 | {cf['sampled_radius']:.5f} | "
              f"{_met(cf['sampled_radius'] < 1)} |",
              f"| {name} | robust stability: mixed-mu upper bound, peak over "
              f"{len(c['omega'])} frequencies | < 1 | {rs:.3f} | {_met(rs < 1)} |",
              f"| {name} | robust performance: mixed-mu upper bound, peak | (reported) | "
              f"{rp:.3f} | - |",
              f"| {name} | DTD / DTD_Cp, largest at a corner (own C_p car) | (reported) | "
              f"{cf['dtd_ratio']:.3f} | - |"]
    for label, (sim, pred) in (simulated or {}).items():
        worst = max(abs(sim[k] / pred[k] - 1) for k in REFERENCE_OUTPUTS)
        lines.append(f"| {label} | simulated against spectral r.m.s., largest of BA, SWS, "
                     f"DTD | <= {100 * T['simulated']:.0f} % | {100 * worst:.1f} % | "
                     f"{_met(worst <= T['simulated'])} |")
    return lines


def markdown(env, simulate_seconds: float = 0.0, variants: bool = False) -> tuple[str, dict]:
    """The report's tables (``env``: ``QuarterCarMotor-v0`` at the baselines'
    ``control_dt``); ``simulate_seconds > 0`` adds the simulations, ``variants`` the
    D-K iteration with other settings (:func:`dk_variants`)."""
    pols = {**_policies(env, "paper", "project"), **_policies(env, "paper", "printed"),
            **_policies(env, "voltage", "printed")}
    curves = {name: mu_curves(p, mixed=True) for name, p in pols.items()}
    car = MotorQuarterCar.from_env(env)
    simulated = {}
    if simulate_seconds > 0:
        cases = [("passive", "passive", {})] + [
            (name, name.split()[0], dict(zip(("plant", "weights"),
                                             name.split("(")[1].rstrip(")").split(", "))))
            for name in pols]
        for label, base, opts in cases:
            model = (env.unwrapped.linear_model() if base == "passive"
                     else closed_loop(env, pols[label].linear_controller()))
            simulated[label] = (simulated_rms(base, simulate_seconds, **opts),
                                stationary_rms(model, car, spectrum="shaping_filter",
                                               n00=0.011))
    project = {k: v for k, v in simulated.items() if "project" in k}
    lines = ["**The project weights against their targets** (the paper's plant; the "
             "paper's road: class C at 20 m/s, ISO 8608 spectrum over 0.011-2.83 "
             "cycles/m; against the paper's passive car `C_p`)", ""]
    lines += targets_table(env, pols, curves, project)
    rms = rms_table(env, pols)
    ref = rms["passive (C_p, the paper's)"]
    lines += ["", "**Against the paper** (Fig. 14-16; the paper's plant): the paper's "
              "figures, and ours with the printed and with the project weights", "",
              "| figure | paper | printed weights | project weights |", "|---|---|---|---|"]

    def cut(name):
        return f"{100 * (1 - rms[name]['z_acc'] / ref['z_acc']):.1f} %"

    def peaks(name):
        c = curves[name]
        return (f"{c['rs_mixed'].max():.3f} / {c['rp_mixed'].max():.3f} (complex "
                f"{c['rs'].max():.3f} / {c['rp'].max():.3f})")

    for method, paper_cut in (("hinf", "44.46 %"), ("mu", "39.81 %")):
        lines.append(f"| {method}: BA cut against the C_p car | {paper_cut} | "
                     f"{cut(f'{method} (paper, printed)')} | "
                     f"{cut(f'{method} (paper, project)')} |")
    for method, paper_mu in (("hinf", "both above 1"), ("mu", "0.33 / 0.97")):
        lines.append(f"| {method}: RS / RP mu peak, mixed | {paper_mu} | "
                     f"{peaks(f'{method} (paper, printed)')} | "
                     f"{peaks(f'{method} (paper, project)')} |")
    lines += ["", "**R.m.s. on the paper's road** (class C, 20 m/s; ISO 8608 spectrum, "
              "0.011-2.83 cycles/m), nominal plant, against the paper's passive car "
              "(Fig. 14: BA -39.81 % with mu, -44.46 % with H-infinity; SWS up to +37.5 %, "
              "within 17.7 mm)", "",
              "| car | BA [m/s^2] | BA vs C_p | SWS [mm] | SWS vs C_p | DTD [mm] | DTD vs C_p |",
              "|---|---|---|---|---|---|---|"]
    for name, r in rms.items():
        lines.append(f"| {name} | {r['z_acc']:.3f} | {_pct(r['z_acc'], ref['z_acc'])} | "
                     f"{1e3 * r['defl1']:.2f} | {_pct(r['defl1'], ref['defl1'])} | "
                     f"{1e3 * r['tire1']:.2f} | {_pct(r['tire1'], ref['tire1'])} |")
    lines += ["", "**Robustness**: mu upper bounds (dkpy, all blocks complex) and the "
              "corner plants (all 128 corners of the 7-parameter box, from "
              "`linear_controller()` and `linear_model(corner)`); the paper: mu controller "
              "RS 0.33, RP 0.97; H-infinity controller both above 1", "",
              "| controller | order | gamma | RS: complex / mixed / lower bound | "
              "RP: complex / mixed | NP peak | unstable corners | "
              "sampled loop at 10 ms / 1 ms | D-K history (gamma, mu) |",
              "|---|---|---|---|---|---|---|---|---|"]
    for name, p in pols.items():
        c = curves[name]
        s = corner_stability(env, p)
        hist = ", ".join(f"({g:.3f}, {m:.3f})" for g, m in p.design.history) or "-"
        K = p.linear_controller()
        rad = [sampled_loop_radius(env, K, dt=dt) for dt in (0.01, CONTROL_DT)]
        k = real_vertex_margin(p)
        lower = f"{1 / k:.3f}" if np.isfinite(k) else "< 0.1"
        lines.append(f"| {name} | {p.design.K.nstates} | {p.design.gamma:.3f} | "
                     f"{c['rs'].max():.3f} / {c['rs_mixed'].max():.3f} / {lower} | "
                     f"{c['rp'].max():.3f} / {c['rp_mixed'].max():.3f} | "
                     f"{c['np'].max():.3f} | "
                     f"{s['unstable']} / {s['corners']} | {rad[0]:.4f} / {rad[1]:.5f} | "
                     f"{hist} |")
    lines += ["", "(gamma: the H-infinity steps' gamma, for the project weights "
              f"{PROJECT.gamma_factor:g} times the smallest reached; complex: dkpy's "
              "bound, every block complex; mixed: the five parameters "
              "real, `baselines.mixed_mu`; both are maxima over the 61-point frequency "
              "grid, and real mu can peak sharply between grid points, so a grid maximum "
              "may fall below the lower bound; lower bound: `1/k` for the smallest "
              "scaling `k` "
              "of the five real ranges at which a vertex loop is unstable, motor nominal; "
              "sampled loop: the "
              "spectral radius of the loop the env runs, the model held over each control "
              "period and the controller discretised by Tustin; above 1 is unstable)"]
    lines += ["", "**The trade-off the project weights sit on**: the nominal H-infinity "
              "design with the project's tire-deflection weight `W_z3` times a gain (the "
              "other weights as they are), against the paper's passive car", "",
              "| W_z3 gain | W_z3 [1/m] | gamma | BA cut | SWS [mm] | DTD / DTD_Cp |",
              "|---|---|---|---|---|---|"]
    for r in dtd_tradeoff(env):
        lines.append(f"| {r['gain']:g} | {r['W_z3']:g} | {r['gamma']:.3f} | "
                     f"{100 * r['ba_cut']:.1f} % | {1e3 * r['sws']:.2f} | "
                     f"{r['dtd_ratio']:.3f} |")
    if simulate_seconds > 0:
        lines += ["", f"**Simulated in `{ENV_ID}`** (nominal plant, class C at 20 m/s, "
                  f"2 x {simulate_seconds:g} s, shaping-filter road; the prediction beside "
                  "it uses the same road spectrum)", "",
                  "| controller | BA sim / predicted | SWS sim / predicted [mm] | "
                  "DTD sim / predicted [mm] | voltage clipped |", "|---|---|---|---|---|"]
        for label, (sim, pred) in simulated.items():
            lines.append(f"| {label} | {sim['z_acc']:.3f} / {pred['z_acc']:.3f} | "
                         f"{1e3 * sim['defl1']:.2f} / {1e3 * pred['defl1']:.2f} | "
                         f"{1e3 * sim['tire1']:.2f} / {1e3 * pred['tire1']:.2f} | "
                         f"{100 * sim['clipped']:.1f} % |")
        lines += ["", "**The switch-on transient**: SWS r.m.s. over the first 10 s of an "
                  "episode (the controller switched on after the passive run-in) and over "
                  "the next 20 s, means over 8 episodes (nominal plant, class C, 20 m/s)",
                  "", "| controller | first 10 s [mm] (worst episode) | next 20 s [mm] | "
                  "episodes the bump stop ended |", "|---|---|---|---|"]
        for label, base, opts in cases:
            tr = switch_on_transient(base, **opts)
            lines.append(f"| {label} | {1e3 * tr['first']:.2f} ({1e3 * tr['first_max']:.1f}) "
                         f"| {1e3 * tr['rest']:.2f} | {tr['ended']} / 8 |")
        lines += ["", "**At the 128 corners in the env** (10 s each, class C at 20 m/s, "
                  "the 48 V supply): episodes the bump stop ended, and the largest share "
                  "of steps with the voltage clipped", "",
                  "| controller | ended by the bump stop | voltage clipped (worst corner) |",
                  "|---|---|---|"]
        for label, base, opts in cases[1:]:
            ce = corner_episodes(base, **opts)
            lines.append(f"| {label} | {ce['ended']} / {ce['corners']} | "
                         f"{100 * ce['clipped']:.1f} % |")
    lines += ["", "**The printed BA weight**: the nominal H-infinity design (paper's plant, "
              "printed weights) with "
              "`W_z1` times a gain, as printed and in the text's reading (pole pair at "
              "4.27 Hz); r.m.s. change against the paper's passive car, and the corners "
              "(of 128) where the loop is unstable", "",
              "| W_z1 | gain | gamma | BA | SWS | SWS [mm] | DTD | unstable corners |",
              "|---|---|---|---|---|---|---|---|"]
    for r in weight_scan(env):
        if "z_acc" in r:
            cells = (f"{100 * r['z_acc']:+.1f} % | {100 * r['defl1']:+.1f} % | "
                     f"{1e3 * r['sws']:.1f} | {100 * r['tire1']:+.1f} %")
        else:
            cells = "unstable | - | - | -"
        lines.append(f"| {r['reading']} | {r['gain']:g} | {r['gamma']:.3f} | {cells} | "
                     f"{r['unstable']} |")
    if variants:
        lines += ["", "**Other D-K settings** (paper's plant, printed weights): the last "
                  "iteration's mu peak "
                  "(complex) and the lowest on the way, and the r.m.s. change against the "
                  "paper's passive car", "",
                  "| fit order | iterations | controller order | mu (last / lowest) | BA | "
                  "SWS [mm] |", "|---|---|---|---|---|---|"]
        for r in dk_variants(env):
            lines.append(f"| {r['fit_order']} | {r['n_iterations']} | {r['order']} | "
                         f"{r['mu']:.3f} / {r['mu_min']:.3f} | {100 * r['ba']:+.1f} % | "
                         f"{1e3 * r['sws']:.2f} |")
    return "\n".join(lines) + "\n", {"curves": curves, "policies": pols}


def figures(env, curves, pols, directory: pathlib.Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for ax, key, title in zip(axes, ("rs", "rp"), ("robust stability", "robust performance")):
        for name, c in curves.items():
            line, = ax.semilogx(c["omega"], c[key], label=f"{name}, complex")
            if f"{key}_mixed" in c:
                ax.semilogx(c["omega"], c[f"{key}_mixed"], "--", color=line.get_color(),
                            label=f"{name}, mixed")
        ax.axhline(1.0, color="k", lw=0.6)
        ax.set(title=f"{title}: mu upper bounds", xlabel="omega [rad/s]")
        ax.set_yscale("log")
    axes[0].set_ylabel("mu")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(directory / "seed001_mu.png", dpi=110)
    fr = frequency_responses(env, {k: v for k, v in pols.items() if "paper" in k})
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for i, (ax, label) in enumerate(zip(axes, ("BA / x_g [1/s^2]", "SWS / x_g", "DTD / x_g"))):
        for name, mag in fr.items():
            if name != "omega":
                ax.loglog(fr["omega"], mag[i], label=name)
        ax.set(xlabel="omega [rad/s]", ylabel=label)
        ax.axvspan(25, 50, color="0.9")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(directory / "seed001_response.png", dpi=110)
    plt.close("all")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure-dir", type=pathlib.Path, default=None)
    ap.add_argument("--write", type=pathlib.Path, default=None)
    ap.add_argument("--simulate", type=float, default=0.0, metavar="SECONDS")
    ap.add_argument("--synthesize", action="store_true")
    ap.add_argument("--dk-variants", action="store_true",
                    help="also rerun the D-K iteration with other settings (3 minutes)")
    args = ap.parse_args(argv)
    if args.synthesize:
        synthesize_cache()
    env = gym.make(ENV_ID, control_dt=CONTROL_DT)
    text, parts = markdown(env, args.simulate, args.dk_variants)
    print(text)
    if args.figure_dir is not None:
        figures(env, parts["curves"], parts["policies"], args.figure_dir)
    if args.write is not None:
        write_between_markers(args.write, MARK, text, "python -m baselines.mu_report")


if __name__ == "__main__":
    main()


__all__ = ["TARGETS", "corner_episodes", "corner_figures", "corner_rms", "corner_stability",
           "dk_variants", "dtd_tradeoff", "frequency_responses", "mu_curves",
           "nominal_figures", "real_vertex_margin", "rms_table", "simulated_rms",
           "switch_on_transient", "synthesize_cache", "targets_table", "weight_scan"]
