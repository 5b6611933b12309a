"""The command line's argument helpers: argparse types, output folders and files, extras.

At the bottom of the project's layers, so that every command module imports it and none imports the
command line's top (``buv_gym.cli``): a one-line error parser, ``whole_number``, ``check_out_dir``,
``check_out_file``, ``output_dir`` (removes what a failed command made) and ``require_extra``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import shutil
import tempfile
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
