"""Exact zero-order-hold discretisation.

For ``x' = A x + B u`` with ``u`` held over ``[t, t + dt)``::

    x(t + dt) = Ad x(t) + Bd u(t),   [[Ad, Bd], [0, I]] = expm([[A, B], [0, 0]] dt)

(Van Loan's block exponential).  This is exact for a staircase input, with no
truncation error and no stability limit on ``dt``, unlike Euler or Runge-Kutta.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

if TYPE_CHECKING:
    from .model import LinearModel


def zoh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(Ad, Bd)`` of the exact ZOH discretisation over ``dt`` [s]."""
    dt = float(dt)
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be a finite positive number of seconds, got {dt!r}")
    n, m = B.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n] = A
    blk[:n, n:] = B
    blk *= dt
    E = expm(blk)
    return E[:n, :n], E[:n, n:]


def discretize(model: LinearModel,
               dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """ZOH discretisation of a :class:`~suspension_env.physics.model.LinearModel`.

    Returns ``(Ad, Bd, C, D)`` for the step ``dt`` [s]; outputs are unchanged by sampling.
    """
    Ad, Bd = zoh(model.A, model.B, dt)
    return Ad, Bd, model.C, model.D


def simulate(model: LinearModel, u: ArrayLike, dt: float,
             x0: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Simulate a :class:`LinearModel` with inputs ``u`` (``(n_inputs, N)``) held over
    each step ``dt`` [s] (exact ZOH) from the state ``x0`` (default zero).  Returns
    ``(x, y)`` with ``x`` of shape ``(n_states, N + 1)`` and ``y`` ``(n_outputs, N)``
    evaluated at the sample instants.
    """
    u = np.asarray(u, dtype=float)
    if u.ndim != 2 or u.shape[0] != model.B.shape[1]:
        raise ValueError(f"u must have shape ({model.B.shape[1]}, N) for inputs "
                         f"{list(model.inputs)}, got {u.shape}")
    if not np.all(np.isfinite(u)):
        raise ValueError("u contains NaN or inf")
    Ad, Bd = zoh(model.A, model.B, dt)
    n, N = model.A.shape[0], u.shape[1]
    x = np.empty((n, N + 1))
    x[:, 0] = 0.0 if x0 is None else np.asarray(x0, dtype=float)
    Bu = Bd @ u
    for k in range(N):
        x[:, k + 1] = Ad @ x[:, k] + Bu[:, k]
    y = model.C @ x[:, :N] + model.D @ u
    return x, y
