"""``mounttune report RESULTS_DIR [--out FILE] [--pdf]``: the HTML design report of a results folder.

Reads what ``mounttune pareto`` wrote (front.json, candidates.npz, study.toml), recomputes the
robustness, frequency responses and whole-vehicle runs, and writes one self-contained HTML file
(default ``RESULTS_DIR/report.html``); with ``--pdf`` also its PDF, printed by headless Chromium,
beside it. Bad input (no such folder, no front.json, another format or mounttune version) exits 2
with one line and writes nothing.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError

__all__ = ["HELP", "add_arguments", "run"]

HELP = "write the HTML (and with --pdf the PDF) design report of a mounttune pareto results folder"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", metavar="RESULTS_DIR", help="a folder written by mounttune pareto")
    parser.add_argument("--out", metavar="FILE", help="the HTML file to write (default RESULTS_DIR/report.html)")
    parser.add_argument("--pdf", action="store_true", help="also print the report to PDF (FILE with .pdf) with headless Chromium")


def run(args: argparse.Namespace) -> int:
    from ..report.files import atomic_write_text
    from ..report.html import build_context, render
    from ..report.results import load_results

    res = load_results(args.results)
    target = Path(args.out) if args.out else res.folder / "report.html"
    if target.is_dir():
        raise InputError("--out", str(target), "name a file, not a folder")
    if not target.parent.is_dir():
        raise InputError("--out", str(target), "be in an existing folder")
    pdf = target.with_suffix(".pdf") if args.pdf else None
    if pdf is not None:
        from ..report.pdf import find_chromium

        find_chromium()  # before any work: a missing browser is one line, nothing written
    html = render(build_context(res))
    if pdf is not None:
        from ..report.pdf import print_pdf

        print_pdf(html, pdf)
    written = atomic_write_text(target, html)
    if pdf is not None:
        print(f"pdf: {pdf}")
    print(f"report: {written}")
    return 0
