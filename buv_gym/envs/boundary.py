"""The compiled step's boundary: one table of the task's arrays, bound once per task.

:func:`buv_gym.envs.step.task_step` takes ``(lo, hi, table)``: the vehicle range and a flat int64 array
that describes every array the step reads or writes, field by field of ``KERNEL_RECORDS`` (the vehicles'
state, their setpoint schedule, the per-vehicle constants drawn at reset, the constants they share, the
step's outputs, and the per-call arrays). Each field takes ``FIELD_WIDTH`` entries: the array's data
address, its shape and its strides (bytes), padded to three dimensions; a scalar field holds its value
(a float's bits). Inside the kernel, :func:`field` rebuilds the array from its entries, typed at compile
time from the field's row of the table (dimensions, dtype, layout).

Why a table: numba types and unboxes every argument at each call, and it counts references to every
array a function holds across its loops. 43 positional arrays cost 3.4-5 us a call; a numba record of
records (a structref) cost 0.2 us to unbox but about 0.7 us more inside the step, where numba incremented
and decremented the reference count of each of its 40 arrays (atomic operations) around the loops. The
arrays rebuilt from the table belong to no one (no reference count), and one int64 array unboxes in
about 70 ns (``python scripts/dispatch_forms.py`` measures the forms side by side; ``buv-gym bench``'s
"compiled step call, no vehicle" row the step's own).

The table holds addresses, so :class:`KernelTable` keeps a reference to every array it describes: an
array stays alive as long as a table points at it. The task writes its arrays in place; a task that
replaces one (a longer setpoint trajectory) binds a new table.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import intrinsic
from numba.np.arrayobj import make_array

from buv_gym.envs.atomics import array_at

# (name, shape, dtype, unit, writer) per field, in groups; a shape of "scalar" is a value, not an array.
KERNEL_RECORDS: dict[str, tuple[tuple[str, str, str, str, str], ...]] = {
    # changed by every step
    "state": (
        ("action", "(N, act_dim)", "float64", "-1..1, this step's commands (written by the caller)", "caller"),
        ("state", "(N, 12)", "float64", "eta, nu: m, rad, m/s, rad/s", "physics"),
        ("phase", "(N, 2)", "float64", "rad, fin phases", "physics"),
        ("freq", "(N, 2)", "float64", "Hz, the fins' actual frequencies (observed)", "fin drive"),
        ("lag", "(N, 2)", "float64", "m/s, each fin's induced inflow (its thrust's build-up)", "fin drive"),
        ("tbar", "(N, 2)", "float64", "N, mean thrust at rest in the water over the period", "fin drive"),
        ("f_cmd", "(N, 2)", "float64", "Hz, commanded frequencies", "actuation"),
        ("delta", "(N, 2)", "float64", "rad, neutral angles", "actuation"),
        ("cur", "(N, 5)", "float64", "m/s: speed, episode mean, cos dir, sin dir, vertical", "sensing (Gauss-Markov)"),
        (
            "vc",
            "(N, 4)",
            "float64",
            "m/s, current in NED over the period; m/s^2, the water's acceleration down",
            "actuation",
        ),
        ("t", "(N,)", "float64", "s, episode time", "sensing"),
        ("integral", "(N,)", "float64", "m s, depth-error integral", "sensing"),
        ("meas", "(N, 2)", "float64", "m, rad: measured depth and trim", "sensing"),
        ("noise_idx", "(N,)", "int64", "next row of the noise block", "sensing"),
        ("sp_idx", "(N,)", "int64", "the setpoint trajectory's last point reached", "sensing"),
    ),
    # the setpoint trajectory, per episode (capacity: the longest in use, grown on demand)
    "schedule": (
        ("sp_times", "(N, capacity)", "float64", "s", "reset"),
        ("sp_depths", "(N, capacity)", "float64", "m", "reset"),
        ("sp_count", "(N,)", "int64", "points in use", "reset"),
        ("sp_mode", "(N,)", "int64", "0: step, 1: linear interpolation", "reset"),
    ),
    # per-vehicle constants drawn at reset
    "vehicle": (
        ("noise", "(N, NOISE_BLOCK, N_NOISE)", "float64", "standard normals", "reset, refills"),
        ("envp", "(N, N_ENVP)", "float64", "kernel.VEHICLE_CONSTANTS", "reset"),
        ("M_lanes", "(ceil(N / LANES), 36 LANES)", "float64", "M^-1 in block layout", "reset"),
        (
            "rng",
            "(N, RNG_WIDTH)",
            "int64",
            "each vehicle's bit generator: state address, next_uint64, next_uint32, next_double (noise.Generators)",
            "reset (a new generator)",
        ),
        ("noise_cols", "(n_sources,)", "int64", "the noise columns drawn (the sources in use)", "init"),
    ),
    # shared constants
    "shared": (
        ("cfg", "(N_CFG,)", "float64", "TASK_CONSTANTS", "init"),
        ("low", "(OBS_DIM,)", "float64", "observation bounds", "init"),
        ("high", "(OBS_DIM,)", "float64", "observation bounds", "init"),
        ("tail", "(3,)", "float64", "N, -, -: tail thrust, cos beta, sin beta", "init"),
        ("M_RB", "(6, 6)", "float64", "rigid-body mass matrix", "init"),
        ("M_A0", "(6, 6)", "float64", "nominal added-mass matrix", "init"),
        ("p", "(N_CONST,)", "float64", "kernel.CONSTANTS", "init"),
        ("f_grid", "(n,)", "float64", "Hz, side-fin thrust table", "init"),
        ("t_grid", "(n,)", "float64", "N, side-fin thrust table", "init"),
        ("dt", "scalar", "float64", "s, control period", "init"),
        ("n_sub", "scalar", "int64", "RK4 substeps per period", "init"),
    ),
    # the step's outputs
    "outputs": (
        ("obs", "(N, OBS_DIM)", "float64", "OBS_NAMES", "sensing"),
        ("fin_z", "(N,)", "float64", "N, side fins' thrust Z force", "physics"),
        ("terms", "(N, 5)", "float64", "REWARD_TERMS and their sum", "actuation, sensing"),
        ("term", "(N,)", "int64", "TERMINATION_REASONS index", "sensing"),
    ),
    # per call: which vehicles step, the info arrays, the thread's scratch block
    "call": (
        ("active", "(N,)", "bool", "the vehicles that step", "caller"),
        ("info", "(N_INFO, N)", "float64", "INFO_KEYS: this step's array (written; rows may be padded)", "sensing"),
        (
            "info_prev",
            "(N_INFO, N)",
            "float64",
            "the last step's info (read: inactive and non-finite vehicles keep it)",
            "caller",
        ),
        ("block", "(kernel.BLOCK_SIZE,)", "float64", "zero-initialised scratch buffer, one per thread", "physics"),
    ),
}
# task_step's arguments
KERNEL_CALL: tuple[tuple[str, str, str], ...] = (
    ("lo", "int", "first vehicle of the chunk"),
    ("hi", "int", "one past its last vehicle"),
    ("table", f"(FIELD_WIDTH * {sum(len(g) for g in KERNEL_RECORDS.values())},) int64",
     "the arrays of KERNEL_RECORDS (KernelTable)"),
)  # fmt: skip

FIELD_WIDTH = 7  # address (or a scalar's value), shape (3), strides in bytes (3)
_DTYPES = {"float64": np.dtype(np.float64), "int64": np.dtype(np.int64), "bool": np.dtype(np.bool_)}
_NB_DTYPES: dict[str, Any] = {"float64": types.float64, "int64": types.int64, "bool": types.boolean}
# fields whose rows may be padded (strided layout 'A'); every other array is C-contiguous
_STRIDED = frozenset({"info", "info_prev"})


class Field(NamedTuple):
    """One field of the table: its group, entry offset, dimensions (0: a scalar), dtype and numba layout."""

    group: str
    slot: int
    ndim: int
    dtype: str
    layout: str


def _ndim(shape: str) -> int:
    return 0 if shape == "scalar" else len([d for d in shape.strip("()").split(",") if d.strip()])


FIELDS: dict[str, Field] = {
    name: Field(group, FIELD_WIDTH * i, _ndim(shape), dtype, "A" if name in _STRIDED else "C")
    for i, (group, (name, shape, dtype, *_)) in enumerate(
        (group, row) for group, rows in KERNEL_RECORDS.items() for row in rows
    )
}
TABLE_SIZE = FIELD_WIDTH * len(FIELDS)


def view_codegen(context: Any, builder: Any, table_type: Any, table: Any, slot: int, ret: Any) -> Any:
    """LLVM code of the value of type ``ret`` (an array or a scalar) that the entries at ``slot`` of the
    int64 ``table`` describe (the body of :func:`field`)."""
    entries = make_array(table_type)(context, builder, table).data

    def entry(k: int) -> Any:
        return builder.load(builder.gep(entries, [context.get_constant(types.intp, slot + k)]))

    if not isinstance(ret, types.Array):
        value = entry(0)
        return builder.bitcast(value, context.get_value_type(ret)) if ret == types.float64 else value
    shape = [entry(1 + i) for i in range(ret.ndim)]
    return array_at(context, builder, ret, entry(0), shape, [entry(4 + i) for i in range(ret.ndim)])


def _field(typingctx: Any, table: Any, name: Any) -> Any:
    """The field ``name`` (a string literal) of a kernel table: an array over the memory the table
    describes, typed by the field's row of KERNEL_RECORDS, owned by no one (the table's owner keeps the
    array alive), or a scalar's value."""
    if not isinstance(name, types.StringLiteral):
        return None
    spec = FIELDS[name.literal_value]
    dt = _NB_DTYPES[spec.dtype]
    layout: Any = spec.layout
    ret = dt if spec.ndim == 0 else types.Array(dt, spec.ndim, layout)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return view_codegen(context, builder, signature.args[0], args[0], spec.slot, ret)

    return ret(table, name), codegen


