"""Checks of user-given values, shared by the vehicle parameters, the env and the CLI.

Each check names the value in its error, accepts NumPy scalars wherever a Python number
or bool is accepted, refuses strings (also numeric ones: ``"2.0"`` is not a number here)
and returns a plain Python value. They raise ``ValueError`` (Gymnasium's convention for a
bad argument, so that callers catch one class), except :func:`seed`, which raises
``TypeError`` for a seed that is not an integer.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np


def is_real(value: Any) -> bool:
    """A Python or NumPy real number that is not a bool."""
    return isinstance(value, (numbers.Real, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def number(
    name: str, value: Any, lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False, hi_open: bool = False
) -> float:
    """``value`` as a finite float in the interval [lo, hi] (ends open where asked)."""
    if not is_real(value):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        v = float(value)
    except OverflowError:  # a Python int beyond the float range
        raise ValueError(f"{name} must be finite, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
        raise ValueError(
            f"{name} must be in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}, got {v!r}"
        )
    return v


def integer(name: str, value: Any, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as a Python int in [lo, hi]; a float is refused even when whole (``2.0``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        lo_s = "-inf" if lo is None else str(lo)
        hi_s = "inf" if hi is None else str(hi)
        raise ValueError(f"{name} must be an integer in [{lo_s}, {hi_s}], got {v}")
    return v


def flag(name: str, value: Any) -> bool:
    """``value`` as a bool (``True``/``False`` or a NumPy bool)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def number_pair(name: str, value: Any, lo: float, hi: float) -> tuple[float, float]:
    """A (low, high) pair of numbers in [lo, hi] with low <= high."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
        raise ValueError(f"{name} must be a (low, high) pair of numbers, got {value!r}")
    a = number(f"{name}[0]", value[0], lo, hi)
    b = number(f"{name}[1]", value[1], lo, hi)
    if a > b:
        raise ValueError(f"{name} must have low <= high, got {value!r}")
    return (a, b)


def seed(name: str, value: Any, hi: int | None = None) -> int:
    """A random seed: an integer >= 0 (Python or NumPy), at most ``hi`` if given.

    Raises ``TypeError`` for a value that is not an integer and ``ValueError`` for one out of range.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Integral, np.integer)):
        raise TypeError(f"{name} must be an integer >= 0 or None, got {value!r} ({type(value).__name__})")
    v = int(value)
    if v < 0 or (hi is not None and v > hi):
        raise ValueError(f"{name} must be an integer in [0, {hi if hi is not None else 'inf'}], got {v}")
    return v
