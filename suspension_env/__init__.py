"""suspension_env: vehicle suspension plants, actuators, roads and comfort metrics.

The physics layer (:mod:`suspension_env.physics`) is plain numpy/scipy/python-control
math; the gymnasium environments arrive on top of it.
"""

__version__ = "0.1.0"
