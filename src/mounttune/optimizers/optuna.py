"""``optuna``: multi-objective optuna (NSGA-II by default, TPE or GP), persisted, batched, many workers.

Constraints go through optuna's public constraint interface: each trial gets its normalised constraint
values G = (value − limit)/|limit| (:func:`~mounttune.optimizers.constraints.normalised_constraints`,
feasible when ≤ 0) in the format of :meth:`optuna.trial.FrozenTrial.set_constraint`, under the
constraint's name, before it is told; every optuna sampler reads them from the trial (optuna 5 deprecated the samplers'
``constraints_func`` argument for this). Journals written before keep their constraints under
optuna's older list format, which :attr:`optuna.trial.FrozenTrial.constraints` still reads.

Persistence: by default the study lives in a journal file, ``<results>/optuna.journal``
(:class:`optuna.storages.JournalStorage` on a :class:`~optuna.storages.journal.JournalFileBackend`);
``storage`` takes any optuna storage URL instead (``sqlite:///...``, ``postgresql+psycopg2://...``).
``trials`` is the *total* number of completed trials wanted in the study, however many processes
work on it: running the same study again continues it, keeping every earlier trial, and adds only
what is missing (raise ``trials`` to add more). The optuna study name carries a fingerprint of the
problem (car, road, objectives, constraints, variables), so an edited study never mixes with trials
of an earlier definition (``mounttune study`` names studies itself and compares definitions instead).

Many workers (processes on one or many machines) may run one study at once:

* before each batch a worker counts the study's COMPLETE and in-flight (RUNNING) trials and asks
  only what is missing, so the study ends with ``trials`` complete ones; two workers that count at
  the same moment may both ask the last batch — the overshoot is at most one batch per other worker;
  a worker stops only when the study holds ``trials`` complete trials (it waits for others' in-flight
  trials, which may still fail);
* dead workers are found without touching live ones' trials. On a database (:class:`optuna.storages.RDBStorage`)
  through optuna's heartbeats (``heartbeat_interval``, ``grace_period``): a trial whose worker stopped
  beating is failed by :func:`optuna.storages.fail_stale_trials` and retried by
  :class:`optuna.storages.RetryFailedTrialCallback` (a trial created by a worker killed before its
  first heartbeat is taken as lost once older than :data:`ORPHAN_FACTOR` grace periods — mounttune's
  trials take milliseconds). optuna's journal store has no heartbeat, so
  each worker holds a kernel lock (``flock``) on its own file in ``<journal>.workers/`` for as long
  as it lives and lists its in-flight trials beside it: a worker whose lock is free is dead, its
  listed RUNNING trials are failed and retried the same way; a RUNNING trial no worker lists (killed
  between ask and listing, or left by an older mounttune) is failed once older than the grace period;
* a tell on a trial another worker already closed is skipped (``skip_if_finished``), never an error;
* a storage that stops answering (a database restart) is retried with exponential backoff for up to
  :data:`RETRY_WINDOW_S` seconds; trials evaluated meanwhile are told once it is back;
* SIGINT and SIGTERM stop a worker after its current batch (a second signal stops at once): its
  evaluated trials are told, the others are told FAIL, none is left RUNNING; :class:`Interrupted`
  (a :class:`KeyboardInterrupt`) is raised afterwards with the signal's number.

The journal file is written under an ``flock`` lock (``optuna.journal.flock``), which the kernel
releases when its holder dies however it dies, so a crash never blocks the next run (optuna's
default symlink lock, left behind by SIGKILL, makes the next run wait for its grace period, or
forever with a relative path). A journal whose last record was cut (full disk, interrupted copy) is
repaired up to its last complete record, with a one-line warning and a copy of the damaged file
kept beside it; a journal damaged anywhere else is refused with a message saying where.

Speed: trials are asked in batches of ``batch`` (by default one NSGA-II generation), evaluated
together by the vectorised exact H2 path, then told one by one, so a batch is never lost to an
interruption after it was evaluated. A trial's cost is the storage's, so the round trips are cut
with optuna's public API. The sampler draws on an in-memory copy of the study's trials counted
before each batch (:class:`_Mirror`; NSGA-II is given the problem's search space instead of
inferring it, :func:`_fixed_space`), so no draw reads the stored trials — on a database every
worker's batch in flight — back. Each draw becomes a RUNNING trial written through the storage
(``create_new_trial``: one journal record with its parameters and the sampler's attributes; on a
database a bare trial, its heartbeat, then its parameters, outside the lock optuna holds on the
study while numbering a trial), and is told through the storage by its id (the constraints with
``set_trial_system_attr`` in the format ``FrozenTrial.set_constraint`` produces, then
``set_trial_state_values``): optuna's ask, suggest and tell read the trial back several times.
The drawn trials are optuna's own: tests compare every store and sampler against optuna's own
batched ask/tell loop. Each count reads the study once; a database worker re-beats a trial only as
it nears the grace period (:class:`_Heartbeats`).
Trials with non-finite objectives (unstable designs) and trials
whose evaluation raised are told FAIL with their parameters and a ``fail_reason`` user attribute;
after ``max(100, trials)`` failures in a row the run stops with an :class:`InputError` (every design
fails: check the variables' bounds).
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import fcntl
import hashlib
import importlib
import inspect
import json
import math
import os
import random
import shutil
import signal
import socket
import sys
import threading
import time
import uuid
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ..errors import InputError
from .constraints import constraint_scale, normalised_constraints
from .contract import (
    Optimizer,
    Problem,
    Progress,
    Settings,
)
from .front import Candidates, Front, Provenance

__all__ = [
    "HEARTBEAT_INTERVAL_S",
    "GRACE_PERIOD_S",
    "Interrupted",
    "JOURNAL",
    "OPTIMIZER",
    "OptunaSettings",
    "RETRY_WINDOW_S",
    "SAMPLERS",
    "StoredStudy",
    "WORKER_ATTR",
    "iter_trials",
    "failure_cap",
    "open_study",
    "optuna_study_name",
    "repair_journal",
    "run",
    "stored_front",
]

SAMPLERS: tuple[str, ...] = ("nsga2", "tpe", "gp")
JOURNAL = "optuna.journal"  # the journal file's name in the results folder
HEARTBEAT_INTERVAL_S = 2  # a database worker records the heartbeat of its in-flight trials this often
GRACE_PERIOD_S = 10  # ... and a trial whose heartbeat is older than this is failed (journal: unlisted trials)
RETRY_WINDOW_S = 120.0  # how long a worker keeps retrying a storage that stopped answering
WORKER_ATTR = "mounttune.worker:"  # study attribute prefix of a worker's record (``record_worker``)
ORPHAN_FACTOR = 3  # database: a RUNNING trial older than this many grace periods is taken as lost
MAX_RETRY = 3  # a failed-by-heartbeat trial is retried this many times (RetryFailedTrialCallback)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped an optuna run (after closing its batch); ``signum`` says which."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


@dataclass(frozen=True)
class OptunaSettings(Settings):
    """``trials``: total completed trials wanted; ``sampler``: one of :data:`SAMPLERS`;
    ``population``: NSGA-II population (≥ 2); ``batch``: trials asked and evaluated together
    (default: one population); ``storage``: an optuna storage URL (default: the journal file)."""

    optimizer: ClassVar[str] = "optuna"
    trials: int = 2000
    sampler: str = field(default="nsga2", metadata={"choices": SAMPLERS})
    population: int = field(default=50, metadata={"minimum": 2})
    batch: int | None = None
    storage: str | None = None


def optuna_study_name(problem: Problem, base: str, sampler: str) -> str:
    """``<base>-<sampler>-<fingerprint>``: fingerprint = 10 hex digits of the problem definition."""
    fp = getattr(problem, "fingerprint", None)
    text = fp() if callable(fp) else repr((problem.variables, problem.objectives, problem.constraint_names, list(problem.limits)))
    return f"{base}-{sampler}-{hashlib.sha256(text.encode()).hexdigest()[:10]}"


def failure_cap(trials: int) -> int:
    """Failed trials in a row after which a run gives up: every design fails."""
    return max(100, trials)


def _sbx() -> Any:
    """Simulated binary crossover (Deb & Agrawal 1995): on the default study it lifts the 2000-trial
    hypervolume from ~98.4 % to ~98.9 % of the grid reference against optuna's uniform crossover."""
    import optuna

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.nsgaii.SBXCrossover()


