"""Print and accessibility helpers for the HTML reports, used as jinja2 filters by :mod:`.pages`.

:func:`print_table` wraps a rendered ``<table>`` in a horizontal scroll container for the screen
and, when its columns cannot all fit the width of an A4 page, adds a print-only copy that keeps
every column: transposed (one column per row of the screen table) when the table has fewer rows
than columns, then split into parts of as many columns as fit, the key columns repeated in each.
:func:`figure_svg` gives an inline SVG figure ``role="img"``, an ``aria-label`` and a ``<title>``.

Widths are estimated from the text (characters of each cell's longest unbreakable piece at the
print font, ``CHAR_PX`` per character): the tables are the reports' own, one header row, no
``colspan``/``rowspan`` (a table outside that shape gets the scroll container only).
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass

from markupsafe import Markup

__all__ = ["PRINT_WIDTH_PX", "figure_svg", "print_table"]

PRINT_WIDTH_PX = 680.0
"""Width a print table may take (px at 96 dpi): the A4 text width (210 mm − 2 × 12 mm margins ≈ 703 px), less a margin for the estimate."""
CHAR_PX = 6.3
"""Mean character width of the print table font (8 pt DejaVu Sans ≈ 0.59 em), px."""
CELL_PAD_PX = 9.0
"""Horizontal padding and border of a print table cell, px."""
HEADER_CHARS = 8
"""Header cells wrap (print CSS: ``overflow-wrap: anywhere``): their width counts at most this many characters."""
TEXT_CHARS = 10
"""Text cells wrap at spaces (in print anywhere, last): their width counts their longest word, at most this many characters."""

_CELL = re.compile(r"<(th|td)\b([^>]*)>(.*?)</\1>", re.S)
_ROW = re.compile(r"<tr\b[^>]*>(.*?)</tr>", re.S)
_TAGS = re.compile(r"<[^>]+>")


@dataclass(frozen=True)
class _Cell:
    tag: str  # "th" or "td"
    classes: str  # the class attribute's value
    inner: str  # the cell's HTML

    @property
    def text(self) -> str:
        return html.unescape(_TAGS.sub(" ", self.inner.replace("<br>", " "))).strip()

    def chars(self) -> int:
        """Characters of the cell's widest unbreakable piece, as laid out in print."""
        text = self.text
        if not text:
            return 1
        if "num" in self.classes.split():  # numbers do not wrap (td.num: white-space: nowrap)
            return max(len(line) for line in _TAGS.sub("\n", self.inner.replace("<br>", "\n")).split("\n"))
        longest = max(len(w) for w in text.split())
        return min(longest, HEADER_CHARS if self.tag == "th" else TEXT_CHARS)


def _attr(attrs: str, name: str) -> str:
    m = re.search(rf'\b{name}="([^"]*)"', attrs)
    return m.group(1) if m else ""


def _parse(table: str) -> tuple[str, str, list[list[_Cell]], list[list[_Cell]]] | None:
    """(id, caption HTML, header rows, body rows) of a table, or None outside the supported shape."""
    if re.search(r"\b(colspan|rowspan)=", table) or table.count("<table") != 1:
        return None
    head = re.search(r"<thead\b[^>]*>(.*?)</thead>", table, re.S)
    caption = re.search(r"<caption\b[^>]*>(.*?)</caption>", table, re.S)
    if head is None or caption is None:
        return None
    rest = table[head.end():]

    def rows(text: str) -> list[list[_Cell]]:
        return [[_Cell(t, _attr(a, "class"), inner) for t, a, inner in _CELL.findall(r)] for r in _ROW.findall(text)]

    header, body = rows(head.group(1)), rows(rest)
    if len(header) != 1 or not body or any(len(r) != len(header[0]) for r in body):
        return None
    return _attr(table[: table.index(">")], "id"), caption.group(1).strip(), header, body


def _width(columns: list[list[_Cell]]) -> float:
    return sum(max(c.chars() for c in col) * CHAR_PX + CELL_PAD_PX for col in columns)


def _breakable(inner: str) -> str:
    """Header HTML with a break opportunity after each underscore of its text (not inside tags)."""
    return re.sub(r"(_)(?![^<]*>)", r"\1<wbr>", inner)


