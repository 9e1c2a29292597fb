"""Uncertainty descriptions: one uncertain scalar per parameter, as absolute bounds.

Bounds are always **absolute values in the parameter's unit** (never offsets or
fractions), so ``UncertainParameter("M", 800, 600, 800)`` means ``M in [600, 800] kg``.
Relative descriptions such as seed 001's ``m_b = m_b0 (1 + d delta)``, ``|delta| <= 1``
are converted with :meth:`UncertainParameter.relative`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..validation import check_finite

DISTRIBUTIONS = ("uniform", "loguniform")


@dataclass(frozen=True)
class UncertainParameter:
    """Parameter ``name`` with nominal value and absolute bounds ``[low, high]``."""

    name: str
    nominal: float
    low: float
    high: float
    distribution: str = "uniform"  #: how :meth:`sample` draws within the bounds
    source: str = ""  #: where the range comes from (seed, section)

    def __post_init__(self):
        owner = f"UncertainParameter({self.name!r})"
        for f in ("nominal", "low", "high"):
            object.__setattr__(self, f, check_finite(owner, f, getattr(self, f)))
        if not self.low <= self.nominal <= self.high:
            raise ValueError(f"{owner}: need low <= nominal <= high, got low={self.low}, "
                             f"nominal={self.nominal}, high={self.high}")
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(f"{owner}: distribution must be one of {DISTRIBUTIONS}, "
                             f"got {self.distribution!r}")
        if self.distribution == "loguniform" and self.low <= 0:
            raise ValueError(f"{owner}: loguniform needs low > 0, got {self.low}")

    @classmethod
    def relative(cls, name: str, nominal: float, d: float, **kw: str) -> UncertainParameter:
        """``nominal * (1 + d * delta)``, ``delta in [-1, 1]`` (seed 001, Eq. (9)); ``kw``
        are the other fields (``distribution``, ``source``)."""
        d = check_finite(f"UncertainParameter({name!r})", "d", d)
        if not 0.0 <= d < 1.0:
            raise ValueError(f"UncertainParameter({name!r}): relative bound d must be in "
                             f"[0, 1), got {d}")
        return cls(name, nominal, nominal * (1.0 - d), nominal * (1.0 + d), **kw)

    def sample(self, rng: np.random.Generator) -> float:
        """One draw in ``[low, high]`` from ``rng``, uniform or log-uniform as
        ``distribution`` says."""
        if self.distribution == "uniform":
            return float(rng.uniform(self.low, self.high))
        return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))


@dataclass(frozen=True)
class UncertaintySet:
    """A box of independent uncertain parameters."""

    parameters: tuple[UncertainParameter, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "parameters", tuple(self.parameters))
        names = [p.name for p in self.parameters]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"UncertaintySet: duplicate parameter names {dup}")

    @property
    def names(self) -> tuple[str, ...]:
        """The parameter names, in declaration order."""
        return tuple(p.name for p in self.parameters)

    def __len__(self) -> int:
        return len(self.parameters)

    def __getitem__(self, name: str) -> UncertainParameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(f"{name!r} is not uncertain here; uncertain names: {list(self.names)}")

    def nominal(self) -> dict[str, float]:
        """The nominal value of every parameter by name."""
        return {p.name: p.nominal for p in self.parameters}

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        """One draw of every parameter, in declaration order, from ``rng`` only."""
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        return {p.name: p.sample(rng) for p in self.parameters}

    def corners(self) -> list[dict[str, float]]:
        """The ``2**k`` vertices of the box (low/high of each parameter)."""
        return [dict(zip(self.names, vals))
                for vals in itertools.product(*[(p.low, p.high) for p in self.parameters])]

    def grid(self, points: int = 3) -> list[dict[str, float]]:
        """Tensor grid with ``points`` equally spaced values per parameter."""
        if points < 2:
            raise ValueError(f"grid needs points >= 2, got {points}")
        axes = [np.linspace(p.low, p.high, points) for p in self.parameters]
        return [dict(zip(self.names, map(float, vals))) for vals in itertools.product(*axes)]
