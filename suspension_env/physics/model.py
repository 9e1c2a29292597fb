"""Linear plant + actuator models from force and moment balance.

Every plant is a rigid body with generalised coordinates ``q_b`` (a subset of heave
``z`` [m], pitch [rad], roll [rad]) on ``n`` corners.  Corner ``i`` sits at the body
point ``zs_i = G[i] @ q_b`` with ``G[i] = [1, x_i, y_i]`` (``x_i = +lf`` front,
``-lr`` rear; ``y_i = +t`` left, ``-t`` right).  With the wheel heights ``zu`` the strut
deflection is ``D = G q_b - zu = S q`` with ``S = [G, -I]`` and ``q = [q_b, zu]``.

Force on the body point (up positive) from corner ``i``::

    f_i = -(Ks D)_i - c_i D_i' - b_i D_i'' + Fa_i

(``Ks = diag(k) + anti-roll-bar coupling``, ``b_i`` the actuator inertance, ``Fa_i`` the
actuator force).  The wheel receives ``-f_i`` plus the tire force
``kt_i (zr_i - zu_i) + ct_i (zr_i' - zu_i')``.  Virtual work gives the generalised
forces ``S^T f``, so with body loads ``w = [Fs, T_pitch, T_roll]`` (present DOFs only)::

    (Mq + S^T diag(b) S) q'' + (S^T Cs S + Ct) q' + (S^T Ks S + Kt) q
        = S^T Fa + Bzr zr + Bzrd zr' + Bw w

``Mq = diag(body inertias, mu)``, ``Kt = diag(0, kt)``, ``Ct = diag(0, ct)``,
``Bzr = [0; diag(kt)]``, ``Bzrd = [0; diag(ct)]``, ``Bw = [I; 0]``.

The road-velocity term is realised without differentiating the road: the velocity
state is shifted, ``p = q' - Gam zr`` with ``Gam = M^-1 Bzrd``.  Outputs that would need
``zr'`` directly (the acceleration of a wheel with tire damping, its total tire force)
are left out of the model rather than approximated.

Coordinates are deviations from the static equilibrium under gravity
(:func:`static_equilibrium` gives the absolute static deflections).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ._linalg import eye as _eye
from .actuators import Actuator
from .params import FullCarParams, HalfCarParams, PlantParams, QuarterCarParams, _Params

if TYPE_CHECKING:
    import control

G_ACC = 9.80665  #: standard gravity [m/s^2]


LOAD_NAMES = {"z": "Fs", "pitch": "T_pitch", "roll": "T_roll"}


@dataclass(frozen=True, eq=False)
class Mechanics:
    """Mechanical description of a plant (see the module docstring for the symbols)."""

    body_dofs: tuple[str, ...]  #: subset of ("z", "pitch", "roll"), in that order
    body_inertia: np.ndarray  #: mass [kg] / inertias [kg m^2] of the body DOFs
    geometry: np.ndarray  #: G, (n, nb): body point of corner i is G[i] @ q_b
    mu: np.ndarray  #: unsprung masses [kg]
    k: np.ndarray  #: strut stiffness [N/m]
    c: np.ndarray  #: strut damping [N s/m]
    kt: np.ndarray  #: tire stiffness [N/m]
    ct: np.ndarray  #: tire damping [N s/m]
    k_coupling: np.ndarray  #: (n, n) extra strut stiffness (anti-roll bars) [N/m]

    @property
    def n_corners(self) -> int:
        """Number of corners (wheels) ``n``."""
        return len(self.mu)

    @property
    def n_body(self) -> int:
        """Number of body DOFs ``nb`` (``len(body_dofs)``)."""
        return len(self.body_dofs)


def mechanics(params: PlantParams | Mechanics) -> Mechanics:
    """Mechanical description of a quarter, half or full car parameter object (a
    :class:`Mechanics` is returned as it is)."""
    if isinstance(params, QuarterCarParams):
        p = params
        return Mechanics(("z",), np.array([p.ms]), np.array([[1.0]]), np.array([p.mu]),
                         np.array([p.ks]), np.array([p.cs]), np.array([p.kt]),
                         np.array([p.ct]), np.zeros((1, 1)))
    if isinstance(params, HalfCarParams):
        p = params
        return Mechanics(("z", "pitch"), np.array([p.M, p.I]),
                         np.array([[1.0, p.lf], [1.0, -p.lr]]), np.array([p.mu_f, p.mu_r]),
                         np.array([p.k_f, p.k_r]), np.array([p.c_f, p.c_r]),
                         np.array([p.kt_f, p.kt_r]), np.array([p.ct_f, p.ct_r]),
                         np.zeros((2, 2)))
    if isinstance(params, FullCarParams):
        p = params
        g = np.array([[1.0, p.lf, p.tf], [1.0, p.lf, -p.tf],
                      [1.0, -p.lr, p.tr], [1.0, -p.lr, -p.tr]])
        # anti-roll bar: force -/+ kv (D_l - D_r), roll stiffness k_arb = kv (2 t)^2
        vf, vr = p.k_arb_f / (2.0 * p.tf) ** 2, p.k_arb_r / (2.0 * p.tr) ** 2
        kc = np.array([[vf, -vf, 0.0, 0.0], [-vf, vf, 0.0, 0.0],
                       [0.0, 0.0, vr, -vr], [0.0, 0.0, -vr, vr]])
        return Mechanics(("z", "pitch", "roll"), np.array([p.M, p.I_pitch, p.I_roll]), g,
                         np.array([p.mu_f, p.mu_f, p.mu_r, p.mu_r]),
                         np.array([p.k_f, p.k_f, p.k_r, p.k_r]),
                         np.array([p.c_f, p.c_f, p.c_r, p.c_r]),
                         np.array([p.kt_f, p.kt_f, p.kt_r, p.kt_r]),
                         np.array([p.ct_f, p.ct_f, p.ct_r, p.ct_r]), kc)
    if isinstance(params, Mechanics):
        return params
    raise ValueError("plant parameters must be QuarterCarParams, HalfCarParams, "
                     f"FullCarParams or Mechanics, got {type(params).__name__}")


def second_order_matrices(mech: Mechanics, inertance: np.ndarray | None = None
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(M, C, K, S)`` of the second-order form (module docstring), with the
    actuator inertances ``inertance`` [kg] per corner (``None``: none) in ``M``.

    Written block-wise (``S = [G, -I]``) rather than as ``S^T Ks S`` products: a parameter
    draw rebuilds these, and small numpy operations dominate its cost.
    """
    n, nb = mech.n_corners, mech.n_body
    nq = n + nb
    G = mech.geometry
    S = np.empty((n, nq))
    S[:, :nb] = G
    S[:, nb:] = -_eye(n)
    Ks = mech.k_coupling.copy()
    Ks.flat[::n + 1] += mech.k
    K = _sandwich(G, Ks, nb, nq)
    K.flat[nb * nq + nb::nq + 1] += mech.kt
    C = _sandwich(G, None, nb, nq, mech.c)
    C.flat[nb * nq + nb::nq + 1] += mech.ct
    if inertance is not None and inertance.any():
        M = _sandwich(G, None, nb, nq, np.asarray(inertance, dtype=float))
    else:
        M = np.zeros((nq, nq))
    M.flat[::nq + 1] += np.concatenate([mech.body_inertia, mech.mu])
    return M, C, K, S


