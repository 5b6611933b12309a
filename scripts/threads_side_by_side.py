"""A threaded vector env's steps per second alone and with a second process doing the same beside it.

    python scripts/threads_side_by_side.py [--n 1024] [--seconds 8]

The native vector env at N vehicles (from 512 it steps on worker threads) is stepped with random
actions for ``--seconds`` s in one process, then in two processes at once: on a machine with as many
cores as threads per process, the second run has twice as many busy threads as cores, the case where a
thread that spins while it waits can hold the core its partner needs. Prints each process's steps/s.
"""

from __future__ import annotations

import argparse
import subprocess
import sys

STEP = r"""
import sys, time
import gymnasium as gym
import buv_gym  # noqa: F401
n, seconds = int(sys.argv[1]), float(sys.argv[2])
v = gym.make_vec("BUVDepth-v0", num_envs=n, vectorization_mode="vector_entry_point")
v.reset(seed=0)
v.action_space.seed(0)
actions = [v.action_space.sample() for _ in range(16)]
for a in actions:
    v.step(a)
t0, steps = time.perf_counter(), 0
while time.perf_counter() - t0 < seconds:
    for a in actions:
        v.step(a)
    steps += len(actions)
print(f"{steps / (time.perf_counter() - t0):.0f}")
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--seconds", type=float, default=8.0)
    args = ap.parse_args(argv)
    cmd = [sys.executable, "-c", STEP, str(args.n), str(args.seconds)]
    subprocess.run(cmd, check=True, capture_output=True)  # compile and fill the numba cache first
    alone = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip()
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    both = [p.communicate()[0].strip() for p in procs]
    print(f"N = {args.n}, steps/s: alone {alone}; two processes side by side {both[0]} and {both[1]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
