"""An upper bound on the *mixed* structured singular value (real and complex scalar
blocks, one full complex block), which dkpy does not compute.

dkpy's ``SsvLmiBisection`` bounds mu with D-scalings only, which treats every block as
complex; for real parametric uncertainty that is conservative.  The mixed bound adds
the G-scalings of Fan, Tits and Doyle (IEEE TAC 36(1), 1991; the LMI form of Young,
Newlin and Doyle, 1995): ``mu(M) <= beta`` if there are ``D = D* > 0`` and ``G = G*``
commuting with the uncertainty structure, ``G`` zero on the complex blocks, with::

    M* D M + j (G M - M* G) - beta^2 D <= 0.

The structure here is the one seed 001 needs: ``n_real`` real scalars, then
``n_complex`` complex scalars, then optionally one full complex block; a non-square
full block is made square by padding ``M`` with zero columns or rows (which leaves mu
unchanged).  Solved per frequency with cvxpy (Clarabel, dkpy's default solver), by
bisection on ``beta``.  Tested: without real blocks it equals dkpy's bound; a single real
scalar with a complex value has mu 0; the bound lies between the real-vertex lower bound
and the complex bound.
"""

from __future__ import annotations

import numpy as np


def _square(M, full_shape):
    """Pad ``M`` so its full block (the last ``full_shape = (outputs, inputs)``) is
    square; returns the padded matrix and the full block's size."""
    if full_shape is None:
        return M, 0
    n_out, n_in = full_shape
    k = max(n_out, n_in)
    rows, cols = M.shape
    P = np.zeros((rows - n_out + k, cols - n_in + k), dtype=complex)
    P[:rows, :cols] = M
    return P, k


def mixed_mu_upper(M: np.ndarray, n_real: int, n_complex: int,
                   full_shape: tuple[int, int] | None = None, tol: float = 1e-3,
                   beta_max: float = 1e4) -> float:
    """Upper bound on mu of the complex matrix ``M`` (outputs x inputs) for the structure
    ``diag(real scalars (n_real), complex scalars (n_complex), full complex block)``,
    the full block mapping its ``full_shape[0]`` outputs of ``M`` back to its
    ``full_shape[1]`` inputs."""
    import cvxpy as cp
    M, k = _square(np.asarray(M, dtype=complex), full_shape)
    n = M.shape[0]
    if M.shape != (n, n) or n != n_real + n_complex + k:
        raise ValueError(f"M of shape {M.shape} does not fit {n_real} real and {n_complex} "
                         f"complex scalars and a full block of {full_shape}")
    ns = n_real + n_complex
    d = cp.Variable(ns + (1 if k else 0), pos=True)
    g = cp.Variable(max(n_real, 1))  # (one unused entry when there is no real block)
    beta2 = cp.Parameter(nonneg=True)
    diag_d = [d[i] for i in range(ns)] + ([d[ns]] * k if k else [])
    D = cp.diag(cp.hstack(diag_d))
    G = cp.diag(cp.hstack([g[i] for i in range(n_real)] + [0.0] * (n - n_real)))
    Mh = M.conj().T
    lmi = Mh @ D @ M + 1j * (G @ M - Mh @ G) - beta2 * D
    lmi = 0.5 * (lmi + lmi.H)
    # the LMI is homogeneous in (D, G): D >= I fixes the scale, the margin makes the
    # solution strictly feasible so that it survives the check in feasible()
    margin = -1e-6 * np.eye(n)
    with_g = cp.Problem(cp.Minimize(0), [lmi << margin, d >= 1.0])
    lmi0 = Mh @ D @ M - beta2 * D  # G = 0: the complex bound, a fallback
    without_g = cp.Problem(cp.Minimize(0), [0.5 * (lmi0 + lmi0.H) << margin, d >= 1.0])

    def holds(prob, beta, use_g):
        """Whether the LMI holds at ``beta``, checked on the solver's ``D``, ``G`` (so
        an inaccurate solve can only make the bound larger, never wrong)."""
        try:
            prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-9, tol_gap_rel=1e-9,
                       tol_feas=1e-9)
        except cp.error.SolverError:
            return False
        if d.value is None or (use_g and g.value is None):
            return False
        Dn = np.diag(np.r_[d.value[:ns], np.repeat(d.value[ns:], k)])
        gv = g.value[:n_real] if use_g else np.zeros(n_real)
        Gn = np.diag(np.r_[gv, np.zeros(n - n_real)])
        L = Mh @ Dn @ M + 1j * (Gn @ M - Mh @ Gn) - beta * beta * Dn
        return bool(np.max(np.linalg.eigvalsh(0.5 * (L + L.conj().T))) < 0)

    def feasible(beta):
        beta2.value = beta * beta
        return ((n_real > 0 and holds(with_g, beta, True))
                or holds(without_g, beta, False))

    smax = max(np.linalg.norm(M, 2), 1e-12)
    hi = smax * 1.01  # D = I, G = 0 gives sigma_max
    if not feasible(hi):
        hi = min(hi * 2, beta_max)
    lo = 0.0
    while hi - lo > tol * hi and hi > 1e-6 * smax:  # (a real block can make mu 0)
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return float(hi)


def mixed_mu_curve(M_omega: np.ndarray, n_real: int, n_complex: int,
                   full_shape: tuple[int, int] | None = None,
                   tol: float = 1e-3) -> np.ndarray:
    """:func:`mixed_mu_upper` at each frequency of ``M_omega`` (outputs x inputs x
    frequencies, as python-control's frequency response)."""
    return np.array([mixed_mu_upper(M_omega[:, :, i], n_real, n_complex, full_shape, tol)
                     for i in range(M_omega.shape[2])])


__all__ = ["mixed_mu_curve", "mixed_mu_upper"]
