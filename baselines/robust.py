"""Seed 001's H-infinity and mu-synthesis controllers for the DC-motor ball-screw quarter
car (``QuarterCarMotor-v0``), the paper's passive reference car, and the closed-loop
analysis the report and the tests use.

Zhang, Zhang, Yu, "Modeling and mu synthesis control of vehicle active suspension with
motor actuator" (seed 001), Sections 2-4.  The generalized plant (Fig. 10) is
:func:`baselines.robust_plant.generalized_plant`; here:

* :func:`hinf_synthesis`: H-infinity synthesis with slycot's ``sb10ad`` (the routine
  behind python-control's ``hinfsyn``).  ``hinfsyn`` returns its own gamma estimate,
  which on this plant disagrees with the norm its controller achieves (1.7 against 0.29
  with the printed weights: the Riccati solutions near the optimum are ill-conditioned,
  the control weight ``W_uc = 0.0012`` making ``D12`` nearly singular).  So the plant is
  scaled (the control and the measurements to O(1), the states balanced), and gamma is
  bisected with ``sb10ad``'s suboptimal mode (``job=4``): a gamma counts as reached only
  when the closed loop is stable and its norm, computed independently
  (``control.linfnorm``), is at most gamma.
* :func:`design_mu`: D-K iteration with ``dkpy`` (``DkIterFixedOrder``,
  ``SsvLmiBisection``, ``DScaleFitSlicot``) using :func:`hinf_synthesis` for the K step.
  dkpy's mu bound treats every block as **complex** (it has no real diagonal scalings),
  so the paper's mixed mu (five real parameters, one complex motor block) is bounded
  from above conservatively.
* The runtime (``plant="paper"``): the paper's input is ``u = V_act``; the env's command
  is the battery voltage, so the controller commands ``V_bat = u + K_emf SWS'`` with the
  measured strut velocity ``defl1_vel`` (Eq. (30)-(31)), which makes the env's plant the
  paper's exactly (``K_emf`` is not uncertain).  ``plant="voltage"`` designs on the
  env's own voltage plant and needs no compensation.

The controllers read ``z_acc`` and ``defl1`` scaled as the paper's sensors (``alpha1``,
``alpha2``, Table 1) inside ``linear_controller()``, whose inputs are the env's signal
names in physical units.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import control as ct
import numpy as np
import scipy.linalg as sl

from suspension_env.physics.actuators import IdealForce
from suspension_env.physics.metrics import road_response_rms
from suspension_env.physics.model import LinearModel, build_linear_model
from suspension_env.validation import check_integer

from .base import DISCRETISATION, LinearPolicy, disturbance_inputs

if TYPE_CHECKING:
    import gymnasium as gym
from .robust_plant import (
    ALPHA1,
    ALPHA2,
    PLANTS,
    PROJECT,
    UNCERTAINTY_CHANNELS,
    MotorQuarterCar,
    Weights,
    generalized_plant,
    resolve_weights,
)

#: the measurements' scales in the synthesis (``y1 = alpha1 BA`` ~ 0.02 V for 1 m/s^2,
#: ``y2 = alpha2 SWS`` ~ 0.1 V for 1 cm) and the control's (10 V)
Y_SCALE = (0.02, 0.1)
U_SCALE = 10.0
#: the frequency grid of the D-K iteration's D-scales and of the mu analysis [rad/s]
DK_OMEGA = np.logspace(-1, 3, 30)
MU_OMEGA = np.logspace(-1, 3, 61)
#: D-K defaults: D-scale fit order and iteration count (docs/baselines.md)
DK_FIT_ORDER = 1
DK_ITERATIONS = 4
#: processes for dkpy's per-frequency mu bound (its default, -1, takes every core; the
#: frequencies are independent, so the result is the same with one)
SSV_JOBS = 1
#: the committed mu controllers (regenerate: ``python -m reports.mu --synthesize``)
CACHE = os.path.join(os.path.dirname(__file__), "data", "seed001_mu.npz")
#: the paper's passive reference outputs
REFERENCE_OUTPUTS = ("z_acc", "defl1", "tire1")
#: the control period these baselines run at [s] (``baselines.env_kwargs``): the
#: physics rate.  The paper's controllers are continuous-time designs; sampled at the
#: envs' default 10 ms the mu controller's loop is unstable and the H-infinity
#: controller loses a third of its BA cut (docs/baselines.md), at 1 ms both run as
#: designed.
CONTROL_DT = 0.001


# ----------------------------------------------------------------------- synthesis
def require_robust_extra() -> None:
    """Raise ``ImportError`` naming the ``robust`` extra when slycot or dkpy is missing."""
    import importlib.util
    missing = [m for m in ("slycot", "dkpy") if importlib.util.find_spec(m) is None]
    if missing:
        raise ImportError(f"seed 001's robust baselines need {missing}: install the robust "
                          f"extra (pip install -e '.[robust]')")


def _scale_plant(P, n_y, n_u, u_scale, y_scale):
    """``P`` with its control times ``u_scale``, its measurements over ``y_scale`` and
    its states balanced (``scipy.linalg.matrix_balance``)."""
    su = np.broadcast_to(np.asarray(u_scale, dtype=float), (n_u,))
    sy = np.broadcast_to(np.asarray(y_scale, dtype=float), (n_y,))
    tin = np.r_[np.ones(P.ninputs - n_u), su]
    tout = np.r_[np.ones(P.noutputs - n_y), 1.0 / sy]
    A = np.asarray(P.A, dtype=float)
    B = np.asarray(P.B, dtype=float) * tin
    C = tout[:, None] * np.asarray(P.C, dtype=float)
    D = tout[:, None] * np.asarray(P.D, dtype=float) * tin
    _, (s, _) = sl.matrix_balance(A, permute=False, separate=True)
    return ct.ss(A * (1 / s)[:, None] * s, B / s[:, None], C * s, D), su, sy


def _sb10ad(Ps, n_y, n_u, gamma):
    from slycot import sb10ad
    out = sb10ad(Ps.nstates, Ps.ninputs, Ps.noutputs, n_u, n_y, gamma, Ps.A, Ps.B, Ps.C,
                 Ps.D, job=4)
    return ct.ss(*out[1:5])


def hinf_synthesis(P: ct.StateSpace, n_y: int, n_u: int,
                   u_scale: float | Sequence[float] = U_SCALE,
                   y_scale: float | Sequence[float] = Y_SCALE, rtol: float = 0.01,
                   gamma_factor: float = 1.0) -> tuple[ct.StateSpace, float]:
    """``(K, gamma)``: an H-infinity controller for the generalized plant ``P`` (the last
    ``n_y`` outputs measured, the last ``n_u`` inputs controlled) whose closed loop is
    stable with ``||F_l(P, K)||_inf <= gamma``.  The bisection finds the smallest such
    gamma within ``rtol`` (see the module docstring); ``gamma_factor > 1`` returns the
    central controller at that multiple of it (:attr:`Weights.gamma_factor`)."""
    require_robust_extra()
    if not gamma_factor >= 1.0:
        raise ValueError(f"gamma_factor must be at least 1, got {gamma_factor!r}")
    Ps, su, sy = _scale_plant(P, n_y, n_u, u_scale, y_scale)

    def attempt(gamma):
        try:
            K = _sb10ad(Ps, n_y, n_u, gamma)
        except Exception:  # slycot raises when no admissible controller exists
            return None
        cl = Ps.lft(K)
        if cl.nstates and np.max(cl.poles().real) >= 0:
            return None
        return K if ct.linfnorm(cl)[0] <= gamma * (1 + 1e-6) else None

    hi = 1.0
    while attempt(hi) is None:
        hi *= 2.0
        if hi > 1e8:
            raise RuntimeError("H-infinity synthesis found no stabilising controller")
    lo = 0.0 if hi == 1.0 else hi / 2
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if attempt(mid) is None:
            lo = mid
        else:
            hi = mid
    if gamma_factor > 1.0:
        hi *= gamma_factor
    K = attempt(hi)
    if K is None:  # (a larger gamma is always admissible; this guards the solver)
        raise RuntimeError(f"H-infinity synthesis failed at gamma {hi:.4g}")
    K = ct.ss(K.A, K.B / sy, su[:, None] * K.C, su[:, None] * K.D / sy)
    return K, hi


class _DkpyHinf:
    """dkpy's ``ControllerSynthesis`` interface around :func:`hinf_synthesis`, keeping
    each K step's gamma (the iteration history)."""

    def __init__(self, gamma_factor: float = 1.0):
        self.gammas = []
        self.gamma_factor = gamma_factor

    def synthesize(self, P, n_y, n_u):
        K, gamma = hinf_synthesis(P, n_y, n_u, gamma_factor=self.gamma_factor)
        self.gammas.append(gamma)
        return K, P.lft(K), gamma, {}


