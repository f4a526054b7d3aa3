"""``mounttune init NAME [DIR]``: copy a ready study (and the files it names) to start from.

Writes ``DIR/NAME.toml`` (default DIR: the working directory, created if missing) and the files the
study names, at the same paths relative to it (``data/rubber-mount.toml``), so the copy runs as the
ready study does. Never overwrites: when any of those files exists nothing is written (one line,
exit 2). The names are those of ``mounttune studies``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", metavar="NAME", help="a ready study's name (see `mounttune studies`)")
    parser.add_argument("dir", metavar="DIR", nargs="?", default=".", help="folder to copy it into (default: here)")


def run(args: argparse.Namespace) -> int:
    from ..design.catalogue import copy_ready_study, ready_study

    name = args.name.removesuffix(".toml")
    written = copy_ready_study(name, Path(args.dir))
    print("wrote " + ", ".join(str(p) for p in written))
    print(f"run it: mounttune {ready_study(name).command} {written[0]}")
    return 0
