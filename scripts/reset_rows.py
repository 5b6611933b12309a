"""The reset rows of ``buv-gym bench`` (this checkout's ``buv_gym/cli/bench.py``) against whichever
``buv_gym`` is first on the path: the same measurement for an older checkout, whose bench has no such rows.

    python scripts/reset_rows.py                               # this checkout
    cd OLD && PYTHONPATH=OLD python /path/to/scripts/reset_rows.py   # an older one (its own numba cache)

Prints the vector env's reset of all 1024 sub-envs (us a sub-env) and of one, and the single env's
reset (us), medians of 5 repetitions; and the cost of one scalar ``Generator.uniform`` and one
``Generator.random`` call (a reset draws a few dozen scalars a vehicle).
"""

from __future__ import annotations

import importlib.util
import timeit
from pathlib import Path

import numpy as np

import buv_gym

BENCH = Path(__file__).resolve().parent.parent / "buv_gym" / "cli" / "bench.py"


def main() -> None:
    spec = importlib.util.spec_from_file_location("bench_rows", BENCH)
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    rows = {k: v for k, v in bench.vector_profile(1024, 5, 20).items() if "reset" in k}
    rows.update({k: v for k, v in bench.step_profile(5, 2000).items() if "reset" in k})
    print(f"buv_gym from {Path(buv_gym.__file__).parent}")
    for k, v in rows.items():
        print(f"{k}: {v:.1f}")
    rng = np.random.default_rng(0)
    for label, call in (("rng.uniform(0.0, 1.0)", lambda: rng.uniform(0.0, 1.0)), ("rng.random()", rng.random)):
        print(f"{label}: {min(timeit.repeat(call, number=20_000, repeat=5)) / 20_000 * 1e6:.2f} us a call")


if __name__ == "__main__":
    main()
