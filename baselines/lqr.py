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

``effort_scale`` defaults per env id (:data:`EFFORT_SCALE`): the best of 1, 100 and 1e4
for the LQR under the default reward in ``benchmarks/reward_gap.py`` (1e4 on the MR and
motor quarter cars, 100 on the others; 1 saturates the Sharp actuator most of the time).
"""

from __future__ import annotations

import control as ct
import numpy as np

from suspension_env.envs.roads import SHAPING_FILTER_N00
from suspension_env.physics.metrics import static_tire_loads
from suspension_env.physics.model import mechanics
from suspension_env.physics.road import iso8608_gd0, shaping_filter_variance

from .base import LinearPolicy

#: default effort scale per env id: the best of 1, 100 and 1e4 for the full-state LQR
#: under the default reward (``python benchmarks/reward_gap.py --seeds 3``)
EFFORT_SCALE = {"QuarterCarMR-v0": 1e4, "QuarterCarMotor-v0": 1e4, "QuarterCarSharp-v0": 100.0,
                "HalfCarMR-v0": 100.0, "HalfCarSharp-v0": 100.0, "FullCarSharp-v0": 100.0,
                "FullCarMR-v0": 100.0}


def road_model(env, road_class: str = "C"):
    """``(a, q)``: the env's road under each wheel as the shaping filter
    ``zr' = -a zr + w`` (``a = 2 pi n00 V``, white ``w`` of intensity ``q``, so that the
    stationary variance is ``shaping_filter_variance`` of the class); the wheels taken as
    independent (the designs do not know the wheelbase delay or the coherence)."""
    a = 2 * np.pi * SHAPING_FILTER_N00 * max(env.unwrapped.speed, 1.0)
    return a, 2 * a * shaping_filter_variance(iso8608_gd0(road_class), SHAPING_FILTER_N00)


def augmented_plant(env):
    """``linear_model()`` with the road heights as states: ``(A, Bu, C, Du, names)`` of
    ``[x; zr]`` (``x' = A x + Bu u + Br zr``, ``zr' = -a zr``), outputs as the model's."""
    uw = env.unwrapped
    sys_ = uw.linear_model()
    n, nx = uw.n_actuators, sys_.nstates
    A, B, C, D = (np.asarray(m, dtype=float) for m in (sys_.A, sys_.B, sys_.C, sys_.D))
    a, _ = road_model(env)
    Aa = np.block([[A, B[:, n:2 * n]], [np.zeros((n, nx)), -a * np.eye(n)]])
    Ba = np.vstack([B[:, :n], np.zeros((n, n))])
    Ca = np.hstack([C, D[:, n:2 * n]])
    return Aa, Ba, Ca, D[:, :n], list(sys_.output_labels)


def reward_cost(env, travel_weight: float = 1.0, effort_scale: float | None = None):
    """``(Cy, Dy, W, R)``: cost outputs ``Cy [x; zr] + Dy u`` (rows of the outputs of
    :func:`augmented_plant`, scaled), their weights ``W`` and the command weight ``R``."""
    uw = env.unwrapped
    _, _, C, D, names = augmented_plant(env)
    n = uw.n_actuators
    w = uw.reward_weights
    plant = uw.parameter_set.plant  # the nominal plant the design uses
    static = static_tire_loads(plant)
    kt = mechanics(plant).kt
    if effort_scale is None:
        effort_scale = EFFORT_SCALE[uw.env_id]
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
    Cy = np.array([C[j] * s for j, s in rows])
    Dy = np.array([D[j] * s for j, s in rows])
    # (the command itself costs too: for MR and motor actuators it reaches the force only
    # through the actuator's lag)
    R = effort * np.diag(1.0 / uw.command_limit**2)
    return Cy, Dy, np.diag(weights), R


def _symmetric(M):
    return 0.5 * (M + M.T)


def lqr_gain(env, travel_weight: float = 1.0, effort_scale: float | None = None):
    """State feedback ``u = -K [x; zr]`` on the road-augmented model
    (:func:`augmented_plant`, cost :func:`reward_cost`).  The road is a disturbance the
    regulator cannot move: designed without it, the LQR drives the body and wheel
    positions to zero against a road that is centimetres off zero and saturates its
    actuator at every step; with it, the gain on ``zr`` lets the car ride the road."""
    A, B, _, _, _ = augmented_plant(env)
    Cy, Dy, W, Rc = reward_cost(env, travel_weight, effort_scale)
    # (symmetric in exact arithmetic; rounded, Cy' W Cy can miss python-control's symmetry
    # check, as it did for pitch and roll weights 0.1 on FullCarSharp-v0)
    Q = _symmetric(Cy.T @ W @ Cy)
    R = _symmetric(Dy.T @ W @ Dy + Rc)
    N = Cy.T @ W @ Dy
    K, _, _ = ct.lqr(A, B, Q, R, N, method="scipy")
    return np.asarray(K)


class LQR(LinearPolicy):
    name = "lqr"
    description = ("full-state LQR on the reward's terms (privileged: reads every state of "
                   "the linear model and the tyre deflections, from which the road height "
                   "under each wheel follows, zr_i = zu_i - tire_i)")
    privileged = True

    def __init__(self, env, travel_weight: float = 1.0, effort_scale: float | None = None):
        uw = env.unwrapped
        K = lqr_gain(env, travel_weight, effort_scale)
        n, states = uw.n_actuators, list(uw.state_names)
        nx = len(states)
        # u = -Kx x - Kr zr with zr_i = zu_i - tire_i, on the signals [x, tire_1..n]
        G = np.hstack([-K[:, :nx], K[:, nx:]])
        for i in range(n):
            G[:, states.index(f"zu{i + 1}")] -= K[:, nx + i]
        gain = ct.ss([], [], [], G, inputs=states + [f"tire{i + 1}" for i in range(n)],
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
        n = uw.n_actuators
        K = lqr_gain(env, travel_weight, effort_scale)
        Aa, Ba, C, D, outputs = augmented_plant(env)
        names = [s for s in uw.observation_names if s in outputs]
        iy = [outputs.index(s) for s in names]
        Ca, Da = C[iy], D[iy]
        G = np.vstack([np.zeros((Aa.shape[0] - n, n)), np.eye(n)])
        _, q = road_model(env, road_class)
        scale = np.array([uw.observation_scale[list(uw.observation_names).index(s)]
                          for s in names])
        sigma = np.maximum(uw.sensor_noise, noise_floor) * scale
        L, _, _ = ct.lqe(Aa, G, Ca, q * np.eye(n), np.diag(sigma**2 * uw.control_dt))
        L = np.asarray(L)
        # xhat' = Aa xhat + Ba u + L (y - Ca xhat - Da u), u = -K xhat
        Ac = Aa - L @ Ca - (Ba - L @ Da) @ K
        ctrl = ct.ss(Ac, L, -K, np.zeros((n, len(names))), inputs=names,
                     outputs=[f"u{i + 1}" for i in range(n)], name="lqg")
        super().__init__(env, ctrl)
        self.K, self.L = K, L