def _sampler(name: str, seed: int | None, population: int, space: dict[str, Any] | None = None) -> Any:
    """The optuna sampler ``name``; ``space``: the problem's distributions (:func:`_distributions`),
    given to NSGA-II so that it need not infer them (:func:`_fixed_space`)."""
    import optuna

    if name == "nsga2":
        nsga2 = optuna.samplers.NSGAIISampler(population_size=population, seed=seed, crossover=_sbx())
        return nsga2 if space is None else _fixed_space(nsga2, space)
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True)
    if name == "gp":
        try:
            # GPSampler imports torch only at its first model draw (optuna 5): check it here,
            # not after n_startup_trials trials
            importlib.import_module("torch")
            return optuna.samplers.GPSampler(seed=seed)
        except ImportError as exc:  # GPSampler needs torch
            raise InputError("optimizer.optuna.sampler", "gp", f"have its dependencies installed ({exc})") from None
    raise InputError("optimizer.optuna.sampler", name, "be one of " + ", ".join(SAMPLERS))


def _distributions(problem: Problem) -> dict[str, Any]:
    """The problem's variables as optuna distributions, sorted by name (optuna's search-space order)."""
    from optuna.distributions import FloatDistribution

    return {v.name: FloatDistribution(v.low, v.high, log=v.log) for v in sorted(problem.variables, key=lambda v: v.name)}


def _fixed_space(sampler: Any, space: dict[str, Any]) -> Any:
    """The NSGA-II ``sampler`` with its relative search space given instead of inferred.

    NSGA-II infers it on every trial as the intersection of the distributions of the study's
    completed trials (:class:`optuna.search_space.IntersectionSearchSpace`), reading every unfinished
    trial from the storage again: on a database, with a batch of trials in flight, the largest part
    of a trial's cost. Every trial of a mounttune study suggests the same variables, so from the
    first completed trial on that intersection is the problem's space, returned here without a
    storage read; before it (generation 0) NSGA-II has no parents and samples every variable
    independently whatever the space, so the trials drawn are the same (a test checks that the
    fronts are identical).
    """
    import optuna

    base = optuna.samplers.BaseSampler

    class FixedSpace(base):  # type: ignore[misc,valid-type]
        def __init__(self) -> None:
            self.inner, self.space = sampler, {k: d for k, d in space.items() if not d.single()}

        def infer_relative_search_space(self, study: Any, trial: Any) -> dict[str, Any]:
            return dict(self.space)

        def sample_relative(self, study: Any, trial: Any, search_space: dict[str, Any]) -> dict[str, Any]:
            return self.inner.sample_relative(study, trial, search_space)

        def sample_independent(self, study: Any, trial: Any, name: str, distribution: Any) -> Any:
            return self.inner.sample_independent(study, trial, name, distribution)

        def before_trial(self, study: Any, trial: Any) -> None:
            self.inner.before_trial(study, trial)

        def after_trial(self, study: Any, trial: Any, state: Any, values: Any) -> None:
            self.inner.after_trial(study, trial, state, values)

        def reseed_rng(self) -> None:
            self.inner.reseed_rng()

    return FixedSpace()