field: Any = intrinsic(prefer_literal=True)(_field)


def _entries(a: np.ndarray) -> tuple[int, ...]:
    """An array's FIELD_WIDTH table entries: its address, shape and strides (bytes), padded to 3 dimensions."""
    pad = (0,) * (3 - a.ndim)
    return (a.__array_interface__["data"][0], *a.shape, *pad, *a.strides, *pad)


@njit(cache=True)
def _describe(rows: np.ndarray, slot: int, a: np.ndarray) -> None:
    """:func:`_entries` of ``a`` written at ``slot`` of every row of ``rows``, compiled: the per-step
    rebinding of a call field (a tenth of a microsecond, against about one for ``_entries``)."""
    for r in range(rows.shape[0]):
        rows[r, slot] = a.ctypes.data
        for i in range(a.ndim):
            rows[r, slot + 1 + i] = a.shape[i]
            rows[r, slot + 4 + i] = a.strides[i]


class KernelTable:
    """The table of a task's arrays, one row per stepping thread (the rows differ only in ``block``).

    ``KernelTable(sources)`` binds every field of KERNEL_RECORDS (``sources`` keyed by name); each array is
    checked against its field (dtype, dimensions, C order) and referenced while the table points at it.
    ``point`` rebinds one field (the per-call ones), ``row(r)`` is the table a call on thread ``r`` takes.
    """

    def __init__(self, sources: Mapping[str, Any], rows: int = 1) -> None:
        missing = sorted(set(FIELDS) - set(sources))
        extra = sorted(set(sources) - set(FIELDS))
        if missing or extra:
            raise ValueError(f"kernel table: missing fields {missing}, unknown fields {extra}")
        self.rows = np.zeros((rows, TABLE_SIZE), dtype=np.int64)
        self._arrays: dict[str, Any] = {}
        for name, value in sources.items():
            self.point(name, value)

    def point(self, name: str, value: Any, row: int | None = None) -> None:
        """Bind field ``name`` to ``value`` (an array, or a scalar's value) on every row or on one."""
        spec = FIELDS[name]
        rows = self.rows if row is None else self.rows[row : row + 1]
        if spec.ndim == 0:
            if spec.dtype == "float64":
                rows[:, spec.slot] = np.array(float(value)).view(np.int64)
            else:
                rows[:, spec.slot] = int(value)
            self._arrays[name] = value
            return
        if not isinstance(value, np.ndarray) or value.dtype != _DTYPES[spec.dtype] or value.ndim != spec.ndim:
            got = f"{value.dtype} array of {value.ndim} dimensions" if isinstance(value, np.ndarray) else type(value)
            raise ValueError(f"kernel table: field {name!r} takes a {spec.dtype} array of {spec.ndim} dimensions, "
                             f"got {got}")  # fmt: skip
        if spec.layout == "C" and not value.flags.c_contiguous:
            raise ValueError(f"kernel table: field {name!r} takes a C-contiguous array")
        if not value.flags.aligned:
            raise ValueError(f"kernel table: field {name!r} takes an aligned array")
        rows[:, spec.slot : spec.slot + FIELD_WIDTH] = _entries(value)
        if row is None:
            self._arrays[name] = value
        else:
            self._arrays[f"{name}@{row}"] = value

    def rebind(self, name: str, value: np.ndarray) -> None:
        """:meth:`point` of a call field (``active``, ``info``, ``info_prev``) on every row, for each step:
        the entries written by compiled code. For the task's own arrays (numpy allocates them aligned):
        an array of another dtype, dimension or layout takes :meth:`point`'s checks and messages."""
        spec = FIELDS[name]
        if (
            type(value) is not np.ndarray
            or value.dtype is not _DTYPES[spec.dtype]
            or value.ndim != spec.ndim
            or (spec.layout == "C" and not value.flags.c_contiguous)
        ):
            self.point(name, value)  # checks all (alignment too) and names the problem
            return
        _describe(self.rows, spec.slot, value)
        self._arrays[name] = value

    def grow(self, rows: int) -> None:
        """At least ``rows`` rows (new ones copy row 0; bind their ``block`` with ``point(..., row=r)``)."""
        if rows > self.rows.shape[0]:
            self.rows = np.concatenate([self.rows, np.repeat(self.rows[:1], rows - self.rows.shape[0], axis=0)])

    def row(self, r: int = 0) -> np.ndarray:
        """The table a call on thread ``r`` takes."""
        return self.rows[r]

    def array(self, name: str) -> Any:
        """The array (or value) field ``name`` is bound to on every row."""
        return self._arrays[name]

    def sources(self) -> dict[str, Any]:
        """The arrays and values every row's fields are bound to, keyed by field (``KernelTable(sources)``
        binds a table of the same arrays)."""
        return {name: self._arrays[name] for name in FIELDS}

    def addresses(self, row: int = 0) -> dict[str, int]:
        """Each array field's data address on ``row``, as the kernel reads it."""
        return {name: int(self.rows[row, spec.slot]) for name, spec in FIELDS.items() if spec.ndim}
