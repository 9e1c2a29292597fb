"""Compiled exact ZOH transition, its powers and the steady state, for a reset.

A reset with a new parameter draw discretises the plant with the inputs held: the
exponential of Van Loan's block ``[[A dt, B dt], [0, 0]]`` (~30-40 square,
``CarSimulation._discretise``), raised to the run-in's coarse step, and solves for the
static equilibrium.  ``scipy.linalg.expm`` and ``np.linalg.matrix_power`` spend much
of their ~80-150 us and ~30-55 us (2 cores, 24 GiB) on Python-level dispatch around a
dozen small BLAS products of the full block; compiled, and on the block's top rows
only (its zero bottom rows stay zero under products), the same method costs about a
third.

:func:`zoh_transition` is the scaling-and-squaring Pade algorithm of Higham (2005),
"The scaling and squaring method for the matrix exponential revisited", SIAM J.
Matrix Anal. Appl. 26(4), Algorithm 2.3 (orders 3, 5, 7, 9, 13 chosen by the 1-norm,
Table 2.3's thresholds), applied to the block.  The plain references are
``scipy.linalg.expm`` of the full block (Al-Mohy and Higham's 2009 refinement of the
same method), ``np.linalg.matrix_power`` and ``np.linalg.solve``;
``tests/test_discretize.py`` pins them together on every env's matrices and on random
ones.
"""

from __future__ import annotations

import numpy as np

from ._jit import njit_cached

#: Pade coefficients b_0 .. b_m of Higham (2005), Eq. (2.11) and Table 2.3
_B3 = np.array([120.0, 60.0, 12.0, 1.0])
_B5 = np.array([30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0])
_B7 = np.array([17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0])
_B9 = np.array([17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0,
                2162160.0, 110880.0, 3960.0, 90.0, 1.0])
_B13 = np.array([64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                 1187353796428800.0, 129060195264000.0, 10559470521600.0,
                 670442572800.0, 33522128640.0, 1323241920.0, 40840800.0, 960960.0,
                 16380.0, 182.0, 1.0])
#: the largest 1-norm for which order m is accurate to double precision (Table 2.3)
_THETA = np.array([1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                   2.097847961257068e0, 5.371920351148152e0])


@njit_cached()
def _mul(X, Y):
    """The top rows of ``[[X1, X2], [0, 0]] @ [[Y1, Y2], [0, 0]]``: ``X1 @ Y`` (a block
    of the held-input form keeps its zero bottom rows under products)."""
    return np.dot(np.ascontiguousarray(X[:, :X.shape[0]]), Y)


@njit_cached()
def zoh_transition(T):
    """``e^M`` of the Van Loan block ``M = [[A dt, B dt], [0, 0]]`` given by its top rows
    ``T = [A dt, B dt]`` (``nx x (nx + nu)``), as the top rows ``[Ad, Bd]`` of
    ``e^M = [[Ad, Bd], [0, I]]``: the exact ZOH step ``x_j+1 = Ad x_j + Bd w`` with the
    inputs ``w`` held (Higham 2005, Algorithm 2.3, on ``M``).

    Every power of ``M`` keeps the zero bottom rows, so each product is the top rows'
    ``nx x nx`` by ``nx x (nx + nu)`` one (about half of the full square product), and
    the Pade solve ``(V - U) R = V + U`` is, with ``V = V' + b0 I`` and ``U``, ``V'``
    zero below, ``R = [L^-1 (V'1 + U1 + b0 I), L^-1 2 U2]`` over ``L = V'1 - U1 + b0 I``
    (the bottom rows of ``R`` are ``[0, I]``); a squaring of ``[[P, Q], [0, I]]`` is
    ``[P P, P Q + Q]``."""
    nx, nc = T.shape
    norm = 0.0  # the 1-norm of M: its columns are T's
    for j in range(nc):
        col = 0.0
        for i in range(nx):
            col += abs(T[i, j])
        if col > norm:
            norm = col
    s = 0
    if norm <= _THETA[3]:
        for m in range(4):
            if norm <= _THETA[m]:
                break
        b = _B3 if m == 0 else _B5 if m == 1 else _B7 if m == 2 else _B9
        A = T
        A2 = _mul(A, A)
        P = A2  # M^(2k), top rows (each power a new array)
        Ue = b[3] * A2  # sum of b_(2k+1) M^(2k), k >= 1 (top rows; b_1 I apart)
        Ve = b[2] * A2  # sum of b_(2k) M^(2k), k >= 1
        for k in range(2, (b.shape[0] - 1) // 2 + 1):
            P = _mul(P, A2)
            Ue += b[2 * k + 1] * P
            Ve += b[2 * k] * P
        U = _mul(A, Ue) + b[1] * A  # M (Ue + b1 I)
        V = Ve
    else:
        s = max(0, int(np.ceil(np.log2(norm / _THETA[4]))))
        A = T * (0.5 ** s)
        b = _B13
        A2 = _mul(A, A)
        A4 = _mul(A2, A2)
        A6 = _mul(A2, A4)
        W = _mul(A6, b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 \
            + b[3] * A2
        U = _mul(A, W) + b[1] * A
        V = _mul(A6, b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 \
            + b[2] * A2
    b0 = b[0]
    L = V[:, :nx] - U[:, :nx]
    rhs = np.empty((nx, nc))
    rhs[:, :nx] = V[:, :nx] + U[:, :nx]
    rhs[:, nx:] = 2.0 * U[:, nx:]
    for i in range(nx):
        L[i, i] += b0
        rhs[i, i] += b0
    R = np.ascontiguousarray(np.linalg.solve(L, rhs))  # (LAPACK's: Fortran order)
    for _ in range(s):
        R = square(R)
    return R


@njit_cached()
def square(R):
    """The top rows of ``[[P, Q], [0, I]]^2`` from those of ``[[P, Q], [0, I]]``."""
    nx = R.shape[0]
    out = _mul(R, R)
    out[:, nx:] += R[:, nx:]
    return out


@njit_cached()
def transition_power(R, k: int):
    """The top rows of ``[[P, Q], [0, I]]^k`` (``k >= 1``) from those of ``[[P, Q],
    [0, I]]`` (the held-input step over ``k`` steps), by repeated squaring as
    ``np.linalg.matrix_power`` does with the full matrix."""
    nx = R.shape[0]
    # (no array is changed in place: every product and squaring is a new one)
    result = R  # (a placeholder until the first set bit)
    first = True
    z = R
    while k > 0:
        if k & 1:
            if first:
                result = z
                first = False
            else:  # [[P1, Q1], [0, I]] [[P2, Q2], [0, I]] = [[P1 P2, P1 Q2 + Q1], [0, I]]
                prod = _mul(result, z)
                prod[:, nx:] += result[:, nx:]
                result = prod
        k >>= 1
        if k:
            z = square(z)
    return result


@njit_cached()
def steady_state(AB, n_u: int, r):
    """The fixed point ``x = Ad x + Br r`` of the step ``x_j+1 = [Ad, Bu, Br] [x_j; u;
    r]`` at zero command (``AB = [Ad, Bu, Br]``, ``n_u`` command columns): the static
    equilibrium for the held inputs ``r`` (``np.linalg.solve`` of ``I - Ad``)."""
    nx = AB.shape[0]
    M = -AB[:, :nx]
    for i in range(nx):
        M[i, i] += 1.0
    return np.linalg.solve(M, np.dot(np.ascontiguousarray(AB[:, nx + n_u:]), r))
