"""``mounttune compare DESIGNS.toml [--out DIR] [--pdf]``: the design report for named designs, no optimisation.

Reads a designs file (car preset, motor position and parameter overrides per named design, one
ISO 8608 road; see ``studies/compare.toml`` and :mod:`mounttune.report.compare`), prints each
design's metrics as a text table and writes one self-contained HTML report,
``DIR/compare.html`` (default ``results/<name>/``), whose path is printed last. Bad input
(missing or malformed file, unknown key, bad value) exits 2 with one line and writes nothing.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("designs", metavar="DESIGNS.toml", help="designs file (see studies/compare.toml) or a ready one's name (compare); a file that exists wins over a name")
    parser.add_argument("--out", metavar="DIR", help="folder for compare.html (default results/<name>)")
    parser.add_argument("--pdf", action="store_true", help="also print the report to compare.pdf with headless Chromium")


def run(args: argparse.Namespace) -> int:
    from ..report.compare import DECISION_FILE, REPORT_FILE, build_compare_context
    from ..report.decision_text import warning_lines
    from ..report.files import atomic_write_text, check_output_dir
    from ..report.pages import render_page, write_page
    from ..report.tables import format_table, jsonable
    from ..review.compare import compare_decision, load_designs, review_comparison

    from ..design.catalogue import study_argument

    comp = load_designs(study_argument(args.designs, "DESIGNS.toml"))
    out = Path(args.out) if args.out else Path("results") / comp.name
    check_output_dir(out, "--out", [REPORT_FILE, REPORT_FILE.replace(".html", ".pdf"), DECISION_FILE])
    if args.pdf:
        from ..report.pdf import find_chromium

        find_chromium()  # before any work: a missing browser is one line, nothing written
    evidence = review_comparison(comp)
    decision = compare_decision(evidence)
    ctx = build_compare_context(comp, evidence, decision)
    html = render_page("compare.html.j2", ctx)
    for line in warning_lines(decision):
        print(line)
    p = comp.road
    print(f"{comp.name}: {len(comp.designs)} designs; road ISO {p.road_class} at {p.speed:g} m/s; exact H2 RMS values")
    headers = ["design", "motor"] + [m["name"] + (f" ({m['unit']})" if m["unit"] else "") for m in ctx["metrics"]] + ["a_w (m/s²)", "comfort", "lift-off"]
    rows = [[d["label"], d["motor"]] + [c["text"] for c in d["F"]] + [d["aw"]["text"], d["comfort"], d["lift_off"]["text"]]
            for d in ctx["designs"]]
    print(format_table(headers, rows))
    report, *pdf = write_page(html, out / REPORT_FILE, args.pdf)
    atomic_write_text(out / DECISION_FILE, json.dumps(jsonable(decision), indent=2, allow_nan=False))
    for path in pdf:
        print(f"pdf: {path}")
    print(f"report: {report}")
    return 0
