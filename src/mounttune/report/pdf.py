"""PDF of a report through headless Chromium's print-to-PDF (playwright driving the system Chromium)."""

from __future__ import annotations

import datetime
import os
import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import MounttuneError
from .files import temporary_path

if TYPE_CHECKING:
    from playwright.sync_api import PdfMargins

__all__ = ["BrowserMissing", "find_chromium", "page_templates", "print_pdf"]

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "chrome")
MARGIN: "PdfMargins" = {"top": "18mm", "bottom": "16mm", "left": "12mm", "right": "12mm"}
"""Page margins, as the reports' ``@page`` rule has them; the header and footer are printed inside the top and bottom ones."""
_BAND = 'style="font-family: DejaVu Sans, sans-serif; font-size: 8px; color: #555; width: 100%; margin: 0 12mm; display: flex; justify-content: space-between;"'


class BrowserMissing(MounttuneError):
    """No Chromium (or no playwright to drive it) on this machine."""


def find_chromium() -> str:
    """Path of the system Chromium executable: ``$MOUNTTUNE_CHROMIUM`` when set (and then that one only), else
    the first of :data:`CHROMIUM_NAMES` on PATH; BrowserMissing if none."""
    env = os.environ.get("MOUNTTUNE_CHROMIUM")
    if env:  # the browser the user named, or none: never silently another one
        found = shutil.which(env)
        if not found:
            raise BrowserMissing(f"MOUNTTUNE_CHROMIUM must name an executable Chromium (a path or a command on PATH), got {env!r}")
    else:
        found = next((f for f in map(shutil.which, CHROMIUM_NAMES) if f), None)
    if not found:
        raise BrowserMissing(
            "--pdf needs Chromium: none of " + ", ".join(CHROMIUM_NAMES) + " is on PATH "
            "(Debian: apt-get install chromium; or set MOUNTTUNE_CHROMIUM)"
        )
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        raise BrowserMissing("--pdf needs the playwright package to drive Chromium (pip install playwright)") from None
    return found


def page_templates(printed: datetime.date) -> tuple[str, str]:
    """Chromium's header and footer templates: the page's title and the date printed on top, "page n of N" below."""
    header = f'<div {_BAND}><span class="title"></span><span>printed {printed.isoformat()}</span></div>'
    footer = f'<div {_BAND}><span>mounttune</span><span>page <span class="pageNumber"></span> of <span class="totalPages"></span></span></div>'
    return header, footer


def print_pdf(html: str, path: Path) -> Path:
    """Print ``html`` to ``path`` (A4, backgrounds, the print stylesheet) with headless Chromium, atomically;
    every page carries the report's title, the date printed and its page number (:func:`page_templates`)."""
    from playwright.sync_api import Error, sync_playwright

    exe = find_chromium()
    tmp = temporary_path(path)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=exe, args=["--no-sandbox"])
            try:
                page = browser.new_page()
                page.route("**/*", lambda route: route.abort() if not route.request.url.startswith(("data:", "about:")) else route.continue_())
                page.set_content(html, wait_until="load")
                header, footer = page_templates(datetime.date.today())
                page.pdf(path=str(tmp), format="A4", print_background=True, margin=MARGIN, display_header_footer=True,
                         header_template=header, footer_template=footer)
            finally:
                browser.close()
        os.replace(tmp, path)
    except Error as exc:
        raise MounttuneError(f"Chromium could not print the PDF: {str(exc).splitlines()[0]}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return path
