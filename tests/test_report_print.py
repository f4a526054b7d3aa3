"""Every report kind in the browser at 800 px, labelled for assistive technology, and printed to PDF.

Report kinds, each written once per module by the installed command: ``pareto`` (the default
study), ``vehicle`` (studies/vehicle.toml on a 3⁴ grid, as tests/test_vehicle_studies.py runs it),
``co-design`` (studies/co-design.toml), ``compare`` (studies/compare.toml), ``paper`` and
``semi-active`` (``report DIR --semi-active`` of the default study's results). Every kind is printed
with ``--pdf`` (the pareto kinds through ``mounttune report DIR --pdf``).

References independent of the report code: headless Chromium's layout (playwright on the system
Chromium) for what a reader sees, and poppler's ``pdftotext`` for what the PDF holds: every column
header of every table of the HTML (on screen; read by the browser) must be in the PDF text of the
pages from that table's caption to the next table's, and every page must carry "page n of N".
First-screen screenshots of each kind are kept in tests/artifacts/screens/ (ignored by git).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable

import pytest

from mounttune.report.printable import figure_svg, print_table

ROOT = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).parent / "mounttune"
ARTIFACTS = ROOT / "tests" / "artifacts" / "screens"
KINDS = ("pareto", "vehicle", "co-design", "compare", "paper", "semi-active")
A4_TEXT_WIDTH_PX = 703  # 210 mm − 2 × 12 mm margins (report/pdf.py MARGIN) at 96 px per inch


def mounttune(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    cmd = [str(EXE)] if EXE.exists() else [sys.executable, "-m", "mounttune.cli"]
    p = subprocess.run(cmd + list(args), capture_output=True, text=True, cwd=cwd, timeout=600)
    assert p.returncode == 0, p.stderr
    return p


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str], tuple[Path, Path]]:
    """``report(kind)`` -> (HTML, PDF) of that kind, written on first use and kept for the module."""
    base = tmp_path_factory.mktemp("print")
    made: dict[str, tuple[Path, Path]] = {}

    def pareto_results(name: str, *args: str) -> Path:
        out = base / name
        if not (out / "front.json").is_file():
            mounttune("pareto", *args, "--out", str(out), "--no-plot", cwd=base)
        return out

    def make(kind: str) -> tuple[Path, Path]:
        if kind in made:
            return made[kind]
        if kind in ("pareto", "vehicle", "co-design", "semi-active"):
            if kind == "vehicle":
                res = pareto_results(kind, str(ROOT / "studies" / "vehicle.toml"), "--optimizer", "grid", "--points", "3")
            elif kind == "co-design":
                res = pareto_results(kind, str(ROOT / "studies" / "co-design.toml"))
            else:
                res = pareto_results("pareto")
            html = base / f"{kind}-print" / "report.html"
            html.parent.mkdir()
            mounttune("report", str(res), "--out", str(html), "--pdf", *(["--semi-active"] if kind == "semi-active" else []), cwd=base)
        elif kind == "compare":
            mounttune("compare", str(ROOT / "studies" / "compare.toml"), "--out", str(base / kind), "--pdf", cwd=base)
            html = base / kind / "compare.html"
        else:
            mounttune("paper", "--out", str(base / kind), "--pdf", cwd=base)
            html = base / kind / "paper.html"
        made[kind] = (html, html.with_suffix(".pdf"))
        return made[kind]

    return make


@pytest.fixture(scope="module")
def browser(chromium: str) -> Any:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        yield b
        b.close()


def _open(browser: Any, html: Path, width: int, height: int = 900) -> Any:
    page = browser.new_page(viewport={"width": width, "height": height})
    page.route("**/*", lambda r: r.continue_() if r.request.url.startswith(("file:", "data:", "about:")) else r.abort())
    page.goto(html.resolve().as_uri(), wait_until="load")
    return page


# ----- the print helpers on tables built by hand --------------------------------------------------------
def _table(rows: int, cols: int, tid: str = "t") -> str:
    head = "".join(f'<th scope="col">column_{j}</th>' for j in range(cols))
    body = "".join("<tr><td>row %d</td>" % i + "".join(f'<td class="num" data-value="{i}.{j}">{i}.{j:04d}</td>' for j in range(1, cols)) + "</tr>"
                   for i in range(rows))
    return f'<table id="{tid}">\n<caption>Cap</caption>\n<thead><tr>{head}</tr></thead>\n<tbody>{body}</tbody></table>'


def _cells(text: str) -> list[list[str]]:
    return [re.findall(r"<t[hd][^>]*>(.*?)</t[hd]>", r.replace("<wbr>", "")) for r in re.findall(r"<tr>(.*?)</tr>", text)]


def test_a_table_that_fits_the_page_is_only_put_in_a_scroll_box() -> None:
    t = _table(3, 4)
    assert str(print_table(t)) == f'<div class="wide">{t}</div>'


def test_a_wide_table_with_few_rows_is_transposed_for_print_every_cell_kept() -> None:
    t = _table(3, 30)
    out = str(print_table(t))
    screen, printed = out.split('<div class="print-only">')
    assert t in screen and 'class="wide screen-only"' in screen
    assert "data-value" not in printed and printed.count("<table") == 1 and '<table id="t-print-1"' in printed
    rows = _cells(printed)
    assert rows[0] == ["column_0", "row 0", "row 1", "row 2"]  # one column per screen row
    assert [r[0] for r in rows[1:]] == [f"column_{j}" for j in range(1, 30)]  # every other column a row
    assert all(r[1:] == [f"{i}.{j:04d}" for i in range(3)] for j, r in enumerate(rows[1:], 1))
    assert "<caption>Cap" in printed and "<thead>" in printed and 'scope="row"' in printed


def test_a_wide_table_with_many_rows_is_split_with_its_key_columns_repeated() -> None:
    t = _table(40, 30)
    printed = str(print_table(t, key=1)).split('<div class="print-only">')[1]
    parts = re.findall(r"<table .*?</table>", printed, re.S)
    assert len(parts) >= 2 and all(f"in {len(parts)} parts, each with the column_0 column: part {n}." in p for n, p in enumerate(parts, 1))
    seen: list[str] = []
    for p in parts:
        rows = _cells(p)
        assert rows[0][0] == "column_0" and [r[0] for r in rows[1:]] == [f"row {i}" for i in range(40)]
        seen += rows[0][1:]
        for i, r in enumerate(rows[1:]):
            assert r[1:] == [f"{i}.{int(h.split('_')[1]):04d}" for h in rows[0][1:]]
    assert seen == [f"column_{j}" for j in range(1, 30)]  # every column once, in order


def test_a_figure_gets_role_label_and_title_once() -> None:
    svg = '<svg xmlns="http://www.w3.org/2000/svg" width="10pt">\n <g/></svg>'
    once = str(figure_svg(svg, 'Front & "knee"'))
    assert once.startswith('<svg xmlns="http://www.w3.org/2000/svg" width="10pt" role="img" aria-label="Front &amp; &quot;knee&quot;">'
                           "<title>Front &amp; &quot;knee&quot;</title>")
    assert str(figure_svg(once, "other")) == once


# ----- in the browser ----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_at_800_px_nothing_is_wider_than_the_window(report, browser, kind: str) -> None:
    html, _ = report(kind)
    page = _open(browser, html, 800)
    try:
        width, inner, outside = page.evaluate(
            "() => [document.documentElement.scrollWidth, innerWidth,"
            " [...document.querySelectorAll('body *')].filter(e => !e.closest('.wide, pre, svg') &&"
            "  e.getBoundingClientRect().right > innerWidth + 0.5).map(e => e.tagName + '#' + e.id)]"
        )
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        shot = ARTIFACTS / f"{kind}-800px.png"
        page.screenshot(path=str(shot))  # the first screen
        page.set_viewport_size({"width": 1400, "height": 900})
        page.screenshot(path=str(ARTIFACTS / f"{kind}-1400px.png"))
    finally:
        page.close()
    print(f"screenshots: {ARTIFACTS}/{kind}-*.png")
    assert width <= inner == 800 and outside == []
    assert shot.stat().st_size > 10_000


@pytest.mark.parametrize("kind", KINDS)
def test_every_figure_and_table_is_labelled_and_no_reason_is_only_a_tooltip(report, browser, kind: str) -> None:
    html, _ = report(kind)
    page = _open(browser, html, 1400)
    try:
        svgs = page.evaluate(
            "() => [...document.querySelectorAll('svg')].map(s => [s.getAttribute('role'), s.getAttribute('aria-label'),"
            " s.querySelector(':scope > title') ? s.querySelector(':scope > title').textContent : null])"
        )
        tables = page.evaluate(
            "() => [...document.querySelectorAll('table')].map(t => [t.id, t.tHead ? t.tHead.querySelectorAll('th').length : 0,"
            " t.caption ? t.caption.textContent.trim() : '', [...t.querySelectorAll('th')].filter(h => !h.getAttribute('scope')).length])"
        )
        titled = page.evaluate("() => [...document.querySelectorAll('body [title]')].map(e => e.tagName + ': ' + e.getAttribute('title'))")
    finally:
        page.close()
    assert svgs and all(role == "img" and label and title and title == label for role, label, title in svgs), svgs
    assert tables and all(heads > 0 and caption and unscoped == 0 for _, heads, caption, unscoped in tables), tables
    assert titled == []  # every reason is written in the page


@pytest.mark.parametrize("kind", KINDS)
def test_in_print_layout_no_table_is_wider_than_an_a4_page(report, browser, kind: str) -> None:
    html, _ = report(kind)
    page = _open(browser, html, A4_TEXT_WIDTH_PX, 1000)
    try:
        page.emulate_media(media="print")
        wide = page.evaluate(
            "() => [...document.querySelectorAll('table')].filter(t => t.offsetParent !== null)"
            ".filter(t => t.scrollWidth > t.parentElement.clientWidth + 0.5 || t.getBoundingClientRect().right > innerWidth + 0.5)"
            ".map(t => [t.id, t.scrollWidth])"
        )
        width = page.evaluate("() => document.documentElement.scrollWidth")
    finally:
        page.close()
    assert wide == [] and width <= A4_TEXT_WIDTH_PX


# ----- the PDF ------------------------------------------------------------------------------------------
def _pdftotext(pdf: Path, mode: str) -> str:
    exe = shutil.which("pdftotext")
    if exe is None:
        pytest.skip("pdftotext not found (Debian: apt-get install poppler-utils; .ci/run installs it)")
    return subprocess.run([exe, mode, str(pdf), "-"], capture_output=True, text=True, check=True).stdout


def _flat(text: str) -> str:
    return re.sub(r"\s+", "", text)


@pytest.mark.parametrize("kind", KINDS)
def test_pdf_holds_every_column_header_and_numbers_every_page(report, browser, kind: str) -> None:
    html, pdf = report(kind)
    page = _open(browser, html, 1400)
    try:  # the tables a reader sees on screen (print copies excluded), in page order
        tables = page.evaluate(
            "() => [...document.querySelectorAll('table:not(.print-copy)')].map(t => [t.id, t.caption.textContent,"
            " [...t.tHead.querySelectorAll('th')].map(h => h.textContent)])"
        )
        title = page.title()
    finally:
        page.close()
    # per page: content-stream order keeps a cell's lines together (whitespace, i.e. wrapping, is
    # ignored) but not a table's cells after its caption, so a table's headers are looked for on the
    # pages from its caption's to the next table's caption's
    raw = [_flat(t) for t in _pdftotext(pdf, "-raw").split("\f")]
    first, at = [], 0
    for tid, caption, _ in tables:
        at = next((n for n in range(at, len(raw)) if _flat(caption) in raw[n]), -1)
        assert at >= 0, f"the caption of {tid} is not in the PDF"
        first.append(at)
    missing = []
    for (tid, _, headers), p0, p1 in zip(tables, first, first[1:] + [len(raw) - 1]):
        text = "".join(raw[p0 : p1 + 1])
        missing += [(tid, h) for h in headers if _flat(h) not in text]
    assert len(tables) >= 2 and missing == []
    pages = _pdftotext(pdf, "-layout").split("\f")
    assert pages[-1].strip() == ""  # pdftotext ends every page with a form feed
    pages = pages[:-1]
    assert len(pages) >= 2
    for n, text_n in enumerate(pages, 1):
        assert re.search(rf"\bpage {n} of {len(pages)}\b", text_n), f"page {n} has no page number"
        assert _flat(title) in _flat(text_n) and re.search(r"printed \d{4}-\d\d-\d\d", text_n), f"page {n} has no title or date"


@pytest.mark.parametrize("kind", KINDS)
def test_no_nan_none_path_or_source_file_in_the_text_and_every_script_is_json(report, kind: str) -> None:
    """What a colleague reads: no NaN or None, no absolute path of the machine that wrote it, no
    reference to a source file, and the embedded figure data parses as strict JSON (no bare NaN)."""
    import json

    html, _ = report(kind)
    text = html.read_text(encoding="utf-8")
    for script in re.findall(r"<script[^>]*>(.*?)</script>", text, re.S):
        json.loads(script, parse_constant=lambda c: pytest.fail(f"{kind}: {c} in the figure data"))
    body = re.sub(r"<[^>]+>", " ", re.sub(r"<script.*?</script>|<style.*?</style>", "", text, flags=re.S))
    for pattern in (r"\bNaN\b", r"\bNone\b", r"(?<![\w.])/(?:tmp|work|root|home|usr|opt)/", r"\b\w+\.py\b"):
        found = re.findall(rf".{{0,40}}{pattern}.{{0,40}}", body)
        assert not found, (kind, pattern, found[:3])