def uncertainty_scales(P: ct.StateSpace, K: ct.StateSpace,
                       omega: np.ndarray = DK_OMEGA) -> np.ndarray:
    """Per uncertainty channel, the peak gain from the exogenous inputs to ``q`` with the
    controller ``K``: the ``p``/``q`` pairs are divided by it (``delta`` unchanged) so
    the channels are O(1) for the mu bound's LMI solver."""
    n = len(UNCERTAINTY_CHANNELS)
    H = P.lft(K)(1j * np.asarray(omega))
    return np.max(np.abs(H[:n, n:, :]), axis=(1, 2))


def scale_uncertainty(P: ct.StateSpace, scales: np.ndarray) -> ct.StateSpace:
    """``P`` with each uncertainty channel's ``p`` input multiplied and its ``q`` output
    divided by its scale (:func:`uncertainty_scales`): the same loop with every
    ``delta`` unchanged, the channels O(1)."""
    n = len(scales)
    tin = np.r_[scales, np.ones(P.ninputs - n)]
    tout = np.r_[1.0 / np.asarray(scales), np.ones(P.noutputs - n)]
    return ct.ss(P.A, np.asarray(P.B) * tin, tout[:, None] * np.asarray(P.C),
                 tout[:, None] * np.asarray(P.D) * tin, inputs=P.input_labels,
                 outputs=P.output_labels)