class _Mirror:
    """A study's sampler, run on an in-memory copy of the study's trials (every store).

    Drawing a trial's parameters on a database itself makes the sampler read every unfinished
    trial of the study back (NSGA-II once or twice per trial: its parent population, its generation;
    TPE and GP on every draw: they take in-flight trials as pending points), and all workers'
    in-flight batches are unfinished: the cost per trial grows with the number of workers. Here the
    trials the worker counts before each batch anyway are copied into an in-memory study where the
    sampler draws; each draw becomes a RUNNING trial of the stored study holding its parameters and
    the sampler's system attributes (written through the storage: no ask, no suggest, no read-back).
    The journal and the in-memory store take the same path (one worker loop; on the journal one
    record per new trial instead of four).

    The copy holds what the sampler would read on the database while it draws the batch:

    * the COMPLETE trials, copied once each in number order with their system attributes
      (NSGA-II's generation, the constraints);
    * the batch drawn so far, RUNNING: TPE (``constant_liar``, optuna 5's default) and GP read the
      RUNNING trials and their relative parameters, so each draw of a batch sees the earlier ones
      (a draw told FAIL at once hid it from the later ones: their draws differed from the journal's);
    * stand-ins, RUNNING, for the RUNNING trials of the count (other workers' in-flight trials),
      as of that count — for TPE and GP only (``pending``): NSGA-II reads only COMPLETE trials.

    The batch and the stand-ins are told FAIL at the next :meth:`sync`, whose trials bring the
    completed ones back as COMPLETE copies: TPE, GP and NSGA-II read no FAIL trial, and the trials
    they read keep their order (number order on the database) in the copy for one worker. With
    several workers a trial that completes after higher-numbered ones is copied after them: the
    draws then take other random numbers from the same distribution, not the journal path's.
    """

    def __init__(self, sampler: Any, problem: Problem, pending: bool = True) -> None:
        import optuna

        self.storage = optuna.storages.InMemoryStorage()
        self.study = optuna.create_study(storage=self.storage, directions=["minimize"] * len(problem.objectives), sampler=sampler)
        self._study_id = self.storage.get_study_id_from_name(self.study.study_name)
        self._variables = problem.variables
        self._seen: set[int] = set()  # numbers of the database's COMPLETE trials copied
        self._open: list[int] = []  # numbers in the copy of its RUNNING trials (draws, stand-ins)
        self._pending = pending  # stand-ins for RUNNING trials (samplers that read them: TPE, GP)

    def sync(self, trials: list[Any]) -> None:
        """Bring the copy to ``trials`` (frozen trials of the database study, counted before the
        batch): the draws and stand-ins of the last batch are told FAIL, the COMPLETE trials not
        copied yet are copied, and each RUNNING one gets a RUNNING stand-in.

        Called before every batch, with no trial of this worker's batch RUNNING among ``trials``
        (its RUNNING draws stand for them).
        """
        from optuna.trial import TrialState, create_trial

        for number in self._open:
            self.study.tell(number, state=TrialState.FAIL)
        self._open.clear()
        new = sorted((t for t in trials if t.state == TrialState.COMPLETE and t.number not in self._seen), key=lambda t: t.number)
        for t in new:
            self.study.add_trial(create_trial(values=t.values, params=t.params, distributions=t.distributions, system_attrs=t.system_attrs))
            self._seen.add(t.number)
        for t in sorted((t for t in trials if self._pending and t.state == TrialState.RUNNING), key=lambda t: t.number):
            # its relative parameters (system attributes) or parameters are what TPE and GP read
            stand_in = create_trial(state=TrialState.RUNNING, params=t.params, distributions=t.distributions, system_attrs=t.system_attrs)
            self._open.append(self.storage.get_trial_number_from_id(self.storage.create_new_trial(self._study_id, template_trial=stand_in)))

    def draw(self) -> tuple[dict[str, float], dict[str, Any]]:
        """One trial's parameters (the problem's variables) and the system attributes the sampler set;
        the draw stays RUNNING in the copy until the next :meth:`sync`."""
        t = self.study.ask()
        params = {v.name: t.suggest_float(v.name, v.low, v.high, log=v.log) for v in self._variables}
        attrs = self.storage.get_trial_system_attrs(self.storage.get_trial_id_from_study_id_trial_number(self._study_id, t.number))
        self._open.append(t.number)
        return params, dict(attrs)


def _storage_errors() -> tuple[type[BaseException], ...]:
    """What opening a storage raises when the storage, not mounttune, is at fault."""
    import sqlalchemy.exc

    # URL, dialect and server errors (sqlalchemy); a missing database driver (ImportError); a
    # journal file that cannot be created or opened (OSError); optuna's schema-version mismatch;
    # a journal optuna cannot replay (ValueError, KeyError)
    return (sqlalchemy.exc.SQLAlchemyError, ImportError, OSError, RuntimeError, ValueError, KeyError)


OPEN_WINDOW = 60.0  # s: how long opening a database storage retries a refused connection (a restart)


def _is_transient(exc: BaseException) -> bool:
    """Whether ``exc`` says the storage is briefly unreachable (a database restart): a connection
    error of sqlalchemy, raised as such or wrapped by optuna (``StorageInternalError`` from a commit)."""
    import sqlalchemy.exc

    seen: BaseException | None = exc
    for _ in range(5):
        if seen is None:
            return False
        if isinstance(seen, (sqlalchemy.exc.OperationalError, sqlalchemy.exc.InterfaceError)):
            return True
        if isinstance(seen, sqlalchemy.exc.DBAPIError) and seen.connection_invalidated:
            return True
        seen = seen.__cause__ or seen.__context__
    return False


# ----- the journal file: a lock the kernel releases, repair of a cut tail, a registry of workers ---
def _warn(message: str) -> None:
    print(f"mounttune: warning: {message}", file=sys.stderr, flush=True)


def repair_journal(path: Path, warn: Callable[[str], None] = _warn) -> int:
    """Check the journal ``path`` (call it holding the journal lock); return its number of records.

    A cut last record (no final newline, or a last line that is not JSON) is removed: the file is
    copied to ``<path>.damaged-<time>`` first, the complete records are kept, and ``warn`` gets one
    line saying how many. A damaged record followed by others is refused (:class:`InputError`):
    dropping it would replay the later ones out of context.
    """
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return 0
    if not data:
        return 0
    lines = data.split(b"\n")
    tail = lines.pop()  # after the last newline: b"" when the file ends with one
    bad = [i for i, line in enumerate(lines) if not _is_record(line)]
    if bad and bad[0] < len(lines) - 1:
        i = bad[0]
        raise InputError(
            "optuna journal",
            str(path),
            f"be an undamaged optuna journal (record {i + 1} of {len(lines)} is not valid JSON and records follow it; "
            f"restore a backup, or keep the first {i} records with `head -n {i}` if they are all you need)",
        )
    keep = lines[:-1] if bad else lines
    if not tail and not bad:
        return len(lines)
    stamp = _dt.datetime.now().strftime("%Y%m%dT%H%M%S")
    backup = path.with_name(f"{path.name}.damaged-{stamp}-{os.getpid()}")
    shutil.copyfile(path, backup)
    text = b"".join(line + b"\n" for line in keep)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.repair")
    with open(tmp, "wb") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    cut = len(lines) + (1 if tail else 0) - len(keep)
    warn(f"optuna journal {path} ended in a cut record; repaired: kept its {len(keep)} complete records, dropped {cut} (damaged copy: {backup.name})")
    return len(keep)


