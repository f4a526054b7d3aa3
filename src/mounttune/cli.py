"""The ``mounttune`` command line. ``main(argv=None) -> int``.

Sub-commands live in :mod:`mounttune.commands`, one module each, exposing
``HELP: str``, ``add_arguments(parser)`` and ``run(args) -> int``.

Exit status: 0 success, 2 user error (one line on stderr, no traceback), 1 a bug.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import math
import os
import sys
from typing import Any, NoReturn, Sequence

import numpy as np

from .errors import MounttuneError

COMMANDS: tuple[str, ...] = ("response", "rms", "pareto", "simulate")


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


def jsonable(obj: Any) -> Any:
    """Convert numpy values and containers to JSON types; non-finite floats become None (null)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def print_json(obj: Any) -> None:
    """Print ``obj`` as strict JSON (no NaN/Infinity literals)."""
    print(json.dumps(jsonable(obj), indent=2, allow_nan=False))


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A plain-text table with right-aligned numeric columns."""

    def cell(v: Any) -> str:
        if isinstance(v, (float, np.floating)):
            v = float(v)
            if not math.isfinite(v):
                return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
            return f"{v:.5g}"
        return str(v)

    cells = [[cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    def is_number(v: Any) -> bool:
        return isinstance(v, (int, float, np.number)) or v in ("-", "")

    numeric = [all(is_number(row[i]) for row in rows) for i in range(len(headers))]

    def line(vals: Sequence[str]) -> str:
        return "  ".join(v.rjust(w) if num else v.ljust(w) for v, w, num in zip(vals, widths, numeric)).rstrip()

    out = [line(list(headers)), line(["-" * w for w in widths])]
    out += [line(r) for r in cells]
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
