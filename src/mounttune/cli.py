"""The ``mounttune`` command line. ``main(argv=None) -> int``.

Sub-commands live in :mod:`mounttune.commands`, one module each, exposing
``add_arguments(parser)`` and ``run(args) -> int``; their one-line help is in :data:`COMMANDS`, so
that ``mounttune --help`` imports no command module and the command named on the command line
imports its own module only (start-up: ``benchmarks/bench_startup.py``).

Exit status: 0 success, 2 user error (one line on stderr, no traceback), 1 a bug.
Every error message is printed on one line (:func:`one_line`): a library's multi-line message (an
SQLite storage error, a TOML parse error) has its line breaks collapsed. An ``OSError`` that no
command mapped itself (a file system refusing a write) is printed as its path and reason, exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import NoReturn, Sequence

from .errors import MounttuneError

__all__ = ["build_parser", "COMMANDS", "main", "one_line", "UsageError"]

# command -> its one-line help (the sub-command list of `mounttune --help` and the command's description)
COMMANDS: dict[str, str] = {
    "response": "steady-state amplitudes for a sine road swept in frequency (the seed's Figs. 6-15)",
    "rms": "RMS of every output over an ISO 8608 road spectrum (exact H2 for w = 2 without band limits)",
    "pareto": "optimise the motor mount of a study and write its Pareto front (default: studies/default.toml)",
    "simulate": "simulate the whole vehicle (7–11 DOF) over a jump, sine, ISO 8608 or measured road",
    "study": "one optuna study shared by many workers: create, work, status, export",
    "report": "write the HTML (and with --pdf the PDF) design report of a mounttune pareto results folder",
    "compare": "compare named designs (car, motor, mount) on a road: text table and an HTML report, no optimisation",
    "paper": "recompute the seed paper's figures and claims and write them as an HTML report",
    "fit-mount": "fit a passive generalised Maxwell mount (k0, c0, Maxwell elements) to measured K*(f); write a mount file",
    "limits": "the study's passive front against the exact limit of an active mount (LQ state feedback under the study's constraints)",
    "studies": "list the ready studies shipped with mounttune (name, optimiser, run time, what each tunes)",
    "init": "copy a ready study and the files it names into a folder, to start from",
}


class UsageError(MounttuneError):
    """A command-line usage error (unknown option, missing value)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised instead of printed."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


class _Version(argparse.Action):
    """``--version``: the installed version, read only when asked (``importlib.metadata`` costs every command ≈ 60 ms)."""

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help="print mounttune's version and exit")

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: object, option_string: str | None = None) -> None:
        from importlib.metadata import PackageNotFoundError, version

        try:
            number = version("mounttune")
        except PackageNotFoundError:  # pragma: no cover - a source tree that was never installed
            number = "0+unknown"
        print(f"mounttune {number}")
        parser.exit()


def one_line(text: str) -> str:
    """``text`` with every line break (and the blanks around it) collapsed to one space.

    >>> one_line("storage error\\n  (sqlite3.OperationalError) unable to open database file")
    'storage error (sqlite3.OperationalError) unable to open database file'
    """
    return " ".join(part.strip() for part in text.splitlines() if part.strip())


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of the command ``only`` alone.

    Without ``only``, every command is listed by its name and help line from :data:`COMMANDS` (for
    ``mounttune --help`` and an unknown command: no command module imported). With ``only``, that
    command's module alone is imported, to add its arguments and its ``run``: ``main`` passes the
    command named on the command line, so a command imports what it uses, not what the others
    need (the optimisers, casadi, optuna, matplotlib, jinja2).
    """
    parser = _Parser(prog="mounttune", description="Tune the mount of an in-wheel motor.")
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS if only is None else (only,):
        p = sub.add_parser(name, help=COMMANDS[name], description=COMMANDS[name])
        if only is not None:
            module = importlib.import_module(f"mounttune.commands.{name.replace('-', '_')}")  # fit-mount -> fit_mount.py
            module.add_arguments(p)
            p.set_defaults(_run=module.run)
    return parser


def _command_named(argv: Sequence[str]) -> str | None:
    """The command named in ``argv``: its first argument that is not an option (None after --help: it lists them all)."""
    for arg in argv:
        if arg in ("-h", "--help", "--version"):
            return None
        if not arg.startswith("-"):
            return arg if arg in COMMANDS else None
    return None


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser(_command_named(sys.argv[1:] if argv is None else argv)).parse_args(argv)
        return int(args._run(args))
    except MounttuneError as exc:
        print(f"mounttune: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader (e.g. `| head`) went away: silence the final flush, as the Python docs advise
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except OSError as exc:  # a file-system refusal no command anticipated: the path and the reason
        where = f"{exc.filename}: " if exc.filename is not None else ""
        print(f"mounttune: error: {one_line(where + (exc.strerror or str(exc)))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mounttune: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