def block_structure() -> list:
    """The mu block structure: six scalar uncertainties (treated as complex by dkpy) and
    the full performance block from the 4 weighted errors to the 3 exogenous inputs."""
    require_robust_extra()
    import dkpy
    return ([dkpy.ComplexFullBlock(1, 1) for _ in UNCERTAINTY_CHANNELS]
            + [dkpy.ComplexFullBlock(3, 4)])


@dataclass
class Design:
    """A synthesized controller on the paper's sensors: ``K`` maps ``y = [y1, y2]`` [V]
    to ``u`` [V] (``V_act`` on the paper's plant, the battery voltage on the voltage
    plant)."""

    K: ct.StateSpace
    plant: str
    weights: Weights
    method: str
    #: H-infinity: the gamma synthesized for (the achieved norm is at most this);
    #: mu: the last K step's gamma
    gamma: float
    history: list = field(default_factory=list)  #: mu: [(gamma, mu peak)] per iteration
    fit_order: int | None = None
    n_iterations: int | None = None
    reduced_from: int | None = None  #: the order before balanced truncation


def design_hinf(car: MotorQuarterCar, plant: str = "paper", weights: Weights = PROJECT,
                ) -> Design:
    """The paper's H-infinity controller: designed on the nominal generalized plant
    (Section 3, "concerning the nominal augmented system")."""
    P = generalized_plant(car, weights, plant, uncertain=False)
    K, gamma = hinf_synthesis(P, 2, 1, gamma_factor=weights.gamma_factor)
    return Design(K, plant, weights, "hinf", gamma)


