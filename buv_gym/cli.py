"""The buv-gym command line: reproduce the paper, benchmark controllers, train, measure throughput.

A user mistake (a bad option, file or number) ends with one line on stderr naming the
problem and exit status 2, never a traceback, and leaves no output folder behind. The
``reproduce`` and ``bench`` commands run on the plain install; ``train`` and ``benchmark``
need the ``train`` extra and say so when it is missing.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from buv_gym.errors import UserError

MAX_SEED = 2**32 - 1


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error (argparse prints the whole usage first)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def parse_known_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        ns, rest = super().parse_known_args(args, namespace)
        # argparse takes "--option=--" as an empty list without calling the option's type: refuse it
        for action in self._actions:
            if action.nargs is None and action.option_strings and getattr(ns, action.dest, None) == []:
                self.error(f"argument {action.option_strings[0]}: expected one value, got '--'")
        return ns, rest


def whole_number(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in [lo, hi]; ``1e6`` and ``1_000_000`` are accepted."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            try:
                f = float(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
            if not (f == f and abs(f) != float("inf") and f.is_integer()):
                raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
            value = int(f)
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"must be a whole number in [{lo}, {hi}], got {text}")
        return value

    parse.__name__ = "whole number"
    return parse


def missing_modules(modules: Sequence[str]) -> list[str]:
    """Those of ``modules`` that cannot be imported (an extra that is not installed)."""
    missing = []
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError:
            missing.append(name)
    return missing


def require_extra(command: str, extra: str, modules: Sequence[str]) -> None:
    """UserError naming the extra to install if any of ``modules`` cannot be imported."""
    missing = missing_modules(modules)
    if missing:
        raise UserError(
            f"'buv-gym {command}' needs the {extra} extra ({', '.join(missing)} not installed): "
            f'pip install -e ".[{extra}]" in the buv-gym folder, or pip install "buv-gym[{extra}]"'
        )


def check_out_dir(path: str | Path, option: str = "--out") -> Path:
    """Refuse an output folder that is a file, lies below a file or cannot be written (nothing is made)."""
    p = Path(path)
    if str(path).strip() == "":
        raise UserError(f"{option} must not be empty")
    if p.exists() and not p.is_dir():
        raise UserError(f"{option} {p} is a file, not a folder")
    ancestor = p.absolute()
    while not ancestor.exists():
        if ancestor.parent == ancestor:
            break
        ancestor = ancestor.parent
    if ancestor.exists() and not ancestor.is_dir():
        raise UserError(f"{option} {p} cannot be made: {ancestor} is a file")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise UserError(f"{option} {p} cannot be written: no permission to write in {ancestor}")
    # the permission bits do not tell everything (a read-only or virtual file system, root): try it
    top = _outermost_missing(p)
    try:
        p.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=p, prefix=".write-test-"):
            pass
    except OSError as exc:
        raise UserError(f"{option} {p} cannot be written: {exc.strerror or exc}") from None
    finally:
        if top is not None:
            shutil.rmtree(top, ignore_errors=True)
    return p


def _outermost_missing(path: Path) -> Path | None:
    """The outermost folder of ``path`` that does not exist yet (None if ``path`` exists)."""
    top = None
    p = path.absolute()
    while not p.exists() and p.parent != p:
        top = p
        p = p.parent
    return top


def check_out_file(path: str | Path, option: str) -> Path:
    """Refuse an output file that is a folder or whose folder does not exist or cannot be written."""
    p = Path(path)
    if p.is_dir():
        raise UserError(f"{option} {p} is a folder, not a file")
    parent = p.absolute().parent
    if not parent.is_dir():
        raise UserError(f"{option} {p} cannot be written: its folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UserError(f"{option} {p} cannot be written: no permission to write in {parent}")
    return p


@contextlib.contextmanager
def output_dir(path: Path, option: str = "--out") -> Iterator[Path]:
    """Create ``path`` (and missing parents) for a command's output; if the command fails, remove
    what this made, so that a rejected or failed command leaves no empty or partial folder."""
    check_out_dir(path, option)  # has tried to write there
    top = _outermost_missing(path)  # the outermost folder this call creates
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        if top is not None:
            shutil.rmtree(top, ignore_errors=True)
        raise UserError(f"{option} {path} cannot be written: {exc.strerror or exc}") from None
    try:
        yield path
    except BaseException:
        if top is not None:
            shutil.rmtree(top, ignore_errors=True)
        raise


def _cmd_reproduce(args: argparse.Namespace) -> int:
    out = check_out_dir(args.out)
    from buv_gym.reproduce import reproduce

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
    from buv_gym.bench import register_cli as register_bench
    from training.cli import register_cli as register_training

    register_training(sub, helps)
    register_bench(sub, helps["bench"])
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    args.argv = argv  # what was asked, recorded by `train` so a run can be repeated
    try:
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
