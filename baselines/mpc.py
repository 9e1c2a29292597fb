"""Linear model predictive control (``mpc``) on every env, with and without road preview,
and the preview LQR (``lqr`` with ``preview=k``).

The model is the nominal :class:`~baselines.lqr.DesignModel` (``linear_model()`` with the
road heights under the wheels and the ISO 2631-1 Wk filter's states), discretised at the
env's ``control_dt`` by zero-order hold of the command and of the road *rate*: the road
heights are taken piecewise linear between control steps (first-order hold), which is
what a previewed road sampled at the control rate says of the road in between.  One
step, ``s_{k+1} = Ad s_k + Bd u_k + Ed r_k`` with ``r_k = (zr_{k+1} - zr_k) / dt``.

**The cost** is the reward's own physical terms at the end of every control step of the
horizon (the sampled outputs ``z_k = Cy s_k + Dy u_{k-1}`` of
:func:`baselines.lqr.reward_cost`: Wk-weighted heave acceleration, pitch and roll
acceleration, dynamic tire load, actuator force and command, strut travel with
``travel_weight``), with the infinite-horizon LQR's cost-to-go ``s_N' P s_N`` as terminal
cost (the discrete Riccati solution of the same stage cost with the road model
``zr_{k+1} = rho zr_k``, ``rho = exp(-a dt)``).  So with no constraint active the first
move *is* the discrete LQR's, at any horizon (tested).

**The road over the horizon.**  Without preview the road model predicts it, as the LQR
does: ``zr_j = rho^j zr_0`` under every wheel, the wheels independent.  With
``preview=k`` (the env made with ``preview=k``) the front wheels' heights ``1..k``
control steps ahead are the previewed ones, and a rear wheel reads its track's front
heights ``wheelbase / V`` later (kept from earlier steps, interpolated); beyond what is
known the road model continues from the last known height.

**Constraints.**  The command limits are hard bounds (the decision variables are the
commands over their limits, the env's actions).  The working space is soft: one slack
per corner over the horizon, ``|defl_i,k| <= ws (1 + e_i)``, ``e_i >= 0``, charged
``slack_weight (e_i + e_i^2)`` (a linear term makes the penalty exact: no violation
while one can be avoided; the slack keeps the problem feasible always).  The actuator
states need no bound of their own: the env limits only the command, and the MR force
and the motor current are first-order lags of it (within the command's range); the
Sharp extension, a second-order lag with damping 0.707, overshoots by at most 4.3 %.

**Semi-active (MR cars).**  ``semi_active="constrained"`` (default on the MR cars)
puts the damper's constraint in the problem: the force commanded over step ``k`` must
oppose the strut velocity ``v_k`` at the start of the step, so each command is bounded
to ``[-f_max, 0]`` (``v_k > 0``, extending) or ``[0, f_max]`` (``v_k < 0``).  ``v_0`` is
measured (the env then refuses nothing of the command at the step's first physics
step; a velocity that reverses within the step zeroes it from then on, which no
controller sampling at ``control_dt`` sees); the later ``v_k`` are the predictions of
the previous solution: a sequential QP of ``sqp_passes`` passes (default 2), the first
on the last step's solution shifted by one step, each later one on the solution before
it.  The constraint is then a pair of bounds per command: the QP stays a QP, each pass
costs one solve, and the dissipation sign pattern is what the previous solution
predicts (a hybrid/MIQP form would choose the pattern optimally at a branch-and-bound
cost per step that the real-time target does not allow; docs/baselines.md).
``semi_active="clipped"`` is the active MPC whose force the env projects (clipped
optimal control), the comparison.

**State.**  ``estimator="state"`` (default, privileged like ``lqr``) reads the plant's
states and the tire deflections (``zr_i = zu_i - tire_i``) and runs the Wk filter's
states on the model; ``estimator="kalman"`` reads the ``"sensors"`` observation
through a steady-state Kalman filter with :class:`~baselines.lqr.LQG`'s noise model
(the road model's white noise, the sensors' noise of :func:`baselines.lqr.sensor_noise`),
discretised at ``control_dt``, and the semi-active bounds of the first step use the
measured strut velocities (a sensor) rather than the estimate; with preview the front
wheels' current heights (the last step's ``preview_1``) and the rear wheels' (their
tracks' earlier heights) enter it as measurements, and its prediction over the step
uses the road rate they give.

**Solver.**  A condensed dense QP (commands and slacks; the states eliminated), solved
by DAQP (a dual active-set solver for small dense QPs, warm-started from the last
step's active set, one workspace per car) or OSQP (``solver="osqp"``, ADMM, warm-started
from the last solution); the choice is measured in ``benchmarks/bench_mpc.py``.  The
Hessian does not depend on the state, so it is factorised once per car.  ``predict``
takes a batch of cars (one problem each, rows independent: the same as row by row,
tested).  ``stats`` counts the solves and the failed ones (a failed solve, which the
soft constraints should make impossible, falls back to the last solution shifted).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sl

from suspension_env.physics.road import wheel_layout
from suspension_env.validation import check_integer

from .base import Policy
from .lqr import (
    COMFORT,
    LQR,
    DesignModel,
    _plant_and_road,
    _symmetric,
    design_defaults,
    design_model,
    reward_cost,
    road_model,
    sensor_noise,
)

if TYPE_CHECKING:
    import gymnasium as gym

ESTIMATORS = ("state", "kalman")
SEMI_ACTIVE = ("constrained", "clipped")
SOLVERS = ("daqp", "osqp")
#: per env id, the defaults ``(effort_scale, travel_weight, horizon)`` of ``mpc``: the
#: best return on the validation episodes of effort scales 1..1e5 and travel weights
#: 0.1, 1, 10 (class C), then of horizons 10, 20, 40 (class D: the shortest within 0.2 %
#: of the best) (``python benchmarks/design_search.py``; docs/baselines.md)
DEFAULTS = {"FullCarMR-v0": (100.0, 1.0, 10), "FullCarSharp-v0": (10.0, 0.1, 10),
            "HalfCarMR-v0": (100.0, 0.1, 10), "HalfCarSharp-v0": (10.0, 0.1, 10),
            "QuarterCarMR-v0": (100.0, 0.1, 10), "QuarterCarMotor-v0": (10.0, 1.0, 20),
            "QuarterCarSharp-v0": (10.0, 0.1, 10)}
#: with preview the default horizon covers the rear wheels' known road too, up to this
#: many control steps (at walking pace the wheelbase is hundreds of steps)
PREVIEW_HORIZON_CAP = 60
#: the comfort term of ``mpc``'s cost: the reward's own
COMFORT_MPC = "wk"
#: default weight of the working-space slack (linear and quadratic)
SLACK_WEIGHT = 1e3
#: default SQP passes on the MR cars (1, 2 and 3 are level within 0.2 % on the validation
#: episodes, ``benchmarks/design_search.py``; the second pass costs one more solve)
SQP_PASSES = 2
#: the preview baselines' preview [control steps] (``baselines.env_kwargs``): that of
#: the pretrained preview agents
PREVIEW = 20


def discretise(model: DesignModel, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Ad, Bd, Ed)``: the exact zero-order-hold discretisation over ``dt`` of the
    model's command and road-rate inputs (Van Loan's block exponential)."""
    ns, n, nr = model.n_states, model.B.shape[1], model.E.shape[1]
    blk = np.zeros((ns + n + nr, ns + n + nr))
    blk[:ns, :ns] = model.A
    blk[:ns, ns:ns + n] = model.B
    blk[:ns, ns + n:] = model.E
    M = sl.expm(blk * dt)
    return M[:ns, :ns], M[:ns, ns:ns + n], M[:ns, ns + n:]


