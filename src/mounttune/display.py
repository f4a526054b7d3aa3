"""HTML tables for notebooks: what ``Front``, ``RmsResult`` and a results folder show in Jupyter.

Jupyter calls an object's ``_repr_html_``; the results build theirs with :func:`html_table`. Every
text is HTML-escaped (names come from user study files); numbers are printed with 6 significant
digits (:func:`number`), so a cell is the value to a relative 5e-7; column headers carry the unit
of the quantity (:func:`header`, units from :mod:`mounttune.units`).

Examples
--------
>>> html_table(["k3 (N/m)", "a<b"], [[32000.0, "x & y"]], caption="front")
'<table class="mounttune"><caption>front</caption><thead><tr><th>k3 (N/m)</th><th>a&lt;b</th></tr></thead><tbody><tr><td>32000</td><td>x &amp; y</td></tr></tbody></table>'
>>> header("k3"), header("rattle_space", "m")
('k3 (N/m)', 'rattle_space (m)')
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .units import unit_of

__all__ = ["header", "html_table", "number", "shown_rows"]


def number(value: Any) -> str:
    """A cell's text: floats with 6 significant digits (``inf``, ``nan`` as such), the rest as ``str``."""
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return str(v) if not math.isfinite(v) else f"{v:.6g}"
    return str(value)


def header(name: str, unit: str | None = None) -> str:
    """``name (unit)``; the unit from :func:`mounttune.units.unit_of` unless given ('–': dimensionless);
    the name alone when the unit is unknown."""
    u = unit_of(name) if unit is None else unit
    return f"{name} ({u})" if u else name


def shown_rows(n: int, max_rows: int) -> list[int]:
    """The rows a table of ``n`` rows shows: all, or ``max_rows`` evenly spaced ones (first and last included)."""
    if n <= max_rows:
        return list(range(n))
    return sorted({int(round(i)) for i in np.linspace(0, n - 1, max_rows)})


def html_table(
    columns: Sequence[str],
    rows: Sequence[Sequence[Any]],
    caption: str | None = None,
    footer: Sequence[Sequence[Any]] = (),
) -> str:
    """An escaped HTML table: ``columns`` as header cells, ``rows`` (and ``footer`` rows) of cells.

    Parameters
    ----------
    columns : sequence of str
        Header texts (with units, see :func:`header`).
    rows : sequence of sequences
        Body rows, one cell per column; numbers are formatted by :func:`number`.
    caption : str, optional
        The table's caption.
    footer : sequence of sequences
        Rows of the table's foot (how the values were obtained, e.g. ``method``).

    Returns
    -------
    str
        One ``<table class="mounttune">`` element.
    """
    esc = html.escape

    def row(cells: Sequence[Any], tag: str = "td") -> str:
        return "<tr>" + "".join(f"<{tag}>{esc(number(c))}</{tag}>" for c in cells) + "</tr>"

    out = ['<table class="mounttune">']
    if caption:
        out.append(f"<caption>{esc(caption)}</caption>")
    out.append("<thead>" + row(columns, "th") + "</thead>")
    out.append("<tbody>" + "".join(row(r) for r in rows) + "</tbody>")
    if footer:
        out.append("<tfoot>" + "".join(row(r) for r in footer) + "</tfoot>")
    out.append("</table>")
    return "".join(out)
