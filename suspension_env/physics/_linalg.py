"""Small shared numpy helpers for the parameter-draw hot path."""

from __future__ import annotations

import functools

import numpy as np


@functools.lru_cache(maxsize=64)
def eye(n: int) -> np.ndarray:
    """Cached read-only identity (``np.eye`` costs microseconds on the draw hot path)."""
    e = np.eye(n)
    e.flags.writeable = False
    return e
