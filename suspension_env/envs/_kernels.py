"""Compiled (numba) control-step kernels shared by the single and the vector env.

One control step of one car is ``S = control_dt / physics_dt`` exact ZOH physics steps
with the command held and the road/load input row sampled at every physics step.  Per
physics step ``j`` (state ``x_j``, input row ``r_j``)::

    x_j+1 = Ad x_j + Bu u + Br r_j                          (motor, Sharp)
    [x_j+1; v_j+1] = M [x_j; u_j; r_j; r_j+1]               (MR)

where for MR dampers ``v`` are the strut velocities (``v = Cv x + Dvr r``: no direct
command term) and the semi-active rules act before every physics step: a lag-force
state that would push is dropped (``F v > 0 -> F = 0``,
:meth:`~suspension_env.physics.actuators.MRDamper.delivered_force`) and the command is
projected (``u v > 0 -> 0``,
:meth:`~suspension_env.physics.actuators.MRDamper.project_command`).  After the last
physics step the force rule is applied once more (the force the damper delivers now)
and the outputs are ``y = C x_S + D [u_S-1; r_S]``.  ``out[OUT_PROJECTED]`` is the
largest command the projection removed at the step's first physics step (``|u|`` where
it zeroed ``u``, over the dampers: the command against the strut velocity it was
computed from), ``out[OUT_PROJECTED + 1]`` the largest over all the step's physics steps
(a velocity that reverses within the step zeroes the command from then on); both 0
when the projection removed nothing, and on the other cars.

Why compiled code: a control step is ten products of a ~20 x 28 matrix with the rules
in between; in numpy every small operation costs about a microsecond of dispatch, which
made an MR step 10-30x slower than its arithmetic.  numba runs the loop at the speed of
the arithmetic and the vector env runs its cars in parallel (``prange``).  Matrices are
stored transposed (``MT[col, row]``) so the inner loops run over contiguous rows (LLVM
vectorises them; no ``fastmath``, so every sum is evaluated in one fixed order and a
car gives bit-identical trajectories in the single and in the vector env).  The
kernel also maps the action to the command (clip, count), computes the reward terms of
:class:`~suspension_env.envs.rewards.RewardWeights` and the scaled observation, so that
the single and the vector env share one definition of each.

Data of a car (built by ``SuspensionEnv._build``): ``P`` float64, per car (the
parameters change per episode)::

    P = [MT (nz x nm) | CT (nx x ny) | DT ((n + nr) x ny) | u_lim | kt (n) | ct (n)
         | static tyre loads (n)]

(``nm``, ``ny`` padded with zero columns, :func:`padded`; ``y`` has ``ny`` entries, the
model's outputs first.)

``L`` int64, the layout shared by all cars of an env (see :data:`_HEAD`) and ``K``
float64, the constants shared by all cars (working space, force scale, reward weights,
observation scales, bump stop, observation bound).  ``out`` receives ``[reward,
max |defl|, termination code, terms..., obs...]``: the code is 0, or ``1 +`` the index
in :data:`TERMINATIONS` of why the episode ends (an output not finite; a strut past
the bump stop; an observation beyond the bound: the linear model no longer describes
the car), checked in that order: the one rule of the single and the vector env.  An
observation entry is an output ``y[i]`` (``i >= 0`` in the layout) or a state ``x[j]``
(encoded ``-(j + 1)``: the ``"full_state"`` preset observes the linear model's own
states).

``acc`` float64 (:data:`N_ACC_HEAD` + 5 n), the running sums of the episode summary
(:func:`episode_metrics`), added to at every control step::

    [steps, sum a_wk^2, sum a_wk^4, sum pitch_acc^2, sum roll_acc^2,
     sum defl_i^2 (n), max |defl_i| (n), steps with |defl_i| > ws (n),
     sum (F_dyn,i / F_static,i)^2 (n), sum Fa_i^2 (n)]
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from ._jit import njit_cached

# L = [nx, n, nr, ny (padded), mr, n_rot, n_obs, i_wk, nm (padded), iF(n), iv(n),
#      i_defl(n), i_tire(n), i_zu_vel(n), i_fa(n), i_rot(n_rot), i_obs(n_obs)]
_HEAD = 9
#: the reward terms every car has, in ``out`` order (then pitch / roll where the body has
#: them): the fields of :class:`~suspension_env.envs.rewards.RewardWeights`
BASE_TERMS = ("comfort", "travel", "tire", "effort", "deflection")
N_BASE_TERMS = len(BASE_TERMS)  #: (a plain int: the kernel reads it as a constant)
# K = [ws, fa_scale, w_comfort, w_travel, w_tire, w_effort, w_deflection, bump stop,
#      obs bound, w_rot(n_rot), scale(n_obs)]
_KHEAD = 9
K_BUMP_STOP, K_OBS_BOUND = 7, 8  #: where ``K`` holds the termination thresholds
#: the ways an episode ends early, by the code the kernel writes to ``out[2]`` (0: none)
TERMINATIONS = ("numerical_blowup", "bump_stop", "observation_out_of_range")
PAD = 8  #: row lengths of MT, CT, DT are padded (zeros) to a multiple of this


def padded(m: int) -> int:
    """``m`` rounded up to a multiple of :data:`PAD`: the inner loops then have no scalar
    remainder (measured: a 44 x 30 product 1.5x slower than a 44 x 32 one)."""
    return -(-m // PAD) * PAD


def layout(nx, n, nr, ny, mr, i_wk, iF, iv, i_defl, i_tire, i_zu_vel, i_fa, i_rot,
           i_obs) -> np.ndarray:
    """The shared int layout ``L``."""
    head = [nx, n, nr, padded(ny), int(mr), len(i_rot), len(i_obs), i_wk,
            padded(nx + n if mr else nx)]
    iF = list(iF) if mr else [0] * n
    iv = list(iv) if mr else [0] * n
    return np.array(head + iF + iv + list(i_defl) + list(i_tire) + list(i_zu_vel)
                    + list(i_fa) + list(i_rot) + list(i_obs), dtype=np.int64)


def constants(ws, fa_scale, weights: dict, bump_stop, obs_bound, rot_names,
              scales) -> np.ndarray:
    """The shared float constants ``K``."""
    w = [weights[k] for k in BASE_TERMS]
    return np.array([ws, fa_scale, *w, bump_stop, obs_bound,
                     *[weights[r] for r in rot_names], *scales], float)


def n_out(L) -> int:
    """Length of ``out``: reward, max deflection, termination code, the command the
    semi-active projection removed, the ``len(BASE_TERMS) + n_rot`` terms, the
    observation."""
    return OUT_TERMS + len(BASE_TERMS) + int(L[5]) + int(L[6])


#: index in ``out`` of the largest command the projection removed at the first physics
#: step of the control step [N]; the next entry: at any physics step of it
OUT_PROJECTED = 3
OUT_TERMS = 5  #: index of the first reward term in ``out``
N_ACC_HEAD = 5  #: the episode sums before the per-corner blocks of ``acc``


def n_acc(n: int) -> int:
    """Length of ``acc`` for ``n`` corners."""
    return N_ACC_HEAD + 5 * n


def episode_metrics(acc, n: int, control_dt: float, rot_names) -> dict:
    """The episode summary from the running sums ``acc``, as the physics layer's metrics
    define them on the control-rate samples (``suspension_env.physics.metrics``):
    ``a_w`` (r.m.s. of the Wk-weighted heave acceleration, ISO 2631-1 Eq. (1)) [m/s^2],
    ``vdv`` (ISO 2631-1 Eq. (5)) [m/s^1.75], ``pitch_acc_rms`` [rad/s^2] and
    ``roll_acc_rms``, per corner ``travel_rms`` and ``travel_peak`` [m] and
    ``working_space_exceed_fraction`` (share of steps beyond the working space), per
    wheel ``dynamic_tire_load_ratio`` (r.m.s. dynamic over static load), per actuator
    ``actuator_force_rms`` [N]; ``steps``, ``seconds``."""
    steps = max(acc[0], 1.0)
    h = N_ACC_HEAD
    out = {"steps": int(acc[0]), "seconds": acc[0] * control_dt,
           "a_w": math.sqrt(acc[1] / steps),
           "vdv": (acc[2] * control_dt) ** 0.25}
    for j, name in enumerate(("pitch", "roll")):
        if name in rot_names:
            out[f"{name}_acc_rms"] = math.sqrt(acc[3 + j] / steps)
    blk = [acc[h + b * n:h + (b + 1) * n] for b in range(5)]
    out["travel_rms"] = np.sqrt(blk[0] / steps)
    out["travel_peak"] = blk[1].copy()
    out["working_space_exceed_fraction"] = blk[2] / steps
    out["dynamic_tire_load_ratio"] = np.sqrt(blk[3] / steps)
    out["actuator_force_rms"] = np.sqrt(blk[4] / steps)
    return out


@njit_cached(inline="always")
def _matvec_t(MT, z, out):
    """``out[:m] = MT.T @ z`` (``m = MT.shape[1]``), looping over contiguous rows."""
    nrow = MT.shape[1]
    for i in range(nrow):
        out[i] = 0.0
    for j in range(z.shape[0]):
        zj = z[j]
        for i in range(nrow):
            out[i] += MT[j, i] * zj


@njit_cached(inline="always")
def _car_step(x, a, W, Wv, k0, S, P, L, K, y, held, out, acc, z, nxt, u):
    """One control step of one car, in place; returns the number of clipped action
    entries, or -1 (and changes nothing) if the action is not finite.

    ``x`` (nx,) state, advanced; ``a`` (n,) action in [-1, 1] (clipped); ``W`` input
    rows (road heights, loads), ``W[k0 .. k0 + S]`` used; ``Wv`` road velocities, row
    ``k0 + S`` used; ``P``, ``L``, ``K`` see the module docstring; ``y`` (ny,) outputs,
    ``held`` (n,) command held in the last physics step, ``out`` reward / terms /
    observation, all written; ``acc`` the episode sums, added to; ``z``, ``nxt``, ``u``
    scratch (see :func:`_scratch`).
    """
    nx, n, nr, ny = L[0], L[1], L[2], L[3]
    mr = L[4] != 0
    n_rot, n_obs, i_wk = L[5], L[6], L[7]
    o_iF, o_iv = _HEAD, _HEAD + n
    o_defl, o_tire, o_zuv, o_fa = _HEAD + 2 * n, _HEAD + 3 * n, _HEAD + 4 * n, _HEAD + 5 * n
    o_rot = _HEAD + 6 * n
    o_obs = o_rot + n_rot
    nz = nx + n + (2 * nr if mr else nr)
    nm = L[8]
    p0 = nz * nm
    p1 = p0 + nx * ny
    p2 = p1 + (n + nr) * ny
    MT = P[:p0].reshape((nz, nm))
    CT = P[p0:p1].reshape((nx, ny))
    DT = P[p1:p2].reshape((n + nr, ny))
    u_lim = P[p2]
    kt, ct, static = P[p2 + 1:p2 + 1 + n], P[p2 + 1 + n:p2 + 1 + 2 * n], P[p2 + 1 + 2 * n:]
    # action -> command: clip to [-1, 1] (counted), scale to the physical bound
    clipped = 0
    for i in range(n):
        if not np.isfinite(a[i]):
            return -1
    for i in range(n):
        ai = a[i]
        if ai > 1.0:
            ai = 1.0
            clipped += 1
        elif ai < -1.0:
            ai = -1.0
            clipped += 1
        held[i] = ai * u_lim
    u[:] = held
    removed = 0.0
    removed_first = 0.0
    v = nxt[nx:]
    if mr:  # strut velocities at the start: v = C_v x + D_vr r_0
        for i in range(n):
            vi = 0.0
            r = L[o_iv + i]
            for j in range(nx):
                vi += CT[j, r] * x[j]
            for j in range(nr):
                vi += DT[n + j, r] * W[k0, j]
            v[i] = vi
    for s in range(S):
        if mr:
            for i in range(n):
                f = L[o_iF + i]
                if not (x[f] * v[i] <= 0.0):  # the lagged force would push: dropped
                    x[f] = 0.0
                if u[i] * v[i] <= 0.0:
                    held[i] = u[i]
                else:
                    held[i] = 0.0
                    if abs(u[i]) > removed:
                        removed = abs(u[i])
                    if s == 0 and abs(u[i]) > removed_first:
                        removed_first = abs(u[i])
        for j in range(nx):
            z[j] = x[j]
        for i in range(n):
            z[nx + i] = held[i]
        for j in range(nr):
            z[nx + n + j] = W[k0 + s, j]
        if mr:
            for j in range(nr):
                z[nx + n + nr + j] = W[k0 + s + 1, j]
        _matvec_t(MT, z, nxt)
        for j in range(nx):
            x[j] = nxt[j]
    if mr:
        for i in range(n):
            f = L[o_iF + i]
            if not (x[f] * v[i] <= 0.0):
                x[f] = 0.0
    # outputs y = C x + D [held; r_S]
    for i in range(ny):
        y[i] = 0.0
    for j in range(nx):
        xj = x[j]
        for i in range(ny):
            y[i] += CT[j, i] * xj
    for j in range(n):
        hj = held[j]
        for i in range(ny):
            y[i] += DT[j, i] * hj
    for j in range(nr):
        rj = W[k0 + S, j]
        for i in range(ny):
            y[i] += DT[n + j, i] * rj
    # reward terms (RewardWeights): BASE_TERMS, then pitch / roll; and the episode sums
    # (module docstring)
    ws, fa_scale = K[0], K[1]
    h = N_ACC_HEAD
    travel = 0.0
    deflection = 0.0
    tire = 0.0
    effort = 0.0
    max_defl = 0.0
    acc[0] += 1.0
    for i in range(n):
        d = abs(y[L[o_defl + i]])
        if d > max_defl:
            max_defl = d
        deflection += (d / ws) ** 2
        if d > ws:
            travel += ((d - ws) / ws) ** 2
            acc[h + 2 * n + i] += 1.0
        acc[h + i] += d * d
        if d > acc[h + n + i]:
            acc[h + n + i] = d
        f = -kt[i] * y[L[o_tire + i]] + ct[i] * (Wv[k0 + S, i] - y[L[o_zuv + i]])
        tire += (f / static[i]) ** 2
        acc[h + 3 * n + i] += (f / static[i]) ** 2
        fa = y[L[o_fa + i]]
        effort += (fa / fa_scale) ** 2
        acc[h + 4 * n + i] += fa * fa
    comfort = y[i_wk] ** 2
    acc[1] += comfort
    acc[2] += comfort * comfort
    reward = -(K[2] * comfort + K[3] * travel + K[4] * tire + K[5] * effort
               + K[6] * deflection)
    o = OUT_TERMS
    out[o] = comfort
    out[o + 1] = travel
    out[o + 2] = tire
    out[o + 3] = effort
    out[o + 4] = deflection
    nb = N_BASE_TERMS
    for r in range(n_rot):
        t = y[L[o_rot + r]] ** 2
        out[o + nb + r] = t
        acc[3 + r] += t  # (rotations are pitch, then roll: present in that order)
        reward -= K[_KHEAD + r] * t
    out[0] = reward
    out[1] = max_defl
    out[OUT_PROJECTED] = removed_first
    out[OUT_PROJECTED + 1] = removed
    o += nb + n_rot
    max_obs = 0.0
    for i in range(n_obs):
        src = L[o_obs + i]
        v = (y[src] if src >= 0 else x[-src - 1]) / K[_KHEAD + n_rot + i]
        out[o + i] = v
        if abs(v) > max_obs:
            max_obs = abs(v)
    code = 0.0
    for i in range(ny):
        if not np.isfinite(y[i]):
            code = 1.0
    if code == 0.0 and max_defl > K[K_BUMP_STOP]:
        code = 2.0
    if code == 0.0 and max_obs > K[K_OBS_BOUND]:
        code = 3.0
    out[2] = code
    return clipped


@njit_cached(inline="always")
def _scratch(L):
    """Scratch arrays of one car's step: ``z``, ``nxt``, ``u``."""
    nx, n, nr = L[0], L[1], L[2]
    return (np.empty(nx + n + (2 * nr if L[4] != 0 else nr)), np.empty(L[8] + n),
            np.empty(n))


