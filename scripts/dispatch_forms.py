"""numba's dispatch cost of the ways a compiled step can take its arrays, measured side by side.

    python scripts/dispatch_forms.py

Two kernels, a no-op (it adds 1 to one element) and one that reads every array in a loop over the
vehicles (as the step does: numba then counts references to each array the function holds across the
loop), each called with: 43 positional arrays (the step's boundary before issue 20), one tuple of 40
arrays, five records (numba structrefs of 8 arrays each) side by side, one record of 40 arrays, one
record of five records (the boundary before the table), each beside the per-call arrays the step also
took, and one int64 table describing 40 arrays (the shipped form, ``buv_gym/envs/boundary.py``).
Prints the median microseconds per call of each.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from numba import njit
from numba.core import types
from numba.experimental import structref
from numba.extending import intrinsic

from buv_gym.envs.boundary import view_codegen


def per_call(f, n: int = 20000, repeats: int = 9) -> float:
    f()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        out.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(out)


def record_class(name: str, fields: list[str]) -> type:
    """A structref proxy class with these fields (defined here, not cached: this script's own)."""

    def preprocess_fields(self, fs):
        return tuple((n, types.unliteral(t)) for n, t in fs)

    typ = type(name + "Type", (types.StructRef,), {"preprocess_fields": preprocess_fields})
    structref.register(typ)
    proxy = type(name, (structref.StructRefProxy,), {})
    structref.define_proxy(proxy, typ, fields)
    return proxy


@intrinsic(prefer_literal=True)
def table_array(typingctx, table, slot):
    """The (N, 12) float64 array a 7-entry table row describes at ``slot`` (as boundary.field does)."""
    if not isinstance(slot, types.IntegerLiteral):
        return None
    ret = types.Array(types.float64, 2, "C")

    def codegen(context, builder, signature, args):
        return view_codegen(context, builder, signature.args[0], args[0], slot.literal_value, ret)

    return ret(table, slot), codegen


def forms(body: str) -> dict[str, object]:
    """The five boundaries, each compiled around ``body`` (``{a}`` stands for one array, repeated for all 40)."""
    names = [f"a{i}" for i in range(43)]
    src = {
        "f43": "def f43(lo, hi, " + ", ".join(names) + "):\n",
        "ftuple": "def ftuple(lo, hi, act, t, info, prev, blk):\n",
        "ffive": "def ffive(lo, hi, act, r0, r1, r2, r3, r4, info, prev, blk):\n",
        "fflat": "def fflat(lo, hi, act, k, info, prev, blk):\n",
        "fnested": "def fnested(lo, hi, act, k, info, prev, blk):\n",
        "ftable": "def ftable(lo, hi, table):\n",
    }
    refs = {
        "f43": [f"a{i}" for i in range(40)],
        "ftuple": [f"t[{i}]" for i in range(40)],
        "ffive": [f"r{i // 8}.f{i % 8}" for i in range(40)],
        "fflat": [f"k.a{i}" for i in range(40)],
        "fnested": [f"k.r{i // 8}.f{i % 8}" for i in range(40)],
        "ftable": [f"table_array(table, {7 * i})" for i in range(40)],
    }
    out = {}
    for name, head in src.items():
        lines = [head.rstrip("\n")] + [f"    x{i} = {r}" for i, r in enumerate(refs[name])]
        for line in body.split("\n"):
            expand = range(40) if "{x}" in line else [None]
            lines += ["    " + (line if i is None else line.replace("{x}", f"x{i}")) for i in expand]
        ns: dict = {"table_array": table_array}
        exec("\n".join(lines), ns)
        out[name] = njit(nogil=True)(ns[name])
    return out


def main() -> int:
    arr = [np.zeros((1, 12)) for _ in range(43)]
    act, info, prev, blk = np.ones(1, np.bool_), np.zeros((21, 1)), np.zeros((21, 1)), np.zeros(100)
    fields8 = [f"f{i}" for i in range(8)]
    five = [record_class(f"R{r}", fields8)(*arr[8 * r : 8 * r + 8]) for r in range(5)]
    flat = record_class("Flat", [f"a{i}" for i in range(40)])(*arr[:40])
    nested = record_class("Nested", [f"r{i}" for i in range(5)])(*five)
    tup = tuple(arr[:40])
    table = np.zeros(7 * 40, dtype=np.int64)
    for i, a in enumerate(arr[:40]):
        table[7 * i : 7 * i + 7] = (a.ctypes.data, *a.shape, 0, *a.strides, 0)
    bodies = {
        "no-op (one array's element + 1)": "x0[0, 0] += 1.0",
        "every array read in a loop over the vehicles": "for e in range(lo, hi):\n    {x}[e, 0] += 1.0",
    }
    print("| boundary | " + " | ".join(f"{b}, us per call (median)" for b in bodies) + " |")
    print("|---|" + "---|" * len(bodies))
    results: dict[str, list[float]] = {}
    labels = {
        "f43": "43 positional arrays",
        "ftuple": "a tuple of 40 arrays + 4 arrays",
        "ffive": "five records side by side + 4 arrays",
        "fflat": "one record of 40 arrays + 4 arrays",
        "fnested": "one record of five records + 4 arrays (before the table)",
        "ftable": "one int64 table of 40 arrays (shipped: boundary.KernelTable)",
    }
    for body in bodies.values():
        f = forms(body)
        calls = {
            "f43": lambda f=f: f["f43"](0, 1, *arr),
            "ftuple": lambda f=f: f["ftuple"](0, 1, act, tup, info, prev, blk),
            "ffive": lambda f=f: f["ffive"](0, 1, act, *five, info, prev, blk),
            "fflat": lambda f=f: f["fflat"](0, 1, act, flat, info, prev, blk),
            "fnested": lambda f=f: f["fnested"](0, 1, act, nested, info, prev, blk),
            "ftable": lambda f=f: f["ftable"](0, 1, table),
        }
        for name, call in calls.items():
            results.setdefault(name, []).append(per_call(call))
    for name, label in labels.items():
        print(f"| {label} | " + " | ".join(f"{v:.2f}" for v in results[name]) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
