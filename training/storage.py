"""Where a study lives: a journal file (default) or an RDB storage (``--storage URL``), checked before
any worker starts, with heartbeats and retries of dead workers' trials."""

from __future__ import annotations

import math
import re
import time
from pathlib import Path
from typing import Any

DEFAULT_STORAGE_TIMEOUT = 10  # s: the longest a worker waits for the --storage database to answer


class StorageError(ValueError):
    """A ``--storage`` URL that is malformed, or whose database cannot be reached in time; the message
    names the URL with its password masked."""


def mask_url(url: str) -> str:
    """``url`` with the password of its ``user:password@`` part replaced by ``***``: everything from the
    ``:`` after the user name to the last ``@`` (a password may hold ``:``, ``/`` or ``@``; masking a
    little too much is the safe side)."""
    m = re.match(r"^([^:/]*://[^:/@]*:)(.*)@", url)
    return f"{m.group(1)}***{url[m.end() - 1 :]}" if m else url


def check_storage_url(url: str) -> Any:
    """The parsed SQLAlchemy URL of a ``--storage`` value (a database server: not SQLite, whose file
    is not safe for parallel workers); StorageError naming the URL otherwise."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError

    shown = mask_url(url)
    if "://" not in url:
        raise StorageError(
            f"--storage must be an SQLAlchemy URL (e.g. postgresql+psycopg2://user@host/db), got {shown}"
        )
    try:
        parsed = make_url(url)
        parsed.port  # noqa: B018  (the port is parsed lazily by some versions)
    except (ArgumentError, ValueError, TypeError) as exc:
        raise StorageError(f"--storage {shown} is not a valid SQLAlchemy URL: {exc}") from None
    if parsed.get_backend_name() == "sqlite":
        raise StorageError(
            f"--storage {shown}: SQLite is not safe for parallel workers (Optuna's advice); use the default journal "
            "file on one host, or PostgreSQL"
        )
    return parsed


def journal_storage(journal: Path, lock: Any = None) -> Any:
    """Optuna's journal-file storage, whose writes are not cut by Ctrl-C or SIGTERM.

    Optuna's file lock cannot be interrupted safely: a KeyboardInterrupt raised between its rename and
    unlink makes its own clean-up fail with FileNotFoundError, which replaces the interrupt, fails the
    trial with a traceback and can leave the lock file behind for the next worker to wait on. Each append
    here runs with the two signals held (:func:`buv_gym.errors.deferred_signals`), so the interrupt arrives
    once the line is written and the lock released. ``lock`` is passed on to the backend (tests)."""
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    from buv_gym.errors import deferred_signals

    class _SignalSafeJournal(JournalFileBackend):
        def append_logs(self, logs: list[dict[str, Any]]) -> None:
            with deferred_signals():
                super().append_logs(logs)

    return JournalStorage(_SignalSafeJournal(str(journal), lock_obj=lock))


def storage_for(
    url: str | None, journal: Path, heartbeat: int = 10, grace: int = 30, timeout: float = DEFAULT_STORAGE_TIMEOUT
) -> Any:
    """A journal file (default) or an RDB storage with heartbeats and retries of dead workers' trials.

    A database URL is checked first (:func:`check_storage_url`) and connected to with a connection
    timeout of ``timeout`` s (the driver's ``connect_timeout``, PostgreSQL and MySQL); a database that
    does not answer within it, or refuses, raises StorageError naming the URL (password masked)."""
    import optuna

    if url is None:
        journal.parent.mkdir(parents=True, exist_ok=True)
        return journal_storage(journal)
    import random
    import warnings

    import sqlalchemy.exc

    parsed = check_storage_url(url)
    shown = mask_url(url)
    connect_args = {}
    if parsed.get_backend_name() in ("postgresql", "mysql", "mariadb"):
        connect_args["connect_timeout"] = max(1, math.ceil(timeout))
    retry = (
        getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None) or optuna.storages.RetryFailedTrialCallback
    )
    for attempt in range(8):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                return optuna.storages.RDBStorage(
                    url, engine_kwargs={"connect_args": connect_args, "pool_pre_ping": True},
                    heartbeat_interval=heartbeat, grace_period=grace, heartbeat_stale_trial_callback=retry(max_retry=3),
                )  # fmt: skip
        except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.ProgrammingError):
            # two workers creating the tables of a new database at once: one wins, the other retries
            if attempt == 7:
                raise
            time.sleep(0.2 + random.random())
        except ImportError as exc:  # the URL's database driver is not installed
            raise StorageError(
                f"--storage {shown}: {exc} (is its database driver installed? pip install -e '.[tune]')"
            ) from None
        except (sqlalchemy.exc.SQLAlchemyError, OSError, ValueError) as exc:
            first = str(getattr(exc, "orig", None) or exc).strip().splitlines()
            raise StorageError(
                f"--storage {shown}: the database did not answer within {timeout:g} s or refused: "
                f"{first[0] if first else type(exc).__name__}"
            ) from None
    raise AssertionError("unreachable")


class _NoInterruptTraceback:
    """A logging filter: Optuna's warning that a trial failed keeps its line but drops the traceback when
    the failure was an interrupt (Ctrl-C or SIGTERM), which is no error in the objective."""

    def filter(self, record: Any) -> bool:
        if record.exc_info and record.exc_info[0] is KeyboardInterrupt:
            record.exc_info = None
            record.exc_text = None
        return True


def quiet_interrupts() -> None:
    """Install :class:`_NoInterruptTraceback` on Optuna's log handlers (once a process)."""
    import logging

    import optuna

    optuna.logging.get_logger("optuna")  # makes sure Optuna's default handler exists
    for handler in logging.getLogger("optuna").handlers:
        if not any(isinstance(f, _NoInterruptTraceback) for f in handler.filters):
            handler.addFilter(_NoInterruptTraceback())
