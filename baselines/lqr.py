"""LQR (full state, privileged) and LQG (Kalman filter on the car's sensors) for every env,
weighted by the env's own reward terms: the optimal-control reference for the agents.

The quadratic cost integrates, with the env's reward weights (``RewardWeights``):
heave, pitch and roll acceleration (``comfort``, ``pitch``, ``roll``), the dynamic tire
load over the static load per wheel (``tire``), the strut deflection over the working
space per corner (``travel_weight``, default 1: the reward only charges travel beyond
the working space, which a quadratic cannot express), the actuator force over the env's
``force_scale`` and the command over its limit (both ``effort`` times
``effort_scale``).  The heave term is the reward's own, the ISO 2631-1 Wk-weighted
acceleration, with ``comfort="wk"`` (the default): the Wk filter's states are then
states of the design model (:func:`design_model`; the LQR runs them inside the
controller, the LQG's filter estimates them); ``comfort="heave"`` weights the
unweighted acceleration.  Designed with python-control (``lqr`` with the cross term,
``lqe``) on the nominal ``linear_model()``.  On the MR envs the LQR force is the
desired damper force and the env makes it semi-active (clipped optimal control).

``comfort`` and ``effort_scale`` default per baseline and env id (:data:`DEFAULTS`): of
"wk" and "heave" at effort scales 1, 100 and 1e4, the better return on the validation
episodes (``python benchmarks/design_search.py``, docs/baselines.md).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import control as ct
import numpy as np

from suspension_env.physics.iso2631 import weighting_statespace
from suspension_env.physics.metrics import static_tire_loads
from suspension_env.physics.model import mechanics
from suspension_env.physics.road import (
    SHAPING_FILTER_N00,
    iso8608_gd0,
    shaping_filter_variance,
)

from .base import LinearPolicy

if TYPE_CHECKING:
    import gymnasium as gym

#: per baseline and env id, ``(comfort, effort_scale)``: of "wk" and "heave" at effort
#: scales 1, 100 and 1e4, the better return on the validation episodes
#: (``python benchmarks/design_search.py``; the table is in docs/baselines.md)
DEFAULTS = {
    "lqr": {"FullCarMR-v0": ("wk", 100.0), "FullCarSharp-v0": ("heave", 100.0),
            "HalfCarMR-v0": ("wk", 100.0), "HalfCarSharp-v0": ("wk", 100.0),
            "QuarterCarMR-v0": ("heave", 1e4), "QuarterCarMotor-v0": ("wk", 100.0),
            "QuarterCarSharp-v0": ("wk", 100.0)},
    "lqg": {"FullCarMR-v0": ("wk", 100.0), "FullCarSharp-v0": ("wk", 100.0),
            "HalfCarMR-v0": ("heave", 100.0), "HalfCarSharp-v0": ("wk", 100.0),
            "QuarterCarMR-v0": ("wk", 100.0), "QuarterCarMotor-v0": ("heave", 100.0),
            "QuarterCarSharp-v0": ("wk", 100.0)},
}

#: the heave terms a design can weight: the Wk-weighted acceleration (the reward's) or
#: the unweighted one
COMFORT = ("wk", "heave")


def design_defaults(baseline: str, env: gym.Env, comfort: str | None,
                    effort_scale: float | None) -> tuple[str, float]:
    """``(comfort, effort_scale)`` with the unset ones from :data:`DEFAULTS`."""
    c, e = DEFAULTS[baseline][env.unwrapped.env_id]
    return (c if comfort is None else comfort), (e if effort_scale is None else
                                                 float(effort_scale))


def road_model(env: gym.Env, road_class: str = "C") -> tuple[float, float]:
    """``(a, q)``: the env's road under each wheel as the shaping filter
    ``zr' = -a zr + w`` (``a = 2 pi n00 V``, white ``w`` of intensity ``q``, so that the
    stationary variance is ``shaping_filter_variance`` of the class); the wheels taken as
    independent (the designs do not know the wheelbase delay or the coherence)."""
    a = 2 * np.pi * SHAPING_FILTER_N00 * max(env.unwrapped.speed, 1.0)
    return a, 2 * a * shaping_filter_variance(iso8608_gd0(road_class), SHAPING_FILTER_N00)


@dataclass(frozen=True)
class DesignModel:
    """The nominal ``linear_model()`` with the road heights under the wheels and, for
    ``comfort="wk"``, the ISO 2631-1 Wk filter on the heave acceleration as states.

    States ``s = [x; zr; xw]`` (``x`` the plant's, in ``state_names`` order; ``zr`` one
    road height per wheel [m]; ``xw`` the Wk filter's, none for ``comfort="heave"``);
    inputs the commands ``u`` and the road *rates* ``r = zr'`` [m/s]::

        s' = A s + B u + E r,     y = C s + D u

    ``A`` has ``zr' = r`` (the road is whatever the rates make it): the regulators
    close it with the road model, ``r = -a zr`` (:meth:`with_road_decay`), the preview
    designs with the previewed heights.  Outputs: ``linear_model()``'s, then
    ``z_acc_wk`` (``comfort="wk"``).  The body loads are not modelled.
    """

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    C: np.ndarray
    D: np.ndarray
    outputs: tuple[str, ...]
    states: tuple[str, ...]
    n_plant: int
    n_road: int
    n_wk: int
    road_decay: float  #: ``a = 2 pi n00 V`` of :func:`road_model` [1/s]
    comfort: str

    @property
    def n_states(self) -> int:
        """The number of states of ``s`` (plant, road heights and Wk filter)."""
        return self.A.shape[0]

    @property
    def road(self) -> slice:
        """Where the road heights ``zr`` [m] lie in ``s``."""
        return slice(self.n_plant, self.n_plant + self.n_road)

    @property
    def wk(self) -> slice:
        """Where the Wk filter's states lie in ``s`` (empty for ``comfort="heave"``)."""
        return slice(self.n_plant + self.n_road, self.n_states)

    def with_road_decay(self) -> np.ndarray:
        """``A`` closed with the road model ``r = -a zr`` (the regulators' model)."""
        A = self.A.copy()
        A += self.E @ (-self.road_decay * np.eye(self.n_states)[self.road])
        return A

    def rows(self, names: Iterable[str]) -> tuple[np.ndarray, np.ndarray]:
        """``(C, D)`` rows of the named outputs."""
        idx = [self.outputs.index(nm) for nm in names]
        return self.C[idx], self.D[idx]


def design_model(env: gym.Env, comfort: str = "heave") -> DesignModel:
    """The :class:`DesignModel` of ``env``'s nominal plant at its speed."""
    if comfort not in COMFORT:
        raise ValueError(f"comfort must be one of {COMFORT}, got {comfort!r}")
    uw = env.unwrapped
    sys_ = uw.linear_model()
    n, nx = uw.n_actuators, sys_.nstates
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys_.A, sys_.B, sys_.C, sys_.D))
    outputs = list(sys_.output_labels)
    states = list(sys_.state_labels) + [f"zr{i + 1}" for i in range(n)]
    Bu, Br = B[:, :n], B[:, n:2 * n]
    Ap = np.block([[A, Br], [np.zeros((n, nx + n))]])
    Bp = np.vstack([Bu, np.zeros((n, n))])
    Ep = np.vstack([np.zeros((nx, n)), np.eye(n)])
    Cp = np.hstack([C, D[:, n:2 * n]])
    Dp = D[:, :n]
    n_wk = 0
    if comfort == "wk":
        Aw, Bw, Cw, Dw = (np.asarray(m, dtype=float) for m in weighting_statespace("Wk"))
        n_wk = Aw.shape[0]
        iz = outputs.index("z_acc")
        cz, dz = Cp[iz:iz + 1], Dp[iz:iz + 1]  # z_acc = cz [x; zr] + dz u
        m = Ap.shape[0]
        Ap = np.block([[Ap, np.zeros((m, n_wk))], [Bw @ cz, Aw]])
        Bp = np.vstack([Bp, Bw @ dz])
        Ep = np.vstack([Ep, np.zeros((n_wk, n))])
        Cp = np.vstack([np.hstack([Cp, np.zeros((Cp.shape[0], n_wk))]),
                        np.hstack([Dw @ cz, Cw])])
        Dp = np.vstack([Dp, Dw @ dz])
        outputs.append("z_acc_wk")
        states += [f"wk{j + 1}" for j in range(n_wk)]
    a, _ = road_model(env)
    return DesignModel(Ap, Bp, Ep, Cp, Dp, tuple(outputs), tuple(states), nx, n, n_wk,
                       float(a), comfort)