@njit_cached()
def car_step(x, a, W, Wv, k0, S, P, L, K, y, held, out, acc):
    """:func:`_car_step` for one car (the single env)."""
    z, nxt, u = _scratch(L)
    return _car_step(x, a, W, Wv, k0, S, P, L, K, y, held, out, acc, z, nxt, u)


@njit_cached()
def car_run_in(x, W, k0, S, steps, P, L):
    """Advance one car's state ``x`` over ``steps`` control steps of ``S`` physics steps
    at zero command from input row ``k0`` (the run-in before an episode on a random
    road, ``CarSimulation.start``).  At zero command from the static equilibrium an MR
    damper's lag force stays zero and no semi-active rule acts, so the step is the
    plain ZOH recursion ``x_j+1 = Ad x_j + Br r_j``; no outputs or rewards are computed."""
    nx, n, nr = L[0], L[1], L[2]
    mr = L[4] != 0
    nz = nx + n + (2 * nr if mr else nr)
    MT = P[:nz * L[8]].reshape((nz, L[8]))
    z, nxt, _ = _scratch(L)
    for i in range(n):
        z[nx + i] = 0.0
    for j in range(steps * S):
        r = k0 + j
        for i in range(nx):
            z[i] = x[i]
        for i in range(nr):
            z[nx + n + i] = W[r, i]
        if mr:  # (the strut-velocity rows of M read the next row; unused here)
            for i in range(nr):
                z[nx + n + nr + i] = W[r + 1, i]
        _matvec_t(MT, z, nxt)
        for i in range(nx):
            x[i] = nxt[i]


