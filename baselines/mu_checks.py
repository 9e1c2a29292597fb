"""Seed 001's robust designs, analysed, as data: mu bounds (Fig. 15-16), closed-loop
frequency responses (Fig. 12), r.m.s. on the paper's road (Fig. 14), corner stability,
the project weights against their targets.

The parts: :func:`mu_curves`, :func:`real_vertex_margin`, :func:`corner_stability`,
:func:`nominal_figures`, :func:`corner_figures`, :func:`target_checks`,
:func:`robustness`, :func:`frequency_responses`, :func:`rms_table`,
:func:`simulated_rms`, :func:`switch_on_transient`, :func:`corner_episodes`,
:func:`dtd_tradeoff`, :func:`weight_scan`, :func:`dk_variants`;
:func:`synthesize_cache` reruns the D-K iterations and rewrites the committed
controllers (``baselines/data/seed001_mu.npz``).  The tables and figures in
docs/baselines.md: ``python -m reports.mu``.

The mu bounds are dkpy's upper bounds (``SsvLmiBisection``) with every block complex;
dkpy computes no lower bound.  For the real parametric uncertainty the corner plants
give the real picture: a controller unstable at a corner has real mu above 1 there.
"""

from __future__ import annotations

from collections.abc import Sequence

import control as ct
import gymnasium as gym
import numpy as np

from .base import closed_loop, rollout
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

ENV_ID = "QuarterCarMotor-v0"
#: a seed-001 policy (H-infinity or mu)
Robust = HInf | Mu

def mu_curves(policy: Robust, omega: np.ndarray = MU_OMEGA, performance: bool = True,
              mixed: bool = False) -> dict:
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


def real_vertex_margin(policy: Robust, k_max: float = 10.0, tol: float = 1e-3) -> float:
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


def corner_stability(env: gym.Env, policy: Robust) -> dict:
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


def corner_rms(env: gym.Env, K: ct.StateSpace) -> list[dict]:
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


def nominal_figures(env: gym.Env, K: ct.StateSpace) -> dict:
    """The nominal loop closed with the controller ``K`` (a ``linear_controller()``) on
    the paper's road against the paper's passive
    car: ``ba_cut`` (1 - BA/BA_Cp), ``sws`` [m], ``dtd_ratio`` (DTD/DTD_Cp)."""
    car = MotorQuarterCar.from_env(env)
    ref = paper_passive_rms(car)
    r = stationary_rms(closed_loop(env, K), car)
    return {"ba_cut": 1 - r["z_acc"] / ref["z_acc"], "sws": r["defl1"],
            "dtd_ratio": r["tire1"] / ref["tire1"]}


def corner_figures(env: gym.Env, K: ct.StateSpace) -> dict:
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


def dtd_tradeoff(env: gym.Env, gains: Sequence[float] = (0.5, 0.75, 1.0, 1.5, 2.0, 3.0)
                 ) -> list[dict]:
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


def frequency_responses(env: gym.Env, policies: dict[str, Robust],
                        omega: np.ndarray = RESPONSE_OMEGA) -> dict:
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


def rms_table(env: gym.Env, policies: dict[str, Robust]) -> dict:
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
                  **options: str) -> dict:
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
                        window: float = 10.0, **options: str) -> dict:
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


def corner_episodes(policy_name: str, seconds: float = 10.0, **options: str) -> dict:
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


def weight_scan(env: gym.Env, gains: Sequence[float] = (1.0, 10.0, 30.0, 100.0, 300.0, 1000.0)
                ) -> list[dict]:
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


def dk_variants(env: gym.Env, settings: Sequence[tuple[int, int]] = ((1, 4), (2, 4), (1, 8))
                ) -> list[dict]:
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


def report_policies(env: gym.Env) -> dict[str, Robust]:
    """The six controllers of the report, ``"<method> (<plant>, <weights>)"``: H-infinity
    and mu on the paper's plant with the project and the printed weights, and on the
    voltage plant with the printed weights."""
    return {**_policies(env, "paper", "project"), **_policies(env, "paper", "printed"),
            **_policies(env, "voltage", "printed")}


def _options(label: str) -> dict:
    """``{"plant": ..., "weights": ...}`` from a label ``"<method> (<plant>, <weights>)"``."""
    return dict(zip(("plant", "weights"), label.split("(")[1].rstrip(")").split(", ")))


def simulation_cases(policies: dict[str, Robust]) -> list[tuple[str, str, dict]]:
    """``(label, baseline name, its options)`` of the simulations: ``passive`` (the
    unpowered motor), then every controller of ``policies``."""
    return [("passive", "passive", {})] + [(label, label.split()[0], _options(label))
                                           for label in policies]


def simulated_and_predicted(env: gym.Env, policies: dict[str, Robust],
                            seconds: float) -> dict[str, tuple[dict, dict]]:
    """Per case of :func:`simulation_cases`: the r.m.s. simulated in the env
    (:func:`simulated_rms`, ``seconds`` per episode) and the stationary r.m.s. the
    linear loop predicts on the same shaping-filter road."""
    car = MotorQuarterCar.from_env(env)
    out = {}
    for label, base, opts in simulation_cases(policies):
        model = (env.unwrapped.linear_model() if base == "passive"
                 else closed_loop(env, policies[label].linear_controller()))
        out[label] = (simulated_rms(base, seconds, **opts),
                      stationary_rms(model, car, spectrum="shaping_filter", n00=0.011))
    return out