def _is_record(line: bytes) -> bool:
    try:
        return isinstance(json.loads(line), dict)
    except ValueError:
        return False


def _journal_lock_class() -> type:
    from optuna.storages.journal import JournalFileOpenLock

    class FlockJournalLock(JournalFileOpenLock):  # type: ignore[misc]
        """A journal lock held with ``flock`` on ``<journal>.flock``: the kernel releases it when its
        holder exits, however it exits, so a crash never leaves a lock behind; taken, it also cuts a
        partial record a dead writer left at the end of the journal (a full disk), so nothing is ever
        appended onto one."""

        def __init__(self, journal: str) -> None:
            super().__init__(journal, grace_period=None)
            self._journal = Path(journal)
            self._lock_path = journal + ".flock"
            self._fd: int | None = None
            self.check_tail = True  # off while open_study repairs the whole journal itself
            self._mutex = threading.Lock()  # one holder per process (flock is per open file)

        def acquire(self) -> bool:
            self._mutex.acquire()
            try:
                fd = os.open(self._lock_path, os.O_RDWR | os.O_CREAT, 0o644)
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX)
                    if self.check_tail:
                        _cut_partial_tail(self._journal)
                except BaseException:
                    os.close(fd)
                    raise
                self._fd = fd
                return True
            except BaseException:
                self._mutex.release()
                raise

        def release(self) -> None:
            fd, self._fd = self._fd, None
            if fd is not None:
                os.close(fd)  # closing the descriptor releases the flock
                self._mutex.release()

    return FlockJournalLock


def _cut_partial_tail(journal: Path) -> None:
    """Truncate ``journal`` to its last newline if a writer died mid-record (holding the lock)."""
    try:
        with open(journal, "rb+") as f:
            size = f.seek(0, os.SEEK_END)
            if size == 0:
                return
            f.seek(size - 1)
            if f.read(1) == b"\n":
                return
            start = max(0, size - (1 << 20))
            f.seek(start)
            chunk = f.read()
            cut = chunk.rfind(b"\n")
            if cut < 0 and start > 0:
                return  # a record longer than 1 MiB: leave it to repair_journal at the next open
            keep = start + cut + 1 if cut >= 0 else 0
            stamp = _dt.datetime.now().strftime("%Y%m%dT%H%M%S")
            backup = journal.with_name(f"{journal.name}.damaged-{stamp}-{os.getpid()}.tail")
            backup.write_bytes(chunk[cut + 1 :] if cut >= 0 else chunk)
            _warn(f"optuna journal {journal}: removed a partial record ({size - keep} bytes, kept in {backup.name}) a dead writer left at its end")
            f.truncate(keep)
    except FileNotFoundError:
        return


class _JournalWorkers:
    """The live workers of a journal: each holds ``flock`` on ``<dir>/<id>.lock`` while it lives and
    lists its in-flight trial numbers in ``<dir>/<id>.trials`` (replaced atomically)."""

    def __init__(self, journal: Path) -> None:
        self.dir = Path(str(journal) + ".workers")
        self.dir.mkdir(exist_ok=True)
        self.id = f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        tmp = self.dir / f".{self.id}.new"
        self._fd = os.open(tmp, os.O_RDWR | os.O_CREAT, 0o644)
        fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.replace(tmp, self.dir / f"{self.id}.lock")  # visible only once locked
        self._list = self.dir / f"{self.id}.trials"
        self.owned: set[int] = set()

    def own(self, numbers: set[int]) -> None:
        self.owned = set(numbers)
        tmp = self.dir / f".{self.id}.trials.tmp"
        tmp.write_text(" ".join(map(str, sorted(numbers))))
        os.replace(tmp, self._list)

    def close(self) -> None:
        for p in (self._list, self.dir / f"{self.id}.lock"):
            with contextlib.suppress(OSError):
                p.unlink()
        with contextlib.suppress(OSError):
            os.close(self._fd)

    @staticmethod
    def _numbers(path: Path) -> set[int]:
        try:
            return {int(x) for x in path.read_text().split()}
        except (OSError, ValueError):
            return set()

    def survey(self) -> tuple[set[int], set[int], int]:
        """(trials listed by live workers, trials listed by dead ones, number of other live workers);
        a dead worker's files are removed."""
        live, dead, others = set(self.owned), set(), 0
        for lock in self.dir.glob("*.lock"):
            wid = lock.name[: -len(".lock")]
            if wid == self.id:
                continue
            try:
                fd = os.open(lock, os.O_RDWR)
            except OSError:
                continue
            try:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError as exc:
                    if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                        others += 1
                        live |= self._numbers(self.dir / f"{wid}.trials")
                        continue
                    raise
                dead |= self._numbers(self.dir / f"{wid}.trials")
                for p in (self.dir / f"{wid}.trials", lock):
                    with contextlib.suppress(OSError):
                        p.unlink()
            finally:
                os.close(fd)
        return live, dead, others


# ----- opening a study -------------------------------------------------------------------------
@dataclass
class StoredStudy:
    """An open optuna study and how it is stored: ``kind`` is ``journal``, ``rdb`` or ``memory``."""

    study: Any
    storage: Any
    where: str
    kind: str
    journal: Path | None = None
    grace_period: float = GRACE_PERIOD_S


