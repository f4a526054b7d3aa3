"""The registry of a journal's live workers: a kernel lock per worker, its in-flight trials listed beside it."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import socket
import uuid
from collections.abc import Iterator
from pathlib import Path


class _JournalWorkers:
    """The live workers of a journal: each holds ``flock`` on ``<dir>/<id>.lock`` while it lives,
    lists its in-flight trial numbers in ``<dir>/<id>.trials`` and the number of its whole-trial
    draws being evaluated (not in the journal yet) in ``<dir>/<id>.pending`` (both replaced
    atomically): other workers count those as in flight, so that they do not ask them again.

    A worker counts the study and publishes what it will ask holding the lock ``<dir>/.claim``
    (:meth:`claim`), so that no two workers ever ask the same missing trials: the journal's study
    ends with exactly its total, at any batch size."""

    def __init__(self, journal: Path) -> None:
        self.dir = Path(str(journal) + ".workers")
        self.dir.mkdir(exist_ok=True)
        self.id = f"{socket.gethostname()}-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        tmp = self.dir / f".{self.id}.new"
        self._fd = os.open(tmp, os.O_RDWR | os.O_CREAT, 0o644)
        fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.replace(tmp, self.dir / f"{self.id}.lock")  # visible only once locked
        self._list = self.dir / f"{self.id}.trials"
        self._pending = self.dir / f"{self.id}.pending"
        self.owned: set[int] = set()
        self.pending_count = 0  # this worker's whole-trial draws being evaluated
        self.others_pending = 0  # ... and other live workers', at the last survey

    def own(self, numbers: set[int]) -> None:
        if numbers == self.owned:
            return  # listed already (no list file reads as none listed)
        self.owned = set(numbers)
        tmp = self.dir / f".{self.id}.trials.tmp"
        tmp.write_text(" ".join(map(str, sorted(numbers))))
        os.replace(tmp, self._list)

    @contextlib.contextmanager
    def claim(self) -> Iterator[None]:
        """Held while this worker counts the study and publishes its next batch (:meth:`pending`)."""
        fd = os.open(self.dir / ".claim", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)  # released by the kernel however its holder dies
            yield
        finally:
            os.close(fd)

    def pending(self, count: int) -> None:
        """Publish ``count`` draws being evaluated, stored only once evaluated (0: none)."""
        if count == self.pending_count:
            return
        self.pending_count = count
        tmp = self.dir / f".{self.id}.pending.tmp"
        tmp.write_text(str(count))
        os.replace(tmp, self._pending)

    def close(self) -> None:
        for p in (self._list, self._pending, self.dir / f"{self.id}.lock"):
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

    @staticmethod
    def _count(path: Path) -> int:
        try:
            return max(0, int(path.read_text()))
        except (OSError, ValueError):
            return 0

    def survey(self) -> tuple[set[int], set[int], int]:
        """(trials listed by live workers, trials listed by dead ones, number of other live workers);
        :attr:`others_pending` is set to the other live workers' draws being evaluated; a dead
        worker's files are removed."""
        live, dead, others = set(self.owned), set(), 0
        self.others_pending = 0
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
                        self.others_pending += self._count(self.dir / f"{wid}.pending")
                        continue
                    raise
                dead |= self._numbers(self.dir / f"{wid}.trials")
                for p in (self.dir / f"{wid}.trials", self.dir / f"{wid}.pending", lock):
                    with contextlib.suppress(OSError):
                        p.unlink()
            finally:
                os.close(fd)
        return live, dead, others
