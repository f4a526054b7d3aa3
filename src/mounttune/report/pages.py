"""Rendering helpers shared by the design, compare and paper reports.

:func:`render_page` fills one of the package's jinja2 templates (autoescaped, strict) whose figures
carry SVG text; :func:`reprefix` renames the element ids of an inline SVG so that several figures
drawn by the same function can share one page; :func:`write_page` writes a page (and its PDF).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from .tables import jsonable

__all__ = ["render_page", "reprefix", "write_page"]


def render_page(template: str, context: dict[str, Any]) -> str:
    """The HTML of ``template`` (in ``mounttune/report/templates``) for ``context``.

    ``context["figures"]`` is a list of dicts whose ``svg`` is trusted SVG text (marked safe). The
    templates' filters ``print_table`` and ``figure_svg`` are :mod:`.printable`'s.
    """
    import jinja2
    from markupsafe import Markup

    from .printable import figure_svg, print_table

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("mounttune.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        bytecode_cache=_bytecode_cache(),
    )
    env.filters["print_table"] = print_table
    env.filters["figure_svg"] = figure_svg
    ctx = dict(context)
    ctx["figures"] = [dict(f, svg=Markup(f["svg"])) for f in context.get("figures", [])]
    if "figure_data" in ctx:  # strict JSON in the page: a value that does not apply (NaN) is null
        ctx["figure_data"] = jsonable(ctx["figure_data"])
    return env.get_template(template).render(**ctx)


def _bytecode_cache() -> Any:
    """jinja2's cache of compiled templates in the user's cache folder, or None where it cannot be made.

    Compiling the report's templates is most of rendering them (0.37 of 0.52 s on the 2-core CI
    machine); jinja2 keys each entry on the template's name and a checksum of its source, so an
    edited or upgraded template is compiled afresh. ``$XDG_CACHE_HOME/mounttune/jinja2`` (default
    ``~/.cache``); ``MOUNTTUNE_NO_CACHE=1`` turns it off.
    """
    import os

    import jinja2

    if os.environ.get("MOUNTTUNE_NO_CACHE"):
        return None
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "mounttune" / "jinja2"
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError:  # a read-only home: compile every time
        return None
    class QuietCache(jinja2.FileSystemBytecodeCache):
        def dump_bytecode(self, bucket: Any) -> None:  # a full disk or an unwritable folder: no cache, no error
            try:
                super().dump_bytecode(bucket)
            except OSError:
                pass

    return QuietCache(str(root))


def reprefix(svg: str, old: str, new: str) -> str:
    """``svg`` with the id prefix ``old-`` (ids, ``url(#…)`` and ``href="#…"``) renamed to ``new-``."""
    svg = re.sub(rf'\bid="{re.escape(old)}-', f'id="{new}-', svg)
    svg = re.sub(rf"url\(#{re.escape(old)}-", f"url(#{new}-", svg)
    return re.sub(rf'href="#{re.escape(old)}-', f'href="#{new}-', svg)


def write_page(html: str, target: Path, pdf: bool) -> list[Path]:
    """Write the page ``html`` to ``target`` (and, with ``pdf``, its print through headless Chromium
    beside it, ``.pdf``), each through a temporary renamed into place; returns the paths written."""
    from .files import atomic_write_text

    written = []
    if pdf:
        from .pdf import print_pdf

        target.parent.mkdir(parents=True, exist_ok=True)
        print_pdf(html, target.with_suffix(".pdf"))
        written.append(target.with_suffix(".pdf"))
    return [atomic_write_text(target, html), *written]