def road_decay_matrix(model: DesignModel, dt: float) -> np.ndarray:
    """``G`` with ``r_k = G s_k`` under the road model (``zr_{k+1} = rho zr_k``)."""
    rho = math.exp(-model.road_decay * dt)
    return (rho - 1.0) / dt * np.eye(model.n_states)[model.road]


def discrete_lqr(model: DesignModel,
                 cost: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], dt: float,
                 discrete: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                 ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``(K, P, (Q, R, N))``: the infinite-horizon discrete LQR ``u_k = -K s_k`` of the
    stage cost ``|z_{k+1}|_W^2 + u_k' Rc u_k`` (``z = Cy s + Dy u``, ``cost = (Cy, Dy, W,
    Rc)``, the outputs sampled at the end of the step the command is held over) on the
    model discretised at ``dt`` with the road model; ``P`` the cost-to-go.  ``discrete``:
    :func:`discretise`'s ``(Ad, Bd, Ed)`` when the caller has them already."""
    Ad, Bd, Ed = discretise(model, dt) if discrete is None else discrete
    Cy, Dy, W, Rc = cost
    Ar = Ad + Ed @ road_decay_matrix(model, dt)
    Mx, Mu = Cy @ Ar, Cy @ Bd + Dy
    Q = _symmetric(Mx.T @ W @ Mx)
    R = _symmetric(Mu.T @ W @ Mu + Rc)
    N = Mx.T @ W @ Mu
    P = sl.solve_discrete_are(Ar, Bd, Q, R, s=N)
    P = _symmetric(P)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ar + N.T)
    return K, P, (Q, R, N)


