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
and the outputs are ``y = C x_S + D [u_S-1; r_S]``.

Why compiled code: a control step is ten products of a ~20 x 28 matrix with the rules
in between; in numpy every small operation costs about a microsecond of dispatch, which
made an MR step 10-30x slower than its arithmetic.  numba runs the loop at the speed of
the arithmetic and the vector env runs its cars in parallel (``prange``).  Matrices are
stored transposed (``MT[col, row]``) so the inner loops run over contiguous rows (LLVM
vectorises them; no ``fastmath``, so every sum is evaluated in one fixed order and a
car gives bit-identical trajectories in the single and in the vector env).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _matvec_t(MT, z, out):
    """``out[:m] = MT.T @ z`` (``m = MT.shape[1]``), looping over contiguous rows."""
    nrow = MT.shape[1]
    for i in range(nrow):
        out[i] = 0.0
    for j in range(z.shape[0]):
        zj = z[j]
        for i in range(nrow):
            out[i] += MT[j, i] * zj


@njit(cache=True, inline="always")
def _car_step(x, u, W, k0, S, MT, CT, DT, iF, iv, mr, y, held, z, nxt):
    """One control step of one car, in place.

    ``x`` (nx,) state, advanced; ``u`` (n,) commands within their bounds; ``W``
    (rows, nr) input rows, ``W[k0 .. k0 + S]`` used; ``MT`` the transposed physics-step
    matrix, (nx + n + nr, nx), or for MR (nx + n + 2 nr, nx + n); ``CT`` (nx, ny), ``DT``
    (n + nr, ny) transposed output matrices; ``iF``, ``iv``: lag-force states and
    strut-velocity outputs (MR); ``y`` (ny,) outputs, written; ``held`` (n,) command
    held in the last physics step, written; ``z``, ``nxt``: scratch of MT's two sizes.
    """
    nx = x.shape[0]
    n = u.shape[0]
    nr = W.shape[1]
    v = nxt[nx:]
    if mr:  # strut velocities at the start: v = C_v x + D_vr r_0
        for i in range(n):
            acc = 0.0
            r = iv[i]
            for j in range(nx):
                acc += CT[j, r] * x[j]
            for j in range(nr):
                acc += DT[n + j, r] * W[k0, j]
            v[i] = acc
    for i in range(n):
        held[i] = u[i]
    for s in range(S):
        if mr:
            for i in range(n):
                if not (x[iF[i]] * v[i] <= 0.0):  # the lagged force would push: dropped
                    x[iF[i]] = 0.0
                held[i] = u[i] if u[i] * v[i] <= 0.0 else 0.0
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
            if not (x[iF[i]] * v[i] <= 0.0):
                x[iF[i]] = 0.0
    ny = y.shape[0]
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


@njit(cache=True)
def car_step(x, u, W, k0, S, MT, CT, DT, iF, iv, mr, y, held):
    """:func:`_car_step` for one car (the single env)."""
    z = np.empty(MT.shape[0])
    nxt = np.empty(MT.shape[1] + (u.shape[0] if MT.shape[1] == x.shape[0] else 0))
    _car_step(x, u, W, k0, S, MT, CT, DT, iF, iv, mr, y, held, z, nxt)


@njit(cache=True, parallel=True)
def cars_step(X, U, W, K0, S, MT, CT, DT, iF, iv, mr, Y, H, active):
    """:func:`_car_step` for the cars ``active`` of a batch (the vector env), in
    parallel; per car ``c``: ``X[c]``, ``U[c]``, ``W[c]`` from row ``K0[c]``, its own
    matrices ``MT[c]``, ``CT[c]``, ``DT[c]``; writes ``Y[c]`` and ``H[c]``."""
    nz = MT.shape[1]
    nn = MT.shape[2] + (U.shape[1] if MT.shape[2] == X.shape[1] else 0)
    for a in prange(active.shape[0]):
        c = active[a]
        z = np.empty(nz)
        nxt = np.empty(nn)
        _car_step(X[c], U[c], W[c], K0[c], S, MT[c], CT[c], DT[c], iF, iv, mr, Y[c], H[c],
                  z, nxt)
