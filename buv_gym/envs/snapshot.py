"""Checked state snapshots of a depth-control task: what ``get_state`` gives and ``set_state`` takes.

A snapshot is a dict of per-vehicle arrays (vehicle first), the vehicles' random generator states,
the task's configuration and the vehicle count ``n``. :func:`check` validates a whole snapshot
against the task it is put into before anything is written: every key, kind and shape, every index
and count against the array it indexes (the compiled step reads them without bounds checks), the
setpoint trajectories, the generator states and the configuration. A refused snapshot raises
``ValueError`` (``TypeError`` for a snapshot that is not a mapping) naming the key, and changes
nothing.
"""

from __future__ import annotations

import copy
import dataclasses
import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

# Per-vehicle arrays (vehicle first) copied by get_state / set_state: (owner, attribute).
STATE_ARRAYS = (
    ("sim", "state"), ("sim", "phase"), ("sim", "freq"), ("sim", "lag"), ("sim", "tbar"), ("sim", "envp"),
    ("task", "f_cmd"), ("task", "delta"), ("task", "cur"), ("task", "vc"), ("task", "t"), ("task", "integral"),
    ("task", "meas"), ("task", "noise"), ("task", "noise_idx"), ("task", "sp_idx"), ("task", "sp_count"),
    ("task", "sp_mode"), ("task", "obs"), ("task", "fin_z"), ("task", "terms"), ("task", "term"),
    ("task", "_action"),
)  # fmt: skip
EXTRA_KEYS = ("n", "sp_times", "sp_depths", "M_inv", "info", "rng", "config")
KEYS = tuple(name for _, name in STATE_ARRAYS) + EXTRA_KEYS

_KINDS = {"f": "float", "i": "integer", "u": "integer", "b": "bool"}


def refusal(message: str) -> ValueError:
    return ValueError(f"set_state: {message}")


def vehicle_indices(name: str, value: Any, n: int, *, unique: bool) -> np.ndarray:
    """``value`` (an int or a 1-D sequence of ints) as int64 indices into ``n`` vehicles, checked."""
    if isinstance(value, (bool, np.bool_)):
        raise refusal(f"{name} must be vehicle indices (integers), got {value!r}")
    if isinstance(value, (numbers.Integral, np.integer)):
        arr = np.array([int(value)], dtype=np.int64)
    else:
        try:
            raw = np.asarray(value)
        except (TypeError, ValueError) as exc:
            raise refusal(f"{name} must be vehicle indices (integers): {exc}") from None
        if raw.ndim > 1:
            raise refusal(f"{name} must be an integer or a 1-D sequence of integers, got shape {raw.shape}")
        if raw.size and raw.dtype.kind not in "iu":
            raise refusal(f"{name} must be integers, got {raw.dtype} values {raw.reshape(-1)[:5].tolist()}")
        arr = raw.astype(np.int64).reshape(-1)
    if arr.size and (arr.min() < 0 or arr.max() >= n):
        bad = int(arr[(arr < 0) | (arr >= n)][0])
        raise refusal(f"{name} index {bad} out of range (0..{n - 1})")
    if unique and np.unique(arr).size != arr.size:
        raise refusal(f"{name} holds an index twice: each vehicle can be written once")
    return arr


def _array(snapshot: Mapping[str, Any], key: str, target: np.ndarray, n_src: int) -> np.ndarray:
    arr = snapshot[key]
    if not isinstance(arr, np.ndarray):
        raise refusal(f"{key!r} must be a NumPy array, got {type(arr).__name__}")
    want = (n_src, *target.shape[1:])
    if arr.shape != want:
        raise refusal(f"{key!r} has shape {arr.shape}, expected {want}")
    kind = target.dtype.kind
    if _KINDS.get(arr.dtype.kind) != _KINDS[kind]:
        raise refusal(f"{key!r} must hold {_KINDS[kind]} values, got {arr.dtype}")
    return arr


def _in_range(key: str, arr: np.ndarray, lo: np.ndarray | int, hi: np.ndarray | int, what: str) -> None:
    bad = np.flatnonzero((arr < lo) | (arr > hi))
    if bad.size:
        i = int(bad[0])
        lo_i = int(lo[i]) if isinstance(lo, np.ndarray) else lo
        hi_i = int(hi[i]) if isinstance(hi, np.ndarray) else hi
        raise refusal(f"{key!r}[{i}] = {int(arr[i])} is outside {lo_i}..{hi_i} ({what})")


