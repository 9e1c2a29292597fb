"""suspension_env: vehicle suspension plants, actuators, roads and comfort metrics, and
gymnasium environments over them.

Importing the package registers the environment ids (``HalfCarMR-v0`` etc.) with
gymnasium; ``gymnasium.register_envs(suspension_env)`` works too.  The physics layer
(:mod:`suspension_env.physics`) is plain numpy/scipy/python-control math and imports
nothing from gymnasium.
"""

from .envs.registration import register_envs as _register_envs

__version__ = "0.1.0"

_register_envs()
