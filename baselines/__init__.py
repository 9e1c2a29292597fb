"""The seed papers' controllers and the classical references as fixed policies.

``baselines.make(name, env, **options)`` returns a policy with Stable-Baselines3's
``predict(observation, state=None, episode_start=None, deterministic=True)`` and
``reset()`` (``baselines.base.Policy``), designed on the env's nominal
``linear_model()`` and reading only the env's observation, by name.
``baselines.available(env_id)`` lists the names that apply to an env and
``baselines.signals(name, env_id)`` the signals a baseline reads (an empty list means it
reads nothing) and ``baselines.env_kwargs(name, env_id)`` the keywords to make the env
with (its ``observation=``, ``semi_active=False`` for ``qft_active``, ``control_dt``
for ``hinf`` and ``mu``, ``preview`` for the preview baselines).
``baselines.is_privileged(name, env_id)`` says whether a baseline reads signals a
production car does not measure.  Details: docs/baselines.md.
"""

from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym

from suspension_env.envs import ENV_SPECS

from .base import LinearPolicy, Policy, rollout
from .lqr import LQG
from .mpc import MPC, PREVIEW, lqr_policy
from .qft import QFT, QFTActive, QFTSequential
from .robust import CONTROL_DT as ROBUST_CONTROL_DT
from .robust import HInf, Mu
from .semi_active import ADD, SHADD, Groundhook, Hybrid, Passive, Skyhook
from .smith_wang import SmithWang

#: name -> (policy class, which envs it applies to, the observation it is made with)
_REGISTRY = {
    "passive": (Passive, lambda spec: True, None),
    "skyhook": (Skyhook, lambda spec: spec.pset.actuator.kind == "mr", None),
    "groundhook": (Groundhook, lambda spec: spec.pset.actuator.kind == "mr", None),
    "hybrid": (Hybrid, lambda spec: spec.pset.actuator.kind == "mr", None),
    "add": (ADD, lambda spec: spec.pset.actuator.kind == "mr", "with_corner_acc"),
    "sh_add": (SHADD, lambda spec: spec.pset.actuator.kind == "mr", "with_corner_acc"),
    "lqr": (lqr_policy, lambda spec: True, "full_state_and_tires"),
    "lqg": (LQG, lambda spec: True, None),
    "mpc": (MPC, lambda spec: True, "full_state_and_tires"),
    "mpc_clipped": (functools.partial(MPC, semi_active="clipped"),
                    lambda spec: spec.pset.actuator.kind == "mr", "full_state_and_tires"),
    "mpc_kalman": (functools.partial(MPC, estimator="kalman"), lambda spec: True, None),
    "lqr_preview": (functools.partial(lqr_policy, preview=PREVIEW), lambda spec: True,
                    "full_state_and_tires"),
    "mpc_preview": (functools.partial(MPC, preview=PREVIEW), lambda spec: True,
                    "full_state_and_tires"),
    "mpc_kalman_preview": (functools.partial(MPC, estimator="kalman", preview=PREVIEW),
                           lambda spec: True, None),
    "qft": (QFT, lambda spec: spec.env_id == "HalfCarMR-v0", "with_heave_pitch"),
    "qft_active": (QFTActive, lambda spec: spec.env_id == "HalfCarMR-v0", "with_heave_pitch"),
    "qft_sequential": (QFTSequential, lambda spec: spec.env_id == "HalfCarMR-v0",
                       "with_heave_pitch"),
    "hinf": (HInf, lambda spec: spec.env_id == "QuarterCarMotor-v0", None),
    "mu": (Mu, lambda spec: spec.env_id == "QuarterCarMotor-v0", None),
    "smith_wang": (SmithWang, lambda spec: spec.pset.actuator.kind == "sharp", None),
}
#: env keywords a baseline needs besides its observation
_ENV_KWARGS = {"qft_active": {"semi_active": False},
               "hinf": {"control_dt": ROBUST_CONTROL_DT}, "mu": {"control_dt": ROBUST_CONTROL_DT},
               **{name: {"preview": PREVIEW}
                  for name in ("lqr_preview", "mpc_preview", "mpc_kalman_preview")}}
NAMES = tuple(_REGISTRY)


def available(env_id: str) -> list[str]:
    """The baselines that apply to ``env_id``."""
    spec = _spec(env_id)
    return [name for name, (_, applies, _) in _REGISTRY.items() if applies(spec)]


def signals(name: str, env_id: str) -> list[str]:
    """The signals baseline ``name`` reads on ``env_id`` (pass as ``observation=``)."""
    return list(make(name, _env_for(name, env_id)).signals)


def is_privileged(name: str, env_id: str) -> bool:
    """Whether baseline ``name`` reads signals a production car does not measure (the
    full state, the road under the wheels)."""
    return bool(make(name, _env_for(name, env_id)).privileged)


def observation(name: str, env_id: str) -> str | list[str]:
    """The ``observation=`` to make ``env_id`` with for baseline ``name``."""
    return _observation(name, env_id)


def make(name: str, env: gym.Env, **options: Any) -> Policy:
    """Baseline ``name`` designed for ``env`` (a gymnasium env of this package, wrapped or
    not); ``options`` are the baseline's documented keywords."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown baseline {name!r}; available: {list(NAMES)}")
    cls, applies, _ = _REGISTRY[name]
    env_id = env.unwrapped.env_id
    if not applies(_spec(env_id)):
        raise ValueError(f"baseline {name!r} does not apply to {env_id} (available there: "
                         f"{available(env_id)})")
    return cls(env, **options)


def _spec(env_id):
    if env_id not in ENV_SPECS:
        raise ValueError(f"unknown env id {env_id!r}; registered: {sorted(ENV_SPECS)}")
    return ENV_SPECS[env_id]


def _observation(name, env_id):
    if name not in _REGISTRY:
        raise ValueError(f"unknown baseline {name!r}; available: {list(NAMES)}")
    obs = _REGISTRY[name][2]
    if obs in ("with_corner_acc", "full_state_and_tires", "with_heave_pitch"):
        uw = gym.make(env_id).unwrapped
        n = uw.n_actuators
        if obs == "with_corner_acc":
            return list(uw.observation_names) + [f"zs{i + 1}_acc" for i in range(n)]
        if obs == "with_heave_pitch":
            return list(uw.observation_names) + ["z", "pitch"]
        return list(uw.state_names) + [f"tire{i + 1}" for i in range(n)]
    return "sensors" if obs is None else obs


def env_kwargs(name: str, env_id: str) -> dict:
    """The keywords to make ``env_id`` with for baseline ``name``: its ``observation``
    and, for ``qft_active``, ``semi_active=False``; for ``hinf`` and ``mu``
    ``control_dt=0.001`` (:data:`baselines.robust.CONTROL_DT`); for the preview
    baselines ``preview`` (:data:`baselines.mpc.PREVIEW` control steps)."""
    return {"observation": _observation(name, env_id), **_ENV_KWARGS.get(name, {})}


def _env_for(name, env_id):
    return gym.make(env_id, **env_kwargs(name, env_id))


__all__ = ["NAMES", "LinearPolicy", "Policy", "available", "env_kwargs", "is_privileged",
           "make", "observation", "rollout", "signals"]
