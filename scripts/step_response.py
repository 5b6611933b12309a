"""Each shipped seed's step from the surface to one depth: how fast it gets there and how hard it drives.

    python scripts/step_response.py [--algo ppo] [--depth 2.0] [--duration 120] [--seed 3]

For every seed of ALGO in training/pretrained/index.json (and the tuned PID and SMC beside them): one
episode of the ``constant`` scenario to ``--depth`` m (the class defaults: calm water, nominal vehicle),
run as the benchmark runs a policy (deterministic, with the observation interface it was trained with);
prints the time at which the depth first comes within 10 cm of the setpoint, the mean commanded fin
frequency until then, and the error at the end. Needs the train extra.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def summary(traj: dict[str, np.ndarray], depth: float) -> tuple[float, float, float]:
    """(time to within 10 cm s, mean fin frequency until then Hz, final error m) of one episode."""
    d, f, t = traj["depth"], traj["fin_frequency_left"], traj["time"]
    near = np.flatnonzero(np.abs(d - depth) < 0.1)
    first = float(t[near[0]]) if near.size else math.nan
    until = t <= (first if near.size else t[-1])
    return first, float(f[until][1:].mean()), float(d[-1] - depth)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algo", default="ppo")
    ap.add_argument("--depth", type=float, default=2.0, help="setpoint, m (default: 2)")
    ap.add_argument("--duration", type=float, default=120.0, help="episode length, s (default: 120)")
    ap.add_argument("--seed", type=int, default=3, help="the episode's seed (default: 3)")
    args = ap.parse_args(argv)
    from baselines import PID, SMC
    from buv_gym.evaluation.rollout import run_episode
    from training.benchmark import SB3Policy
    from training.shipped import PRETRAINED_DIR, read_index

    rec = read_index()["algos"].get(args.algo)
    if rec is None:
        raise SystemExit(f"step_response: no shipped algorithm {args.algo!r} in training/pretrained/index.json")
    kw = {"scenario": "constant", "target_depth": args.depth, "episode_duration": args.duration}
    policies = [("PID (tuned)", PID.tuned()), ("SMC (tuned)", SMC.tuned())]
    policies += [(f"{rec['name']} seed {s}", SB3Policy(PRETRAINED_DIR / args.algo / f"seed{s}" / "best_model.zip"))
                 for s in rec["seeds"]]  # fmt: skip
    print(f"from the surface to {args.depth} m ({args.duration:.0f} s, episode seed {args.seed})")
    print("| controller | within 10 cm at, s | mean fin frequency until then, Hz | error at the end, m |")
    print("|---|---|---|---|")
    for name, policy in policies:
        first, freq, err = summary(run_episode(policy, kw, seed=args.seed), args.depth)
        print(f"| {name} | {first:.1f} | {freq:.2f} | {err:+.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