@njit_cached(inline="always")
def _cars_block(b, blocks, X, A, W, Wv, K0, S, P, L, K, Y, H, OUT, ACC, CLIP, active):
    """Block ``b`` of ``blocks`` contiguous blocks of the cars ``active``, with one set of
    scratch arrays; car ``c`` uses row ``c`` of every batched argument and the rows of
    its own road window ``W[c]``, ``Wv[c]`` from ``K0[c]``."""
    m = active.shape[0]
    z, nxt, u = _scratch(L)
    for q in range(b * m // blocks, (b + 1) * m // blocks):
        c = active[q]
        CLIP[c] = _car_step(X[c], A[c], W[c], Wv[c], K0[c], S, P[c], L, K, Y[c], H[c],
                            OUT[c], ACC[c], z, nxt, u)


@njit_cached(parallel=True)
def cars_step(X, A, W, Wv, K0, S, P, L, K, Y, H, OUT, ACC, CLIP, active, blocks):
    """:func:`_car_step` for the cars ``active`` of a batch (the vector env), in
    parallel over ``blocks`` blocks of cars (a few per thread; :func:`_cars_block`)."""
    blocks = max(1, min(active.shape[0], blocks))
    for b in prange(blocks):
        _cars_block(b, blocks, X, A, W, Wv, K0, S, P, L, K, Y, H, OUT, ACC, CLIP, active)


@njit_cached()
def cars_step_serial(X, A, W, Wv, K0, S, P, L, K, Y, H, OUT, ACC, CLIP, active):
    """:func:`cars_step` on the calling thread (small batches: no thread pool woken, so
    nothing competes with a learner's threads; see ``SuspensionVectorEnv``)."""
    _cars_block(0, 1, X, A, W, Wv, K0, S, P, L, K, Y, H, OUT, ACC, CLIP, active)
