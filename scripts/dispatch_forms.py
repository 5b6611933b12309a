"""numba's dispatch cost of the ways a compiled step can take its arrays, measured side by side.

    python scripts/dispatch_forms.py

A no-op kernel (it adds 1 to one element) called with: 43 positional arrays (the step's boundary before
issue 20), one tuple of 40 arrays, five records (numba structrefs of 8 arrays each) side by side, one
record of 40 arrays, and one record of five records (the shipped form, ``buv_gym/envs/step.py``), each
beside the per-call arrays the step also takes. Prints the median microseconds per call of each.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from numba import njit
from numba.core import types
from numba.experimental import structref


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


def main() -> int:
    arr = [np.zeros((1, 12)) for _ in range(43)]
    act, info, prev, blk = np.ones(1, np.bool_), np.zeros((21, 1)), np.zeros((21, 1)), np.zeros(100)
    names = [f"a{i}" for i in range(43)]
    ns: dict = {}
    exec("def f43(lo, hi, " + ", ".join(names) + "):\n    a0[0, 0] += 1.0\n", ns)
    f43 = njit(nogil=True)(ns["f43"])

    @njit(nogil=True)
    def ftuple(lo, hi, act, t, info, prev, blk):
        t[0][0, 0] += 1.0

    @njit(nogil=True)
    def ffive(lo, hi, act, r0, r1, r2, r3, r4, info, prev, blk):
        r0.f0[0, 0] += 1.0

    @njit(nogil=True)
    def fflat(lo, hi, act, k, info, prev, blk):
        k.a0[0, 0] += 1.0

    @njit(nogil=True)
    def fnested(lo, hi, act, k, info, prev, blk):
        k.r0.f0[0, 0] += 1.0

    fields8 = [f"f{i}" for i in range(8)]
    five = [record_class(f"R{r}", fields8)(*arr[:8]) for r in range(5)]
    flat = record_class("Flat", names[:40])(*arr[:40])
    nested = record_class("Nested", [f"r{i}" for i in range(5)])(*five)
    tup = tuple(arr[:40])
    rows = {
        "43 positional arrays": lambda: f43(0, 1, *arr),
        "a tuple of 40 arrays + 4 arrays": lambda: ftuple(0, 1, act, tup, info, prev, blk),
        "five records side by side + 4 arrays": lambda: ffive(0, 1, act, *five, info, prev, blk),
        "one record of 40 arrays + 4 arrays": lambda: fflat(0, 1, act, flat, info, prev, blk),
        "one record of five records + 4 arrays (shipped)": lambda: fnested(0, 1, act, nested, info, prev, blk),
    }
    print("| boundary | us per call (median) |\n|---|---|")
    for label, f in rows.items():
        print(f"| {label} | {per_call(f):.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
