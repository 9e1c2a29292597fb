"""The passive car and the semi-active (skyhook) family.

Sign convention (``docs/conventions.md``): a force ``F`` on the body is positive up and
pushes body and wheel apart; the strut extension rate is ``v_i = zs_i' - zu_i'``
(``defl<i>_vel``).  A damper can deliver ``F`` only when ``F v <= 0``; the MR envs
enforce that (and the force bound) on the force a law asks for, so each law below
computes the force it wants and the env makes it semi-active.  ``zu_i' = zs_i' - v_i``.

=============  ===========================================================================
name           desired force at corner ``i``
=============  ===========================================================================
``passive``    0: the MR damper at its passive (field-off) setting, the Sharp actuator
               idle, the motor unpowered
``skyhook``    ``-c_sky zs_i'`` (Karnopp, Crosby, Harwood 1974); ``law="eq27"`` (default)
               passes it only while the strut extends, ``v_i > 0``, as seed 000 writes
               its comparison controller (Section 5, Eq. 27, with ``C_sky = 9000 N s/m``);
               ``law="karnopp"`` passes it whenever a damper can deliver it
               (``zs_i' v_i >= 0``, the classical on-off skyhook)
``groundhook`` ``+c_gnd zu_i'`` (on the wheel ``-c_gnd zu_i'``: the wheel hooked to the
               ground; Valasek et al. 1997)
``hybrid``     ``-(alpha c_sky zs_i' - (1 - alpha) c_gnd zu_i')`` (Ahmadian, Song,
               Southward 2004: skyhook and groundhook blended by ``alpha``)
``add``        ``-c_max v_i`` if ``zs_i'' v_i > 0`` else ``-c_min v_i`` (acceleration
               driven damper, Savaresi et al. 2005)
``sh_add``     ``-c_max v_i`` if ``(zs_i''^2 - alpha^2 zs_i'^2 <= 0`` and
               ``zs_i' v_i > 0)`` or ``(zs_i''^2 - alpha^2 zs_i'^2 > 0`` and
               ``zs_i'' v_i > 0)``, else ``-c_min v_i`` (mixed SH-ADD, Savaresi and
               Spelta 2007; ``alpha`` [rad/s] the crossover frequency)
=============  ===========================================================================
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from .base import Policy

if TYPE_CHECKING:
    import gymnasium as gym

#: seed 000's skyhook gain (Section 5, below Eq. 27) [N s/m]
C_SKY_SEED000 = 9000.0
#: default skyhook gains per env id [N s/m]: of the gains searched, the one with the
#: lowest Wk-weighted r.m.s. heave acceleration on ISO class C at 20 m/s, nominal plant,
#: law "eq27", 3 seeds, when they were chosen (``python -m reports.skyhook``; the table
#: is in docs/baselines.md: the optimum is flat, and on today's road streams each lies
#: within 0.4 % of the best gain; a test re-checks that each beats its half and its
#: double)
C_SKY_DEFAULT = {"QuarterCarMR-v0": 1500.0, "HalfCarMR-v0": 3000.0, "FullCarMR-v0": 4000.0}
C_GND_DEFAULT = 2000.0  #: groundhook gain [N s/m] (project choice)
C_MAX_DEFAULT = 3000.0  #: ADD / SH-ADD high damping [N s/m] (project choice)
ALPHA_SH_ADD = 2 * np.pi * 1.5  #: SH-ADD crossover [rad/s] (project choice, see docs)


def _corner(n, fmt):
    return [fmt.format(i=i + 1) for i in range(n)]


class Passive(Policy):
    """The passive car: a zero command on every actuator (the MR damper at its field-off
    setting, the Sharp actuator idle, the motor unpowered); it observes nothing."""

    name = "passive"
    description = "zero command: the passive car (MR field off, Sharp idle, motor unpowered)"

    def __init__(self, env: gym.Env):
        super().__init__(env, [])

    def command(self, signals: np.ndarray, state: object | None,
                ) -> tuple[np.ndarray, None]:
        """Zero commands ``(N, n)`` for any ``N`` rows of signals (there are none to
        read)."""
        return np.zeros((signals.shape[0], self.n_actuators)), None


class _SemiActive(Policy):
    """A law on the corner signals ``zs_i'``, ``v_i`` (and ``zs_i''``)."""

    uses_acceleration = False

    def __init__(self, env: gym.Env):
        uw = env.unwrapped
        if not uw.is_semi_active:
            raise ValueError(f"{self.name!r} is a semi-active law for the MR envs, not "
                             f"{uw.env_id}")
        n = uw.n_actuators
        sig = _corner(n, "zs{i}_vel") + _corner(n, "defl{i}_vel")
        if self.uses_acceleration:
            sig += _corner(n, "zs{i}_acc")
        super().__init__(env, sig)

    def command(self, signals: np.ndarray, state: object | None,
                ) -> tuple[np.ndarray, None]:
        """The law's desired damper forces [N] ``(N, n)`` from the corner signals
        ``(N, len(signals))``."""
        n = self.n_actuators
        zs_vel, v = signals[:, :n], signals[:, n:2 * n]
        acc = signals[:, 2 * n:] if self.uses_acceleration else None
        return self.force(zs_vel, v, acc), None

    def force(self, zs_vel: np.ndarray, v: np.ndarray, zs_acc: np.ndarray | None,
              ) -> np.ndarray:
        """Desired damper forces [N] ``(N, n)`` from the corners' body velocities
        ``zs_vel`` and strut extension rates ``v`` [m/s] and, for a law that uses them,
        body accelerations ``zs_acc`` [m/s^2] (else ``None``)."""
        raise NotImplementedError


