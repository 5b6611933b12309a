"""The actions' checks: what an env's ``step`` accepts, and the messages of what it refuses."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np


def _as_action_array(action: Any) -> np.ndarray:
    """``action`` as a real-valued NumPy array, or a TypeError/ValueError that says what is wrong."""
    if action is None or isinstance(action, (str, bytes, bytearray, Mapping, set, frozenset, complex)):
        raise TypeError(f"action must be an array of real numbers, got {type(action).__name__}: {action!r}")
    if isinstance(action, np.ndarray) and action.dtype.kind == "O":
        raise TypeError(f"action must be an array of real numbers, got an object array: {action.tolist()!r}")
    try:
        a = np.asarray(action)
    except (ValueError, TypeError) as exc:  # ragged nesting and the like
        raise ValueError(f"action must be an array of real numbers: {exc}") from None
    if a.dtype.kind == "O":
        items = a.ravel().tolist()
        if items and all(isinstance(v, int) and not isinstance(v, bool) for v in items):
            # Python integers beyond int64 (NumPy keeps them as objects): numbers, if a float holds them
            try:
                return np.array([float(v) for v in items], dtype=np.float64).reshape(a.shape)
            except OverflowError:
                raise ValueError(f"action values must fit in a 64-bit float, got {a.tolist()}") from None
        raise TypeError(f"action must be an array of real numbers, got an object array: {a.tolist()!r}")
    if a.dtype.kind not in "fiu":
        raise TypeError(f"action must be an array of real numbers, got dtype {a.dtype}")
    return a


def _to_float(a: np.ndarray) -> np.ndarray:
    """Clip to [-1, 1] in the array's own dtype (no overflow), then convert to float64."""
    if a.dtype.kind == "u":
        return np.minimum(a, 1).astype(np.float64)
    return np.clip(a, -1, 1).astype(np.float64)


def check_action(action: Any, n: int, act_dim: int, single: bool) -> np.ndarray:
    """Validate an action batch; returns an (N, act_dim) float array.

    ``n`` vehicles of ``act_dim`` actions each: the single env (``single``, N = 1) takes shape
    ``(act_dim,)``, the vector env ``(N, act_dim)``; any other shape raises ValueError. Real numbers
    only: strings, bytes, None, mappings, bools, complex and object arrays raise TypeError; NaN or
    inf, and Python integers too large for a float, raise ValueError. Every message starts with
    "action". A float32 or float64 array of the right shape is returned as it is (no copy; the task's
    step copies it and the kernel clips it), other numeric dtypes are clipped to [-1, 1] and converted.
    """
    expected = (act_dim,) if single else (n, act_dim)
    if type(action) is np.ndarray and action.shape == expected and action.dtype.kind == "f":
        # the common case: a float array of the right shape
        if single:
            vals = action.tolist()
            if not all(math.isfinite(v) for v in vals):
                raise ValueError(f"action must be finite, got {vals}")
        elif np.count_nonzero(np.isfinite(action)) != action.size:  # (faster than .all() on a small batch)
            bad = np.argwhere(~np.isfinite(action)).tolist()
            raise ValueError(f"action must be finite, got non-finite values at {bad}")
        a = action if action.dtype.itemsize in (4, 8) else _to_float(action)
        return a.reshape(n, act_dim)
    a = _as_action_array(action)
    if a.shape != expected:
        raise ValueError(f"action has shape {a.shape}, expected {expected}")
    if not np.isfinite(a).all():
        raise ValueError(f"action must be finite, got {a.tolist()}")
    if a.dtype != np.float64 and a.dtype != np.float32:
        a = _to_float(a)
    return a.reshape(n, act_dim)