def _sandwich(G, Ks, nb, nq, diag=None):
    """``S^T Ks S`` for ``S = [G, -I]`` (``Ks`` full, or ``diag(diag)``)."""
    out = np.empty((nq, nq))
    GtK = G.T @ Ks if diag is None else G.T * diag
    out[:nb, :nb] = GtK @ G
    out[:nb, nb:] = -GtK
    out[nb:, :nb] = -GtK.T
    if diag is None:
        out[nb:, nb:] = Ks
    else:
        out[nb:, nb:] = 0.0
        out[nb:, nb:].flat[::nq - nb + 1] = diag
    return out


@dataclass(frozen=True, eq=False)
class LinearModel:
    """Continuous-time ``x' = A x + B u``, ``y = C x + D u`` with named signals.

    ``to_statespace()`` gives the same model as a ``control.StateSpace``; the arrays are
    kept so that the simulator can discretise a new parameter draw without the
    python-control object overhead.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    name: str = "plant"

    def to_statespace(self) -> control.StateSpace:
        """The model as a ``control.StateSpace`` with the same state, input and output
        names."""
        import control as ct
        return ct.ss(self.A, self.B, self.C, self.D, states=list(self.states),
                     inputs=list(self.inputs), outputs=list(self.outputs), name=self.name)

    def input_index(self, names: str | Sequence[str]) -> list[int]:
        """Indices of the named inputs; an unknown name raises ``ValueError``."""
        return _indices(self.inputs, names, "input")

    def output_index(self, names: str | Sequence[str]) -> list[int]:
        """Indices of the named outputs; an unknown name raises ``ValueError``."""
        return _indices(self.outputs, names, "output")

    def state_index(self, names: str | Sequence[str]) -> list[int]:
        """Indices of the named states; an unknown name raises ``ValueError``."""
        return _indices(self.states, names, "state")

    def select(self, inputs: str | Sequence[str] | None = None,
               outputs: str | Sequence[str] | None = None) -> LinearModel:
        """Sub-model with the given input and output names (in that order; ``None``: all)."""
        ii = self.input_index(inputs) if inputs is not None else list(range(len(self.inputs)))
        oi = (self.output_index(outputs) if outputs is not None
              else list(range(len(self.outputs))))
        return LinearModel(self.A, self.B[:, ii], self.C[oi], self.D[np.ix_(oi, ii)],
                           self.states, tuple(self.inputs[i] for i in ii),
                           tuple(self.outputs[i] for i in oi), self.name)

    def freqresp(self, omega: ArrayLike) -> np.ndarray:
        """Complex frequency response ``(n_out, n_in, len(omega))`` at ``omega`` [rad/s]."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        return frequency_response(self.A, self.B, self.C, self.D, 1j * omega)

    def dcgain(self) -> np.ndarray:
        """Steady-state gain ``D - C A^-1 B``, shape ``(n_out, n_in)`` (``A`` must be
        invertible)."""
        return self.D - self.C @ np.linalg.solve(self.A, self.B)


