"""The buv-gym command line: reproduce the paper, benchmark controllers, train, measure throughput.

A user mistake (a bad option, file or number) ends with one line on stderr naming the
problem and exit status 2, never a traceback, and leaves no output folder behind. The
``reproduce`` and ``bench`` commands run on the plain install; ``train`` and ``benchmark``
need the ``train`` extra and say so when it is missing.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

from buv_gym.args import MAX_SEED, Parser, check_out_dir, output_dir, whole_number
from buv_gym.errors import UserError, stop_on_signals


def _cmd_reproduce(args: argparse.Namespace) -> int:
    out = check_out_dir(args.out)
    from baselines.reproduce import reproduce

    t0 = time.perf_counter()
    with output_dir(out):
        _, checks, figures = reproduce(out, seed=args.seed, preset=args.preset)
    for c in checks:
        print(f"[{'ok' if c.passed else 'NO'}] {c.target}: {c.measured} ({c.rule})")
    print(f"wrote {len(figures)} figures, metrics.json and metrics.md to {out} in {time.perf_counter() - t0:.1f} s")
    return 0


COMMANDS = (
    ("reproduce", "Run the paper's scenario with PID, SMC and SMC without trim correction; write its figures."),
    ("benchmark", "Score PID, SMC and trained models on a seeded scenario suite (needs the train extra)."),
    ("tune", "Tune PID/SMC gains or PPO/SAC/TD3 hyperparameters with Optuna, on one machine or many (tune extra)."),
    ("sweep", "Train a grid of algorithms x seeds over an Optuna study, on one machine or many (tune, train extras)."),
    ("train", "Train a stable-baselines3 depth controller, or resume a run (needs the train extra)."),
    ("bench", "Measure throughput: env steps per second, memory, first use, PPO frames per second."),
)


def build_parser() -> Parser:
    parser = Parser(
        prog="buv-gym",
        description="Depth control of the ABPP2 biomimetic underwater vehicle: reproduce the paper, "
        "benchmark controllers, train learned ones, measure throughput.",
        epilog="Run 'buv-gym COMMAND --help' for the options of a command. reproduce and bench work on the "
        'plain install; train and benchmark need the train extra (pip install -e ".[train]").',
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    helps = dict(COMMANDS)
    p = sub.add_parser("reproduce", help=helps["reproduce"], description=helps["reproduce"])
    p.add_argument("--out", default="results/paper", help="output folder (default: results/paper)")
    p.add_argument(
        "--seed",
        type=whole_number(0, MAX_SEED),
        default=0,
        help="env seed, 0..2^32-1 (default: 0; the paper scenario has no randomness)",
    )
    p.add_argument(
        "--preset",
        choices=("paper", "full"),
        default="paper",
        help="physics preset: 'paper' (the paper's assumptions: the fin frequency acts at once, quasi-steady "
        "thrust, no hull lift or waterplane) or 'full' (BUVDepth-v0's default model) (default: paper)",
    )
    p.set_defaults(func=_cmd_reproduce)
    from buv_gym.cli.bench import register_cli as register_bench
    from buv_gym.cli.training import register_cli as register_training
    from buv_gym.cli.tuning import register_cli as register_tuning

    register_training(sub, helps)
    register_tuning(sub, helps)
    register_bench(sub, helps["bench"])
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv  # what was asked, recorded by `train` so a run can be repeated
    try:
        with stop_on_signals():  # SIGTERM stops a command as Ctrl-C does: its clean-up runs
            return int(args.func(args))
    except UserError as exc:
        message = " ".join(str(exc).split())  # one line, whatever the message holds
        print(f"buv-gym {args.command}: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"buv-gym {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
