"""Step throughput of two checkouts side by side, each against Gymnasium's yardsticks in its own process.

    python scripts/speed_compare.py --before /path/to/old/checkout [--after .] [--rounds 3]

Each round runs one process per checkout (alternating, so that a noisy machine slows both alike),
and each process measures, through the public API only, the single env through ``gym.make`` and
unwrapped against Pendulum-v1 (random actions of a fixed seed, autoresets counted), and the native
vector env at N = 1024 against CartPole-v1's native vector env. It prints the median over rounds of
each figure and of each ratio (the ratios measured inside one process are the figures to compare:
the machine's load moves both sides of a ratio together). The numba cache of each checkout is
warmed first, so compilation is not timed.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

MEASURE = r"""
import json, statistics, time
import gymnasium as gym
import numpy as np
import buv_gym  # noqa: F401


def per_step(step, n, repeats):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            step()
        out.append((time.perf_counter() - t0) / n)
    return statistics.median(out)


def single(env):
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(256)]
    k = [0]

    def step():
        k[0] += 1
        _, _, term, trunc, _ = env.step(actions[k[0] & 255])
        if term or trunc:
            env.reset()

    for _ in range(200):
        step()
    return step


def vector(venv, n):
    venv.reset(seed=0)
    venv.action_space.seed(0)
    actions = [venv.action_space.sample() for _ in range(16)]
    k = [0]

    def step():
        k[0] += 1
        venv.step(actions[k[0] & 15])

    for _ in range(5):
        step()
    return step


buv = gym.make("BUVDepth-v0")
pend = gym.make("Pendulum-v1")
res = {}
s_buv, s_pend = single(buv), single(pend)
u_buv, u_pend = single(buv.unwrapped), single(pend.unwrapped)
for _ in range(3):  # alternating repeats, medians
    for name, f in (("buv", s_buv), ("pendulum", s_pend), ("buv unwrapped", u_buv), ("pendulum unwrapped", u_pend)):
        res.setdefault(name, []).append(1.0 / per_step(f, 4000, 3))
N = 1024
vb = gym.make_vec("BUVDepth-v0", num_envs=N, vectorization_mode="vector_entry_point")
vc = gym.make_vec("CartPole-v1", num_envs=N, vectorization_mode="vector_entry_point")
v_buv, v_cart = vector(vb, N), vector(vc, N)
for _ in range(3):
    res.setdefault("buv vector N=1024", []).append(N / per_step(v_buv, 60, 3))
    res.setdefault("cartpole vector N=1024", []).append(N / per_step(v_cart, 300, 3))
print(json.dumps({k: statistics.median(v) for k, v in res.items()}))
"""

RATIOS = (
    ("single env via gym.make / Pendulum-v1", "buv", "pendulum"),
    ("single env unwrapped / Pendulum-v1 unwrapped", "buv unwrapped", "pendulum unwrapped"),
    ("native vector env N=1024 / CartPole-v1's", "buv vector N=1024", "cartpole vector N=1024"),
)


def run(checkout: Path) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    out = subprocess.run([sys.executable, "-c", MEASURE], env=env, cwd=checkout, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"speed_compare: the measurement failed in {checkout}:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def revision(checkout: Path) -> str:
    """The checkout's commit (and whether its tree has changes), or why there is none."""
    git = ["git", "-C", str(checkout)]
    head = subprocess.run([*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    if head.returncode != 0 or not head.stdout.strip():
        return "not a git checkout"
    dirty = subprocess.run([*git, "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True)
    return head.stdout.strip() + (" (uncommitted changes)" if dirty.stdout.strip() else "")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, help="the earlier checkout (a git worktree)")
    ap.add_argument("--after", type=Path, default=Path(__file__).resolve().parent.parent)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    for d in (args.before, args.after):
        if not (d / "buv_gym" / "__init__.py").is_file():
            print(f"speed_compare: {d} is not a buv-gym checkout", file=sys.stderr)
            return 2
        run(d)  # warm its numba cache
    rows: dict[str, dict[str, list[float]]] = {"before": {}, "after": {}}
    for _ in range(args.rounds):
        for side, d in (("before", args.before), ("after", args.after)):
            for k, v in run(d).items():
                rows[side].setdefault(k, []).append(v)
    med = {side: {k: statistics.median(v) for k, v in r.items()} for side, r in rows.items()}
    print(f"before: {args.before} at {revision(args.before)}; after: {args.after} at {revision(args.after)}")
    print(f"medians over {args.rounds} rounds (steps/s; ratios measured inside each process)\n")
    print("| figure | before | after |")
    print("|---|---|---|")
    for k in med["before"]:
        print(f"| {k}, steps/s | {med['before'][k]:,.0f} | {med['after'][k]:,.0f} |")
    for label, a, b in RATIOS:
        ratio = {side: statistics.median(x / y for x, y in zip(rows[side][a], rows[side][b], strict=True))
                 for side in rows}  # fmt: skip
        print(f"| {label} | {ratio['before']:.3f} | {ratio['after']:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
