"""Validation helpers shared by every parameter dataclass.

Every check raises :class:`ValueError` whose message names the owner, the field and
the offending value, so that a typo in a parameter set is found at construction and
never propagates into a simulation.  A value of the wrong type (a string such as
``"600"``, ``None``, a complex number, a list) is a :class:`ValueError` too, not a
:class:`TypeError`: one exception type for every bad parameter value, so that a caller
checking a configuration catches one thing.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Callable, Iterable, Mapping
from typing import Any, TypeVar

import numpy as np

_T = TypeVar("_T")


def _fmt(owner: str, name: str, value: Any, need: str) -> str:
    """The one message of every check (``owner`` may be empty: a plain argument)."""
    return f"{owner + '.' if owner else ''}{name} must be {need}, got {value!r}"


def is_real_number(value: Any) -> bool:
    """True for a real number: Python ``int``/``float`` (not ``bool``), numpy integer and
    floating scalars, other :class:`numbers.Real` types, and 0-d numpy arrays of an
    integer or floating dtype.  False for strings, bytes, ``None``, complex numbers,
    booleans (Python or numpy), sequences and arrays with more than one element."""
    if isinstance(value, bool | np.bool_):
        return False
    if isinstance(value, numbers.Real):  # int, float, np.integer, np.floating, Fraction
        return True
    return isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf"


def check_finite(owner: str, name: str, value: Any) -> float:
    """Return ``value`` as float; raise ``ValueError`` if it is not a finite real number
    (see :func:`is_real_number`: ``float("600")`` would succeed, so the type is checked,
    not whether ``float()`` accepts it)."""
    if not is_real_number(value):
        raise ValueError(_fmt(owner, name, value, "a real number"))
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(_fmt(owner, name, value, "a finite real number"))
    return v


def check_positive(owner: str, name: str, value: Any) -> float:
    """Finite and strictly positive (masses, stiffnesses, time constants)."""
    v = check_finite(owner, name, value)
    if v <= 0.0:
        raise ValueError(_fmt(owner, name, value, "> 0"))
    return v


def check_nonnegative(owner: str, name: str, value: Any) -> float:
    """Finite and >= 0 (damping coefficients, optional stiffnesses)."""
    v = check_finite(owner, name, value)
    if v < 0.0:
        raise ValueError(_fmt(owner, name, value, ">= 0"))
    return v


def validate_fields(obj: Any, positive: Iterable[str] = (), nonnegative: Iterable[str] = (),
                    finite: Iterable[str] = ()) -> None:
    """Validate and normalise (to ``float``) fields of a frozen dataclass in place."""
    d = obj.__dict__
    for checker, names in ((check_positive, positive), (check_nonnegative, nonnegative),
                           (check_finite, finite)):
        for name in names:
            v = d[name]
            # fast path (a parameter draw builds these per episode): a float already in
            # range; NaN fails every comparison and takes the checker
            if type(v) is float and ((0.0 < v < math.inf) if checker is check_positive else
                                     (0.0 <= v < math.inf) if checker is check_nonnegative
                                     else (-math.inf < v < math.inf)):
                continue
            object.__setattr__(obj, name, checker(type(obj).__name__, name, v))


def check_known_keys(owner: str, given: Mapping[str, Any] | Iterable[str],
                     known: Iterable[str]) -> None:
    """Raise ``ValueError`` listing every key of ``given`` that is not in ``known``."""
    known = set(known)
    unknown = sorted(set(given) - known)
    if unknown:
        raise ValueError(
            f"{owner}: unknown parameter name(s) {unknown}; valid names are {sorted(known)}")


def replace_checked(obj: Any, **changes: Any) -> Any:
    """``dataclasses.replace`` that rejects unknown field names with a clear message."""
    check_known_keys(type(obj).__name__, changes, (f.name for f in dataclasses.fields(obj)))
    return dataclasses.replace(obj, **changes)


def check_bool(owner: str, name: str, value: Any) -> bool:
    """``True`` or ``False`` (a Python or numpy bool); anything else is a ``ValueError``
    (``bool("no")`` would be ``True``)."""
    if not isinstance(value, bool | np.bool_):
        raise ValueError(_fmt(owner, name, value, "True or False"))
    return bool(value)


def check_integer(owner: str, name: str, value: Any, minimum: int | None = None) -> int:
    """A whole number (an ``int``, an integral numpy scalar or an integral float such as
    ``10.0``; not a ``bool``), at least ``minimum`` if given."""
    if not is_real_number(value) or not math.isfinite(float(value)) or int(value) != value:
        raise ValueError(_fmt(owner, name, value, "an integer"))
    if minimum is not None and value < minimum:
        raise ValueError(_fmt(owner, name, value, f"an integer >= {minimum}"))
    return int(value)


def check_optional(check: Callable[..., _T], owner: str, name: str, value: Any,
                   *args: Any) -> _T | None:
    """``None``, or ``value`` through ``check(owner, name, value, *args)``."""
    return None if value is None else check(owner, name, value, *args)