class _Condensed:
    """The horizon's prediction ``S = Phi s0 + Gam U + Lam Rr`` (``S = [s_1..s_N]``,
    ``U = [u_0..u_{N-1}]``, ``Rr = [r_0..r_{N-1}]``) and the QP in the scaled commands
    ``a = U / limit`` and the slacks ``e``: cost ``0.5 z' H z + (Fs s0 + Fr Rr)' z``
    (``z = [a; e]``), constraints ``lo(s0, Rr) <= G a - e <= hi`` on the strut travel over
    the working space at ``s_1..s_N``, the strut velocities ``v_k = Vs s0 + Vu a + Vr Rr``
    at ``k = 0..N``."""

    def __init__(self, model: DesignModel, cost, dt: float, horizon: int, limits,
                 working_space: float, defl_rows, vel_rows, slack_weight: float):
        Ad, Bd, Ed = discretise(model, dt)
        ns, n, nr, N = model.n_states, Bd.shape[1], Ed.shape[1], horizon
        K, P, _ = discrete_lqr(model, cost, dt, (Ad, Bd, Ed))
        self.K, self.P = K, P  # (P: the terminal cost)
        Cy, Dy, W, Rc = cost
        pw = [np.eye(ns)]
        for _ in range(N):
            pw.append(Ad @ pw[-1])
        Phi = np.vstack(pw[1:])  # (N ns, ns)
        Gam = np.zeros((N * ns, N * n))
        Lam = np.zeros((N * ns, N * nr))
        for k in range(1, N + 1):
            for j in range(k):
                Gam[(k - 1) * ns:k * ns, j * n:(j + 1) * n] = pw[k - 1 - j] @ Bd
                Lam[(k - 1) * ns:k * ns, j * nr:(j + 1) * nr] = pw[k - 1 - j] @ Ed
        Dl = np.diag(np.tile(np.asarray(limits, dtype=float), N))
        Gam = Gam @ Dl  # in the scaled commands
        I_N = np.eye(N)
        Cyb, Dyb = np.kron(I_N, Cy), np.kron(I_N, Dy) @ Dl
        Wb, Rb = np.kron(I_N, W), Dl @ np.kron(I_N, Rc) @ Dl
        M = Cyb @ Gam + Dyb
        last = slice((N - 1) * ns, N * ns)
        GN = Gam[last]
        H = 2.0 * (M.T @ Wb @ M + Rb + GN.T @ P @ GN)
        self.Fs = 2.0 * (M.T @ Wb @ Cyb @ Phi + GN.T @ P @ Phi[last])
        self.Fr = 2.0 * (M.T @ Wb @ Cyb @ Lam + GN.T @ P @ Lam[last])
        # travel over the working space at s_1..s_N: Cd s_k + Dd u_{k-1}
        Cd, Dd = defl_rows
        Cdb, Ddb = np.kron(I_N, Cd) / working_space, np.kron(I_N, Dd) @ Dl / working_space
        self.G = Cdb @ Gam + Ddb
        self.Gs, self.Gr = Cdb @ Phi, Cdb @ Lam
        nd = Cd.shape[0]  # (one slack per corner: e_i against every k of corner i)
        slack_of_row = np.tile(np.arange(nd), N)
        self.E_slack = np.zeros((N * nd, nd))
        self.E_slack[np.arange(N * nd), slack_of_row] = 1.0
        nz = N * n + nd
        self.H = np.zeros((nz, nz))
        self.H[:N * n, :N * n] = _symmetric(H)
        self.H[N * n:, N * n:] = 2.0 * slack_weight * np.eye(nd)
        self.f_slack = slack_weight * np.ones(nd)
        # the constraint rows: [G, -E; -G, -E] z <= [1 - off; 1 + off]
        self.A = np.vstack([np.hstack([self.G, -self.E_slack]),
                            np.hstack([-self.G, -self.E_slack])])
        # the strut velocities at k = 0..N (rows of the states only: D_v u = 0, asserted)
        Cv = vel_rows
        self.Vs = np.vstack([Cv, np.kron(I_N, Cv) @ Phi])
        self.Vu = np.vstack([np.zeros((Cv.shape[0], N * n)), np.kron(I_N, Cv) @ Gam])
        self.Vr = np.vstack([np.zeros((Cv.shape[0], N * nr)), np.kron(I_N, Cv) @ Lam])
        self.n, self.N, self.nd, self.ns, self.nr = n, N, nd, ns, nr
        self.Ad, self.Bd, self.Ed = Ad, Bd, Ed
        # the unconstrained minimiser's first move: a_0 = -(H^-1 (Fs s0 + Fr Rr))[:n]
        Hu = self.H[:N * n, :N * n]
        self.first_s = -np.linalg.solve(Hu, self.Fs)[:n]
        self.first_r = -np.linalg.solve(Hu, self.Fr)[:n]

    @property
    def n_commands(self) -> int:
        return self.n * self.N