def design_mu(car: MotorQuarterCar, plant: str = "paper", weights: Weights = PROJECT,
              fit_order: int = DK_FIT_ORDER, n_iterations: int = DK_ITERATIONS,
              omega: np.ndarray = DK_OMEGA) -> Design:
    """The paper's mu controller by D-K iteration (dkpy).  The uncertainty channels are
    first scaled by :func:`uncertainty_scales` of the nominal H-infinity design."""
    require_robust_extra()
    import dkpy
    P = generalized_plant(car, weights, plant, uncertain=True)
    scales = uncertainty_scales(P, design_hinf(car, plant, weights).K, omega)
    Ps = scale_uncertainty(P, scales)
    syn = _DkpyHinf(weights.gamma_factor)
    dk = dkpy.DkIterFixedOrder(syn, dkpy.SsvLmiBisection(n_jobs=SSV_JOBS), dkpy.DScaleFitSlicot(),
                               n_iterations=n_iterations, fit_order=fit_order)
    K, _, mu, fits, _ = dk.synthesize(Ps, 2, 1, np.asarray(omega), block_structure())
    if K is None:
        raise RuntimeError("D-K iteration found no controller")
    mus = [float(np.max(f.mu_omega)) for f in fits] + [float(mu)]
    history = list(zip(syn.gammas, mus))
    return Design(ct.ss(K.A, K.B, K.C, K.D), plant, weights, "mu", syn.gammas[-1], history,
                  fit_order, n_iterations)


def reduce(design: Design, order: int) -> Design:
    """Balanced truncation of the controller to ``order`` states (``control.balred``,
    slycot's ``ab09ad``; an unstable controller keeps its unstable part)."""
    K = design.K
    order = check_integer("", "order", order, 1)
    if order >= K.nstates:
        return design
    require_robust_extra()
    Kr = ct.balred(K, order, method="truncate")
    return Design(Kr, design.plant, design.weights, design.method, design.gamma,
                  design.history, design.fit_order, design.n_iterations, K.nstates)


# ----------------------------------------------------------------------- the runtime
def runtime_controller(design: Design, car: MotorQuarterCar, name: str = "") -> ct.StateSpace:
    """The controller on the env's signals: inputs ``z_acc``, ``defl1`` (and
    ``defl1_vel`` on the paper's plant) in physical units, output ``u1``, the battery
    voltage [V]: ``V = K [alpha1 z_acc, alpha2 defl1] (+ K_emf defl1_vel)``."""
    K = design.K
    S = np.diag([ALPHA1, ALPHA2])
    B, D = np.asarray(K.B) @ S, np.asarray(K.D) @ S
    inputs = ["z_acc", "defl1"]
    if design.plant == "paper":
        B = np.hstack([B, np.zeros((K.nstates, 1))])
        D = np.hstack([D, [[car.K_emf]]])
        inputs.append("defl1_vel")
    return ct.ss(K.A, B, K.C, D, inputs=inputs, outputs=["u1"], name=name or design.method)


def sampled_loop_radius(env: gym.Env, controller: ct.StateSpace,
                        params: Mapping[str, float] | None = None,
                        dt: float | None = None) -> float:
    """Spectral radius of the loop the env runs: ``linear_model(params)`` held over each
    control period ``dt`` (default the env's ``control_dt``; exact ZOH) with the
    controller discretised as :class:`~baselines.base.LinearPolicy` does (Tustin),
    closed by name.  Below 1: the sampled loop is stable."""
    uw = env.unwrapped
    dt = uw.control_dt if dt is None else dt
    G = uw.linear_model(params).sample(dt, "zoh")
    K = controller.sample(dt, method=DISCRETISATION)
    ins, outs = disturbance_inputs(G, uw.n_actuators), list(G.output_labels)
    cl = ct.interconnect([G, K], inplist=ins, outlist=outs, inputs=ins, outputs=outs,
                         check_unused=False)
    return float(np.max(np.abs(np.linalg.eigvals(np.asarray(cl.A)))))


def as_linear_model(sys_: ct.StateSpace) -> LinearModel:
    """A python-control model as the physics layer's :class:`LinearModel` (states
    ``x0 ...``, the model's input and output names), for its spectral tools."""
    return LinearModel(np.asarray(sys_.A, dtype=float), np.asarray(sys_.B, dtype=float),
                       np.asarray(sys_.C, dtype=float), np.asarray(sys_.D, dtype=float),
                       tuple(f"x{i}" for i in range(sys_.nstates)), tuple(sys_.input_labels),
                       tuple(sys_.output_labels))