def _rdb_storage(url: str, heartbeat_interval: int, grace_period: int) -> Any:
    """An :class:`optuna.storages.RDBStorage` with heartbeats; optuna's schema creation races when
    workers start together on a fresh database (``duplicate key value violates unique constraint
    "pg_type_typname_nsp_index"``), so a failed creation is retried a few times after a random pause."""
    import optuna
    import sqlalchemy.exc

    kwargs: dict[str, Any] = {"heartbeat_interval": heartbeat_interval, "grace_period": grace_period}
    callback = _retry_callback()
    params = inspect.signature(optuna.storages.RDBStorage).parameters
    kwargs["heartbeat_stale_trial_callback" if "heartbeat_stale_trial_callback" in params else "failed_trial_callback"] = callback
    rng = random.Random()
    for attempt in range(10):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                return optuna.storages.RDBStorage(url, **kwargs)
        except (sqlalchemy.exc.IntegrityError, sqlalchemy.exc.ProgrammingError):
            if attempt == 9:
                raise
            time.sleep(rng.uniform(0.05, 0.3) * (attempt + 1))
    raise AssertionError("unreachable")


def _retry_callback() -> Any:
    """optuna's callback that enqueues a failed trial's parameters again (``RetryFailedTrialCallback``,
    renamed ``RetryHeartbeatStaleTrialCallback`` in optuna 4.9)."""
    import optuna

    cls = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None) or optuna.storages.RetryFailedTrialCallback
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return cls(max_retry=MAX_RETRY)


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
    def connect() -> tuple[Any, Any]:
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
            store = JournalStorage(JournalFileBackend(str(journal), lock_obj=lock))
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
        return study, store

    try:
        # a database that is restarting refuses connections for a moment: retry for OPEN_WINDOW s
        deadline, delay = time.monotonic() + OPEN_WINDOW, 0.05
        while True:
            try:
                study, store = connect()
                break
            except Exception as exc:
                if kind != "rdb" or not _is_transient(exc) or time.monotonic() > deadline:
                    raise
                time.sleep(delay * random.uniform(0.5, 1.5))
                delay = min(2 * delay, 2.0)
    except InputError:
        raise
    except KeyError as exc:
        if not create:
            raise InputError(field_name, where, f"hold the optuna study {name!r} (create it with `mounttune study create`)") from None
        raise InputError(field_name, where, f"be a readable optuna storage (KeyError: {exc})") from None
    except _storage_errors() as exc:
        raise InputError(field_name, where, f"be a reachable optuna storage ({type(exc).__name__}: {exc})") from None
    return StoredStudy(study, store, where, kind, journal, grace_period)


# ----- running ----------------------------------------------------------------------------------
class _Signals:
    """SIGINT/SIGTERM set a flag (the loop stops after its batch); a second one raises at once."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self._old: dict[int, Any] = {}

    def __enter__(self) -> _Signals:
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        if self.signum is not None:
            raise Interrupted(signum)
        self.signum = signum

    def __exit__(self, *exc: Any) -> None:
        for s, old in self._old.items():
            signal.signal(s, old)


class _Heartbeats:
    """Records the heartbeats of a database worker's in-flight trials: at once, then again once a
    trial's last beat is older than ``max(interval, grace/3)`` (checked every ``interval/2`` s).

    optuna's own heartbeat thread beats every trial every interval; a worker's batch stays in flight
    for seconds when several workers share the cores (a batch of 50 at 4 workers: ≈ 3 s), and a beat
    is a database transaction: beating only what could come near the grace period saves one or two
    transactions per trial, and a live trial's last beat is still never older than
    ``max(interval, grace/3) + interval/2`` (4.3 s at the defaults, against a grace period of 10 s;
    1.5 s at interval 1 s and grace 2 s)."""

    def __init__(self, stored: StoredStudy, interval: float) -> None:
        self._storage = stored.storage
        self._last: dict[int, float] = {}  # storage id of an in-flight trial → time of its last beat (monotonic)
        self._refresh = max(float(interval), stored.grace_period / 3)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._interval = float(interval) / 2
        self._thread = threading.Thread(target=self._beat, name="mounttune-heartbeat", daemon=True)
        self._thread.start()

    def add(self, tid: int) -> None:
        """Beat now for the trial of storage id ``tid``, and later while it is in flight."""
        self._storage.record_heartbeat(tid)
        with self._lock:
            self._last[tid] = time.monotonic()

    def discard(self, tid: int) -> None:
        with self._lock:
            self._last.pop(tid, None)

    def _beat(self) -> None:
        while not self._stop.wait(self._interval):
            with self._lock:
                now = time.monotonic()
                due = [tid for tid, last in self._last.items() if now - last >= self._refresh]
            for tid in due:
                try:
                    self._storage.record_heartbeat(tid)
                except Exception:  # the database is away: the main loop retries and reports
                    break
                with self._lock:
                    if tid in self._last:
                        self._last[tid] = time.monotonic()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


class _Retry:
    """Calls a storage operation, retrying transient failures with exponential backoff for up to
    ``window`` seconds (a database restart); stops retrying once a signal asked the run to stop."""

    def __init__(self, window: float, signals: _Signals, where: str, field_name: str) -> None:
        self.window, self.signals, self.where, self.field_name = window, signals, where, field_name
        self.retries = 0

    def __call__(self, fn: Callable[[], Any]) -> Any:
        deadline, delay = time.monotonic() + self.window, 0.05
        while True:
            try:
                return fn()
            except Exception as exc:
                if not _is_transient(exc):
                    raise
                if time.monotonic() > deadline:
                    raise InputError(self.field_name, self.where, f"answer within {self.window:g} s ({type(exc).__name__}: {str(exc).splitlines()[0]})") from None
                if self.signals.signum is not None:
                    raise Interrupted(self.signals.signum) from None
                self.retries += 1
                time.sleep(delay * random.uniform(0.5, 1.5))
                delay = min(2 * delay, 2.0)


def _sweep(stored: StoredStudy, workers: _JournalWorkers | None, trials: list[Any], own_numbers: set[int], own_ids: set[int], study_id: int) -> bool:
    """Fail (and retry) the RUNNING trials of dead workers among ``trials`` (the study's trials, just
    read); never a live worker's (this one's: ``own_numbers`` on the journal, ``own_ids``, storage
    ids, on a database). Whether any was failed here (then ``trials`` is out of date); trials failed
    by optuna's heartbeat check are not counted: the next read sees them."""
    import optuna
    from optuna.trial import TrialState

    study = stored.study
    running = [t for t in trials if t.state == TrialState.RUNNING]
    now = _dt.datetime.now()
    if stored.kind == "rdb":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)
        # a worker killed between creating a trial and recording its first heartbeat leaves a RUNNING
        # trial that no heartbeat will ever fail: taken as lost once older than ORPHAN_FACTOR grace
        # periods (the age first: the storage id costs a query and only old trials need one)
        old = [t for t in running if t.datetime_start is not None and (now - t.datetime_start).total_seconds() > ORPHAN_FACTOR * stored.grace_period]
        lost = [t.number for t in old if stored.storage.get_trial_id_from_study_id_trial_number(study_id, t.number) not in own_ids]
        _fail_and_retry(study, lost)
        return bool(lost)
    if workers is None:
        return False
    if not running:
        workers.survey()  # still clear dead workers' files
        return False
    live, dead, others = workers.survey()
    failed = []
    for t in running:
        if t.number in live or t.number in own_numbers:
            continue
        age = (now - t.datetime_start).total_seconds() if t.datetime_start is not None else math.inf
        # unlisted: killed between its ask and its listing, or left by an older mounttune; with no
        # other worker alive it is certainly an orphan, otherwise once older than the grace period
        if t.number in dead or others == 0 or age > stored.grace_period:
            failed.append(t.number)
    _fail_and_retry(study, failed)
    return bool(failed)


