"""``buv-gym`` command line: reproduce the paper, benchmark, train.

A user mistake (bad argument, missing file) ends with a one-line error and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from buv_gym.errors import UserError


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from buv_gym.reproduce import reproduce

    t0 = time.perf_counter()
    _, checks, figures = reproduce(Path(args.out), seed=args.seed)
    for c in checks:
        print(f"[{'ok' if c.passed else 'NO'}] {c.target}: {c.measured} ({c.rule})")
    print(
        f"wrote {len(figures)} figures, metrics.json and metrics.md to {args.out} in {time.perf_counter() - t0:.1f} s"
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="buv-gym", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("reproduce", help="run the paper scenario for PID, SMC and SMC-notC; write figures and metrics")
    p.add_argument("--out", default="results/paper", help="output folder (default: results/paper)")
    p.add_argument("--seed", type=int, default=0, help="env seed (the scenario has no randomness by default)")
    p.set_defaults(func=_cmd_reproduce)
    from buv_gym.bench import register_cli as register_bench
    from training.cli import register_cli as register_training

    register_training(sub)
    register_bench(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv  # what was asked, recorded by `train` so a run can be repeated
    try:
        return int(args.func(args))
    except UserError as exc:
        print(f"buv-gym {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"buv-gym {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
