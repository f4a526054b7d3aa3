"""``mounttune report RESULTS_DIR [--out FILE] [--pdf] [--semi-active]``: the HTML design report of a results folder.

Reads what ``mounttune pareto`` wrote (front.json, candidates.npz, study.toml), recomputes the
robustness, frequency responses and whole-vehicle runs, and writes one self-contained HTML file
(default ``RESULTS_DIR/report.html``); with ``--pdf`` also its PDF, printed by headless Chromium,
beside it; with ``--semi-active`` the Pareto figure and the limit section add the simulated
semi-active front (two-objective quarter-car k3/c3 studies only). Bad input (no such folder, no front.json, another format or mounttune version) exits 2
with one line and writes nothing.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", metavar="RESULTS_DIR", help="a folder written by mounttune pareto")
    parser.add_argument("--out", metavar="FILE", help="the HTML file to write (default RESULTS_DIR/report.html)")
    parser.add_argument("--pdf", action="store_true", help="also print the report to PDF (FILE with .pdf) with headless Chromium")
    parser.add_argument("--semi-active", action="store_true",
                        help="add the simulated semi-active front to the report (two-objective quarter-car k3/c3 studies; a few seconds)")


def run(args: argparse.Namespace) -> int:
    from ..report.files import atomic_write_text, check_output_file
    from ..report.html import build_context, render
    from ..review.limit import check_semi_active
    from ..review.results import load_results

    res = load_results(args.results)
    semi_active = getattr(args, "semi_active", False)
    if semi_active:
        check_semi_active(res.study)
        if not len(res.front):
            raise InputError("--semi-active", str(res.folder), "be used with a feasible front (the semi-active grid spans its k3 and c3)")
    target = Path(args.out) if args.out else res.folder / "report.html"
    if target.is_dir():
        raise InputError("--out", str(target), "name a file, not a folder")
    if not target.parent.is_dir():
        raise InputError("--out", str(target), "be in an existing folder")
    check_output_file(target, "--out" if args.out else "report file", ())  # a writable folder, before any work
    pdf = target.with_suffix(".pdf") if args.pdf else None
    from ..report.pareto import RESULT_FILES
    from ..review.results import INPUT_FILES

    # the report never replaces what it is built from (a results folder's own files, or their PDF twin)
    own = {(res.folder / n).resolve() for n in RESULT_FILES + INPUT_FILES + ("trials.json", "trials.csv")}
    for path in (target, pdf):
        if path is not None and path.resolve() in own:
            raise InputError("--out", args.out, f"not name a file of the results folder it reads ({path.name})")
    if pdf is not None:
        from ..report.pdf import find_chromium

        find_chromium()  # before any work: a missing browser is one line, nothing written
    html = render(build_context(res, semi_active))
    if pdf is not None:
        from ..report.pdf import print_pdf

        print_pdf(html, pdf)
    written = atomic_write_text(target, html, "--out" if args.out else "report file")
    if pdf is not None:
        print(f"pdf: {pdf}")
    print(f"report: {written}")
    return 0
