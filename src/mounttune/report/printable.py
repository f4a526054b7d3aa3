"""Print and accessibility helpers for the HTML reports, used as jinja2 filters by :mod:`.pages`.

:func:`print_table` wraps a rendered ``<table>`` in a horizontal scroll container for the screen
and, when its columns cannot all fit the width of an A4 page, adds a print-only copy that keeps
every column: transposed (one column per row of the screen table) when the table has fewer rows
than columns, then split into parts of as many columns as fit, the key columns repeated in each.
:func:`figure_svg` gives an inline SVG figure ``role="img"``, an ``aria-label`` and a ``<title>``.

A table's print width is estimated as the sum of its columns' min-content widths (each cell's
longest unbreakable piece in the print font, from the font's character widths): a table wider than
the page by that estimate cannot be laid out on it without losing columns. The screen table is left
as rendered; a print copy's header cells get a ``<wbr>`` after each underscore
(``suspension_<wbr>travel``). The tables are the reports' own: one
header row, no ``colspan``/``rowspan`` (a table outside that shape gets the scroll container only).
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass

from markupsafe import Markup

__all__ = ["PRINT_WIDTH_PX", "figure_svg", "print_table"]

PRINT_WIDTH_PX = 695.0
"""Width a print table may take (px at 96 dpi): the A4 text width (210 mm − 2 × 12 mm margins ≈ 703 px), less about 1 % for the estimate (its error on the reports: within 1 %)."""
EM_PX = 7.5 * 96 / 72
"""The print table font size (7.5 pt, report templates), px."""
CELL_PAD_PX = 12.0
"""Horizontal padding (2 × 0.5 em) and border of a print table cell, px."""
BOLD = 1.1
"""Width of bold (header) text over regular text, DejaVu Sans Bold against Book (≈ 1.08–1.12)."""
_ADVANCE = {  # DejaVu Sans Book advance widths, units of 1/2048 em (the font's hmtx table)
    **dict.fromkeys("0123456789", 1303), "a": 1255, "b": 1300, "c": 1126, "d": 1300, "e": 1260, "f": 721, "g": 1300,
    "h": 1298, "i": 569, "j": 569, "k": 1186, "l": 569, "m": 1995, "n": 1298, "o": 1253, "p": 1300, "q": 1300, "r": 842,
    "s": 1067, "t": 803, "u": 1298, "v": 1212, "w": 1675, "x": 1212, "y": 1212, "z": 1075, " ": 651, ".": 651, ",": 651,
    ":": 690, ";": 690, "(": 799, ")": 799, "_": 1024, "-": 739, "%": 1948, "/": 690, "·": 651, "×": 1716, "≤": 1716,
    "²": 821, "³": 821, "+": 1716, "=": 1716, "−": 1716, "–": 1024, "σ": 1300,
}
_OTHER = 1450  # uppercase and every other character: about an uppercase letter's width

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
        return html.unescape(_TAGS.sub(lambda m: "" if m.group(0) == "<wbr>" else " ", self.inner)).strip()

    def width(self, bold: bool, wbr: bool) -> float:
        """Width (px) of the cell's widest unbreakable piece, its min-content width in print: a number
        cell's widest line (td.num does not wrap), a header's longest word (with ``wbr``, as in a
        print copy: its longest underscore-separated piece), another cell's longest word."""
        text = self.text
        if "num" in self.classes.split():
            pieces = [html.unescape(_TAGS.sub("", line)).strip() for line in self.inner.split("<br>")]
        else:
            pieces = (re.sub(r"_", "_ ", text) if wbr and self.tag == "th" else text).split()
        return max((_text_px(p) for p in pieces), default=0.0) * (BOLD if bold else 1.0) + CELL_PAD_PX


def _text_px(text: str) -> float:
    """Width (px) of ``text`` in the print table font."""
    return sum(_ADVANCE.get(ch, _OTHER) for ch in text) / 2048 * EM_PX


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