def reward_cost(env: gym.Env, model: DesignModel, travel_weight: float, effort_scale: float,
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(Cy, Dy, W, R)``: cost outputs ``Cy s + Dy u`` (rows of ``model``'s outputs,
    scaled as the reward scales them), their weights ``W`` and the command weight ``R``
    (module docstring).  The heave row is ``z_acc_wk`` on a ``comfort="wk"`` model,
    else ``z_acc``."""
    uw = env.unwrapped
    C, D, names = model.C, model.D, model.outputs
    n = uw.n_actuators
    w = uw.reward_weights
    plant = uw.parameter_set.plant  # the nominal plant the design uses
    static = static_tire_loads(plant)
    kt = mechanics(plant).kt
    effort = w.effort * effort_scale
    heave = "z_acc_wk" if model.comfort == "wk" else "z_acc"
    rows, weights = [], []
    for name, wt in ((heave, w.comfort), ("pitch_acc", w.pitch), ("roll_acc", w.roll)):
        if name in names:
            rows.append((names.index(name), 1.0))
            weights.append(wt)
    for i in range(n):
        rows.append((names.index(f"tire{i + 1}"), kt[i] / static[i]))
        weights.append(w.tire)
        rows.append((names.index(f"defl{i + 1}"), 1.0 / uw.working_space))
        weights.append(travel_weight)
        rows.append((names.index(f"Fa{i + 1}"), 1.0 / uw.force_scale))
        weights.append(effort)
    Cy = np.array([C[j] * s for j, s in rows])
    Dy = np.array([D[j] * s for j, s in rows])
    # (the command itself costs too: for MR and motor actuators it reaches the force only
    # through the actuator's lag)
    R = effort * np.diag(1.0 / uw.command_limit**2)
    return Cy, Dy, np.diag(weights), R


def _symmetric(M):
    return 0.5 * (M + M.T)


def lqr_gain(env: gym.Env, travel_weight: float, effort_scale: float, comfort: str,
             ) -> tuple[np.ndarray, DesignModel]:
    """``(K, model)``: state feedback ``u = -K s`` on the :class:`DesignModel` closed
    with the road model (``zr' = -a zr``), cost :func:`reward_cost`.  The road is a
    disturbance the regulator cannot move: designed without it, the LQR drives the body
    and wheel positions to zero against a road that is centimetres off zero and
    saturates its actuator at every step; with it, the gain on ``zr`` lets the car ride
    the road."""
    model = design_model(env, comfort)
    A, B = model.with_road_decay(), model.B
    Cy, Dy, W, Rc = reward_cost(env, model, travel_weight, effort_scale)
    # (symmetric in exact arithmetic; rounded, Cy' W Cy can miss python-control's symmetry
    # check, as it did for pitch and roll weights 0.1 on FullCarSharp-v0)
    Q = _symmetric(Cy.T @ W @ Cy)
    R = _symmetric(Dy.T @ W @ Dy + Rc)
    N = Cy.T @ W @ Dy
    K, _, _ = ct.lqr(A, B, Q, R, N, method="scipy")
    return np.asarray(K), model


def sensor_noise(env: gym.Env, names: Iterable[str], noise_floor: float = 0.01,
                 ) -> np.ndarray:
    """Standard deviations [physical units] of the sensors ``names``: the env's
    ``sensor_noise`` times each signal's scale, at least ``noise_floor`` scales (a filter
    designed for noise-free sensors would trust them without limit)."""
    uw = env.unwrapped
    obs = list(uw.observation_names)
    scale = np.array([uw.observation_scale[obs.index(s)] for s in names])
    return np.maximum(uw.sensor_noise, noise_floor) * scale


def _plant_and_road(model: DesignModel, signals, n: int):
    """``T`` with ``[x; zr] = T [signals]``: the plant states read by name and the road
    heights from ``zr_i = zu_i - tire_i`` (signals: the states, then ``tire1..n``)."""
    nx = model.n_plant
    T = np.zeros((nx + n, len(signals)))
    T[:nx, :nx] = np.eye(nx)
    states = list(model.states)
    for i in range(n):
        T[nx + i, states.index(f"zu{i + 1}")] = 1.0
        T[nx + i, nx + i] = -1.0
    return T


class LQR(LinearPolicy):
    """Full-state LQR on the reward's terms (module docstring), run as a static gain
    (with the Wk filter's states inside the controller for ``comfort="wk"``).

    Privileged: it reads every state of ``linear_model()`` and the tire deflections
    ``tire1..n``, from which the road heights ``zr_i = zu_i - tire_i`` follow.
    """

    name = "lqr"
    description = ("full-state LQR on the reward's terms (privileged: reads every state of "
                   "the linear model and the tire deflections, from which the road height "
                   "under each wheel follows, zr_i = zu_i - tire_i)")
    privileged = True

    def __init__(self, env: gym.Env, travel_weight: float = 1.0,
                 effort_scale: float | None = None, comfort: str | None = None):
        uw = env.unwrapped
        comfort, effort_scale = design_defaults("lqr", env, comfort, effort_scale)
        K, model = lqr_gain(env, travel_weight, effort_scale, comfort)
        n, states = uw.n_actuators, list(uw.state_names)
        signals = states + [f"tire{i + 1}" for i in range(n)]
        T = _plant_and_road(model, signals, n)
        m = model.n_plant + model.n_road
        Kp, Kw = K[:, :m], K[:, m:]
        outputs = [f"u{i + 1}" for i in range(n)]
        if model.n_wk:
            # the Wk filter's states are the controller's own, driven by the heave
            # acceleration the model gives for the measured state and the command:
            # xw' = A_wp [x; zr] + A_ww xw + B_w u,  u = -Kp [x; zr] - Kw xw
            A_wp, A_ww, B_w = model.A[model.wk, :m], model.A[model.wk, model.wk], \
                model.B[model.wk]
            ctrl = ct.ss(A_ww - B_w @ Kw, (A_wp - B_w @ Kp) @ T, -Kw, -Kp @ T,
                         inputs=signals, outputs=outputs, name="lqr")
        else:
            ctrl = ct.ss([], [], [], -Kp @ T, inputs=signals, outputs=outputs, name="lqr")
        super().__init__(env, ctrl)
        self.K, self.comfort, self.effort_scale = K, comfort, effort_scale


class LQG(LinearPolicy):
    """LQR on a Kalman filter's estimate from the ``"sensors"`` observation.

    The filter's model is the :class:`DesignModel` (with the Wk filter's states for
    ``comfort="wk"``) closed with the road model: the shaping filter
    ``zr' = -a zr + w`` with ``a = 2 pi n00 V`` and the stationary variance
    ``shaping_filter_variance`` of the road class (default C), at the env's speed; the
    wheels' roads independent (the filter does not know the wheelbase delay or the
    left/right coherence).  The sensors carry white noise of the env's ``sensor_noise``
    (times each signal's scale, sampled at ``control_dt``), at least 1 % of the scale
    (:func:`sensor_noise`).  Body loads are not modelled.  The filter is driven by the
    commanded force (on the MR cars the env may deliver less: the usual clipped LQG).
    """

    name = "lqg"
    description = "LQG: Kalman filter on the sensors (default observation) + LQR"

    def __init__(self, env: gym.Env, travel_weight: float = 1.0,
                 effort_scale: float | None = None, road_class: str = "C",
                 noise_floor: float = 0.01, comfort: str | None = None):
        uw = env.unwrapped
        n = uw.n_actuators
        comfort, effort_scale = design_defaults("lqg", env, comfort, effort_scale)
        K, model = lqr_gain(env, travel_weight, effort_scale, comfort)
        names = [s for s in uw.observation_names if s in model.outputs]
        Cm, Dm = model.rows(names)
        A, B = model.with_road_decay(), model.B
        _, q = road_model(env, road_class)
        sigma = sensor_noise(env, names, noise_floor)
        L, _, _ = ct.lqe(A, model.E, Cm, q * np.eye(n), np.diag(sigma**2 * uw.control_dt))
        L = np.asarray(L)
        # xhat' = A xhat + B u + L (y - Cm xhat - Dm u), u = -K xhat
        Ac = A - L @ Cm - (B - L @ Dm) @ K
        ctrl = ct.ss(Ac, L, -K, np.zeros((n, len(names))), inputs=names,
                     outputs=[f"u{i + 1}" for i in range(n)], name="lqg")
        super().__init__(env, ctrl)
        self.K, self.L, self.comfort, self.effort_scale = K, L, comfort, effort_scale
