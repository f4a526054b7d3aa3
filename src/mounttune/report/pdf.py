"""PDF of a report through headless Chromium's print-to-PDF (playwright driving the system Chromium)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ..errors import MounttuneError
from .files import temporary_path

__all__ = ["BrowserMissing", "find_chromium", "print_pdf"]

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "chrome")


class BrowserMissing(MounttuneError):
    """No Chromium (or no playwright to drive it) on this machine."""


def find_chromium() -> str:
    """Path of the system Chromium executable (``$MOUNTTUNE_CHROMIUM`` first); BrowserMissing if none."""
    env = os.environ.get("MOUNTTUNE_CHROMIUM")
    candidates = [env] if env else []
    for name in candidates + list(CHROMIUM_NAMES):
        found = shutil.which(name) if name else None
        if found:
            break
    else:
        raise BrowserMissing(
            "--pdf needs Chromium: none of " + ", ".join(CHROMIUM_NAMES) + " is on PATH "
            "(Debian: apt-get install chromium; or set MOUNTTUNE_CHROMIUM)"
        )
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        raise BrowserMissing("--pdf needs the playwright package to drive Chromium (pip install playwright)") from None
    return found


def print_pdf(html: str, path: Path) -> Path:
    """Print ``html`` to ``path`` (A4, backgrounds) with headless Chromium, atomically."""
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
                page.pdf(path=str(tmp), format="A4", print_background=True, margin={"top": "12mm", "bottom": "12mm", "left": "10mm", "right": "10mm"})
            finally:
                browser.close()
        os.replace(tmp, path)
    except Error as exc:
        raise MounttuneError(f"Chromium could not print the PDF: {str(exc).splitlines()[0]}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return path
