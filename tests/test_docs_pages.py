"""The generated documentation pages (``docs/_ext/mounttune_pages.py``) say what the code has.

The Sphinx build itself runs in CI (``make docs``); these checks run the generator's page
functions without Sphinx: every option of every command's parser, every name of
``mounttune.__all__`` and every design variable and constraint of every study file is on its page.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import mounttune_pages as pages  # noqa: E402

from mounttune.cli import COMMANDS, build_parser  # noqa: E402


def _parsers(parser: argparse.ArgumentParser, path: list[str]):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _parsers(sub, [*path, name])


@pytest.mark.parametrize("name", list(COMMANDS))
def test_command_page_lists_every_option(name: str) -> None:
    sub = next(a for a in build_parser(name)._actions if isinstance(a, argparse._SubParsersAction)).choices[name]
    text = pages.command_page(["mounttune", name], sub)
    for path, parser in _parsers(sub, ["mounttune", name]):
        assert " ".join(path) + "\n" in text  # a section per (sub-)command
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            for option in action.option_strings or [action.metavar or action.dest]:
                assert f".. option:: {option}" in text or f", {option}" in text, f"{' '.join(path)}: {option} missing"


def test_rst_escaping() -> None:
    assert pages.esc("a*b_c `d` |e|") == r"a\*b\_c \`d\` \|e\|"
    assert pages.prose("see `x_y` and *z*") == r"see ``x_y`` and \*z\*"


def test_api_page_documents_every_public_name(tmp_path, monkeypatch) -> None:
    import mounttune

    monkeypatch.setattr(pages, "OUT", tmp_path)
    pages.write_api()
    text = (tmp_path / "api.rst").read_text(encoding="utf-8")
    for name in mounttune.__all__:
        if name == "__version__":
            assert ".. data:: __version__" in text
            continue
        assert any(f".. {kind}:: {name}\n" in text for kind in ("autofunction", "autoclass", "autoexception", "data")), name


@pytest.mark.parametrize("path", sorted((ROOT / "studies").glob("*.toml")), ids=lambda p: p.stem)
def test_study_page_shows_the_file_tables(path: Path) -> None:
    text, summary = pages.study_page(path)
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    assert summary and f"studies/{path.name}" in text
    for name in [*data.get("variables", {}), *data.get("constraints", {})]:
        assert pages.literal(name) in text, name
    for design in data.get("designs", []):
        assert pages.esc(design["name"]) in text
