"""Linear plant + actuator models from force and moment balance.

Every plant is a rigid body with generalised coordinates ``q_b`` (a subset of heave
``z`` [m], pitch [rad], roll [rad]) on ``n`` corners.  Corner ``i`` sits at the body
point ``zs_i = G[i] @ q_b`` with ``G[i] = [1, x_i, y_i]`` (``x_i = +lf`` front,
``-lr`` rear; ``y_i = +t`` left, ``-t`` right).  With the wheel heights ``zu`` the strut
deflection is ``D = G q_b - zu = S q`` with ``S = [G, -I]`` and ``q = [q_b, zu]``.

Force on the body point (up positive) from corner ``i``::

    f_i = -(Ks D)_i - c_i D_i' - b_i D_i'' + Fa_i

(``Ks = diag(k) + anti-roll-bar coupling``, ``b_i`` the actuator inertance, ``Fa_i`` the
actuator force).  The wheel receives ``-f_i`` plus the tyre force
``kt_i (zr_i - zu_i) + ct_i (zr_i' - zu_i')``.  Virtual work gives the generalised
forces ``S^T f``, so with body loads ``w = [Fs, T_pitch, T_roll]`` (present DOFs only)::

    (Mq + S^T diag(b) S) q'' + (S^T Cs S + Ct) q' + (S^T Ks S + Kt) q
        = S^T Fa + Bzr zr + Bzrd zr' + Bw w

``Mq = diag(body inertias, mu)``, ``Kt = diag(0, kt)``, ``Ct = diag(0, ct)``,
``Bzr = [0; diag(kt)]``, ``Bzrd = [0; diag(ct)]``, ``Bw = [I; 0]``.

The road-velocity term is realised without differentiating the road: the velocity
state is shifted, ``p = q' - Gam zr`` with ``Gam = M^-1 Bzrd``.  Outputs that would need
``zr'`` directly (the acceleration of a wheel with tyre damping, its total tyre force)
are left out of the model rather than approximated.

Coordinates are deviations from the static equilibrium under gravity
(:func:`static_equilibrium` gives the absolute static deflections).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .actuators import Actuator
from .params import FullCarParams, HalfCarParams, QuarterCarParams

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
    kt: np.ndarray  #: tyre stiffness [N/m]
    ct: np.ndarray  #: tyre damping [N s/m]
    k_coupling: np.ndarray  #: (n, n) extra strut stiffness (anti-roll bars) [N/m]

    @property
    def n_corners(self) -> int:
        return len(self.mu)

    @property
    def n_body(self) -> int:
        return len(self.body_dofs)


def mechanics(params) -> Mechanics:
    """Mechanical description of a quarter, half or full car parameter object."""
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
        kc = np.zeros((4, 4))
        # anti-roll bar: force -/+ kv (D_l - D_r), roll stiffness k_arb = kv (2 t)^2
        for (il, ir), k_arb, t in (((0, 1), p.k_arb_f, p.tf), ((2, 3), p.k_arb_r, p.tr)):
            kv = k_arb / (2.0 * t) ** 2
            kc[np.ix_((il, ir), (il, ir))] += kv * np.array([[1.0, -1.0], [-1.0, 1.0]])
        two = np.ones(2)
        return Mechanics(("z", "pitch", "roll"), np.array([p.M, p.I_pitch, p.I_roll]), g,
                         np.r_[p.mu_f * two, p.mu_r * two], np.r_[p.k_f * two, p.k_r * two],
                         np.r_[p.c_f * two, p.c_r * two], np.r_[p.kt_f * two, p.kt_r * two],
                         np.r_[p.ct_f * two, p.ct_r * two], kc)
    if isinstance(params, Mechanics):
        return params
    raise ValueError("plant parameters must be QuarterCarParams, HalfCarParams, "
                     f"FullCarParams or Mechanics, got {type(params).__name__}")


def second_order_matrices(mech: Mechanics, inertance=None):
    """Return ``(M, C, K, S)`` of the second-order form (module docstring)."""
    n, nb = mech.n_corners, mech.n_body
    S = np.hstack([mech.geometry, -np.eye(n)])
    M = np.diag(np.r_[mech.body_inertia, mech.mu])
    if inertance is not None and np.any(inertance):
        M = M + S.T @ (np.asarray(inertance)[:, None] * S)
    Ks = np.diag(mech.k) + mech.k_coupling
    K = S.T @ Ks @ S
    K[nb:, nb:] += np.diag(mech.kt)
    C = S.T @ (mech.c[:, None] * S)
    C[nb:, nb:] += np.diag(mech.ct)
    return M, C, K, S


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

    def to_statespace(self):
        import control as ct
        return ct.ss(self.A, self.B, self.C, self.D, states=list(self.states),
                     inputs=list(self.inputs), outputs=list(self.outputs), name=self.name)

    def input_index(self, names) -> list[int]:
        return _indices(self.inputs, names, "input")

    def output_index(self, names) -> list[int]:
        return _indices(self.outputs, names, "output")

    def state_index(self, names) -> list[int]:
        return _indices(self.states, names, "state")

    def select(self, inputs=None, outputs=None) -> LinearModel:
        """Sub-model with the given input and output names (in that order)."""
        ii = self.input_index(inputs) if inputs is not None else list(range(len(self.inputs)))
        oi = (self.output_index(outputs) if outputs is not None
              else list(range(len(self.outputs))))
        return LinearModel(self.A, self.B[:, ii], self.C[oi], self.D[np.ix_(oi, ii)],
                           self.states, tuple(self.inputs[i] for i in ii),
                           tuple(self.outputs[i] for i in oi), self.name)

    def freqresp(self, omega) -> np.ndarray:
        """Complex frequency response ``(n_out, n_in, len(omega))`` at ``omega`` [rad/s]."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.A.shape[0]
        out = np.empty((self.C.shape[0], self.B.shape[1], omega.size), dtype=complex)
        for k, w in enumerate(omega):
            out[:, :, k] = self.C @ np.linalg.solve(1j * w * np.eye(n) - self.A, self.B) + self.D
        return out

    def dcgain(self) -> np.ndarray:
        return self.D - self.C @ np.linalg.solve(self.A, self.B)


