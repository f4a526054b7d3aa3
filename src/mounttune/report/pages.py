"""Rendering helpers shared by the compare and paper reports (the design report keeps its own in html.py).

:func:`render_page` fills one of the package's jinja2 templates (autoescaped, strict) whose figures
carry SVG text; :func:`reprefix` renames the element ids of an inline SVG so that several figures
drawn by the same function can share one page; :func:`check_out_dir` refuses an output location
before any work is done.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from ..errors import InputError

__all__ = ["check_out_dir", "render_page", "reprefix"]


def render_page(template: str, context: dict[str, Any]) -> str:
    """The HTML of ``template`` (in ``mounttune/report/templates``) for ``context``.

    ``context["figures"]`` is a list of dicts whose ``svg`` is trusted SVG text (marked safe).
    """
    import jinja2
    from markupsafe import Markup

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("mounttune.report", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    ctx = dict(context)
    ctx["figures"] = [dict(f, svg=Markup(f["svg"])) for f in context.get("figures", [])]
    return env.get_template(template).render(**ctx)


def reprefix(svg: str, old: str, new: str) -> str:
    """``svg`` with the id prefix ``old-`` (ids, ``url(#…)`` and ``href="#…"``) renamed to ``new-``."""
    svg = re.sub(rf'\bid="{re.escape(old)}-', f'id="{new}-', svg)
    svg = re.sub(rf"url\(#{re.escape(old)}-", f"url(#{new}-", svg)
    return re.sub(rf'href="#{re.escape(old)}-', f'href="#{new}-', svg)


def check_out_dir(out: Path, flag: str = "--out") -> None:
    """Refuse ``out`` unless it is an existing folder or can be created in an existing one."""
    if out.exists() and not out.is_dir():
        raise InputError(flag, str(out), "name a folder, not a file")
    parent = out if out.exists() else out.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(flag, str(out), "be a folder in an existing location")
