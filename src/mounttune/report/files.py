"""Writing result files: outputs checked before any work, sets written all-or-nothing, OS errors as one line.

* :func:`check_output_dir` and :func:`check_output_file` are called by a command *before* it computes
  anything: a path that names a file where a folder is needed, a folder under a file, an unwritable
  or impossible location (a NUL byte, a name over 255 bytes, ``/proc``) or a figure suffix matplotlib
  cannot write raises :class:`~mounttune.errors.InputError` naming the flag or key the user wrote.
  They change nothing on disk (writability is probed with a temporary file that is removed at once).
* :func:`write_set` writes several files as one result set: every file to a hidden temporary next to
  its target, then all renamed into place; on any failure or interrupt (KeyboardInterrupt included)
  the temporaries are removed and the previous set is left as it was.
* Every ``OSError`` of a write becomes an :class:`InputError` naming the path and ``strerror``.
"""

from __future__ import annotations

import glob
import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "atomic_write_text",
    "plain_text",
    "check_output_dir",
    "check_output_file",
    "NAME_MAX",
    "PLOT_SUFFIXES",
    "save_figure",
    "temporary_path",
    "write_set",
]

PLOT_SUFFIXES: tuple[str, ...] = (".png", ".pdf", ".svg")
NAME_MAX = 255  # bytes per path component on common file systems (ext4, APFS, NTFS)
_TMP_OVERHEAD = 24  # ".<stem>.<pid>.tmp<suffix>": the temporary's name is this much longer


def _text(path: str | Path) -> str:
    return os.fspath(path)


def _rule_for(exc: OSError) -> str:
    return f"be writable ({exc.strerror or exc})"


def check_output_dir(path: str | Path, field: str, names: Iterable[str] = ()) -> Path:
    """Check that ``path`` is, or can be created as, a writable folder; change nothing on disk.

    Parameters
    ----------
    path : str or Path
        The output folder (it and missing parents are created when the results are written).
    field : str
        The flag or key as the user wrote it (``--out``), for the error message.
    names : iterable of str
        Files the folder will receive; none may exist there as a folder.

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    InputError
        ``--out must <rule>, got '<path>'`` naming the problem (a file in the way, permission denied, ...).
    """
    p = Path(path)
    shown = _text(path)
    if "\0" in shown:
        raise InputError(field, shown, "not contain a NUL byte")
    for part in p.parts:  # before any system call: they fail with ENAMETOOLONG on such a path
        if len(part.encode("utf-8", "surrogateescape")) > NAME_MAX:
            raise InputError(field, shown, f"have path components of at most {NAME_MAX} bytes")
    try:
        if p.exists() and not p.is_dir():
            raise InputError(field, shown, "name a folder, not an existing file")
        existing = p
        while not existing.exists():  # the nearest existing ancestor receives the new folders
            if existing.parent == existing:
                break
            existing = existing.parent
        if not existing.is_dir():
            raise InputError(field, shown, f"be a folder path, but {_text(existing)!r} is a file")
        for name in names:
            if (p / name).is_dir():
                raise InputError(field, shown, f"not hold a folder named {name!r} (a result file goes there)")
        # os.access is no answer for root, read-only mounts or /proc: probe with a real file
        try:
            fd, probe = tempfile.mkstemp(prefix=".mounttune-probe-", dir=existing)
        except OSError as exc:
            raise InputError(field, shown, f"be in a writable folder ({_text(existing)!r}: {exc.strerror or exc})") from None
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(field, shown, _rule_for(exc)) from None
    return p


def check_output_file(path: str | Path, field: str, suffixes: tuple[str, ...] = PLOT_SUFFIXES) -> Path:
    """Check that ``path`` can receive an output file with one of ``suffixes``; change nothing on disk.

    The suffix decides the format (``.png``, ``.pdf``, ``.svg`` for figures; ``()`` accepts any); the folder is checked
    as by :func:`check_output_dir` (missing folders are created when the file is written).

    Raises
    ------
    InputError
        naming ``field``: an unknown suffix, a folder at ``path``, an unwritable location.
    """
    p = Path(path)
    shown = _text(path)
    if "\0" in shown:
        raise InputError(field, shown, "not contain a NUL byte")
    if suffixes and p.suffix.lower() not in suffixes:  # () accepts any name (a text output)
        raise InputError(field, shown, "end in " + ", ".join(suffixes))
    if len(p.name.encode("utf-8", "surrogateescape")) > NAME_MAX - _TMP_OVERHEAD:
        raise InputError(field, shown, f"have a file name of at most {NAME_MAX - _TMP_OVERHEAD} bytes")
    try:
        is_dir = p.is_dir()
    except OSError as exc:
        raise InputError(field, shown, _rule_for(exc)) from None
    if is_dir:
        raise InputError(field, shown, "name a file, not a folder")
    try:
        check_output_dir(p.parent, field)
    except InputError as exc:  # report the path the user gave, not its folder
        rule = exc.rule
        if rule.startswith("name a folder"):
            rule = f"be in a folder, but {_text(p.parent)!r} is a file"
        raise InputError(field, shown, rule) from None
    return p


