"""Ship the finished runs of ``buv-gym sweep`` folders as the pretrained policies (training/pretrained).

    python scripts/ship_pretrained.py runs/sweep_ppo runs/sweep_rest [--algos ppo sac]

Each ``ALGO_seedS`` run's best model (selected on the selection suite during training) and its record
go to ``training/pretrained/ALGO/seedS``; ``index.json`` names each algorithm's best seed (lowest
selection objective). An algorithm's earlier shipped seeds are replaced whole.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from training.shipped import ShippedError, ship


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+", type=Path, help="buv-gym sweep folders")
    ap.add_argument("--algos", nargs="+", default=None, help="only these algorithms (default: all found)")
    args = ap.parse_args(argv)
    try:
        index = ship(args.sweeps, args.algos)
    except ShippedError as exc:
        print(f"ship_pretrained: {exc}", file=sys.stderr)
        return 2
    for rec in index["algos"].values():
        runs = rec["runs"]
        print(
            f"{rec['name']}: seeds {rec['seeds']}, best seed {rec['best_seed']} "
            f"(objective {runs[str(rec['best_seed'])]['objective']:.4g}); "
            + ", ".join(
                f"seed {s}: {r['objective']:.4g} at {r['selected_at_step']} steps, {r['wall_time_s']:.0f} s"
                for s, r in runs.items()
            )
        )
    print(json.dumps({a: r["best_seed"] for a, r in index["algos"].items()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