def _fail_and_retry(study: Any, numbers: list[int]) -> None:
    """Tell the RUNNING trials ``numbers`` FAIL and enqueue their parameters again (as the heartbeat
    path does with RetryFailedTrialCallback); a trial another worker closed first is skipped."""
    import optuna
    from optuna.trial import TrialState

    if not numbers:
        return
    failed = []
    for number in numbers:
        try:
            study.tell(number, state=TrialState.FAIL)
        except (ValueError, optuna.exceptions.UpdateFinishedTrialError):
            continue  # another worker closed it first
        failed.append(number)
    if failed:
        retry = _retry_callback()
        by_number = {t.number: t for t in study.get_trials(deepcopy=False)}
        for number in failed:
            retry(study, by_number[number])


def _constraint_attrs(names: tuple[str, ...], g: np.ndarray) -> dict[str, float]:
    """The system attributes :meth:`optuna.trial.FrozenTrial.set_constraint` stores for the normalised
    constraints ``g`` (shape (c,)) named ``names``: optuna's own format, written by the caller
    straight to the storage (one write each, no read-back)."""
    from optuna.trial import TrialState, create_trial

    trial = create_trial(state=TrialState.RUNNING, constraints={n: float(v) for n, v in zip(names, g)})
    return dict(trial.system_attrs)


def _evaluate(problem: Problem, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str | None]]:
    """F, C of the designs X and, per design, why it failed (None if it did not): a batch whose
    evaluation raises is evaluated design by design, so only the designs that raise fail."""
    m, c = len(problem.objectives), len(problem.constraint_names)
    try:
        ev = problem.evaluate(X)
        F, C = np.asarray(ev.F, dtype=float).reshape(len(X), m), np.asarray(ev.C, dtype=float).reshape(len(X), c)
        reasons: list[str | None] = [None] * len(X)
    except Exception:
        F, C, reasons = np.full((len(X), m), np.nan), np.full((len(X), c), np.nan), []
        for i, x in enumerate(X):
            try:
                ev = problem.evaluate(x[None, :])
                F[i], C[i] = np.ravel(ev.F), np.ravel(ev.C)
                reasons.append(None)
            except Exception as exc:
                reasons.append(f"evaluation raised {type(exc).__name__}: {exc}")
    for i in range(len(X)):
        if reasons[i] is None and not np.all(np.isfinite(F[i])):
            reasons[i] = "non-finite objectives (an unstable design)"
    return F, C, reasons


