"""``mounttune studies [--json]``: the ready studies shipped with mounttune.

One row per study: its name (what ``mounttune pareto NAME`` and ``mounttune init NAME`` accept), the
command that runs it, its optimiser, the measured run time of that command
(:data:`~mounttune.design.catalogue.RUN_TIME_S`) and its one-line description. Reads the files only
(no model is built).
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the list as JSON")


def _time(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    return f"~{seconds:g} s" if seconds < 60 else f"~{seconds / 60:.2g} min"


def run(args: argparse.Namespace) -> int:
    import json

    from ..design.catalogue import ready_studies

    studies = ready_studies()
    if args.json:  # plain strings and numbers: the json module alone (no numpy at start-up)
        print(json.dumps([{"name": s.name, "command": s.command, "optimizer": s.optimizer, "run_time_s": s.run_time_s,
                           "description": s.description, "path": str(s.path)} for s in studies], indent=2, ensure_ascii=False))
        return 0
    rows = [["study", "command", "optimizer", "run time", "description"]]
    rows += [[s.name, s.command, s.optimizer or "-", _time(s.run_time_s), s.description] for s in studies]
    widths = [max(len(r[j]) for r in rows) for j in range(len(rows[0]) - 1)]
    rows.insert(1, ["-" * w for w in widths] + ["-" * len("description")])
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)) + "  " + r[-1])
    print("run time: CPU time of the whole command with the study's settings, measured on a 2-core machine; "
          "about the wall time when the machine is idle (a guide)")
    print("start from one: mounttune init NAME [DIR]; run one as shipped: mounttune pareto NAME")
    return 0