def paper_road(car: MotorQuarterCar) -> tuple[str, float]:
    """Section 4.2's road: ``(class, speed)`` = ISO 8608 class C (``Gd(n0) = 256e-6
    m^3``) at 20 m/s."""
    return car.extras.get("road_class", "C"), float(car.extras.get("speed", 20.0))


def stationary_rms(model: LinearModel | ct.StateSpace, car: MotorQuarterCar,
                   outputs: Sequence[str] = REFERENCE_OUTPUTS, **kwargs: Any,
                   ) -> dict[str, float]:
    """Stationary r.m.s. of ``outputs`` of a linear model (a :class:`LinearModel` or a
    ``StateSpace`` with input ``zr1``) on the paper's road, from the ISO 8608 spectrum
    over its usual band (``physics.metrics.road_response_rms``)."""
    if isinstance(model, ct.StateSpace):
        model = as_linear_model(model)
    road_class, speed = paper_road(car)
    return road_response_rms(model, list(outputs), car.extras["passive_plant"], speed,
                             road_class=road_class, **kwargs)


#: the parameters the paper's passive car shares with an uncertain plant (Section 4:
#: "the other parameters of passive suspension are the same as those of active
#: suspension"); ``C_f``, ``Phi`` and the motor's are the actuator's, not the car's
PASSIVE_SHARED = ("ms", "ks", "kt")


def paper_passive_model(car: MotorQuarterCar, params: dict | None = None) -> LinearModel:
    """Section 4's passive reference: the quarter car with the damper ``C_p = 2083 N s/m``
    in place of the motor (no inertance, no actuator), as a :class:`LinearModel` with the
    env's signal names (its input ``u1`` is an ideal force, left at zero).  ``params``
    (an uncertain plant's, e.g. a corner from ``corner_params()``) sets the body mass,
    spring and tire (:data:`PASSIVE_SHARED`): the passive car the same as that plant."""
    import dataclasses
    plant = car.extras["passive_plant"]
    if params:
        plant = dataclasses.replace(plant, **{k: params[k] for k in PASSIVE_SHARED
                                              if k in params})
    return build_linear_model(plant, IdealForce(), name="seed001_passive_Cp")


def paper_passive_rms(car: MotorQuarterCar, outputs: Sequence[str] = REFERENCE_OUTPUTS,
                      params: dict | None = None, **kwargs: Any) -> dict[str, float]:
    """The passive reference's stationary r.m.s. on the paper's road (``params``: as in
    :func:`paper_passive_model`)."""
    return stationary_rms(paper_passive_model(car, params), car, outputs, **kwargs)


# ----------------------------------------------------------------------- the cache
def save_designs(designs: dict, path: str = CACHE) -> None:
    """Write mu designs (``{key: Design}``) to the cache file."""
    arrays = {}
    for key, d in designs.items():
        for m in ("A", "B", "C", "D"):
            arrays[f"{key}.{m}"] = np.asarray(getattr(d.K, m), dtype=float)
        arrays[f"{key}.history"] = np.asarray(d.history, dtype=float).reshape(-1, 2)
        arrays[f"{key}.meta"] = np.array([d.gamma, d.fit_order, d.n_iterations,
                                          d.reduced_from or 0], dtype=float)
        arrays[f"{key}.weights"] = np.array(repr(d.weights))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    np.savez(path, **arrays)


def cache_key(car: MotorQuarterCar, plant: str, fit_order: int, n_iterations: int,
              weights: Weights) -> str:
    """The cache entry of a mu design: its options and a digest of the car's nominal
    parameters and the weights (a changed parameter set or weight misses the cache)."""
    import dataclasses
    import hashlib
    numbers = {f.name: getattr(car, f.name) for f in dataclasses.fields(car)
               if f.name != "extras"}
    digest = hashlib.sha1(repr((sorted(numbers.items()), weights)).encode()).hexdigest()
    return f"{plant}-o{fit_order}-i{n_iterations}-{digest[:12]}"