class Skyhook(_SemiActive):
    """Skyhook on the MR cars (Karnopp, Crosby, Harwood 1974): the damper force
    ``-c_sky zs_i'`` at each corner, gated as seed 000's Eq. (27) (``law="eq27"``) or as
    the classical on-off skyhook (``law="karnopp"``); it observes the corners' body
    velocities ``zs<i>_vel`` and strut extension rates ``defl<i>_vel``."""

    name = "skyhook"
    description = "skyhook damper -c_sky zs' (seed 000 Eq. 27 gate by default)"
    LAWS = ("eq27", "karnopp")

    def __init__(self, env: gym.Env, c_sky: float | None = None, law: str = "eq27"):
        super().__init__(env)
        if law not in self.LAWS:
            raise ValueError(f"skyhook law must be one of {self.LAWS}, got {law!r}")
        self.law = law
        self.c_sky = _gain("c_sky", C_SKY_DEFAULT[self.env_id] if c_sky is None else c_sky)

    def force(self, zs_vel: np.ndarray, v: np.ndarray, zs_acc: np.ndarray | None,
              ) -> np.ndarray:
        """Skyhook force ``-c_sky zs'`` [N] ``(N, n)``, passed while the strut extends
        (``law="eq27"``) or while a damper can deliver it (``"karnopp"``), else 0."""
        f = -self.c_sky * zs_vel
        if self.law == "eq27":  # seed 000 Eq. (27): only while the strut extends
            return np.where(v > 0.0, f, 0.0)
        return np.where(zs_vel * v >= 0.0, f, 0.0)


class Groundhook(_SemiActive):
    """Groundhook on the MR cars (Valasek et al. 1997): the wheel hooked to the ground,
    ``+c_gnd zu_i'`` at each corner; it observes ``zs<i>_vel`` and ``defl<i>_vel``."""

    name = "groundhook"
    description = "groundhook damper: the wheel hooked to the ground, +c_gnd zu'"

    def __init__(self, env: gym.Env, c_gnd: float = C_GND_DEFAULT):
        super().__init__(env)
        self.c_gnd = _gain("c_gnd", c_gnd)

    def force(self, zs_vel: np.ndarray, v: np.ndarray, zs_acc: np.ndarray | None,
              ) -> np.ndarray:
        """Groundhook force ``+c_gnd zu'`` [N] ``(N, n)`` (``zu' = zs' - v``) where a damper
        can deliver it, else 0."""
        zu_vel = zs_vel - v
        f = self.c_gnd * zu_vel
        return np.where(f * v <= 0.0, f, 0.0)


class Hybrid(_SemiActive):
    """Skyhook-groundhook hybrid on the MR cars (Ahmadian, Song, Southward 2004), the two
    blended by ``alpha``; it observes ``zs<i>_vel`` and ``defl<i>_vel``."""

    name = "hybrid"
    description = "skyhook-groundhook hybrid, blended by alpha"

    def __init__(self, env: gym.Env, c_sky: float | None = None,
                 c_gnd: float = C_GND_DEFAULT, alpha: float = 0.5):
        super().__init__(env)
        self.c_sky = _gain("c_sky", C_SKY_DEFAULT[self.env_id] if c_sky is None else c_sky)
        self.c_gnd = _gain("c_gnd", c_gnd)
        alpha = float(alpha)
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"hybrid alpha must be in [0, 1], got {alpha!r}")
        self.alpha = alpha

    def force(self, zs_vel: np.ndarray, v: np.ndarray, zs_acc: np.ndarray | None,
              ) -> np.ndarray:
        """Hybrid force ``-(alpha c_sky zs' - (1 - alpha) c_gnd zu')`` [N] ``(N, n)`` where a
        damper can deliver it, else 0."""
        zu_vel = zs_vel - v
        f = -(self.alpha * self.c_sky * zs_vel - (1.0 - self.alpha) * self.c_gnd * zu_vel)
        return np.where(f * v <= 0.0, f, 0.0)