def _indices(names_all, names, what):
    if isinstance(names, str):
        names = [names]
    lookup = {n: i for i, n in enumerate(names_all)}
    missing = [n for n in names if n not in lookup]
    if missing:
        raise ValueError(f"unknown {what} name(s) {missing}; available: {list(names_all)}")
    return [lookup[n] for n in names]


def build_linear_model(plant_params, actuator: Actuator, actuator_params=None,
                       name: str = "plant") -> LinearModel:
    """Plant plus one actuator per corner as a continuous-time :class:`LinearModel`.

    Inputs: ``u1..un`` (actuator commands in the actuator's unit), ``zr1..zrn`` (road
    height under each wheel [m]), body loads ``Fs`` [N], ``T_pitch``, ``T_roll`` [N m]
    for the DOFs present.  Outputs: see :data:`OUTPUT_DOC`.
    """
    if not isinstance(actuator, Actuator):
        raise ValueError(f"actuator must be an Actuator instance, got {actuator!r}")
    if actuator_params is None:
        actuator_params = actuator.default_params()
    actuator.check_params(actuator_params)
    mech = mechanics(plant_params)
    n, nb = mech.n_corners, mech.n_body
    nq = n + nb
    blocks = [actuator.linear_blocks(actuator_params, float(mech.k[i])) for i in range(n)]
    na_i = blocks[0].Aa.shape[0]
    na = na_i * n
    inertance = np.array([b.inertance for b in blocks])
    M, Cm, K, S = second_order_matrices(mech, inertance)
    Minv = np.linalg.inv(M)

    Aa = np.zeros((na, na))
    Ba = np.zeros((na, n))
    Ea = np.zeros((na, n))
    Ca = np.zeros((n, na))
    Da = np.zeros((n, n))
    for i, b in enumerate(blocks):
        sl = slice(i * na_i, (i + 1) * na_i)
        Aa[sl, sl] = b.Aa
        Ba[sl, i] = b.Ba[:, 0]
        Ea[sl, i] = b.Ea[:, 0]
        Ca[i, sl] = b.Ca[0]
        Da[i, i] = b.Da

    BF = S.T  # generalised force of the actuator forces
    Bzr = np.zeros((nq, n))
    Bzr[nb:] = np.diag(mech.kt)
    Bzrd = np.zeros((nq, n))
    Bzrd[nb:] = np.diag(mech.ct)
    Bw = np.zeros((nq, nb))
    Bw[:nb] = np.eye(nb)
    Gam = Minv @ Bzrd  # velocity shift per unit road height

    nx = 2 * nq + na
    ni = 2 * n + nb
    A = np.zeros((nx, nx))
    B = np.zeros((nx, ni))
    iq, ip, ia = slice(0, nq), slice(nq, 2 * nq), slice(2 * nq, nx)
    iu, izr, iw = slice(0, n), slice(n, 2 * n), slice(2 * n, ni)
    A[iq, ip] = np.eye(nq)
    A[ip, iq] = -Minv @ K
    A[ip, ip] = -Minv @ Cm
    A[ip, ia] = Minv @ BF @ Ca
    A[ia, ip] = Ea @ S
    A[ia, ia] = Aa
    B[iq, izr] = Gam
    B[ip, iu] = Minv @ BF @ Da
    B[ip, izr] = Minv @ (Bzr - Cm @ Gam)
    B[ip, iw] = Minv @ Bw
    B[ia, iu] = Ba
    B[ia, izr] = Ea @ S @ Gam

    qn = list(mech.body_dofs) + [f"zu{i + 1}" for i in range(n)]
    shifted = np.any(Gam != 0.0, axis=1)
    states = qn + [f"{s}_vel_shifted" if sh else f"{s}_vel" for s, sh in zip(qn, shifted)]
    states += [s.format(i=i + 1) for i, b in enumerate(blocks) for s in b.state_names]
    inputs = ([f"u{i + 1}" for i in range(n)] + [f"zr{i + 1}" for i in range(n)]
              + [LOAD_NAMES[d] for d in mech.body_dofs])

    Cr, Dr, names = [], [], []

    def add(name, c, d):
        names.append(name)
        Cr.append(c)
        Dr.append(d)

    Zx, Zi = np.zeros(nx), np.zeros(ni)
    Cq = np.hstack([np.eye(nq), np.zeros((nq, nq + na))])
    Cv = np.hstack([np.zeros((nq, nq)), np.eye(nq), np.zeros((nq, na))])
    Dv = np.zeros((nq, ni))
    Dv[:, izr] = Gam
    Cacc, Dacc = A[ip], B[ip]
    acc_ok = ~shifted  # q'' = p' + Gam zr': proper only where Gam row is zero
    G = mech.geometry
    for j, d in enumerate(mech.body_dofs):
        add(d, Cq[j], Zi)
    for j, d in enumerate(mech.body_dofs):
        add(f"{d}_vel", Cv[j], Dv[j])
    for j, d in enumerate(mech.body_dofs):
        if acc_ok[j]:
            add(f"{d}_acc", Cacc[j], Dacc[j])
    for i in range(n):
        add(f"zu{i + 1}", Cq[nb + i], Zi)
    for i in range(n):
        add(f"zu{i + 1}_vel", Cv[nb + i], Dv[nb + i])
    for i in range(n):
        if acc_ok[nb + i]:
            add(f"zu{i + 1}_acc", Cacc[nb + i], Dacc[nb + i])
    for i in range(n):  # body point above corner i
        add(f"zs{i + 1}", G[i] @ Cq[:nb], Zi)
    for i in range(n):
        add(f"zs{i + 1}_vel", G[i] @ Cv[:nb], G[i] @ Dv[:nb])
    for i in range(n):
        if np.all(acc_ok[:nb][G[i] != 0.0]):
            add(f"zs{i + 1}_acc", G[i] @ Cacc[:nb], G[i] @ Dacc[:nb])
    for i in range(n):
        add(f"defl{i + 1}", S[i] @ Cq, Zi)
    for i in range(n):
        add(f"defl{i + 1}_vel", S[i] @ Cv, S[i] @ Dv)
    for i in range(n):
        d = Zi.copy()
        d[n + i] = -1.0
        add(f"tire{i + 1}", Cq[nb + i], d)
    for i in range(n):
        if mech.ct[i] == 0.0:
            d = Zi.copy()
            d[n + i] = mech.kt[i]
            add(f"tire_force{i + 1}", -mech.kt[i] * Cq[nb + i], d)
    for i in range(n):
        c = Zx.copy()
        c[ia] = Ca[i]
        d = Zi.copy()
        d[iu] = Da[i]
        add(f"Fa{i + 1}", c, d)
    for k in range(na):
        c = Zx.copy()
        c[2 * nq + k] = 1.0
        add(states[2 * nq + k], c, Zi)
    return LinearModel(A, B, np.array(Cr), np.array(Dr), tuple(states), tuple(inputs),
                       tuple(names), name)


