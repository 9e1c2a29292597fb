"""Registration of the environment ids with gymnasium (idempotent).

Each id's entry points are :class:`EnvMaker` objects that fix ``env_id`` (so
``gym.make("HalfCarMR-v0", env_id="FullCarMR-v0")`` is refused instead of building a
four-damper car under the half car's id).  No id registers a time limit: the env's own
clock (``episode_seconds`` / ``max_episode_steps``, default 10 s) is the one clock, and
the made env's ``spec.max_episode_steps`` reports it (``SuspensionEnv.spec``), so
``gym.make(id, episode_seconds=30)`` runs 30 s and says so.  A ``max_episode_steps=N``
given to ``gym.make`` is gymnasium's own ``TimeLimit`` around the env, which gymnasium
never hands to the env: it can end an episode earlier than the env's length, not later.

``render_mode="human"``: the single env's makers list it among their render modes and
build the env in ``"rgb_array"`` mode inside gymnasium's ``HumanRendering``
(:func:`~suspension_env.envs.render.human_rendering`), so that ``gymnasium.make``
reports a missing pygame at once, naming the ``render`` extra.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from .render import MAKE_RENDER_MODES, human_rendering, require_pygame
from .specs import ENV_SPECS


class EnvMaker:
    """Entry point of one registered id (single env or, ``vector=True``, the vector env)."""

    def __init__(self, env_id: str, vector: bool = False):
        self.env_id, self.vector = env_id, vector

    @property
    def metadata(self) -> dict[str, Any]:
        """The made env's metadata, where ``gymnasium.make`` reads its render modes:
        ``SuspensionEnv.metadata``, with ``"human"`` among the single env's render modes
        (:data:`~suspension_env.envs.render.MAKE_RENDER_MODES`)."""
        from .core import SuspensionEnv
        if self.vector:
            return SuspensionEnv.metadata
        # "human" too: __call__ wraps the rgb_array env (gymnasium.make would otherwise
        # wrap it itself, and a missing pygame would surface at the first reset, naming
        # gymnasium's extra rather than ours)
        return {**SuspensionEnv.metadata, "render_modes": list(MAKE_RENDER_MODES)}

    def __call__(self, **kwargs):
        if "env_id" in kwargs:
            raise TypeError(f"env_id is fixed by the registered id {self.env_id!r} (got "
                            f"env_id={kwargs['env_id']!r}); make that id instead, e.g. "
                            f"gymnasium.make({kwargs['env_id']!r})")
        if self.vector:
            from .vector import SuspensionVectorEnv
            return SuspensionVectorEnv(self.env_id, **kwargs)
        from .core import SuspensionEnv
        if kwargs.get("render_mode") == "human":
            require_pygame()  # (before building the env)
            return human_rendering(SuspensionEnv(self.env_id, **{**kwargs,
                                                                 "render_mode": "rgb_array"}))
        return SuspensionEnv(self.env_id, **kwargs)

    def __repr__(self):
        kind = "SuspensionVectorEnv" if self.vector else "SuspensionEnv"
        return f"EnvMaker({self.env_id!r}: {kind})"


def _maker_name(env_id: str, vector: bool = False) -> str:
    return env_id.replace("-", "_") + ("_vector" if vector else "")


# one module-level maker per id and kind, so that the registered entry points are strings
# ("suspension_env.envs.registration:HalfCarMR_v0"): gymnasium can then serialise the
# specs (EnvSpec.to_json), which it cannot do for a callable entry point
for _env_id in ENV_SPECS:
    for _vector in (False, True):
        globals()[_maker_name(_env_id, _vector)] = EnvMaker(_env_id, vector=_vector)


def register_envs() -> None:
    """Register every id of :data:`~suspension_env.envs.specs.ENV_SPECS` with gymnasium
    (single and vector entry points); ids already registered are left as they are."""
    for env_id in ENV_SPECS:
        if env_id in gym.registry:
            continue
        gym.register(id=env_id, entry_point=f"{__name__}:{_maker_name(env_id)}",
                     vector_entry_point=f"{__name__}:{_maker_name(env_id, True)}")