#: the checks of :func:`target_checks`, by name
TARGET_CHECKS = ("ba_cut", "sws", "dtd_ratio", "corner_ba_cut", "corner_sws",
                 "unstable_corners", "sampled_radius", "rs_mixed", "rp_mixed",
                 "corner_dtd_ratio", "simulated")


def target_checks(env: gym.Env, policies: dict[str, Robust], curves: dict[str, dict],
                  simulated: dict[str, tuple[dict, dict]] | None = None) -> list[dict]:
    """The project weights' figures against :data:`TARGETS` (``policies`` and ``curves``
    hold ``hinf (paper, project)`` and ``mu (paper, project)``; ``simulated``: label ->
    (simulated, predicted) r.m.s., :func:`simulated_and_predicted`, where the report
    simulated).  One row per check: ``controller``, ``check`` (its name), ``value``,
    ``target`` (None where the figure is only reported), ``met`` (None likewise), and
    what the check's wording needs (``corners``, ``frequencies``, ``dt`` [s])."""
    car = MotorQuarterCar.from_env(env)
    limit = car.extras["sws_rms_limit"]
    T = TARGETS
    rows = []

    def add(controller, check, value, target, met, **context):
        assert check in TARGET_CHECKS, check
        rows.append({"controller": controller, "check": check, "value": value,
                     "target": target, "met": met, **context})

    for name, cut in (("hinf (paper, project)", T["hinf_ba_cut"]),
                      ("mu (paper, project)", T["mu_ba_cut"])):
        f = nominal_figures(env, policies[name].linear_controller())
        add(name, "ba_cut", f["ba_cut"], cut, f["ba_cut"] >= cut)
        add(name, "sws", f["sws"], limit, f["sws"] <= limit)
        add(name, "dtd_ratio", f["dtd_ratio"], T["dtd_ratio"], f["dtd_ratio"] <= T["dtd_ratio"])
    name = "mu (paper, project)"
    cf = corner_figures(env, policies[name].linear_controller())
    c = curves[name]
    rs, rp = float(np.max(c["rs_mixed"])), float(np.max(c["rp_mixed"]))
    add(name, "corner_ba_cut", cf["worst_ba_cut"], T["mu_corner_ba_cut"],
        cf["worst_ba_cut"] >= T["mu_corner_ba_cut"], corners=cf["corners"])
    add(name, "corner_sws", cf["sws"], limit, cf["sws"] <= limit)
    add(name, "unstable_corners", cf["unstable"], 0, cf["unstable"] == 0)
    add(name, "sampled_radius", cf["sampled_radius"], 1.0, cf["sampled_radius"] < 1,
        dt=env.unwrapped.control_dt)
    add(name, "rs_mixed", rs, 1.0, rs < 1, frequencies=len(c["omega"]))
    add(name, "rp_mixed", rp, None, None)
    add(name, "corner_dtd_ratio", cf["dtd_ratio"], None, None)
    for label, (sim, pred) in (simulated or {}).items():
        worst = max(abs(sim[k] / pred[k] - 1) for k in REFERENCE_OUTPUTS)
        add(label, "simulated", worst, T["simulated"], worst <= T["simulated"])
    return rows


def robustness(env: gym.Env, policies: dict[str, Robust], curves: dict[str, dict]
               ) -> list[dict]:
    """Per controller: its ``order``, ``gamma``, the peaks of the mu bounds (``rs``,
    ``rs_mixed``, ``rp``, ``rp_mixed``, the nominal ``np``), the ``lower`` bound on
    robust-stability mu from :func:`real_vertex_margin` (None where no vertex loop up
    to 10 times the box is unstable), the corner stability (:func:`corner_stability`),
    the spectral ``radius`` of the sampled loop at 10 ms and at :data:`CONTROL_DT`
    (``radius_10ms``, ``radius_control_dt``) and the D-K ``history``."""
    rows = []
    for name, p in policies.items():
        c = curves[name]
        s = corner_stability(env, p)
        K = p.linear_controller()
        k = real_vertex_margin(p)
        rows.append({"controller": name, "order": p.design.K.nstates,
                     "gamma": p.design.gamma, "rs": float(c["rs"].max()),
                     "rs_mixed": float(c["rs_mixed"].max()),
                     "lower": 1 / k if np.isfinite(k) else None,
                     "rp": float(c["rp"].max()), "rp_mixed": float(c["rp_mixed"].max()),
                     "np": float(c["np"].max()), "unstable": s["unstable"],
                     "corners": s["corners"],
                     "radius_10ms": sampled_loop_radius(env, K, dt=0.01),
                     "radius_control_dt": sampled_loop_radius(env, K, dt=CONTROL_DT),
                     "history": list(p.design.history)})
    return rows


def synthesize_cache() -> None:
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


__all__ = ["ENV_ID", "RESPONSE_OMEGA", "TARGETS", "TARGET_CHECKS", "Robust",
           "corner_episodes", "corner_figures", "corner_rms", "corner_stability",
           "dk_variants", "dtd_tradeoff", "frequency_responses", "mu_curves",
           "nominal_figures", "real_vertex_margin", "report_policies", "rms_table",
           "robustness", "simulated_and_predicted", "simulated_rms", "simulation_cases",
           "switch_on_transient", "synthesize_cache", "target_checks", "weight_scan"]
