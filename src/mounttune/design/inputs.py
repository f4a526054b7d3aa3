"""The files a study reads besides itself (a mount file, a vehicle file, a road profile), each with
the sha256 of its contents, recorded while the study is parsed (:func:`recording`, :func:`note_input`).

A stored study compares them (``mounttune study``): a file whose contents changed defines another
problem even when every number the study file writes is the same.
"""

from __future__ import annotations

import contextlib
import hashlib
from collections.abc import Iterator
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path

__all__ = ["InputFile", "note_input", "recording"]


@dataclass(frozen=True)
class InputFile:
    """A file a study read: the ``field`` that names it and its ``path`` as the study file writes
    them (``car.mount``, ``mount.toml``), and the sha256 of its bytes (hex)."""

    field: str
    path: str
    sha256: str


_RECORD: ContextVar[list[InputFile] | None] = ContextVar("mounttune_study_inputs", default=None)


@contextlib.contextmanager
def recording() -> Iterator[list[InputFile]]:
    """The files read by :func:`note_input` calls inside the block, in the order read."""
    files: list[InputFile] = []
    token = _RECORD.set(files)
    try:
        yield files
    finally:
        _RECORD.reset(token)


def note_input(field: str, written: str, file: Path) -> None:
    """Record that the study read ``file`` (named ``written`` by ``field``), once it was read."""
    files = _RECORD.get()
    if files is None:
        return
    try:
        digest = hashlib.sha256(Path(file).read_bytes()).hexdigest()
    except OSError as exc:  # read a moment ago: gone since (its reader said what it found)
        digest = f"unreadable ({exc.strerror})"
    files.append(InputFile(field, written, digest))