OUTPUT_DOC = {
    "z, pitch, roll": "body heave [m], pitch [rad, nose-up], roll [rad, left up]",
    "<dof>_vel, <dof>_acc": "their rates [m/s, rad/s] and accelerations [m/s^2, rad/s^2]",
    "zu<i>, zu<i>_vel, zu<i>_acc": "wheel height, velocity, acceleration (acc only "
                                   "where the tyre is undamped)",
    "zs<i>, zs<i>_vel, zs<i>_acc": "body point above corner i",
    "defl<i>, defl<i>_vel": "strut deflection body - wheel [m] (+ = extension), its rate",
    "tire<i>": "tyre deflection wheel - road [m]",
    "tire_force<i>": "dynamic tyre load kt (zr - zu) [N] (only where ct = 0)",
    "Fa<i>": "actuator force pushing body and wheel apart [N] (linear model)",
    "<actuator state><i>": "F (MR lag force) [N], i (motor current) [A], e, e_vel "
                           "(Sharp extension) [m, m/s]",
}


def static_equilibrium(plant_params, g: float = G_ACC) -> dict[str, np.ndarray]:
    """Static deflections under gravity, from ``K q = f_gravity``.

    Returns body displacement ``q_body`` and wheel displacements ``zu`` from the
    unloaded (spring free-length) configuration, strut deflections ``defl`` (negative =
    compressed), tyre deflections ``tire`` and the static tyre loads ``tire_load`` [N].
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