def frequency_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                       s: ArrayLike) -> np.ndarray:
    """``C (s I - A)^-1 B + D`` at each complex ``s``, shape ``(n_out, n_in, len(s))``:
    ``s = j omega`` for a continuous model, ``s = e^(j theta)`` for a discrete one."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    n = A.shape[0]
    X = np.linalg.solve(s[:, None, None] * np.eye(n) - A,
                        np.broadcast_to(np.asarray(B, dtype=complex), (s.size, *B.shape)))
    return np.moveaxis(C @ X + D, 0, -1)


def _indices(names_all, names, what):
    if isinstance(names, str):
        names = [names]
    lookup = {n: i for i, n in enumerate(names_all)}
    missing = [n for n in names if n not in lookup]
    if missing:
        raise ValueError(f"unknown {what} name(s) {missing}; available: {list(names_all)}")
    return [lookup[n] for n in names]


def build_linear_model(plant_params: PlantParams | Mechanics, actuator: Actuator,
                       actuator_params: _Params | None = None,
                       name: str = "plant") -> LinearModel:
    """Plant plus one actuator per corner as a continuous-time :class:`LinearModel`.

    Inputs: ``u1..un`` (actuator commands in the actuator's unit), ``zr1..zrn`` (road
    height under each wheel [m]), body loads ``Fs`` [N], ``T_pitch``, ``T_roll`` [N m]
    for the DOFs present.  Outputs: see :data:`OUTPUT_DOC`.

    Every output is a fixed kinematic combination (``Wout``) of the rows of
    ``X = [q; q'; q''; xa; Fa; tire force]`` expressed in ``[x; u]``; ``Wout`` and the
    signal names depend only on the model's structure and geometry and are cached.

    Parameter draws usually change body mass and inertias and actuator time constants
    only.  With a diagonal mass matrix (no actuator inertance) the body inertias just
    scale the body rows of ``q''``, so the rest of the model is cached per value of the
    other parameters and a draw only rescales those rows (:class:`_MassScaledModel`);
    the result is the same to rounding as the full assembly, which the tests check.
    """
    if not isinstance(actuator, Actuator):
        raise ValueError(f"actuator must be an Actuator instance, got {actuator!r}")
    if actuator_params is None:
        actuator_params = actuator.default_params()
    actuator.check_params(actuator_params)
    mech = mechanics(plant_params)
    ab = actuator.stacked_blocks(actuator_params, mech.k)
    if ab.inertance.any():
        return _build_general(mech, ab, name)
    key = (mech.body_dofs, ab.state_names, mech.geometry.tobytes(), mech.mu.tobytes(),
           mech.k.tobytes(), mech.c.tobytes(), mech.kt.tobytes(), mech.ct.tobytes(),
           mech.k_coupling.tobytes(), ab.Ca.tobytes(), ab.Da.tobytes(), ab.Ea.tobytes())
    entry = _MASS_CACHE.get(key)
    if entry is None:
        entry = _MassScaledModel(_build_general(mech, ab, name, keep=True), mech)
        if len(_MASS_CACHE) >= 128:
            _MASS_CACHE.pop(next(iter(_MASS_CACHE)))
        _MASS_CACHE[key] = entry
    return entry.instantiate(mech.body_inertia, ab, name)


_MASS_CACHE: dict = {}


class _MassScaledModel:
    """A model with the body-inertia scaling of its ``q''`` rows factored out."""

    def __init__(self, built, mech: Mechanics):
        model, X, st = built
        nb, nq = mech.n_body, mech.n_body + mech.n_corners
        self.st, self.nb, self.nq = st, nb, nq
        AB = np.hstack([model.A, model.B])
        self.F_body = AB[nq:nq + nb] * mech.body_inertia[:, None]  # unscaled generalised force
        self.AB0 = AB
        self.AB0[nq:nq + nb] = 0.0
        na = st.nx - 2 * nq
        self.i_act = slice(2 * nq, st.nx)
        self.n = mech.n_corners
        # Y = Wout @ X, and of X only the body-acceleration rows change with the body
        # inertias (X holds q, q', q'' and actuator-output rows, none of them Aa or Ba)
        acc = slice(2 * nq, 2 * nq + nb)
        X0 = X.copy()
        X0[acc] = 0.0
        self.Wacc = st.Wout[:, acc].copy()
        self.Y0 = st.Wout @ X0
        self.na = na

    def instantiate(self, body_inertia, ab, name) -> LinearModel:
        nq, nb, st, n = self.nq, self.nb, self.st, self.n
        AB = self.AB0.copy()
        body = self.F_body / body_inertia[:, None]
        AB[nq:nq + nb] = body
        if self.na:
            AB[self.i_act, 2 * nq:st.nx] = ab.Aa
            AB[self.i_act, st.nx:st.nx + n] = ab.Ba
        Y = self.Y0 + self.Wacc @ body
        nx = st.nx
        return LinearModel(AB[:, :nx], AB[:, nx:], Y[:, :nx], Y[:, nx:], st.states, st.inputs,
                           st.outputs, name)


def _build_general(mech: Mechanics, ab, name: str, keep: bool = False):
    """Full assembly from the second-order matrices (any mass matrix)."""
    n, nb = mech.n_corners, mech.n_body
    nq = n + nb
    M, Cm, K, S = second_order_matrices(mech, ab.inertance)
    if ab.inertance.any():
        Minv = np.linalg.inv(M)
        lmul = Minv.__matmul__  # M^-1 @ X
    else:  # diagonal mass matrix: scale rows
        minv = 1.0 / M.flat[::nq + 1]
        Minv = None

        def lmul(X):
            return X * minv[:, None]
    # M^-1 Bzrd: velocity shift per unit road height (Bzrd = [0; diag(ct)])
    ar = np.arange(n)
    if Minv is not None:
        Gam = Minv[:, nb:] * mech.ct
    else:
        Gam = np.zeros((nq, n))
        Gam[nb + ar, ar] = minv[nb:] * mech.ct
    shifted = (Gam != 0.0).any(axis=1)
    st = _structure(mech.body_dofs, n, ab.state_names, tuple(shifted),
                    tuple(mech.ct == 0.0), mech.geometry.tobytes(), mech.geometry.shape)
    na = ab.Aa.shape[0]
    nx, ni = st.nx, st.ni
    i_zr = slice(nx + n, nx + 2 * n)

    # [A | B] row blocks: q' = p + Gam zr ; p' = M^-1 (...) ; xa' = Aa xa + Ba u + Ea D'
    AB = np.zeros((nx, nx + ni))
    AB[:nq, nq:2 * nq] = _eye(nq)
    AB[:nq, i_zr] = Gam
    MinvST = lmul(S.T)  # actuator forces through M^-1
    CmGam = Cm @ Gam
    if na:
        EaS = ab.Ea @ S
        AB[2 * nq:, nq:2 * nq] = EaS
        AB[2 * nq:, 2 * nq:nx] = ab.Aa
        AB[2 * nq:, nx:nx + n] = ab.Ba
        AB[2 * nq:, i_zr] = EaS @ Gam
    rows = AB[nq:2 * nq]
    rows[:, :nq] = lmul(-K)
    rows[:, nq:2 * nq] = lmul(-Cm)
    rows[:, 2 * nq:nx] = MinvST @ ab.Ca
    rows[:, nx:nx + n] = MinvST * ab.Da
    Bzr = -CmGam
    Bzr[nb + ar, ar] += mech.kt
    rows[:, i_zr] = lmul(Bzr)
    if Minv is not None:
        rows[:, nx + 2 * n:] = Minv[:, :nb]
    else:
        rows[np.arange(nb), nx + 2 * n + np.arange(nb)] = minv[:nb]

    # X = [q; q'; q''; xa; Fa; tire spring force; -zr] in terms of [x; u]
    X = np.zeros((st.nX, nx + ni))
    X[:nq, :nq] = _eye(nq)
    X[nq:3 * nq] = AB[:2 * nq]
    o = 3 * nq
    X[o:o + na, 2 * nq:nx] = _eye(na)
    o += na
    X[o:o + n, 2 * nq:nx] = ab.Ca
    X[o + ar, nx + ar] = ab.Da
    o += n
    X[o + ar, nb + ar] = -mech.kt
    X[o + ar, nx + n + ar] = mech.kt
    X[o + n + ar, nx + n + ar] = -1.0
    Y = st.Wout @ X
    model = LinearModel(AB[:, :nx], AB[:, nx:], Y[:, :nx], Y[:, nx:], st.states, st.inputs,
                        st.outputs, name)
    return (model, X, st) if keep else model


@dataclass(frozen=True, eq=False)
class _Structure:
    states: tuple
    inputs: tuple
    outputs: tuple
    act_names: tuple
    nx: int
    ni: int
    nX: int
    Wout: np.ndarray  #: (n_outputs, nX) kinematic map from the rows of X


@functools.lru_cache(maxsize=256)
def _structure(body_dofs, n, act_templates, shifted, ct_zero, geom_bytes, geom_shape):
    G = np.frombuffer(geom_bytes, dtype=float).reshape(geom_shape)
    nb = len(body_dofs)
    nq = nb + n
    na = len(act_templates)
    nx, ni = 2 * nq + na, 2 * n + nb
    qn = list(body_dofs) + [f"zu{i + 1}" for i in range(n)]
    states = qn + [f"{s}_vel_shifted" if sh else f"{s}_vel" for s, sh in zip(qn, shifted)]
    states += list(act_templates)
    inputs = ([f"u{i + 1}" for i in range(n)] + [f"zr{i + 1}" for i in range(n)]
              + [LOAD_NAMES[d] for d in body_dofs])
    # kinematic maps over q: body dofs, wheels, body points above the corners, struts
    E = np.eye(nq)
    S = np.hstack([G, -np.eye(n)])
    Gq = np.hstack([G, np.zeros((n, n))])
    nX = 3 * nq + na + 3 * n
    off = {"pos": 0, "vel": nq, "acc": 2 * nq, "act": 3 * nq, "fa": 3 * nq + na,
           "tf": 3 * nq + na + n, "tire_road": 3 * nq + na + 2 * n}
    acc_ok = [not s for s in shifted]
    names, rows = [], []

    def add(label, block, w):
        r = np.zeros(nX)
        r[off[block]:off[block] + w.size] = w
        names.append(label)
        rows.append(r)

    for kind, sfx in (("pos", ""), ("vel", "_vel"), ("acc", "_acc")):
        for j, d in enumerate(body_dofs):
            if kind != "acc" or acc_ok[j]:
                add(f"{d}{sfx}", kind, E[j])
    for kind, sfx in (("pos", ""), ("vel", "_vel"), ("acc", "_acc")):
        for i in range(n):
            if kind != "acc" or acc_ok[nb + i]:
                add(f"zu{i + 1}{sfx}", kind, E[nb + i])
    for kind, sfx in (("pos", ""), ("vel", "_vel"), ("acc", "_acc")):
        for i in range(n):
            if kind != "acc" or all(acc_ok[j] for j in range(nb) if G[i, j] != 0.0):
                add(f"zs{i + 1}{sfx}", kind, Gq[i])
    for kind, sfx in (("pos", ""), ("vel", "_vel")):
        for i in range(n):
            add(f"defl{i + 1}{sfx}", kind, S[i])
    for i in range(n):  # tire deflection zu - zr
        add(f"tire{i + 1}", "pos", E[nb + i])
        rows[-1][off["tire_road"] + i] = 1.0
    for i in range(n):
        if ct_zero[i]:
            add(f"tire_force{i + 1}", "tf", np.eye(n)[i])
    for i in range(n):
        add(f"Fa{i + 1}", "fa", np.eye(n)[i])
    for k in range(na):
        add(states[2 * nq + k], "act", np.eye(na)[k])
    return _Structure(tuple(states), tuple(inputs), tuple(names), act_templates, nx, ni, nX,
                      np.array(rows))


OUTPUT_DOC = {
    "z, pitch, roll": "body heave [m], pitch [rad, nose-up], roll [rad, left up]",
    "<dof>_vel, <dof>_acc": "their rates [m/s, rad/s] and accelerations [m/s^2, rad/s^2]",
    "zu<i>, zu<i>_vel, zu<i>_acc": "wheel height, velocity, acceleration (acc only "
                                   "where the tire is undamped)",
    "zs<i>, zs<i>_vel, zs<i>_acc": "body point above corner i",
    "defl<i>, defl<i>_vel": "strut deflection body - wheel [m] (+ = extension), its rate",
    "tire<i>": "tire deflection wheel - road [m]",
    "tire_force<i>": "dynamic tire load kt (zr - zu) [N] (only where ct = 0)",
    "Fa<i>": "actuator force pushing body and wheel apart [N] (linear model)",
    "<actuator state><i>": "F (MR lag force) [N], i (motor current) [A], e, e_vel "
                           "(Sharp extension) [m, m/s]",
}


def static_equilibrium(plant_params: PlantParams | Mechanics,
                       g: float = G_ACC) -> dict[str, np.ndarray]:
    """Static deflections under gravity ``g`` [m/s^2], from ``K q = f_gravity``.

    Returns body displacement ``q_body`` and wheel displacements ``zu`` from the
    unloaded (spring free-length) configuration, strut deflections ``defl`` (negative =
    compressed), tire deflections ``tire`` and the static tire loads ``tire_load`` [N].
    """
    mech = mechanics(plant_params)
    _, _, K, S = second_order_matrices(mech)
    nb = mech.n_body
    if mech.body_dofs[0] != "z":
        raise ValueError("static_equilibrium needs a body with a heave DOF, got "
                         f"{mech.body_dofs}")
    f = np.zeros(nb + mech.n_corners)
    f[0] = -mech.body_inertia[0] * g
    f[nb:] = -mech.mu * g
    q = np.linalg.solve(K, f)
    zu = q[nb:]
    return {"q_body": q[:nb], "zu": zu, "defl": S @ q, "tire": zu, "tire_load": -mech.kt * zu}
