"""Exceptions shared by the command-line tools, and how they stop on a signal."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any


class UserError(Exception):
    """A problem with what the user asked for; the CLI reports it in one line, exit status 2."""


# -- stopping on a signal -------------------------------------------------------------------
def _interrupt_once(signum: int, frame: Any) -> None:
    """Raise KeyboardInterrupt for the first SIGINT or SIGTERM and ignore the ones after it, so that the
    clean-up the first one starts (a checkpoint saved, a half-written folder removed, a trial marked
    failed in its study) is not itself interrupted."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    raise KeyboardInterrupt


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block, SIGTERM (a scheduler's ``kill``, a CI timeout) stops the process the way Ctrl-C
    does: KeyboardInterrupt, once. The handlers are put back afterwards; outside the main thread,
    where Python takes no handler, nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in before:
        signal.signal(sig, _interrupt_once)
    try:
        yield
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)


@contextlib.contextmanager
def deferred_signals() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends: a write that must not be cut in half (a study's
    journal line and its lock) finishes, and a signal that arrived meanwhile is raised again as the
    block ends, to whatever handler was in place before it. Outside the main thread, where Python takes
    no handler, the block runs unprotected.

    The signals are recorded by a Python handler rather than masked: a process-directed signal goes to
    any thread that does not mask it (numba's and torch's threads among them), so a mask on the main
    thread alone does not hold it, while Python runs every handler in the main thread."""
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    if threading.current_thread() is not threading.main_thread() or None in before.values():
        yield  # (None: a handler set outside Python, which could not be put back)
        return
    held: list[int] = []
    for sig in before:
        signal.signal(sig, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)
        for signum in dict.fromkeys(held):
            signal.raise_signal(signum)


def interrupted_worker(target: Callable[..., Any], *args: Any) -> None:
    """A worker process's entry: ``target(*args)`` under :func:`stop_on_signals`; an interrupt (its own, or
    the SIGTERM its parent forwards) ends it with status 130 and no traceback, after ``target`` has
    cleaned up."""
    try:
        with stop_on_signals():
            target(*args)
    except KeyboardInterrupt:
        sys.exit(130)


def join_workers(procs: Sequence[Any], grace: float = 120.0) -> None:
    """Wait for worker processes; interrupted (Ctrl-C, SIGTERM), forward SIGTERM to the ones still running,
    give them ``grace`` s to clean up, kill what is left, and re-raise."""
    try:
        for p in procs:
            p.join()
    except KeyboardInterrupt:
        for p in procs:
            if p.is_alive():
                p.terminate()
        deadline = time.monotonic() + grace
        for p in procs:
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join()
        raise
