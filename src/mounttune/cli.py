"""The ``mounttune`` command line. ``main(argv=None) -> int``.

Sub-commands live in :mod:`mounttune.commands`, one module each, exposing
``HELP: str``, ``add_arguments(parser)`` and ``run(args) -> int``.

Exit status: 0 success, 2 user error (one line on stderr, no traceback), 1 a bug.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys
from typing import NoReturn, Sequence

from .errors import MounttuneError

__all__ = ["build_parser", "COMMANDS", "main", "UsageError"]

COMMANDS: tuple[str, ...] = ("response", "rms", "pareto", "simulate", "study")


class UsageError(MounttuneError):
    """A command-line usage error (unknown option, missing value)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, raised instead of printed."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{message} (see '{self.prog} --help')")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="mounttune", description="Tune the mount of an in-wheel motor.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        if importlib.util.find_spec(f"mounttune.commands.{name}") is None:
            continue
        module = importlib.import_module(f"mounttune.commands.{name}")
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return int(args._run(args))
    except MounttuneError as exc:
        print(f"mounttune: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mounttune: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader (e.g. `| head`) went away: silence the final flush, as the Python docs advise
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
