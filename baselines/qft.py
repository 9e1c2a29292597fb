"""Seed 000's QFT controller for the MR half car: a dynamic decoupler at the plant input
and two SISO QFT controllers on ``y = [z, pitch]``.

Jeyasenthil, Yoon, Choi, Kim (IJRNC 2021), Sections 3-4: the plant ``P(s)`` maps the
desired damper forces ``u = [u1, u2]`` (front, rear) to ``y = [z, pitch]`` (output
matrix (A4): the body's heave and pitch); the decoupler ``De`` (Eq. 9, the polynomials
of Eq. 19-20 for the nominal plant) sits at the plant input and the diagonal controller
``G = diag(g11, g22)`` (Eq. 25-26, Table 2's ``(b, c)`` notation
``s^2/c^2 + 2 b s/c + 1``) acts on the regulation error ``e = -y``::

    u = De(s) G(s) (-y)

Through the MR dampers the env makes ``u`` semi-active.  The paper's pitch and force
signs agree with this project's (its (A1) pitch row has ``+b1/I F1``: a front force
pitches the nose up, the project's convention).  The loop with the printed polynomials
is stable at the nominal plant and at the 8 corners of seed 000's box (tested).

``decoupler="printed"`` uses Eq. (19)-(20) as printed; ``"recomputed"`` the exact ratios
``-p12/p11`` and ``-p21/p22`` of the nominal plant (:func:`recomputed_decoupler`).  Both
are of order 6 (the transfer functions of one row share their poles, and one zero,
``s = -1/tau``, the other damper's lag, cancels), with coefficients of the same size, but
the printed ones do not follow from the model exactly: their DC gains are -0.709 and
1.221 where the model gives -0.857 and 0.833, so that the RGA of ``P0 De`` at DC is
``[[1.018, -0.018], ...]`` with the printed decoupler and exactly the identity of
Eq. (21) with the recomputed one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import control as ct
import numpy as np

from .base import LinearPolicy

if TYPE_CHECKING:
    import gymnasium as gym

#: Eq. (19): -p120(s)/p110(s), numerator and denominator (highest power first)
D12_PRINTED = ([-1.0, -79.8, -1.142e4, -4.025e5, -2.606e7, -9.265e7, -1.166e9],
               [1.0, 74.74, 1.149e4, 3.982e5, 2.679e7, 1.049e8, 1.645e9])
#: Eq. (20): -p210(s)/p220(s)
D21_PRINTED = ([0.8667, 112.1, 1.282e4, 6.099e5, 2.68e7, 7.77e7, 1.218e9],
               [1.0, 123.9, 1.48e4, 6.93e5, 3.112e7, 7.92e7, 9.975e8])
#: Eq. (25)-(26) / Table 2 (proposed method): gain, (b, c) of the numerator and of the
#: denominator quadratic, over an integrator
G11_PRINTED = (19537.0, (0.85, 2.0), (0.85, 60.0))
G22_PRINTED = (-16206.0, (0.5, 2.5), (0.95, 50.0))
#: Table 2, the sequential-QFT controllers ``Sg11``, ``Sg22`` (seed 000's reference 28),
#: designed on the coupled plant without a decoupler.  Their gains are printed
#: "130.081" and "-104.876.4", with the same thousands separator that prints Eq. (25)'s
#: 19,537 as "19.537" in the same table: read as 130,081 and -104,876.4 (with these the
#: loop is stable at all 8 corners; tested)
SG11_PRINTED = (130081.0, (0.65, 3.84), (0.55, 90.0))
SG22_PRINTED = (-104876.4, (0.95, 4.454), (0.47, 90.0))


def quadratic(b: float, c: float) -> list[float]:
    """Table 2's ``(b, c)``: ``s^2/c^2 + 2 b s/c + 1``."""
    return [1.0 / c**2, 2.0 * b / c, 1.0]


def qft_controller(gain_num_den: tuple[float, tuple[float, float], tuple[float, float]],
                   ) -> ct.TransferFunction:
    """``k (b1, c1) / (s (b2, c2))`` as a ``control.TransferFunction``."""
    k, num, den = gain_num_den
    return ct.tf(k * np.array(quadratic(*num)), np.polymul(quadratic(*den), [1.0, 0.0]))


def decoupled_controller(g11: ct.TransferFunction, g22: ct.TransferFunction,
                         d12: ct.TransferFunction, d21: ct.TransferFunction,
                         name: str = "qft") -> ct.StateSpace:
    """``u = De G (-y)`` as a ``control.StateSpace`` with inputs ``z``, ``pitch`` and
    outputs ``u1``, ``u2`` (``De = [[1, d12], [d21, 1]]``, ``G = diag(g11, g22)``)."""
    blocks = [
        ct.ss(g11, inputs="e1", outputs="v1", name="g11"),
        ct.ss(g22, inputs="e2", outputs="v2", name="g22"),
        ct.ss(d12, inputs="v2", outputs="w12", name="d12"),
        ct.ss(d21, inputs="v1", outputs="w21", name="d21"),
        ct.summing_junction(inputs=["v1", "w12"], output="u1", name="sum1"),
        ct.summing_junction(inputs=["w21", "v2"], output="u2", name="sum2"),
        ct.summing_junction(inputs=["-z"], output="e1", name="err1"),
        ct.summing_junction(inputs=["-pitch"], output="e2", name="err2"),
    ]
    sys_ = ct.interconnect(blocks, inputs=["z", "pitch"], outputs=["u1", "u2"],
                           check_unused=False, name=name)
    return ct.ss(sys_.A, sys_.B, sys_.C, sys_.D, inputs=["z", "pitch"],
                 outputs=["u1", "u2"], name=name)