def run(
    problem: Problem,
    settings: OptunaSettings,
    seed: int | None = 0,
    progress: Progress | None = None,
    results_dir: str | Path | None = None,
    study_name: str = "study",
    stop_after: int | None = None,
    storage_field: str = "optimizer.optuna.storage",
    exact_name: str | None = None,
    create: bool = True,
    heartbeat_interval: int = HEARTBEAT_INTERVAL_S,
    grace_period: int = GRACE_PERIOD_S,
    retry_window: float = RETRY_WINDOW_S,
    worker: int = 0,
    on_batch: Callable[[int], None] | None = None,
    record_worker: bool = False,
) -> Front:
    """Run (or continue) the optuna study of ``problem`` until it holds ``settings.trials`` complete
    trials; see the module docstring.

    ``progress(completed, trials)`` after every batch. ``results_dir`` holds the journal when
    ``settings.storage`` is not set (neither: in memory); ``study_name`` is the base of the optuna
    study name, or ``exact_name`` the whole name (``create=False``: the study must exist);
    ``stop_after`` stops after that many new trials in this call (used to test interruption);
    ``storage_field`` names the storage setting as the user gave it, for errors; ``worker`` (≥ 0)
    makes the sampler's seed differ between workers started on one study with one seed;
    ``on_batch(asked)`` is called after each batch is asked, before it is evaluated (tests);
    ``record_worker`` stores a study attribute ``mounttune.worker:<host>-<pid>-<id>`` for this worker
    (what ``mounttune study status`` counts as ``workers_seen``).
    """
    import optuna
    from optuna.trial import TrialState, create_trial

    t0 = time.perf_counter()
    space = _distributions(problem)
    trials, sampler_name, population = settings.trials, settings.sampler, settings.population
    batch = settings.batch if settings.batch is not None else population
    limits = np.asarray(problem.limits, dtype=float)
    names = tuple(problem.constraint_names)
    name = exact_name or optuna_study_name(problem, study_name, sampler_name)
    folder = Path(results_dir) if results_dir is not None else None
    stored = open_study(
        name, len(problem.objectives), settings.storage, folder, storage_field, create, heartbeat_interval, grace_period
    )
    study = stored.study
    cap = failure_cap(trials)
    new = failed_in_row = 0
    resumed = 0
    last_reason = ""
    with contextlib.ExitStack() as stack:
        quiet = stack.enter_context(warnings.catch_warnings())
        # the heartbeat is recorded here for batched ask/tell, which optuna's warning does not foresee
        warnings.filterwarnings("ignore", message="Heartbeat of storage is supposed to be used")
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        # a retried trial (RetryFailedTrialCallback copies system attributes) may already hold the
        # constraints of the failed one: the same design, so the same values
        warnings.filterwarnings("ignore", message="The constraint value is ignored because this constraint")
        del quiet
        signals = stack.enter_context(_Signals())
        retry = _Retry(retry_window, signals, stored.where, storage_field if stored.kind == "rdb" else "optuna journal")
        workers = _JournalWorkers(stored.journal) if stored.journal is not None else None
        if workers is not None:
            stack.callback(workers.close)
        beats = _Heartbeats(stored, heartbeat_interval) if stored.kind == "rdb" else None
        if beats is not None:
            stack.callback(beats.close)
        study_id = retry(lambda: stored.storage.get_study_id_from_name(name))
        storage = stored.storage
        mirror: _Mirror  # set below, once the storage's trials are counted
        # this worker's trials asked and not yet told: storage id → parameters (and, on the journal,
        # → number: other workers learn from the listing which RUNNING trials are alive)
        inflight: dict[int, dict[str, float]] = {}
        numbers: dict[int, int] = {}

        def forget(tid: int) -> None:
            inflight.pop(tid, None)
            numbers.pop(tid, None)
            if beats is not None:
                beats.discard(tid)

        def tell_fail(tid: int, reason: str | None) -> None:
            def op() -> None:
                with contextlib.suppress(optuna.exceptions.UpdateFinishedTrialError):  # closed by another worker
                    if reason:
                        storage.set_trial_user_attr(tid, "fail_reason", reason)
                    storage.set_trial_state_values(tid, TrialState.FAIL)

            retry(op)
            forget(tid)

        def tell_complete(tid: int, f: np.ndarray, g: np.ndarray) -> None:
            def op() -> None:
                # through the storage: optuna's Trial.set_constraint and study.tell read the trial back
                with contextlib.suppress(optuna.exceptions.UpdateFinishedTrialError):  # taken for dead and closed by another worker
                    for attr, value in _constraint_attrs(names, g).items():
                        storage.set_trial_system_attr(tid, attr, value)
                    storage.set_trial_state_values(tid, TrialState.COMPLETE, [float(x) for x in f])

            retry(op)
            forget(tid)

        seen: list[Any] = []  # the study's trials at the last count
        waiting: list[Any] = []  # ... of them WAITING: failed trials enqueued again, asked first

        def counts() -> tuple[int, int, int]:
            # one read of the study per count: on a database every read fetches all workers'
            # unfinished trials again (optuna's cache keeps only finished ones)
            ts = study.get_trials(deepcopy=False)
            if _sweep(stored, workers, ts, set(numbers.values()), set(inflight), study_id):
                ts = study.get_trials(deepcopy=False)
            seen[:] = ts
            waiting[:] = sorted((t for t in ts if t.state == TrialState.WAITING), key=lambda t: t.number)
            done = sum(t.state == TrialState.COMPLETE for t in ts)
            return done, sum(t.state == TrialState.RUNNING for t in ts), len(ts)

        def pop_waiting() -> tuple[int, dict[str, float]] | None:
            """A WAITING trial made this worker's, as optuna's ask does (whoever sets it RUNNING owns
            it), with its parameters; None when none is left."""
            while waiting:
                t = waiting.pop(0)
                tid = storage.get_trial_id_from_study_id_trial_number(study_id, t.number)
                try:
                    if not storage.set_trial_state_values(tid, TrialState.RUNNING):
                        continue  # another worker took it
                except optuna.exceptions.UpdateFinishedTrialError:
                    continue
                params = {**t.system_attrs.get("fixed_params", {}), **t.params}
                missing = [v.name for v in problem.variables if v.name not in params]
                if missing:  # an enqueued trial without all parameters: drawn
                    params.update({n: x for n, x in mirror.draw()[0].items() if n in missing})
                for n in (v.name for v in problem.variables):
                    if n not in t.params:  # stored as optuna's suggest would
                        storage.set_trial_param(tid, n, space[n].to_internal_repr(params[n]), space[n])
                return tid, {v.name: float(params[v.name]) for v in problem.variables}
            return None

        def create_drawn(params: dict[str, float], attrs: dict[str, Any]) -> int:
            """A RUNNING trial holding the drawn ``params`` and the sampler's ``attrs`` (and, on a
            database, beating); its storage id.

            On a database it is created bare, then beats, then is written: optuna locks the study's
            row while it creates a trial (to number it), and a template's parameters and attributes
            would be written under that lock — four workers on two cores then queue on it (measured:
            ≈ 15 % fewer trials per second). Elsewhere one template: one journal record, not four."""
            if stored.kind != "rdb":
                template = create_trial(state=TrialState.RUNNING, params=params, distributions=space, system_attrs=attrs)
                return int(retry(lambda: storage.create_new_trial(study_id, template_trial=template)))
            tid = int(retry(lambda: storage.create_new_trial(study_id)))
            if beats is not None:  # from here a killed worker's trial is found by its heartbeat
                retry(lambda: beats.add(tid))

            def write() -> None:
                with contextlib.suppress(optuna.exceptions.UpdateFinishedTrialError):  # closed by another worker
                    for n, x in params.items():
                        storage.set_trial_param(tid, n, space[n].to_internal_repr(x), space[n])
                    for key, value in attrs.items():
                        storage.set_trial_system_attr(tid, key, value)

            retry(write)
            return tid

        try:
            if record_worker:
                wid = workers.id if workers is not None else f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
                record = {"host": socket.gethostname(), "pid": os.getpid(), "worker": worker, "started": _dt.datetime.now().isoformat(timespec="seconds")}
                retry(lambda: study.set_user_attr(f"{WORKER_ATTR}{wid}", record))
            done, running, total = retry(counts)
            resumed = done
            # the sampler's seed: the study's seed, moved on by what the storage already holds (a resumed
            # study continues the random stream instead of replaying it) and by the worker's index
            sampler = _sampler(sampler_name, None if seed is None else seed + total + 7919 * worker, population, space)
            # every store: the sampler draws on the copy (NSGA-II reads only COMPLETE trials, TPE and
            # GP also the RUNNING ones: pending points); its draws are checked equal to optuna's own
            mirror = _Mirror(sampler, problem, pending=sampler_name != "nsga2")
            while stop_after is None or new < stop_after:
                if signals.signum is not None:
                    break
                missing = trials - done - running
                if missing <= 0:
                    if done >= trials:
                        break
                    time.sleep(0.1)  # others' in-flight trials may still fail: wait for them
                    done, running, total = retry(counts)
                    continue
                k = min(batch, missing) if stop_after is None else min(batch, missing, stop_after - new)
                asked: list[int] = []
                mirror.sync(seen)
                for _ in range(k):
                    got = retry(pop_waiting) if waiting else None
                    if got is None:
                        params, attrs = mirror.draw()
                        got = create_drawn(params, attrs), params
                    elif beats is not None:
                        retry(lambda: beats.add(got[0]))
                    inflight[got[0]] = got[1]
                    asked.append(got[0])
                    if workers is not None:
                        numbers[got[0]] = int(storage.get_trial_number_from_id(got[0]))
                # listed once per batch: a trial asked but not yet listed is left alone by other live
                # workers for a grace period, and the batch is asked in milliseconds
                if workers is not None:
                    workers.own(set(numbers.values()))
                if on_batch is not None:
                    on_batch(len(asked))
                X = np.array([[inflight[tid][v.name] for v in problem.variables] for tid in asked]).reshape(len(asked), len(problem.variables))
                F, C, reasons = _evaluate(problem, X)
                G = normalised_constraints(C, limits)
                for tid, f, g, reason in zip(asked, F, G, reasons):
                    if reason is not None:
                        tell_fail(tid, reason)
                        failed_in_row += 1
                        last_reason = reason
                        continue
                    tell_complete(tid, f, g)
                    failed_in_row = 0
                new += k
                if workers is not None:
                    workers.own(set(numbers.values()))
                if failed_in_row >= cap:
                    raise InputError(
                        "study",
                        name,
                        f"have designs that can be evaluated: the last {failed_in_row} trials in a row failed "
                        f"(last reason: {last_reason}); check the variables' bounds",
                    )
                done, running, total = retry(counts)
                if progress is not None:
                    progress(done, trials)
            # the study is complete, but a dead worker's trial may still be RUNNING (its heartbeat or
            # orphan age not yet stale): keep sweeping, bounded, so that no trial is left RUNNING
            limit = time.monotonic() + ORPHAN_FACTOR * stored.grace_period + 5.0
            while stop_after is None and done >= trials and running > 0 and signals.signum is None and time.monotonic() < limit:
                time.sleep(0.5)
                done, running, total = retry(counts)
        finally:
            for tid in list(inflight):  # asked, never told: close them, none left RUNNING
                with contextlib.suppress(Exception):
                    tell_fail(tid, "interrupted")
        if signals.signum is not None:
            raise Interrupted(signals.signum)
        notes = f"optuna {optuna.__version__}; {resumed} completed trials found in storage, {new} asked in this run"
        if retry.retries:
            notes += f"; {retry.retries} storage operations retried"
        info = {"trials": trials, "sampler": sampler_name, "population": population, "batch": batch, "study_name": name, "storage": stored.where}
        return retry(lambda: stored_front(problem, study, info, seed, notes, t0))