def config_difference(mine: Any, theirs: Any) -> list[str]:
    """The settings in which two task configurations differ, as ``name (here, snapshot)`` strings."""
    if not dataclasses.is_dataclass(theirs) or type(theirs) is not type(mine):
        return [f"config (a {type(mine).__name__} here, {type(theirs).__name__} in the snapshot)"]
    out = []
    for f in dataclasses.fields(mine):
        a, b = getattr(mine, f.name), getattr(theirs, f.name)
        if a != b:
            if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
                sub = [g.name for g in dataclasses.fields(a) if getattr(a, g.name) != getattr(b, g.name)]
                out.append(f"{f.name} ({', '.join(sub)})")
            else:
                out.append(f"{f.name} ({a!r} here, {b!r} in the snapshot)")
    return out


def take(task: Any) -> dict[str, Any]:
    """A copy of every vehicle's physical and task state and the task's configuration."""
    from buv_gym.dynamics import kernel as K

    out: dict[str, Any] = {"n": task.n, "config": task.cfg}
    for owner, name in STATE_ARRAYS:
        src = task.sim if owner == "sim" else task
        out[name] = getattr(src, name).copy()
    cap = int(task.sp_count.max())
    out["sp_times"] = task.sp_times[:, :cap].copy()
    out["sp_depths"] = task.sp_depths[:, :cap].copy()
    out["M_inv"] = task.sim.M_lanes.reshape(-1, 36, K.LANES).transpose(0, 2, 1).reshape(-1, 36)[: task.n].copy()
    out["info"] = np.array(task.info).T.copy()  # (N, N_INFO)
    out["rng"] = [copy.deepcopy(r.bit_generator.state) for r in task.rngs]
    return out


