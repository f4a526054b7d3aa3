"""Opening a study on its storage: the journal file, a database URL or memory (:func:`open_study`)."""

from __future__ import annotations

import contextlib
import random
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...errors import InputError
from .journal import _held_backend, _journal_lock_class, _warn, repair_journal
from .rdb import OPEN_WINDOW, _is_transient, _rdb_storage
from .settings import GRACE_PERIOD_S, HEARTBEAT_INTERVAL_S, JOURNAL


_ANSWERED: set[str] = set()  # database storages that answered this process: worth retrying when refused


@dataclass
class StoredStudy:
    """An open optuna study and how it is stored: ``kind`` is ``journal``, ``rdb`` or ``memory``."""

    study: Any
    storage: Any
    where: str
    kind: str
    journal: Path | None = None
    grace_period: float = GRACE_PERIOD_S
    backend: Any = None  # the journal's backend (:func:`_held_backend`): appends written together

    def add_finished(self, trials: list[Any]) -> None:
        """Store the finished ``trials`` (:func:`optuna.trial.create_trial`) with optuna's
        ``study.add_trial``: one record each, on the journal all in one append (one ``fsync``).
        Not used on a database: there optuna writes a template trial row by row in one transaction
        that holds the study's lock (module docstring)."""
        with self.backend.held() if self.backend is not None else contextlib.nullcontext():
            for t in trials:
                self.study.add_trial(t)


def _storage_errors() -> tuple[type[BaseException], ...]:
    """What opening a storage raises when the storage, not mounttune, is at fault."""
    import sqlalchemy.exc

    # URL, dialect and server errors (sqlalchemy); a missing database driver (ImportError); a
    # journal file that cannot be created or opened (OSError); optuna's schema-version mismatch;
    # a journal optuna cannot replay (ValueError, KeyError)
    return (sqlalchemy.exc.SQLAlchemyError, ImportError, OSError, RuntimeError, ValueError, KeyError)


# a database driver's module -> the mounttune extra that installs it
DRIVER_EXTRAS: dict[str, str] = {"psycopg2": "postgresql"}


def missing_driver_rule(exc: ImportError) -> str:
    """The rule an :class:`InputError` states when a storage URL's database driver is not installed.

    optuna re-raises the driver's ImportError as its own ("Failed to import DB access module ..."),
    so the driver's is looked for along the chain of causes.

    >>> missing_driver_rule(ModuleNotFoundError("No module named 'psycopg2'", name="psycopg2"))
    "have its database driver installed: pip install 'mounttune[postgresql]' (No module named 'psycopg2')"
    """
    seen: BaseException | None = exc
    while seen is not None and not (isinstance(seen, ImportError) and seen.name):
        seen = seen.__cause__ or seen.__context__
    driver = seen if isinstance(seen, ImportError) else exc
    extra = DRIVER_EXTRAS.get((driver.name or "").split(".")[0])
    if extra is not None:
        return f"have its database driver installed: pip install 'mounttune[{extra}]' ({driver})"
    return f"have its database driver installed ({driver}; mounttune[postgresql] installs psycopg2 for PostgreSQL)"