class ADD(_SemiActive):
    """Acceleration-driven damper on the MR cars (Savaresi et al. 2005): ``c_max`` where
    ``zs_i'' v_i > 0``, else ``c_min``; it observes ``zs<i>_vel``, ``defl<i>_vel`` and the
    corners' body accelerations ``zs<i>_acc``."""

    name = "add"
    description = "acceleration-driven damper: c_max where zs'' v > 0, else c_min"
    uses_acceleration = True

    def __init__(self, env: gym.Env, c_max: float = C_MAX_DEFAULT, c_min: float = 0.0):
        super().__init__(env)
        self.c_max, self.c_min = _gain("c_max", c_max), _gain("c_min", c_min, zero=True)

    def force(self, zs_vel: np.ndarray, v: np.ndarray, zs_acc: np.ndarray | None,
              ) -> np.ndarray:
        """ADD force ``-c v`` [N] ``(N, n)``: ``c = c_max`` where ``zs'' v > 0``, else
        ``c_min``."""
        c = np.where(zs_acc * v > 0.0, self.c_max, self.c_min)
        return -c * v


class SHADD(_SemiActive):
    """Mixed skyhook-ADD on the MR cars (Savaresi and Spelta 2007): ADD above the
    crossover frequency ``alpha`` [rad/s], skyhook below it; it observes ``zs<i>_vel``,
    ``defl<i>_vel`` and ``zs<i>_acc``."""

    name = "sh_add"
    description = "mixed skyhook-ADD (Savaresi and Spelta 2007)"
    uses_acceleration = True

    def __init__(self, env: gym.Env, c_max: float = C_MAX_DEFAULT, c_min: float = 0.0,
                 alpha: float = ALPHA_SH_ADD):
        super().__init__(env)
        self.c_max, self.c_min = _gain("c_max", c_max), _gain("c_min", c_min, zero=True)
        self.alpha = _gain("alpha", alpha)

    def force(self, zs_vel: np.ndarray, v: np.ndarray, zs_acc: np.ndarray | None,
              ) -> np.ndarray:
        """SH-ADD force ``-c v`` [N] ``(N, n)``: ``c = c_max`` where ``zs'' v > 0`` (if
        ``zs''^2 > alpha^2 zs'^2``) or ``zs' v > 0`` (otherwise), else ``c_min``."""
        add_region = zs_acc**2 - self.alpha**2 * zs_vel**2 > 0.0
        high = np.where(add_region, zs_acc * v > 0.0, zs_vel * v > 0.0)
        return -np.where(high, self.c_max, self.c_min) * v


def _gain(name, value, zero=False) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0 or (v == 0 and not zero):
        raise ValueError(f"{name} must be finite and {'>= 0' if zero else '> 0'}, got "
                         f"{value!r}")
    return v


def skyhook_gain_search(env_id: str,
                        gains: Iterable[float] = (500.0, 1000.0, 1500.0, 2000.0, 2500.0,
                                                  3000.0, 4000.0, 6000.0, 9000.0),
                        seeds: int = 3, law: str = "eq27") -> dict[float, float]:
    """Wk-weighted r.m.s. heave acceleration ``a_w`` [m/s^2] of skyhook for each gain (and
    0: passive) on ISO class C at 20 m/s, nominal plant, ``seeds`` 10 s episodes: the
    search behind :data:`C_SKY_DEFAULT`."""
    import gymnasium as gym

    env = gym.make(env_id, road="iso:C", speed=20.0, randomize=False)
    out = {}
    for c in (0.0, *gains):
        policy = Passive(env) if c == 0.0 else Skyhook(env, c_sky=c, law=law)
        aw = []
        for s in range(seeds):
            obs, _ = env.reset(seed=s)
            done = False
            while not done:
                action, _ = policy.predict(obs)
                obs, _, term, trunc, info = env.step(action)
                done = term or trunc
            aw.append(info["episode_metrics"]["a_w"])
        out[c] = float(np.mean(aw))
    return out