def load_design(key: str, weights: Weights, path: str = CACHE) -> Design | None:
    """A cached mu design, or ``None`` when the cache has no entry for ``key``."""
    if not os.path.exists(path):
        return None
    with np.load(path) as f:
        if f"{key}.A" not in f:
            return None
        if str(f[f"{key}.weights"]) != repr(weights):
            return None
        K = ct.ss(*(f[f"{key}.{m}"] for m in ("A", "B", "C", "D")))
        gamma, order, iters, red = f[f"{key}.meta"]
        history = [(float(g), float(m)) for g, m in f[f"{key}.history"]]
    plant = key.split("-")[0]
    return Design(K, plant, weights, "mu", float(gamma), history, int(order), int(iters),
                  int(red) or None)


# ----------------------------------------------------------------------- the policies
class _Seed001Policy(LinearPolicy):
    method = ""

    def __init__(self, env, design: Design):
        self.design = design
        self.car = MotorQuarterCar.from_env(env)
        super().__init__(env, runtime_controller(design, self.car, self.name))
        uw = env.unwrapped
        radius = sampled_loop_radius(env, self.linear_controller())
        if radius >= 1.0:
            raise ValueError(
                f"baseline {self.name!r} ({design.plant} plant) is unstable sampled at "
                f"control_dt={uw.control_dt} s (spectral radius {radius:.3f} of the "
                f"sampled loop): make the env with control_dt={CONTROL_DT} "
                f"(baselines.env_kwargs({self.name!r}, {uw.env_id!r}))")

    @property
    def gamma(self) -> float:
        return self.design.gamma


def _check_plant(plant):
    if plant not in PLANTS:
        raise ValueError(f"plant must be one of {PLANTS}, got {plant!r}")


class HInf(_Seed001Policy):
    """Seed 001's H-infinity controller (Section 3: designed on the nominal augmented
    plant), on the motor voltage; ``weights`` the performance weights (``"project"``:
    the ones that meet the paper's targets here, ``"paper"``: its printed ones), ``order``
    a balanced truncation of the controller."""

    name = "hinf"
    description = ("seed 001's H-infinity controller (nominal design, Section 3) on the "
                   "motor voltage, reading z_acc and defl1 (and defl1_vel for the back-EMF "
                   "compensation of the paper's plant)")

    def __init__(self, env: gym.Env, plant: str = "paper", weights: str | Weights = "project",
                 order: int | None = None):
        _check_plant(plant)
        weights = resolve_weights(weights)
        car = MotorQuarterCar.from_env(env)
        design = design_hinf(car, plant, weights)
        if order is not None:
            design = reduce(design, order)
        super().__init__(env, design)


class Mu(_Seed001Policy):
    """Seed 001's mu-synthesis controller (Section 3: D-K iteration, with dkpy, over the
    six parameter uncertainties and the performance block), on the motor voltage;
    ``cached``: reuse the committed synthesis of these settings when there is one."""

    name = "mu"
    description = ("seed 001's mu-synthesis controller (D-K iteration with dkpy, "
                   "Section 3) on the motor voltage, reading z_acc, defl1 (and defl1_vel)")

    def __init__(self, env: gym.Env, plant: str = "paper", weights: str | Weights = "project",
                 fit_order: int = DK_FIT_ORDER, n_iterations: int = DK_ITERATIONS,
                 order: int | None = None, cached: bool = True):
        _check_plant(plant)
        weights = resolve_weights(weights)
        fit_order = check_integer("", "fit_order", fit_order, 0)
        n_iterations = check_integer("", "n_iterations", n_iterations, 0)
        car = MotorQuarterCar.from_env(env)
        key = cache_key(car, plant, fit_order, n_iterations, weights)
        design = load_design(key, weights) if cached else None
        if design is None:
            design = design_mu(car, plant, weights, fit_order, n_iterations)
        if order is not None:
            design = reduce(design, order)
        super().__init__(env, design)

    @property
    def history(self) -> list[tuple[float, float]]:
        """``[(gamma, mu peak)]`` per D-K iteration (the K step's H-infinity gamma on
        the D-scaled plant, and the peak of the complex mu upper bound after it)."""
        return list(self.design.history)