class _DAQP:
    """One DAQP workspace per car: ``H`` and the constraint matrix factorised once, the
    linear term and the bounds updated per step, warm-started from the active set it is
    given (the car's last one, kept in the policy's state).  The solution is a function
    of the problem and that active set only, not of the workspace's history, so a copy of
    the policy (pickled, with its cars' active sets; the workspace is rebuilt) continues
    bit for bit."""

    def __init__(self, H, A):
        self._H, self._A = np.ascontiguousarray(H), np.ascontiguousarray(A)
        self._model = None

    def solve(self, f, lo, hi, warm):
        """``(z, ok, warm')``: the minimiser, whether DAQP found it, its active set."""
        if self._model is None:
            import daqp
            self._model = daqp.Model()
            self._model.setup(self._H, f, self._A, hi, lo)
        self._model.update(f=f, bupper=hi, blower=lo, sense=warm)
        x, _, flag, info = self._model.solve()
        lam = info["lam"]
        # (DAQP's flags: 1 active, 2 at the lower bound)
        active = np.where(lam > 0, 1, np.where(lam < 0, 3, 0)).astype(np.int32)
        return np.asarray(x), flag == 1, active

    def __getstate__(self):
        return {"_H": self._H, "_A": self._A, "_model": None}


class _OSQP:
    """One OSQP workspace per car (sparse ``H`` and constraints factorised once; the
    simple bounds as identity rows), warm-started from the car's last solution."""

    def __init__(self, H, A):
        import scipy.sparse as sp
        nz = H.shape[0]
        self._Afull = sp.csc_matrix(np.vstack([np.eye(nz), A]))
        self._H = sp.csc_matrix(np.triu(H))
        self._solver = None

    def solve(self, f, lo, hi, warm):
        lo, hi = np.maximum(lo, -1e20), np.minimum(hi, 1e20)
        if self._solver is None:
            import osqp
            self._solver = osqp.OSQP()
            self._solver.setup(P=self._H, q=f, A=self._Afull, l=lo, u=hi, verbose=False,
                               eps_abs=1e-7, eps_rel=1e-7, polishing=True, max_iter=20000)
        else:
            self._solver.update(q=f, l=lo, u=hi)
        if warm is not None and np.size(warm) == self._H.shape[0]:
            self._solver.warm_start(x=warm)
        res = self._solver.solve(raise_error=False)
        ok = res.info.status_val in (1, 2)  # solved, solved inaccurate
        return np.asarray(res.x), ok, np.asarray(res.x).copy()

    def __getstate__(self):
        return {"_Afull": self._Afull, "_H": self._H, "_solver": None}


_SOLVER_CLASSES = {"daqp": _DAQP, "osqp": _OSQP}