def _width(columns: list[list[_Cell]], wbr: bool = True) -> float:
    """Estimated min-content width (px) of a table of ``columns`` (each its header cell first, bold);
    ``wbr``: its headers may break after an underscore (a print copy's)."""
    return sum(max([col[0].width(True, wbr)] + [c.width(False, wbr) for c in col[1:]]) for col in columns)


def _breakable(inner: str) -> str:
    """Header HTML with a break opportunity after each underscore of its text (not inside tags)."""
    return re.sub(r"(_)(?![^<]*>)(?!<wbr>)", r"\1<wbr>", inner)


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
    """The non-key columns in as few consecutive groups as fit ``width`` with the key columns beside
    each, as even in number as they can be (a lone last column reads as an accident)."""
    keys, rest = columns[:key], columns[key:]
    room = width - _width(keys)
    greedy: list[list[list[_Cell]]] = [[]]
    for col in rest:
        if greedy[-1] and _width(greedy[-1] + [col]) > room:
            greedy.append([])
        greedy[-1].append(col)
    n = len(greedy)
    size = -(-len(rest) // n)
    even = [rest[i : i + size] for i in range(0, len(rest), size)]
    groups = even if len(even) == n and all(_width(g) <= room for g in even) else greedy
    return [keys + g for g in groups]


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

    Examples
    --------
    >>> t = ('<table id="t"><caption>C</caption><thead><tr><th>design</th>'
    ...      + "".join(f"<th>metric_{j}</th>" for j in range(40)) + "</tr></thead><tbody><tr><td>knee</td>"
    ...      + "".join(f'<td class="num">{j}.000</td>' for j in range(40)) + "</tr></tbody></table>")
    >>> out = str(print_table(t))
    >>> out.count("<table"), 'id="t-print-1"' in out, "one column per row of the screen table" in out
    (2, True, True)
    """
    table = str(table)  # a Markup would escape what is joined to it
    parsed = _parse(table)
    if parsed is None:
        return Markup(f'<div class="wide">{table}</div>')
    table_id, caption, header, body = parsed
    columns = [[header[0][j]] + [r[j] for r in body] for j in range(len(header[0]))]
    if _width(columns, wbr=False) <= width:
        return Markup(f'<div class="wide">{table}</div>')
    transposed = len(body) < len(columns) - key  # fewer rows than columns: one column per row reads better
    if transposed:
        name = " / ".join(c.text for c in header[0][:key])
        first = [_Cell("th", "", html.escape(name))] + [col[0] for col in columns[key:]]
        columns = [first] + [[_Cell("th", "", "<br>".join(c.inner for c in r[:key]))] + r[key:] for r in body]
        key = 1
    parts = _parts(columns, key, width)
    out = []
    for n, part in enumerate(parts, 1):
        how = ["transposed, one column per row of the screen table"] if transposed else []
        if len(parts) > 1:
            how.append(f"in {len(parts)} parts, each with the {html.escape(part[0][0].text)} column: part {n}")
        note = f' <span class="print-note">(Printed {", ".join(how)}.)</span>' if how else ""
        out.append(_render(f"{table_id}-print-{n}", caption + note, part, key))
    return Markup(f'<div class="wide screen-only">{table}</div>\n<div class="print-only">\n' + "\n".join(out) + "\n</div>")


def figure_svg(svg: str, title: str) -> Markup:
    """An inline SVG figure labelled for assistive technology.

    Parameters
    ----------
    svg : str
        The text of one ``<svg>`` element (trusted: the report's own figures).
    title : str
        The figure's title (plain text, escaped here).

    Returns
    -------
    Markup
        ``svg`` with ``role="img"``, ``aria-label`` and a first-child ``<title>`` on its root
        element; attributes or a title it already has are kept.

    Examples
    --------
    >>> str(figure_svg('<svg width="10pt"><g/></svg>', "Pareto front"))
    '<svg width="10pt" role="img" aria-label="Pareto front"><title>Pareto front</title><g/></svg>'
    """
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