def open_study(
    name: str,
    directions: int,
    storage: str | None = None,
    results_dir: Path | None = None,
    storage_field: str = "optimizer.optuna.storage",
    create: bool = True,
    heartbeat_interval: int = HEARTBEAT_INTERVAL_S,
    grace_period: int = GRACE_PERIOD_S,
    warn: Callable[[str], None] = _warn,
) -> StoredStudy:
    """Create (``create``) or load the optuna study ``name`` with ``directions`` minimised objectives.

    ``storage`` is an optuna storage URL; without it the journal ``results_dir/optuna.journal``
    (absolute path, ``flock`` lock, a cut tail repaired); without either, in memory. Any failure of
    the storage raises :class:`InputError` naming it (``storage_field`` for a URL).
    """
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    journal: Path | None = None
    if storage:
        field_name, where, kind = storage_field, storage, "rdb"
    elif results_dir is not None:
        journal = (Path(results_dir) / JOURNAL).absolute()
        field_name, where, kind = "optuna journal", str(journal), "journal"
    else:
        field_name, where, kind = "optuna storage", "in-memory", "memory"
    if journal is not None and not create:
        # a study that must exist: refused before anything is created (no folder, journal or lock left)
        if journal.exists() and not journal.is_file():
            raise InputError(field_name, where, "be an optuna journal file, not a folder or special file")
        if not journal.is_file() or journal.stat().st_size == 0:
            raise InputError(field_name, where, f"hold the optuna study {name!r} (create it with `mounttune study create`)")
    flock = Path(str(journal) + ".flock") if journal is not None else None
    flock_was_there = flock is None or flock.exists()

    def connect() -> tuple[Any, Any, Any]:
        backend = None
        if storage:
            store: Any = _rdb_storage(storage, heartbeat_interval, grace_period)
        elif journal is not None:
            journal.parent.mkdir(parents=True, exist_ok=True)
            legacy = Path(str(journal) + ".lock")  # optuna's symlink lock, left by a crash of an older run
            if legacy.is_symlink() and not legacy.exists():
                legacy.unlink()
            lock = _journal_lock_class()(str(journal))
            lock.check_tail = False
            lock.acquire()
            try:
                repair_journal(journal, warn)
            finally:
                lock.release()
                lock.check_tail = True
            backend = _held_backend(JournalFileBackend(str(journal), lock_obj=lock))
            store = JournalStorage(backend)
        else:
            store = optuna.storages.InMemoryStorage()
        if create:
            study = optuna.create_study(
                study_name=name,
                storage=store,
                directions=["minimize"] * directions,
                load_if_exists=True,
                sampler=optuna.samplers.RandomSampler(seed=0),
            )
        else:
            study = optuna.load_study(study_name=name, storage=store, sampler=optuna.samplers.RandomSampler(seed=0))
        return study, store, backend

    try:
        return _opened(name, where, kind, journal, grace_period, connect, storage, create, field_name)
    except BaseException:
        if not flock_was_there and flock is not None:
            _remove_own_lock(flock)  # refused: the lock file this call made goes too
        raise


def _remove_own_lock(flock: Path) -> None:
    """Remove the journal's lock file that a refused open created, unless someone holds it."""
    import fcntl
    import os

    try:
        fd = os.open(flock, os.O_RDWR)
    except OSError:
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        flock.unlink()
    except OSError:
        pass
    finally:
        os.close(fd)


def _opened(
    name: str, where: str, kind: str, journal: Path | None, grace_period: int, connect: Callable[[], tuple[Any, Any, Any]],
    storage: str | None, create: bool, field_name: str,
) -> StoredStudy:
    """``connect()`` with the retries and refusals of :func:`open_study`."""
    try:
        # a database server that is restarting refuses connections for a moment: a storage that
        # answered this process before is retried for OPEN_WINDOW s; one never reached is refused at
        # once (an unreachable server, a wrong port: no 60 s wait to say so). An SQLite file has no
        # server to restart: only its lock is worth waiting for (another worker writing)
        sqlite = str(storage).lower().startswith("sqlite")
        deadline, delay = time.monotonic() + OPEN_WINDOW, 0.05
        while True:
            try:
                study, store, backend = connect()
                break
            except Exception as exc:
                if kind != "rdb" or not _is_transient(exc) or time.monotonic() > deadline:
                    raise
                if "locked" not in str(exc) if sqlite else storage not in _ANSWERED:
                    raise
                time.sleep(delay * random.uniform(0.5, 1.5))
                delay = min(2 * delay, 2.0)
    except InputError:
        raise
    except ImportError as exc:  # the URL's dialect needs a driver that is not installed
        raise InputError(field_name, where, missing_driver_rule(exc)) from None
    except KeyError as exc:
        if not create:
            raise InputError(field_name, where, f"hold the optuna study {name!r} (create it with `mounttune study create`)") from None
        raise InputError(field_name, where, f"be a readable optuna storage (KeyError: {exc})") from None
    except _storage_errors() as exc:
        raise InputError(field_name, where, f"be a reachable optuna storage ({type(exc).__name__}: {exc})") from None
    if storage:
        _ANSWERED.add(storage)
    return StoredStudy(study, store, where, kind, journal, grace_period, backend)