class MPC(Policy):
    """Model predictive control on the reward's terms (module docstring).

    Options: ``horizon`` [control steps] (default per env id, :data:`DEFAULTS`; with
    preview at least the preview and, up to :data:`PREVIEW_HORIZON_CAP`, the preview
    plus the rear wheels' delay, so that the known heights are used); ``preview`` (the
    env's ``preview=k``, 0 for none); ``estimator``
    ``"state"`` (privileged) or ``"kalman"`` (the sensors); ``semi_active``
    ``"constrained"`` or ``"clipped"`` (the MR cars only); ``sqp_passes``; the cost's
    ``travel_weight`` and ``effort_scale`` (defaults :data:`DEFAULTS`) and ``comfort``
    (as :class:`~baselines.lqr.LQR`, default "wk", the reward's);
    ``slack_weight``; ``solver`` ``"daqp"`` or ``"osqp"``; for the Kalman filter
    ``road_class`` and ``noise_floor`` (as :class:`~baselines.lqr.LQG`).
    """

    name = "mpc"
    description = ("linear MPC on the reward's terms (Wk-weighted heave), command limits "
                   "hard, working space soft, semi-active constraint by sequential QP on "
                   "the MR cars")
    constrained = True

    def __init__(self, env: gym.Env, horizon: int | None = None, preview: int = 0,
                 estimator: str = "state", semi_active: str = "constrained",
                 sqp_passes: int = SQP_PASSES, travel_weight: float | None = None,
                 effort_scale: float | None = None, comfort: str = COMFORT_MPC,
                 slack_weight: float = SLACK_WEIGHT, solver: str = "daqp",
                 road_class: str = "C", noise_floor: float = 0.01):
        uw = env.unwrapped
        preview = _count("preview", preview, 0)
        d_effort, d_travel, d_horizon = DEFAULTS[uw.env_id]
        effort_scale = d_effort if effort_scale is None else float(effort_scale)
        travel_weight = d_travel if travel_weight is None else float(travel_weight)
        if horizon is None:
            horizon = d_horizon
            if preview:  # (every height known, up to PREVIEW_HORIZON_CAP)
                horizon = max(horizon, preview,
                              min(preview + _longest_delay(env), PREVIEW_HORIZON_CAP))
        horizon = _count("horizon", horizon, 1)
        if comfort not in COMFORT:
            raise ValueError(f"comfort must be one of {COMFORT}, got {comfort!r}")
        sqp_passes = _count("sqp_passes", sqp_passes, 1)
        for label, value, choices in (("estimator", estimator, ESTIMATORS),
                                      ("semi_active", semi_active, SEMI_ACTIVE),
                                      ("solver", solver, SOLVERS)):
            if value not in choices:
                raise ValueError(f"{self.name} {label} must be one of {choices}, got "
                                 f"{value!r}")
        if not uw.is_semi_active and semi_active != "constrained":
            raise ValueError(f"semi_active={semi_active!r} applies to the MR cars, not "
                             f"{uw.env_id}")
        if getattr(uw, "preview", 0) != preview:
            raise ValueError(f"{self.name} with preview={preview} needs the env made with "
                             f"preview={preview} (it has preview="
                             f"{getattr(uw, 'preview', 0)})")
        if preview > horizon:
            raise ValueError(f"preview={preview} is longer than the horizon ({horizon} "
                             "steps): the previewed heights past the horizon would be unused")
        slack_weight = float(slack_weight)
        if not (np.isfinite(slack_weight) and slack_weight > 0):
            raise ValueError(f"slack_weight must be finite and > 0, got {slack_weight!r}")
        n = uw.n_actuators
        self.horizon, self.preview, self.estimator = horizon, preview, estimator
        self.semi_active = uw.is_semi_active and semi_active == "constrained"
        self.sqp_passes = sqp_passes if self.semi_active else 1
        self.privileged = estimator == "state"
        self.dt = float(uw.control_dt)
        model = design_model(env, comfort)
        self.model, self.comfort = model, comfort
        self.effort_scale, self.travel_weight = effort_scale, travel_weight
        cost = reward_cost(env, model, travel_weight, effort_scale)
        self.limits = np.asarray(uw.command_limit, dtype=float)
        defl = model.rows([f"defl{i + 1}" for i in range(n)])
        Cv, Dv = model.rows([f"defl{i + 1}_vel" for i in range(n)])
        if np.any(Dv):
            raise AssertionError("the strut velocities must not depend on the command")
        self.qp = _Condensed(model, cost, self.dt, horizon, self.limits,
                             float(uw.working_space), defl, Cv, slack_weight)
        self.K, self.P = self.qp.K, self.qp.P  # (the terminal cost's LQR)
        self.rho = math.exp(-model.road_decay * self.dt)
        self.solver = solver
        # the road's geometry: each wheel's track and its distance behind the front axle
        tracks, offsets = wheel_layout(uw.parameter_set.plant)
        self.wheel_track = np.asarray(tracks, dtype=int)
        speed = float(uw.speed)
        self.delay_steps = (np.asarray(offsets) / (speed * self.dt) if speed > 0
                            else np.zeros(len(offsets)))
        self.n_tracks = int(self.wheel_track.max()) + 1
        self.fronts = [int(np.flatnonzero((self.wheel_track == t) & (self.delay_steps == 0))[0])
                       for t in range(self.n_tracks)]
        if preview:
            prev = ([f"preview_{k}" for k in range(1, preview + 1)] if self.n_tracks == 1
                    else [f"preview_{s}{k}" for s in "lr" for k in range(1, preview + 1)])
        else:
            prev = []
        self._history = int(math.ceil(self.delay_steps.max())) + 1 if preview else 0
        if estimator == "state":
            sig = list(uw.state_names) + [f"tire{i + 1}" for i in range(n)]
            self._n_meas = len(sig)
            self._T = _plant_and_road(model, sig, n)
        else:
            sig = [s for s in uw.observation_names if s in model.outputs]
            self._n_meas = len(sig)
            self._kalman_setup(env, sig, road_class, noise_floor)
        vel = [f"defl{i + 1}_vel" for i in range(n)]
        self._i_strut_vel = ([sig.index(v) for v in vel] if estimator == "kalman"
                             and all(v in sig for v in vel) else None)
        super().__init__(env, sig + prev)
        self.stats = {"solves": 0, "failed": 0}
        self.reset()

    # ---------------------------------------------------------------- the runtime
    def reset(self) -> None:
        """Forget every car's state (estimate, last solution, kept road heights, solver
        workspace): the next ``predict`` starts each row afresh."""
        self._rows = None

    def _start_rows(self, state, episode_start, n_rows):
        if state is not None:
            raise ValueError(f"{self.name} keeps its cars' states itself; pass state=None "
                             "(and episode_start to mark new episodes)")
        if self._rows is None or self._rows["s"].shape[0] != n_rows:
            self._rows = self._fresh(n_rows)
        if episode_start is not None:
            new = np.asarray(episode_start, dtype=bool).reshape(-1)
            if new.any():
                fresh = self._fresh(int(new.sum()))
                for k, v in self._rows.items():
                    if isinstance(v, list):
                        for j, i in enumerate(np.flatnonzero(new)):
                            v[i] = fresh[k][j]
                    else:
                        v[new] = fresh[k]
        return None

    def _fresh(self, n_rows):
        qp = self.qp
        return {"s": np.zeros((n_rows, qp.ns)), "u": np.zeros((n_rows, qp.n)),
                "started": np.zeros(n_rows, dtype=bool),
                "a": np.zeros((n_rows, qp.n_commands)),
                "hist": np.full((n_rows, self.n_tracks, max(self._history, 1)), np.nan),
                "front_next": np.full((n_rows, self.n_tracks), np.nan),
                "solver": [None] * n_rows, "warm": [None] * n_rows}

    def command(self, signals: np.ndarray, state: object | None,
                ) -> tuple[np.ndarray, None]:
        """The first move of each car's horizon: commands ``(N, n)`` in the units of
        ``linear_model()``'s inputs ([N], [V] or [m] by actuator) for the physical
        signals ``(N, len(signals))``; the cars' states stay inside the policy
        (``state`` is ``None``)."""
        rows = self._rows
        meas, prev = signals[:, :self._n_meas], signals[:, self._n_meas:]
        s0 = self._state_now(meas, rows)
        Rr, heights = self._road_rates(s0, prev, rows)
        v = None if self._i_strut_vel is None else meas[:, self._i_strut_vel]
        a = self._solve(s0, Rr, rows, v)
        u = a[:, :self.qp.n] * self.limits
        rows["s"], rows["u"], rows["started"] = s0, u, np.ones(len(u), dtype=bool)
        if self.preview:
            rows["hist"] = np.concatenate([rows["hist"][:, :, 1:],
                                           heights[:, :, None]], axis=2)
            rows["front_next"] = prev.reshape(len(u), self.n_tracks, self.preview)[:, :, 0]
        return u, None

    # the state now
    def _state_now(self, meas, rows):
        model, qp = self.model, self.qp
        if self.estimator == "kalman":
            return self._kalman_update(meas, rows)
        s0 = np.zeros((meas.shape[0], qp.ns))
        s0[:, :self._T.shape[0]] = meas @ self._T.T  # ([x; zr], zr_i = zu_i - tire_i)
        if model.n_wk:
            # the Wk filter on the model: its states one step on from the last step's
            # (state, command, and the road rate the new heights say it had)
            st = rows["started"]
            r = (s0[:, model.road] - rows["s"][:, model.road]) / self.dt
            pred = rows["s"] @ qp.Ad.T + rows["u"] @ qp.Bd.T + r @ qp.Ed.T
            s0[:, model.wk] = np.where(st[:, None], pred[:, model.wk], 0.0)
        return s0

    # the road over the horizon
    def _road_rates(self, s0, prev, rows):
        """``(Rr, front)``: the road rates ``r_0..r_{N-1}`` per car (module docstring)
        and the front wheels' heights now (kept for the rear wheels)."""
        N, n, dt = self.horizon, self.qp.n, self.dt
        n_rows = s0.shape[0]
        zr0 = s0[:, self.model.road]
        j = np.arange(N + 1)
        Z = zr0[:, :, None] * self.rho ** j[None, None, :]  # (rows, wheels, N + 1)
        front = zr0[:, self.fronts]
        if self.preview:
            p, Hh = self.preview, self._history
            pv = prev.reshape(n_rows, self.n_tracks, p)
            # each track's front heights at steps -Hh..p: kept, now, previewed
            seq = np.concatenate([rows["hist"], front[:, :, None], pv], axis=2)
            steps_seq = np.arange(-Hh, p + 1)
            for w in range(n):
                trk, d = self.wheel_track[w], self.delay_steps[w]
                # wheel w is at step j where its track's front was at j - d: known up to
                # j = p + d
                jk = j[j <= p + d]
                z = np.empty((n_rows, jk.size))
                for r in range(n_rows):
                    z[r] = np.interp(jk - d, steps_seq, seq[r, trk])
                # (from before the kept history, at an episode's start: its height now)
                z = np.where(np.isnan(z), zr0[:, w:w + 1], z)
                z[:, 0] = zr0[:, w]  # (its own height now, measured or estimated)
                m = jk.size
                Z[:, w, :m] = z
                Z[:, w, m:] = z[:, -1:] * self.rho ** (j[m:] - (m - 1))[None, :]
        Rr = (Z[:, :, 1:] - Z[:, :, :-1]) / dt  # (rows, wheels, N)
        return Rr.transpose(0, 2, 1).reshape(n_rows, N * n), front

    # the QP
    def _solve(self, s0, Rr, rows, v_measured=None):
        """The scaled commands over the horizon per car; on the MR cars the first step's
        semi-active bounds from ``v_measured`` (the sensors' strut velocities) where
        given, else from the state."""
        qp = self.qp
        n_rows, n, nA, nd = s0.shape[0], qp.n, qp.n_commands, qp.nd
        if not self.constrained:
            return s0 @ qp.first_s.T + Rr @ qp.first_r.T
        f = np.empty((n_rows, nA + nd))
        f[:, :nA] = s0 @ qp.Fs.T + Rr @ qp.Fr.T
        f[:, nA:] = qp.f_slack
        off = s0 @ qp.Gs.T + Rr @ qp.Gr.T
        # the bounds, [commands (scaled), slacks, G a - e <= 1 - off, -G a - e <= 1 + off]
        ng = off.shape[1]
        lo = np.empty((n_rows, nA + nd + 2 * ng))
        hi = np.empty_like(lo)
        lo[:, :nA], hi[:, :nA] = -1.0, 1.0
        lo[:, nA:nA + nd], hi[:, nA:nA + nd] = 0.0, np.inf
        lo[:, nA + nd:] = -np.inf
        hi[:, nA + nd:nA + nd + ng] = 1.0 - off
        hi[:, nA + nd + ng:] = 1.0 + off
        # the last solution shifted one step (the first guess of the SQP and the fallback)
        guess = np.empty((n_rows, nA))
        guess[:, :-n], guess[:, -n:] = rows["a"][:, n:], rows["a"][:, -n:]
        out = np.empty((n_rows, nA))
        v_base = None
        if self.semi_active:
            v_base = s0 @ qp.Vs.T + Rr @ qp.Vr.T
            if v_measured is not None:  # (at the first step, the velocity itself)
                v_base[:, :n] = v_measured
        solvers, warms = rows["solver"], rows["warm"]
        for r in range(n_rows):
            if solvers[r] is None:
                solvers[r] = _SOLVER_CLASSES[self.solver](qp.H, qp.A)
            a, warm = guess[r], warms[r]
            if warm is None and self.solver == "daqp":
                warm = np.zeros(lo.shape[1], dtype=np.int32)
            lo_r, hi_r = lo[r], hi[r]
            for _ in range(self.sqp_passes):
                if self.semi_active:
                    # the commands oppose the strut velocity at the start of their step:
                    # v_0 measured, v_k (k >= 1) as the last solution predicts them
                    v = v_base[r, :nA] + a @ qp.Vu[:nA].T
                    lo_r[:nA] = -1.0 * (v > 0.0)
                    hi_r[:nA] = v < 0.0
                z, ok, new_warm = solvers[r].solve(f[r], lo_r, hi_r, warm)
                self.stats["solves"] += 1
                if not ok:
                    self.stats["failed"] += 1
                    break
                a, warm = z[:nA], new_warm
            warms[r] = warm
            out[r] = a
        rows["a"] = out
        return out

    # the Kalman filter
    def _kalman_setup(self, env, names, road_class, noise_floor):
        model, dt, qp = self.model, self.dt, self.qp
        self._Akf = qp.Ad + qp.Ed @ road_decay_matrix(model, dt)
        _, q = road_model(env, road_class)
        ns, n = model.n_states, model.n_road
        # the road's white noise enters zr' (continuous intensity q per wheel), its
        # discrete covariance by Van Loan over one step
        Ac = model.with_road_decay()
        G = model.E
        blk = np.block([[-Ac, G @ (q * np.eye(n)) @ G.T], [np.zeros((ns, ns)), Ac.T]]) * dt
        V = sl.expm(blk)
        Qd = _symmetric(V[ns:, ns:].T @ V[:ns, ns:])
        Cm, Dm = model.rows(names)
        self._Cm, self._Dm = Cm, Dm
        self._Rm = np.diag(sensor_noise(env, names, noise_floor) ** 2)
        self._Qkf = Qd
        self._gains = {}

    def _kalman_gain(self, road_known: tuple):
        """The steady-state filter gain with the sensors and, where ``road_known``, the
        road heights under those wheels as measurements (preview)."""
        if road_known not in self._gains:
            C, R = self._Cm, self._Rm
            known = [w for w, k in enumerate(road_known) if k]
            if known:
                Cr = np.eye(self.model.n_states)[self.model.road][known]
                C = np.vstack([C, Cr])
                R = sl.block_diag(R, (1e-4) ** 2 * np.eye(len(known)))
            P = _symmetric(sl.solve_discrete_are(self._Akf.T, C.T, self._Qkf, R))
            L = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
            self._gains[road_known] = (L, C)
        return self._gains[road_known]

    def _kalman_update(self, meas, rows):
        n_rows, qp = meas.shape[0], self.qp
        y = meas - rows["u"] @ self._Dm.T
        # the road heights known now: a front wheel's from the last step's preview_1, a
        # rear wheel's from its track's kept heights (delay within the history)
        known = np.zeros((n_rows, qp.n), dtype=bool)
        heights = np.zeros((n_rows, qp.n))
        if self.preview:
            Hh = self._history
            steps_past = np.arange(-Hh, 1)
            for w in range(qp.n):
                trk, d = self.wheel_track[w], self.delay_steps[w]
                past = np.concatenate([rows["hist"][:, trk],
                                       rows["front_next"][:, trk:trk + 1]], axis=1)
                for r in range(n_rows):
                    heights[r, w] = np.interp(-d, steps_past, past[r])
                known[:, w] = np.isfinite(heights[:, w])
        # the prediction over the last step: the road rate the known heights say it had,
        # the road model's (zr_{k+1} = rho zr_k) where none is known
        zr_prev = rows["s"][:, self.model.road]
        rate = np.where(known, (np.where(known, heights, 0.0) - zr_prev) / self.dt,
                        (self.rho - 1.0) / self.dt * zr_prev)
        pred = rows["s"] @ qp.Ad.T + rows["u"] @ qp.Bd.T + rate @ qp.Ed.T
        out = np.empty_like(pred)
        for r in range(n_rows):
            key = tuple(bool(k) for k in known[r])
            L, C = self._kalman_gain(key)
            yr = np.concatenate([y[r], heights[r, known[r]]])
            x = pred[r] if rows["started"][r] else np.zeros_like(pred[r])
            out[r] = x + L @ (yr - C @ x)
        return out

    def __repr__(self):
        return (f"{type(self).__name__}({self.name!r} on {self.env_id}, horizon "
                f"{self.horizon}, preview {self.preview}, estimator {self.estimator!r})")


