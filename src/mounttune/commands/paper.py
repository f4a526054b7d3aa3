"""``mounttune paper [--out DIR] [--pdf]``: the seed paper's analysis recomputed as a report.

Regenerates the paper's figures that mounttune's models cover (quarter-car frequency responses of
Figs. 6–15, whole-vehicle jump and sine traces of §V) beside what the paper's figures show, and its
claims table (:mod:`mounttune.review.claims`); prints the claims' verdicts as a text table and writes
``DIR/paper.html`` (default ``results/paper/``), whose path is printed last.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", metavar="DIR", help="folder for paper.html (default results/paper)")
    parser.add_argument("--pdf", action="store_true", help="also print the report to paper.pdf with headless Chromium")


def run(args: argparse.Namespace) -> int:
    from ..report.files import check_output_dir
    from ..report.pages import render_page, write_page
    from ..report.paper import REPORT_FILE, build_paper_context
    from ..report.tables import format_table

    out = Path(args.out) if args.out else Path("results") / "paper"
    check_output_dir(out, "--out", [REPORT_FILE, REPORT_FILE.replace(".html", ".pdf")])
    if args.pdf:
        from ..report.pdf import find_chromium

        find_chromium()
    ctx = build_paper_context()
    html = render_page("paper.html.j2", ctx)
    rows = [[c["id"], f"{c['section']}, {c['figures']}", c["verdict"]] for c in ctx["claims"]]
    print(format_table(["claim", "where", "reproduced"], rows))
    n = ctx["counts"]
    print(f"{len(rows)} claims of the seed paper: {n['yes']} yes, {n['partly']} partly, {n['no']} no, {n['unchecked']} unchecked (reasons in the report)")
    report, *pdf = write_page(html, out / REPORT_FILE, args.pdf)
    for path in pdf:
        print(f"pdf: {path}")
    print(f"report: {report}")
    return 0
