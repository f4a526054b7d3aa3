"""The journal file: a lock the kernel releases (``flock``), repair of a cut tail, appends written together."""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import os
import shutil
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from ...errors import InputError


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
    if not keep and not data.lstrip().startswith(b"{"):  # not a journal cut in its first record: refused, left as it is
        raise InputError("optuna journal", str(path), "be an optuna journal (it holds no JSON record: move it away or remove it)")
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


def _held_backend(inner: Any) -> Any:
    """optuna's journal ``inner`` backend with appends that can be held and written together.

    Inside :meth:`held` every record the journal storage appends (each a complete record of optuna's
    own format, one line) is kept, and at its end all are appended at once: one lock, one write, one
    ``fsync`` for a batch instead of one per record. The records of one call land together in the
    file (other workers' records never between them); a writer killed mid-write leaves a partial
    last line, cut under the lock by the next writer (:func:`_cut_partial_tail`) — the complete
    records before it are kept. Reads go to ``inner`` unchanged. Only records that need nothing
    read back (finished trials written whole) are held: optuna numbers them when it replays them.
    """
    from optuna.storages.journal import BaseJournalBackend

    class HeldJournalBackend(BaseJournalBackend):  # type: ignore[misc]
        def __init__(self) -> None:
            self.inner = inner
            self._held: list[dict[str, Any]] | None = None

        def read_logs(self, log_number_from: int) -> Iterable[dict[str, Any]]:
            return self.inner.read_logs(log_number_from)  # type: ignore[no-any-return]

        def append_logs(self, logs: list[dict[str, Any]]) -> None:
            if self._held is not None:
                self._held.extend(logs)
            else:
                self.inner.append_logs(logs)

        @contextlib.contextmanager
        def held(self) -> Iterator[None]:
            """Hold the appends made inside; write them in one append at the end (also on an error:
            the records held are complete trials)."""
            self._held = []
            try:
                yield
            finally:
                logs, self._held = self._held, None
                if logs:
                    self.inner.append_logs(logs)

    return HeldJournalBackend()
