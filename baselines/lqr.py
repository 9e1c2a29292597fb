"""LQR (full state, privileged) and LQG (Kalman filter on the car's sensors) for every env,
weighted by the env's own reward terms: the optimal-control reference for the agents.

The quadratic cost integrates, with the env's reward weights (``RewardWeights``):
heave, pitch and roll acceleration (``comfort``, ``pitch``, ``roll``; the reward's heave
term is Wk-weighted, the LQR's is not: the linear model has no Wk states), the dynamic
tyre load over the static load per wheel (``tire``), the strut deflection over the
working space per corner (``travel_weight``, default 1: the reward only charges travel
beyond the working space, which a quadratic cannot express), the actuator force over
the env's ``force_scale`` and the command over its limit (both ``effort`` times
``effort_scale``).  Designed with python-control (``lqr`` with the cross term, ``lqe``)
on the nominal ``linear_model()``.  On the MR envs the LQR force is the desired damper
force and the env makes it semi-active (clipped optimal control).

``effort_scale`` defaults by actuator: 1e4 on the MR and motor cars (an aggressive gain
is clipped or lags behind the actuator and does worse than passive there), 1 on the
Sharp cars: the best of 1, 100 and 1e4 under the default reward in
``benchmarks/reward_gap.py``.
"""

from __future__ import annotations

import control as ct
import numpy as np

from suspension_env.envs.roads import SHAPING_FILTER_N00
from suspension_env.physics.metrics import static_tire_loads
from suspension_env.physics.model import mechanics
from suspension_env.physics.road import iso8608_gd0, shaping_filter_variance

from .base import LinearPolicy

EFFORT_SCALE = {"mr": 1e4, "motor": 1e4, "sharp": 1.0}


def reward_cost(env, travel_weight: float = 1.0, effort_scale: float | None = None):
    """``(Cy, Dy, W, R)``: cost outputs ``Cy x + Dy u`` (rows of ``linear_model()``'s
    outputs, scaled), their weights ``W`` and the command weight ``R``."""
    uw = env.unwrapped
    sys_ = uw.linear_model()
    names = list(sys_.output_labels)
    n = uw.n_actuators
    w = uw.reward_weights
    plant = uw.parameter_set.plant  # the nominal plant the design uses
    static = static_tire_loads(plant)
    kt = mechanics(plant).kt
    if effort_scale is None:
        effort_scale = EFFORT_SCALE[uw.actuator.kind]
    effort = w.effort * effort_scale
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
        weights.append(effort)
    Cy = np.array([sys_.C[j] * s for j, s in rows])
    Dy = np.array([sys_.D[j, :n] * s for j, s in rows])
    # (the command itself costs too: for MR and motor actuators it reaches the force only
    # through the actuator's lag)
    R = effort * np.diag(1.0 / uw.command_limit**2)
    return Cy, Dy, np.diag(weights), R


def lqr_gain(env, travel_weight: float = 1.0, effort_scale: float | None = None):
    """State feedback ``u = -K x`` on ``linear_model()``'s states (:func:`reward_cost`)."""
    uw = env.unwrapped
    sys_ = uw.linear_model()
    n = uw.n_actuators
    Cy, Dy, W, Rc = reward_cost(env, travel_weight, effort_scale)
    Q = Cy.T @ W @ Cy
    R = Dy.T @ W @ Dy + Rc
    N = Cy.T @ W @ Dy
    K, _, _ = ct.lqr(sys_.A, sys_.B[:, :n], Q, R, N, method="scipy")
    return np.asarray(K)


class LQR(LinearPolicy):
    name = "lqr"
    description = ("full-state LQR on the reward's terms (privileged: reads every state of "
                   "the linear model, observation='full_state')")
    privileged = True

    def __init__(self, env, travel_weight: float = 1.0, effort_scale: float | None = None):
        uw = env.unwrapped
        K = lqr_gain(env, travel_weight, effort_scale)
        n = uw.n_actuators
        gain = ct.ss([], [], [], -K, inputs=list(uw.state_names),
                     outputs=[f"u{i + 1}" for i in range(n)], name="lqr")
        super().__init__(env, gain)
        self.K = K


class LQG(LinearPolicy):
    """LQR on a Kalman filter's estimate from the ``"sensors"`` observation.

    The filter's model is the nominal plant with the road height under each wheel as a
    state: the env's own road model, the shaping filter ``zr' = -a zr + w`` with
    ``a = 2 pi n00 V`` and the stationary variance ``shaping_filter_variance`` of the
    road class (default C), at the env's speed; the wheels' roads independent (the
    filter does not know the wheelbase delay or the left/right coherence).  The sensors
    carry white noise of the env's ``sensor_noise`` (times each signal's scale, sampled
    at ``control_dt``), at least 1 % of the scale.  Body loads are not modelled.  The
    filter is driven by the commanded force (on the MR cars the env may deliver less:
    the usual clipped LQG).
    """

    name = "lqg"
    description = "LQG: Kalman filter on the sensors (default observation) + LQR"

    def __init__(self, env, travel_weight: float = 1.0, effort_scale: float | None = None,
                 road_class: str = "C", noise_floor: float = 0.01):
        uw = env.unwrapped
        sys_ = uw.linear_model()
        n = uw.n_actuators
        K = lqr_gain(env, travel_weight, effort_scale)
        names = [s for s in uw.observation_names if s in sys_.output_labels]
        iy = [list(sys_.output_labels).index(s) for s in names]
        nx = sys_.nstates
        A, B, C, D = (np.asarray(m, dtype=float) for m in (sys_.A, sys_.B, sys_.C, sys_.D))
        Bu, Br = B[:, :n], B[:, n:2 * n]
        # estimator state [x; zr]: x' = A x + Bu u + Br zr, zr' = -a zr + noise
        a = 2 * np.pi * SHAPING_FILTER_N00 * max(uw.speed, 1.0)
        Aa = np.block([[A, Br], [np.zeros((n, nx)), -a * np.eye(n)]])
        Ba = np.vstack([Bu, np.zeros((n, n))])
        Ca = np.hstack([C[iy], D[iy][:, n:2 * n]])
        Da = D[iy][:, :n]
        G = np.vstack([np.zeros((nx, n)), np.eye(n)])
        q = 2 * a * shaping_filter_variance(iso8608_gd0(road_class), SHAPING_FILTER_N00)
        scale = np.array([uw.observation_scale[list(uw.observation_names).index(s)]
                          for s in names])
        sigma = np.maximum(uw.sensor_noise, noise_floor) * scale
        L, _, _ = ct.lqe(Aa, G, Ca, q * np.eye(n), np.diag(sigma**2 * uw.control_dt))
        L = np.asarray(L)
        Ka = np.hstack([K, np.zeros((n, n))])
        # xhat' = Aa xhat + Ba u + L (y - Ca xhat - Da u), u = -Ka xhat
        Ac = Aa - L @ Ca - (Ba - L @ Da) @ Ka
        ctrl = ct.ss(Ac, L, -Ka, np.zeros((n, len(names))), inputs=names,
                     outputs=[f"u{i + 1}" for i in range(n)], name="lqg")
        super().__init__(env, ctrl)
        self.K, self.L = K, L