def _ratio_of_zeros(num_sys, den_sys):
    """``-num/den`` of two SISO paths of one plant row (same poles): the ratio of their
    zero polynomials, common zeros cancelled, scaled to the exact DC gain."""
    zn, zd = list(ct.zeros(num_sys)), list(ct.zeros(den_sys))
    for z in list(zn):
        j = int(np.argmin([abs(z - w) for w in zd])) if zd else -1
        if j >= 0 and abs(zd[j] - z) < 1e-6 * max(1.0, abs(z)):
            zn.remove(z)
            zd.pop(j)
    num, den = np.real(np.poly(zn)), np.real(np.poly(zd))
    k = -ct.dcgain(num_sys) / ct.dcgain(den_sys) * den[-1] / num[-1]
    return ct.tf(k * num, den)


def recomputed_decoupler(model: ct.StateSpace) -> tuple[ct.TransferFunction, ct.TransferFunction]:
    """``(d12, d21) = (-p12/p11, -p21/p22)`` of ``model`` (a ``control.StateSpace``
    with outputs ``z``, ``pitch`` and inputs ``u1``, ``u2``): Eq. (9) from the model."""
    o, i = list(model.output_labels), list(model.input_labels)

    def p(out, inp):
        return model[o.index(out), i.index(inp)]
    return (_ratio_of_zeros(p("z", "u2"), p("z", "u1")),
            _ratio_of_zeros(p("pitch", "u1"), p("pitch", "u2")))


class QFT(LinearPolicy):
    """Seed 000's QFT controller on ``HalfCarMR-v0`` (Sections 3-4): the dynamic
    decoupler ``De`` (Eq. 19-20 as printed, or recomputed from the model) and the SISO
    controllers g11, g22 (Eq. 25-26) on ``-[z, pitch]``, through the MR dampers.

    It reads the body's heave ``z`` and pitch, which a production car estimates rather
    than measures.
    """

    name = "qft"
    description = ("seed 000's QFT controller: dynamic decoupler (Eq. 19-20) and g11, g22 "
                   "(Eq. 25-26) on the body's heave and pitch (reads z and pitch, which a "
                   "production car estimates rather than measures), through the MR dampers")
    DECOUPLERS = ("printed", "recomputed")

    def __init__(self, env: gym.Env, decoupler: str = "printed"):
        uw = env.unwrapped
        if uw.env_id != "HalfCarMR-v0":
            raise ValueError(f"qft is seed 000's half-car design, not one for {uw.env_id}")
        if decoupler not in self.DECOUPLERS:
            raise ValueError(f"decoupler must be one of {self.DECOUPLERS}, got {decoupler!r}")
        self.decoupler = decoupler
        d12, d21 = ((ct.tf(*D12_PRINTED), ct.tf(*D21_PRINTED)) if decoupler == "printed"
                    else recomputed_decoupler(uw.linear_model()))
        self.d12, self.d21 = d12, d21
        ctrl = decoupled_controller(qft_controller(G11_PRINTED), qft_controller(G22_PRINTED),
                                    d12, d21)
        super().__init__(env, ctrl)


class QFTActive(QFT):
    """Seed 000's QFT controller (as :class:`QFT`, reading ``z`` and pitch) on an active
    force actuator: ``HalfCarMR-v0`` made with ``semi_active=False`` (the damper's lag and
    force bound, no dissipativity constraint), the comparison for the semi-active one."""

    name = "qft_active"
    description = ("seed 000's QFT controller on an active force actuator: the MR env with "
                   "semi_active=False (the damper's lag and force bound, no dissipativity "
                   "constraint), for comparison with the semi-active qft")

    def __init__(self, env: gym.Env, decoupler: str = "printed"):
        if env.unwrapped.is_semi_active:
            raise ValueError("qft_active runs on an active actuator: make the env with "
                             "semi_active=False (baselines.env_kwargs('qft_active', ...))")
        super().__init__(env, decoupler)


class QFTSequential(LinearPolicy):
    """The sequential-QFT controllers Sg11, Sg22 of seed 000's Table 2 on ``-[z, pitch]``,
    without a decoupler, through the MR dampers of ``HalfCarMR-v0``; it reads ``z`` and
    pitch."""

    name = "qft_sequential"
    description = ("the sequential-QFT controllers of seed 000's Table 2 (Sg11, Sg22) on "
                   "[z, pitch], no decoupler, through the MR dampers")

    def __init__(self, env: gym.Env):
        if env.unwrapped.env_id != "HalfCarMR-v0":
            raise ValueError(f"qft_sequential is seed 000's half-car design, not one for "
                             f"{env.unwrapped.env_id}")
        zero = ct.tf([0.0], [1.0])
        super().__init__(env, decoupled_controller(qft_controller(SG11_PRINTED),
                                                   qft_controller(SG22_PRINTED), zero, zero,
                                                   name="qft_sequential"))