def stored_front(
    problem: Problem, study: Any, settings: dict[str, Any], seed: int | None = None, notes: str = "", t0: float | None = None
) -> Front:
    """The front of the COMPLETE trials stored in ``study`` (the candidates in trial-number order);
    ``settings``, ``seed``, ``notes`` go into its provenance, the wall time counts from ``t0``."""
    from optuna.trial import TrialState

    names = tuple(problem.constraint_names)
    limits = np.asarray(problem.limits, dtype=float)
    complete = sorted(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)), key=lambda t: t.number)
    X = np.array([[t.params[v.name] for v in problem.variables] for t in complete]).reshape(len(complete), len(problem.variables))
    F = np.array([t.values for t in complete], dtype=float).reshape(len(complete), len(problem.objectives))
    G = np.array([_constraints(t, names) for t in complete], dtype=float).reshape(len(complete), len(limits))
    C = G * constraint_scale(limits) + limits  # constraint values (SI) back from the normalised ones optuna holds
    wall = time.perf_counter() - t0 if t0 is not None else 0.0
    provenance = Provenance("optuna", settings, seed, len(complete), wall, notes)
    cand = Candidates(X, F, C, tuple(f"trial {t.number}" for t in complete))
    return Front.from_candidates([v.name for v in problem.variables], problem.objectives, problem.constraint_names, limits, cand, provenance)


def _constraints(trial: Any, names: tuple[str, ...]) -> list[float]:
    """A trial's normalised constraints in the problem's order: by name, or by position for journals
    written with optuna's older list format ("0", "1", ...); NaN where a trial has none."""
    values = trial.constraints
    if all(n in values for n in names):
        return [float(values[n]) for n in names]
    if all(str(i) in values for i in range(len(names))):
        return [float(values[str(i)]) for i in range(len(names))]
    return [math.nan] * len(names)


def iter_trials(study: Any) -> Iterator[Any]:
    """Every trial of ``study`` in number order."""
    yield from sorted(study.get_trials(deepcopy=False), key=lambda t: t.number)


OPTIMIZER = Optimizer("optuna", OptunaSettings, run)
