"""Compiled matrix exponential and matrix power for a reset's discretisation.

A reset with a new parameter draw discretises the plant (Van Loan's block exponential
of ~20-40 x 20-40, ``CarSimulation._discretise``) and raises the physics step's
transition to the run-in's coarse step.  ``scipy.linalg.expm`` and
``np.linalg.matrix_power`` spend most of their ~80-150 us and ~30-55 us on a 2-core
machine on Python-level dispatch around a dozen small BLAS products; the same
arithmetic compiled costs ~15-25 us and ~5-10 us.

:func:`expm` is the scaling-and-squaring Pade algorithm of Higham (2005), "The scaling
and squaring method for the matrix exponential revisited", SIAM J. Matrix Anal. Appl.
26(4), Algorithm 2.3 (orders 3, 5, 7, 9, 13 chosen by the 1-norm, Table 2.3's
thresholds).  The plain reference is ``scipy.linalg.expm`` (Al-Mohy and Higham's 2009
refinement of the same method); ``tests/test_discretize.py`` pins the two together on
every env's matrices and on random ones, and :func:`power` to ``np.linalg.matrix_power``.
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
def _norm1(A) -> float:
    best = 0.0
    for j in range(A.shape[1]):
        s = 0.0
        for i in range(A.shape[0]):
            s += abs(A[i, j])
        if s > best:
            best = s
    return best


@njit_cached()
def _pade_low(A, b):
    """``(U, V)`` of the order ``len(b) - 1`` (3, 5, 7 or 9) Pade approximant."""
    n = A.shape[0]
    eye = np.eye(n)
    A2 = np.dot(A, A)
    P = eye.copy()  # A^(2k)
    U = b[1] * eye
    V = b[0] * eye
    for k in range(1, (b.shape[0] - 1) // 2 + 1):
        P = np.dot(P, A2)
        U += b[2 * k + 1] * P
        V += b[2 * k] * P
    return np.dot(A, U), V


@njit_cached()
def expm(A):
    """``e^A`` of a square float array (Higham 2005, Algorithm 2.3)."""
    norm = _norm1(A)
    n = A.shape[0]
    if norm <= _THETA[3]:
        for m in range(4):
            if norm <= _THETA[m]:
                break
        b = _B3 if m == 0 else _B5 if m == 1 else _B7 if m == 2 else _B9
        U, V = _pade_low(A, b)
        return np.ascontiguousarray(np.linalg.solve(V - U, V + U))
    s = max(0, int(np.ceil(np.log2(norm / _THETA[4]))))
    A = A * (0.5 ** s)
    b = _B13
    eye = np.eye(n)
    A2 = np.dot(A, A)
    A4 = np.dot(A2, A2)
    A6 = np.dot(A2, A4)
    U = np.dot(A, np.dot(A6, b[13] * A6 + b[11] * A4 + b[9] * A2)
               + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * eye)
    V = np.dot(A6, b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 \
        + b[2] * A2 + b[0] * eye
    R = np.ascontiguousarray(np.linalg.solve(V - U, V + U))  # (LAPACK's: Fortran order)
    for _ in range(s):
        R = np.dot(R, R)
    return R


@njit_cached()
def power(A, k: int):
    """``A^k`` (``k >= 1``) by repeated squaring, as ``np.linalg.matrix_power``."""
    result = A.copy()
    first = True
    z = A.copy()
    while k > 0:
        if k & 1:
            result = z.copy() if first else np.dot(result, z)
            first = False
        k >>= 1
        if k:
            z = np.dot(z, z)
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