class PreviewLQR(MPC):
    """The classical preview LQR: the discrete LQR on the reward's terms (as ``mpc``'s
    cost) with the optimal feedforward on the previewed road heights, over a horizon
    of ``horizon`` steps with the LQR's cost-to-go beyond it.  It is ``mpc`` with no
    constraint (a fixed linear gain on the state and the previewed heights, no QP; the
    env clips the command and, on the MR cars, projects the force)."""

    name = "lqr"
    description = "discrete LQR with the optimal feedforward on the road preview"
    constrained = False

    def __init__(self, env: gym.Env, preview: int, horizon: int | None = None,
                 estimator: str = "state", travel_weight: float = 1.0,
                 effort_scale: float | None = None, comfort: str | None = None,
                 road_class: str = "C", noise_floor: float = 0.01):
        preview = _count("preview", preview, 1)
        # (the LQR's cost: its defaults, not mpc's)
        comfort, effort_scale = design_defaults("lqr", env, comfort, effort_scale)
        super().__init__(env, horizon=horizon, preview=preview, estimator=estimator,
                         semi_active="clipped" if env.unwrapped.is_semi_active
                         else "constrained",
                         travel_weight=travel_weight, effort_scale=effort_scale,
                         comfort=comfort, road_class=road_class, noise_floor=noise_floor)


def lqr_policy(env: gym.Env, travel_weight: float = 1.0, effort_scale: float | None = None,
               comfort: str | None = None, preview: int = 0,
               horizon: int | None = None) -> Policy:
    """Baseline ``lqr``: the continuous-time LQR (:class:`~baselines.lqr.LQR`) without
    preview, the discrete preview LQR (:class:`PreviewLQR`) with ``preview=k``."""
    preview = _count("preview", preview, 0)
    if preview == 0:
        if horizon is not None:
            raise ValueError("horizon applies to lqr with preview=k only")
        return LQR(env, travel_weight, effort_scale, comfort)
    return PreviewLQR(env, preview, horizon, travel_weight=travel_weight,
                      effort_scale=effort_scale, comfort=comfort)


def _longest_delay(env) -> int:
    """The rear wheels' delay behind the front ones at the env's speed [control steps,
    rounded up]."""
    uw = env.unwrapped
    _, offsets = wheel_layout(uw.parameter_set.plant)
    if uw.speed <= 0:
        return 0
    return int(math.ceil(max(offsets) / (uw.speed * uw.control_dt) - 1e-9))


def _count(name, value, minimum) -> int:
    return check_integer("", name, value, minimum)
