"""Where first use's compilation goes: each numba function's own compile time (its callees' compiles
excluded) for ``gym.make("BUVDepth-v0")``, a reset and a step, in a fresh process on an empty cache.

    python scripts/compile_times.py [--min 0.05]

numba reports each compilation as a "numba:compile" event (``numba.core.event``); a function that
calls another one compiles it inside its own, so the listener subtracts the nested compiles. The
total is the first use of ``buv-gym bench`` (import, compile, first step), measured the same way.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import sys, time
t_start = time.perf_counter()
from numba.core import event

own, stack = {}, []


class Nested(event.Listener):
    def on_start(self, ev):
        if ev.kind == "numba:compile":
            stack.append((ev.data["dispatcher"].py_func.__qualname__, time.perf_counter(), [0.0]))

    def on_end(self, ev):
        if ev.kind == "numba:compile":
            name, t0, nested = stack.pop()
            dt = time.perf_counter() - t0
            own[name] = own.get(name, 0.0) + dt - nested[0]
            if stack:
                stack[-1][2][0] += dt


event.register("numba:compile", Nested())
import gymnasium as gym
import buv_gym  # noqa: F401

env = gym.make("BUVDepth-v0")
env.reset(seed=0)
env.step(env.action_space.sample())
total = time.perf_counter() - t_start
least = float(sys.argv[1])
for name, t in sorted(own.items(), key=lambda kv: -kv[1]):
    if t >= least:
        print(f"{t:6.2f} s  {name}")
print(f"{sum(own.values()):6.2f} s  all compilation; first use (import, compile, first step) {total:.2f} s")
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--min", type=float, default=0.05, help="list functions of at least this many seconds")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        subprocess.run([sys.executable, "-c", CHILD, str(args.min)], env=env, check=True)


if __name__ == "__main__":
    main()
