"""Lazy import of optional dependencies, with an error that names the extra to install."""

from __future__ import annotations

import importlib
from types import ModuleType

#: module name -> extra of ``suspension_env`` that provides it
EXTRAS = {
    "slycot": "robust",
    "dkpy": "robust",
    "stable_baselines3": "train",
    "torch": "train",
    "tensorboard": "train",
    "tqdm": "train",
    "rich": "train",
    "matplotlib": "plot",
    "matplotlib.pyplot": "plot",
}


def require(module: str) -> ModuleType:
    """Import ``module`` or raise ``ImportError`` saying which extra provides it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        extra = EXTRAS.get(module, EXTRAS.get(module.split(".")[0]))
        hint = (f"pip install 'suspension_env[{extra}]'" if extra
                else f"pip install {module.split('.')[0]}")
        raise ImportError(f"{module!r} is needed for this feature but is not installed; "
                          f"install it with: {hint}") from exc