def _render(table_id: str, caption: str, columns: list[list[_Cell]], key: int) -> str:
    """One print table from its columns (each a list of cells, the header cell first)."""
    head = "".join(f'<th scope="col">{_breakable(col[0].inner)}</th>' for col in columns)
    rows = []
    for i in range(1, len(columns[0])):
        cells = []
        for j, col in enumerate(columns):
            c = col[i]
            if j < key:
                cells.append(f'<th scope="row">{_breakable(c.inner)}</th>')
            else:
                cls = f' class="{c.classes}"' if c.classes else ""
                cells.append(f"<td{cls}>{c.inner}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return (f'<table id="{table_id}" class="print-copy">\n<caption>{caption}</caption>\n<thead><tr>{head}</tr></thead>\n'
            f"<tbody>\n" + "\n".join(rows) + "\n</tbody></table>")


def _parts(columns: list[list[_Cell]], key: int, width: float) -> list[list[list[_Cell]]]:
    """The non-key columns in consecutive groups that fit ``width`` with the key columns beside each."""
    keys, rest = columns[:key], columns[key:]
    room = width - _width(keys)
    parts: list[list[list[_Cell]]] = []
    current: list[list[_Cell]] = []
    for col in rest:
        if current and _width(current + [col]) > room:
            parts.append(keys + current)
            current = []
        current.append(col)
    if current:
        parts.append(keys + current)
    return parts


def print_table(table: str, key: int = 1, width: float = PRINT_WIDTH_PX) -> Markup:
    """The rendered ``table`` for screen and print; see the module docstring.

    Parameters
    ----------
    table : str
        HTML of one ``<table>`` with a ``<caption>``, a ``<thead>`` of one row and its body rows.
    key : int
        Leading columns that name a row (``design``; ``design, against``): repeated in each print
        part; with more than one they are joined into one header when the table is transposed.
    width : float
        Width (px) the print copy may take.

    Returns
    -------
    Markup
        ``<div class="wide">`` around the table when it fits a page; otherwise the table in a
        ``<div class="wide screen-only">`` and its print parts in a ``<div class="print-only">``,
        ids ``<id>-print-<n>``, no ``data-*`` attributes or ``title`` tooltips.
    """
    table = str(table)  # a Markup would escape what is joined to it
    parsed = _parse(table)
    if parsed is None:
        return Markup(f'<div class="wide">{table}</div>')
    table_id, caption, header, body = parsed
    columns = [[header[0][j]] + [r[j] for r in body] for j in range(len(header[0]))]
    if _width(columns) <= width:
        return Markup(f'<div class="wide">{table}</div>')
    note = "the screen table"
    if len(body) < len(columns) - key:  # fewer rows than columns: one column per row reads better
        name = " / ".join(c.text for c in header[0][:key])
        first = [_Cell("th", "", html.escape(name))] + [col[0] for col in columns[key:]]
        columns = [first] + [[_Cell("th", "", "<br>".join(c.inner for c in r[:key]))] + r[key:] for r in body]
        key = 1
        note = "the screen table transposed (one column per row)"
    parts = _parts(columns, key, width)
    out = []
    for n, part in enumerate(parts, 1):
        where = f"{note}, part {n} of {len(parts)}" if len(parts) > 1 else note
        out.append(_render(f"{table_id}-print-{n}", f"{caption} <span class=\"print-note\">(For print: {where}.)</span>", part, key))
    return Markup(f'<div class="wide screen-only">{table}</div>\n<div class="print-only">\n' + "\n".join(out) + "\n</div>")


def figure_svg(svg: str, title: str) -> Markup:
    """``svg`` (an inline ``<svg>`` element's text) with ``role="img"``, ``aria-label`` and a first-child
    ``<title>`` of ``title`` on its root element; attributes or a title it already has are kept."""
    svg = str(svg)  # a Markup would escape what is joined to it
    m = re.search(r"<svg\b[^>]*>", svg)
    if m is None:
        return Markup(svg)
    tag = m.group(0)
    new = tag[:-1].rstrip("/")
    label = html.escape(title, quote=True)
    if not re.search(r"\brole=", tag):
        new += ' role="img"'
    if not re.search(r"\baria-label(ledby)?=", tag):
        new += f' aria-label="{label}"'
    new += "/>" if tag.endswith("/>") else ">"
    after = svg[m.end():]
    if not re.match(r"\s*<title\b", after):
        after = f"<title>{label}</title>" + after
    return Markup(svg[: m.start()] + new + after)