def temporary_path(path: Path) -> Path:
    """A hidden sibling of ``path`` with the same suffix (so writers that go by it still work)."""
    return path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process (EPERM): alive
        return True
    return True


def sweep_stale_temporaries(targets: Iterable[Path]) -> list[Path]:
    """Remove the temporaries (:func:`temporary_path`) of ``targets`` that a writer killed by SIGKILL
    or SIGTERM left behind: only files named exactly ``.<stem>.<pid>.tmp<suffix>`` for a target of
    this set, whose ``pid`` is not this process and is not a live process of this machine; the
    removed paths."""
    removed = []
    for target in targets:
        target = Path(target)
        prefix, end = f".{target.stem}.", f".tmp{target.suffix}"
        try:
            names = [q for q in target.parent.glob(f".{glob.escape(target.stem)}.*.tmp{glob.escape(target.suffix)}")]
        except OSError:
            continue
        for q in names:
            pid = q.name[len(prefix): len(q.name) - len(end)]
            if not pid.isdigit() or int(pid) == os.getpid() or _alive(int(pid)) or not q.is_file() or q.is_symlink():
                continue
            try:
                q.unlink()
                removed.append(q)
            except OSError:
                pass
    return removed


def _make_parents(paths: Iterable[Path]) -> list[Path]:
    """Create the missing folders of ``paths``; return those created, deepest first."""
    made: list[Path] = []
    for parent in {p.parent for p in paths}:
        chain = []
        d = parent
        while not d.exists():
            chain.append(d)
            d = d.parent
        for d in reversed(chain):
            d.mkdir()
            made.append(d)
    return sorted(made, key=lambda d: len(d.parts), reverse=True)


def write_set(
    writers: Mapping[Path, Callable[[Path], object]], field: str = "output", remove: Iterable[Path] = ()
) -> list[Path]:
    """Write a result set all-or-nothing.

    Parameters
    ----------
    writers : mapping of Path to callable
        Target path → ``write(tmp)`` that writes that file's content to the temporary path ``tmp``.
    field : str
        The flag or key that named the location (``--out``), for the error message.
    remove : iterable of Path
        Files of an older set that this set replaces but does not rewrite (e.g. a figure it no
        longer has); removed after the new files are in place, so no set is ever mixed.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    InputError
        naming ``field`` and the path when the operating system refuses a write (``strerror``).
        Nothing of the new set remains then, and the old set is untouched.
    """
    targets = [Path(p) for p in writers]
    tmps: list[Path] = []
    made: list[Path] = []
    done = False
    current = targets[0] if targets else Path(".")
    try:
        made = _make_parents(targets)
        sweep_stale_temporaries(targets)  # a writer killed mid-set (SIGKILL, SIGTERM) left these
        for target, write in zip(targets, writers.values()):
            current = target
            tmp = temporary_path(target)
            tmps.append(tmp)
            write(tmp)
        for target, tmp in zip(targets, tmps):  # renames within a folder: they do not fail for want of space
            current = target
            os.replace(tmp, target)
        for old in remove:
            current = Path(old)
            if current not in targets:
                current.unlink(missing_ok=True)
        done = True
    except OSError as exc:
        raise InputError(field, _text(current), _rule_for(exc)) from None
    finally:
        for tmp in tmps:
            tmp.unlink(missing_ok=True)
        if not done:
            for d in made:  # folders this call created, now empty again
                try:
                    d.rmdir()
                except OSError:
                    pass
    return targets


def atomic_write_text(path: str | Path, text: str, field: str = "output file") -> Path:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file renamed into place."""
    path = Path(path)
    write_set({path: lambda tmp: tmp.write_text(text, encoding="utf-8")}, field)
    return path


def plain_text(text: str) -> str:
    r"""``text`` (a user's design, baseline, study or file name) for a matplotlib label, shown as written.

    matplotlib reads a string with an even number of unescaped ``$`` as mathtext (``$\alpha$``
    becomes α, ``$\foo$`` fails to draw); every ``$`` escaped as ``\$`` is drawn as ``$``.

    >>> print(plain_text(r"$\alpha$ mount"))
    \$\alpha\$ mount
    """
    return text.replace("$", "\\$")


def save_figure(fig: "Figure", path: str | Path, dpi: int = 110, field: str = "output file") -> Path:
    """Write ``fig`` to ``path`` atomically; the format follows the suffix (PNG, SVG, PDF, ...)."""
    path = Path(path)
    write_set({path: lambda tmp: fig.savefig(tmp, dpi=dpi)}, field)
    return path