def check(
    task: Any, snapshot: Any, dst: Any = None, src: Any = None, extra: Sequence[str] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """Validate ``snapshot`` for writing its vehicles ``src`` into ``task``'s vehicles ``dst``; returns
    the checked (dst, src) indices. Writes nothing. ``extra`` names further keys the caller requires."""
    from buv_gym.envs.config import MAX_SETPOINTS
    from buv_gym.envs.layout import N_INFO, NOISE_BLOCK, TERMINATION_REASONS

    if not isinstance(snapshot, Mapping):
        raise TypeError(f"set_state: the snapshot must be a dict from get_state(), got {type(snapshot).__name__}")
    missing = [k for k in (*KEYS, *extra) if k not in snapshot]
    if missing:
        listed = ", ".join(map(repr, missing))
        raise refusal(f"the snapshot lacks {listed} (not a get_state() snapshot of this version)")
    n_src = snapshot["n"]
    if isinstance(n_src, (bool, np.bool_)) or not isinstance(n_src, (numbers.Integral, np.integer)) or n_src < 1:
        raise refusal(f"'n' must be the snapshot's vehicle count (an integer >= 1), got {n_src!r}")
    n_src = int(n_src)
    diff = config_difference(task.cfg, snapshot["config"])
    if diff:
        raise refusal(f"the snapshot is of an env with other settings: {'; '.join(diff)}")
    dst_i = np.arange(task.n) if dst is None else vehicle_indices("dst", dst, task.n, unique=True)
    if src is None:
        if n_src != 1 and n_src != task.n and dst is None:
            raise refusal(f"the snapshot holds {n_src} vehicles, this env {task.n}: give dst and src")
        src_i = np.zeros(dst_i.size, dtype=np.int64) if n_src == 1 else dst_i
        if src_i.size and src_i.max() >= n_src:
            first = int(dst_i[src_i >= n_src][0])
            raise refusal(f"dst index {first} has no vehicle in the snapshot (it holds {n_src})")
    else:
        src_i = vehicle_indices("src", src, n_src, unique=False)
    if src_i.size != dst_i.size:
        raise refusal(f"{src_i.size} source vehicles for {dst_i.size} destinations")
    arrays = {}
    for owner, name in STATE_ARRAYS:
        target = getattr(task.sim if owner == "sim" else task, name)
        arrays[name] = _array(snapshot, name, target, n_src)
    for key in ("sp_times", "sp_depths"):
        arr = snapshot[key]
        if not isinstance(arr, np.ndarray) or arr.ndim != 2 or arr.shape[0] != n_src or arr.dtype.kind != "f":
            shape = getattr(arr, "shape", None)
            raise refusal(f"{key!r} must be a float array of shape ({n_src}, points), got {type(arr).__name__} {shape}")
        if not 1 <= arr.shape[1] <= MAX_SETPOINTS:
            raise refusal(f"{key!r} holds {arr.shape[1]} points per vehicle, expected 1..{MAX_SETPOINTS}")
    times, depths = snapshot["sp_times"], snapshot["sp_depths"]
    if times.shape != depths.shape:
        raise refusal(f"'sp_times' {times.shape} and 'sp_depths' {depths.shape} differ in shape")
    for key, shape in (("M_inv", (n_src, 36)), ("info", (n_src, N_INFO))):
        arr = snapshot[key]
        if not isinstance(arr, np.ndarray) or arr.shape != shape or arr.dtype.kind != "f":
            got = f"{type(arr).__name__} {getattr(arr, 'shape', None)}"
            raise refusal(f"{key!r} must be a float array of shape {shape}, got {got}")
    if not np.isfinite(snapshot["M_inv"]).all():
        raise refusal("'M_inv' must be finite")
    # values: finite, except for a vehicle whose episode ended on a non-finite state (term 3), which may
    # hold what its diverged integration left (its next step is a reset)
    ended = arrays["term"] == 3
    for name, arr in arrays.items():
        if arr.dtype.kind == "f":
            bad = ~np.isfinite(arr.reshape(n_src, -1)).all(axis=1) & ~ended
            if bad.any():
                first = int(np.flatnonzero(bad)[0])
                raise refusal(
                    f"{name!r}[{first}] must be finite (that vehicle's episode did not end on a non-finite state)"
                )
    # every index and count against the array it indexes
    count = arrays["sp_count"]
    _in_range("sp_count", count, 1, times.shape[1], "the stored setpoint points")
    _in_range("sp_idx", arrays["sp_idx"], 0, count - 1, "below sp_count")
    _in_range("sp_mode", arrays["sp_mode"], 0, 1, "0 step, 1 linear")
    _in_range("noise_idx", arrays["noise_idx"], 0, NOISE_BLOCK - 1, "inside the noise block")
    _in_range("term", arrays["term"], 0, len(TERMINATION_REASONS) - 1, "a termination code")
    for v in np.unique(src_i).tolist():
        m = int(count[v])
        t, d = times[v, :m], depths[v, :m]
        if not (np.isfinite(t).all() and np.isfinite(d).all()):
            raise refusal(f"vehicle {v}'s setpoint trajectory must be finite")
        if m > 1 and not (np.diff(t) > 0.0).all():
            raise refusal(f"vehicle {v}'s setpoint times must increase strictly")
    rngs = snapshot["rng"]
    if not isinstance(rngs, (list, tuple)) or len(rngs) != n_src:
        raise refusal(f"'rng' must be a list of {n_src} generator states")
    kind = type(task.rngs[0].bit_generator)
    for v in np.unique(src_i).tolist():
        probe = kind()
        try:
            probe.state = copy.deepcopy(rngs[v])
        except (TypeError, ValueError, KeyError) as exc:
            raise refusal(f"'rng'[{v}] is not a {kind.__name__} state: {exc}") from None
    return dst_i, src_i


def restore(task: Any, snapshot: Mapping[str, Any], dst_i: np.ndarray, src_i: np.ndarray) -> None:
    """Write a snapshot that :func:`check` accepted."""
    from buv_gym.dynamics import kernel as K

    task._ensure_setpoint_capacity(snapshot["sp_times"].shape[1])
    for owner, name in STATE_ARRAYS:
        target = getattr(task.sim if owner == "sim" else task, name)
        target[dst_i] = snapshot[name][src_i]
    cap = snapshot["sp_times"].shape[1]
    task.sp_times[dst_i] = 0.0
    task.sp_depths[dst_i] = 0.0
    task.sp_times[dst_i, :cap] = snapshot["sp_times"][src_i]
    task.sp_depths[dst_i, :cap] = snapshot["sp_depths"][src_i]
    lanes = task.sim.M_lanes.reshape(-1, 36, K.LANES)
    lanes[dst_i // K.LANES, :, dst_i % K.LANES] = snapshot["M_inv"][src_i]
    info = np.array(task.info)  # a new info array: the ones handed out stay as they were
    info[:, dst_i] = snapshot["info"][src_i].T
    task.info = task._new_info()
    task.info[...] = info
    for d, s in zip(dst_i.tolist(), src_i.tolist(), strict=True):
        task.rngs[d].bit_generator.state = copy.deepcopy(snapshot["rng"][s])
