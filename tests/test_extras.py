"""The optional parts as extras (issue 23 item 1): ``mounttune[postgresql]``, ``[dashboard]``, ``[all]``.

The extras are read from pyproject.toml; a missing PostgreSQL driver is simulated by blocking its
import (``sys.modules["psycopg2"] = None`` makes ``import psycopg2`` raise ModuleNotFoundError, as an
environment without it does), and the command must say in one line which extra installs it.
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

import pytest

from mounttune.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"]
URL = "postgresql+psycopg2://nobody@127.0.0.1:1/nothing"  # never reached: the driver is missing first


def _names(requirements: list[str]) -> list[str]:
    return [re.split(r"[<>=!~\[; ]", r, maxsplit=1)[0].lower() for r in requirements]


def test_extras_name_the_real_parts_once() -> None:
    assert _names(EXTRAS["postgresql"]) == ["psycopg2-binary"]
    assert _names(EXTRAS["dashboard"]) == ["optuna-dashboard"]
    assert EXTRAS["all"] == ["mounttune[postgresql,dashboard]"]
    assert "mounttune[all]" in EXTRAS["test"]
    # test depends on the extras rather than repeating their packages
    assert not {"psycopg2-binary", "optuna-dashboard"} & set(_names(EXTRAS["test"]))


@pytest.mark.parametrize("argv", [
    ["study", "create", "default", "--storage", URL],
    ["pareto", "default", "--optimizer", "optuna", "--trials", "4", "--storage", URL],
])
def test_missing_postgresql_driver_names_the_extra(argv: list[str], monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "psycopg2", None)  # as if psycopg2-binary were not installed
    assert main([argv[0], *argv[1:], *(["--out", str(tmp_path / "r")] if argv[0] == "pareto" else [])]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1
    assert err.startswith("mounttune: error: --storage must have its database driver installed: pip install 'mounttune[postgresql]'")
    assert "No module named 'psycopg2'" in err or "psycopg2" in err
    assert not (tmp_path / "r").exists()  # nothing written


@pytest.mark.parametrize("doc", ["README.md", "docs/optimisation.md"])
def test_docs_name_the_extra_with_the_feature(doc: str) -> None:
    """Each paragraph that tells how to use PostgreSQL storage or the dashboard names the extra that installs it
    (a code block counts with the paragraph that introduces it)."""
    text = (ROOT / doc).read_text(encoding="utf-8")
    paragraphs = re.split(r"\n\s*\n", text)
    paragraphs = [(paragraphs[i - 1] + "\n\n" if p.startswith("```") and i else "") + p for i, p in enumerate(paragraphs)]
    checked = 0
    for para in paragraphs:
        checked += "--storage postgresql" in para or "optuna-dashboard" in para
        if "--storage postgresql" in para:
            assert re.search(r"mounttune\[[a-z,]*\bpostgresql\b", para), para[:200]
        if re.search(r"^optuna-dashboard ", para, flags=re.MULTILINE) or "**optuna-dashboard**" in para:
            assert re.search(r"mounttune\[[a-z,]*\bdashboard\b", para), para[:200]
    assert checked >= 1  # the doc does name the features
