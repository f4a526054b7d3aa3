"""Sphinx extension: the documentation pages generated from the code, so that they cannot drift.

At ``builder-inited`` it writes into ``docs/generated/`` (not kept in git):

* ``commands/<name>.rst``: one page per command of :data:`mounttune.cli.COMMANDS`, rendered from the
  command's own argparse parser (:func:`mounttune.cli.build_parser`): usage, description, every
  positional argument and option with its metavar, default and help; sub-commands (``study
  create`` ...) recursively;
* ``studies/<name>.rst``: one page per file of ``studies/``: its opening comment, name, description,
  objectives, road, design variables, constraints, optimiser, baselines, read from the file's own
  TOML tables, and the file itself;
* ``api.rst``: the API reference of every name in :data:`mounttune.__all__` (autodoc + numpydoc);
* ``examples/<name>.ipynb``: each ``examples/*.py`` (jupytext percent format) as a notebook, executed
  by myst-nb when the site is built, so the outputs shown are those of the code as it is.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import re
import shutil
import tomllib
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
OUT = DOCS / "generated"


# ----- reStructuredText helpers ----------------------------------------------------------------
def esc(text: str) -> str:
    """``text`` with reStructuredText's inline markup characters escaped."""
    return re.sub(r"([\\`*_|\[\]<>])", r"\\\1", text)


def prose(text: str) -> str:
    """Plain text with its `back-quoted` spans as inline literals, the rest escaped."""
    parts = text.split("`")
    if len(parts) % 2 == 0:  # an unpaired back-quote: no literals
        return esc(text)
    return "".join(literal(p) if i % 2 else esc(p) for i, p in enumerate(parts))


def heading(text: str, char: str) -> str:
    return f"{text}\n{char * len(text)}\n\n"


def literal(text: str) -> str:
    """An inline literal (double back-quotes) that survives any content."""
    text = text.strip()
    return "``" + text.replace("`", "'") + "``" if text else ""


def table(columns: list[str], rows: list[list[str]]) -> str:
    """A ``list-table`` (cells already rst)."""
    out = [".. list-table::", "   :header-rows: 1", ""]
    for row in [columns, *rows]:
        out.append("   * - " + (row[0] or " "))
        out.extend("     - " + (c or " ") for c in row[1:])
    return "\n".join(out) + "\n\n"


# ----- commands ---------------------------------------------------------------------------------
def _help(parser: argparse.ArgumentParser, action: argparse.Action) -> str:
    if action.help in (None, argparse.SUPPRESS):
        return ""
    return parser._get_formatter()._expand_help(action)  # %(default)s and the like, as --help prints them


def _invocation(action: argparse.Action) -> str:
    if not action.option_strings:
        return action.metavar or action.dest  # type: ignore[return-value]
    if action.nargs == 0:
        return ", ".join(action.option_strings)
    metavar = action.metavar or action.dest.upper()
    if isinstance(metavar, tuple):
        metavar = " ".join(metavar)
    return ", ".join(f"{o} {metavar}" for o in action.option_strings)


def command_page(path: list[str], parser: argparse.ArgumentParser, level: int = 0) -> str:
    """A command's section: usage, description, arguments, options; its sub-commands below it."""
    chars = "=-~^"
    name = " ".join(path)
    out = [heading(name, chars[level])]
    if level == 0:
        out.append(f".. program:: {name}\n\n")
    else:
        out.append(f".. program:: {name}\n\n")
    if parser.description:
        out.append(esc(parser.description) + "\n\n")
    out.append(".. code-block:: text\n\n" + "".join("   " + line + "\n" for line in parser.format_usage().strip().splitlines()) + "\n")
    positionals, options, subs = [], [], None
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        if isinstance(action, argparse._SubParsersAction):
            subs = action
        elif action.option_strings:
            options.append(action)
        else:
            positionals.append(action)
    for title, actions in (("Arguments", positionals), ("Options", options)):
        if not actions:
            continue
        out.append(f"**{title}**\n\n")
        for action in actions:
            out.append(f".. option:: {_invocation(action)}\n\n")
            text = _help(parser, action)
            extra = []
            if action.choices and not isinstance(action, argparse._SubParsersAction):
                extra.append("one of " + ", ".join(literal(str(c)) for c in action.choices))
            if action.default not in (None, False, argparse.SUPPRESS) and action.nargs != 0:
                extra.append("default " + literal(str(action.default)))
            body = prose(text) + (" (" + "; ".join(extra) + ")" if extra else "")
            out.append("   " + (body or "(no help text)") + "\n\n")
    if subs is not None:
        helps = {a.dest: a.help for a in subs._choices_actions}
        for sub_name, sub_parser in subs.choices.items():
            if not sub_parser.description and helps.get(sub_name):
                sub_parser.description = helps[sub_name]
            out.append(command_page([*path, sub_name], sub_parser, level + 1))
    return "".join(out)


def write_commands() -> None:
    from mounttune.cli import COMMANDS, build_parser

    d = OUT / "commands"
    d.mkdir(parents=True, exist_ok=True)
    top = build_parser()
    index = [heading("Commands", "="), esc(top.description or "") + "\n\n",
             "Each page is generated from the command's argument parser (``mounttune NAME --help`` prints the same).\n\n",
             ".. toctree::\n   :maxdepth: 1\n\n"]
    index += [f"   {name}\n" for name in COMMANDS]
    index.append("\n" + table(["command", "what it does"], [[f":doc:`mounttune {name} <{name}>`", esc(COMMANDS[name])] for name in COMMANDS]))
    _write(d / "index.rst", "".join(index))
    for name in COMMANDS:
        parser = build_parser(name)
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        _write(d / f"{name}.rst", command_page(["mounttune", name], sub.choices[name]))


# ----- studies ----------------------------------------------------------------------------------
def _opening_comment(text: str) -> str:
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    return " ".join(lines)


def _value(v: Any) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{k} = {_value(x)}" for k, x in v.items())
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return f"{v:g}" if isinstance(v, float) else str(v)


def study_page(path: Path) -> tuple[str, str]:
    """The page of one study file and its one-line summary for the index."""
    from mounttune.units import unit_of

    text = path.read_text(encoding="utf-8")
    data = tomllib.loads(text)
    name = str(data.get("name", path.stem))
    desc = str(data.get("description", ""))
    out = [f".. _study-{path.stem}:\n\n", heading(f"{path.name}", "=")]
    if desc:
        out.append(f"*{esc(desc)}*\n\n")
    comment = _opening_comment(text)
    if comment:
        out.append(prose(comment) + "\n\n")
    if "designs" in data and "variables" not in data:  # a designs file of ``mounttune compare``
        return designs_page(path, data, out), desc or comment
    car = data.get("car", {})
    road = data.get("road", {})
    opt = data.get("optimizer", {})
    method = opt.get("method", "grid")
    facts = [
        ["name", literal(name)],
        ["model", literal(str(car.get("model", "quarter")))],
        ["car", esc(_value({k: v for k, v in car.items() if not isinstance(v, dict)}))],
        ["objectives", ", ".join(literal(o) for o in data.get("objectives", []))],
        ["road", esc(_value(road))],
        ["optimiser", literal(method) + (" (" + esc(_value(opt[method])) + ")" if isinstance(opt.get(method), dict) else "")],
        ["seed", str(data.get("seed", ""))],
    ]
    if "robust" in data:
        robust = data["robust"]
        facts.append(["robust", esc(_value({k: v for k, v in robust.items() if k != "cases"}))
                      + "".join("; case " + esc(_value(c)) for c in robust.get("cases", []))])
    out.append(table(["", ""], facts))
    variables = data.get("variables", {})
    if variables:
        out.append("**Design variables**\n\n")
        out.append(table(["variable", "low", "high", "scale", "unit"],
                         [[literal(k), _value(v.get("low", "")), _value(v.get("high", "")), str(v.get("scale", "linear")), esc(unit_of(k))]
                          for k, v in variables.items()]))
    constraints = data.get("constraints", {})
    if constraints:
        out.append("**Constraints** (σ × metric ≤ max at every operating point)\n\n")
        out.append(table(["constraint", "metric", "σ", "max", "unit", "description"],
                         [[literal(k), literal(str(c.get("metric", ""))), _value(c.get("sigma", 1.0)), _value(c.get("max", "")),
                           esc(unit_of(str(c.get("metric", "")))), esc(str(c.get("description", "")))] for k, c in constraints.items()]))
    baselines = data.get("baselines", {})
    if baselines:
        names = [literal(b) for b in baselines.get("include", [])] + [literal(str(b.get("name", ""))) for b in baselines.get("designs", [])]
        out.append("**Baselines**: " + ", ".join(names) + "\n\n")
    out.append(f"Run it with ``mounttune pareto studies/{path.name}``.\n\n")
    out.append(f".. literalinclude:: /../studies/{path.name}\n   :language: toml\n   :caption: studies/{path.name}\n\n")
    return "".join(out), desc or comment


def designs_page(path: Path, data: dict[str, Any], out: list[str]) -> str:
    """The page of a designs file (named designs compared on one road, no optimisation)."""
    out.append(f"A designs file of :doc:`mounttune compare <../commands/compare>`: named designs compared on one road, no optimisation.\n\n")
    out.append(table(["", ""], [
        ["metrics", ", ".join(literal(m) for m in data.get("metrics", []))],
        ["road", esc(_value(data.get("road", {})))],
        ["baselines", ", ".join(literal(b) for b in data.get("baselines", []))],
        ["tolerance", esc(_value(data.get("tolerance", {})))],
    ]))
    designs = data.get("designs", [])
    keys = sorted({k for d in designs for k in d if k not in ("name", "note")})
    out.append("**Designs**\n\n")
    out.append(table(["design", *keys, "note"], [[esc(str(d.get("name", ""))), *(esc(_value(d[k])) if k in d else "" for k in keys), esc(str(d.get("note", "")))]
                                               for d in designs]))
    out.append(f"Run it with ``mounttune compare studies/{path.name}``.\n\n")
    out.append(f".. literalinclude:: /../studies/{path.name}\n   :language: toml\n   :caption: studies/{path.name}\n\n")
    return "".join(out)


def write_studies() -> None:
    d = OUT / "studies"
    d.mkdir(parents=True, exist_ok=True)
    rows = []
    files = sorted((ROOT / "studies").glob("*.toml"))
    for path in files:
        page, summary = study_page(path)
        _write(d / f"{path.stem}.rst", page)
        rows.append([f":ref:`{path.name} <study-{path.stem}>`", esc(summary)])
    index = [heading("Studies", "="),
             "The ready studies of ``studies/``; each page is generated from the study file's own tables and comments.\n\n",
             ".. toctree::\n   :hidden:\n\n", *[f"   {p.stem}\n" for p in files], "\n", table(["study", "description"], rows)]
    _write(d / "index.rst", "".join(index))


# ----- API reference ----------------------------------------------------------------------------
def write_api() -> None:
    import mounttune

    names = sorted((n for n in mounttune.__all__ if n != "__version__"), key=str.lower)
    classes, functions, data = [], [], []
    for n in names:
        obj = getattr(mounttune, n)
        if inspect.isclass(obj):
            classes.append(n)
        elif callable(obj):
            functions.append(n)
        else:
            data.append(n)
    out = [heading("API reference", "="),
           ".. module:: mounttune\n\n",
           esc(inspect.getdoc(mounttune).split("\n\n")[0]) + "\n\n",  # type: ignore[union-attr]
           "Every name below is importable from ``mounttune`` (``mounttune.__all__``). SI units everywhere.\n\n",
           ".. data:: __version__\n\n   The installed version of mounttune (``importlib.metadata``).\n\n"]
    out.append(heading("Functions", "-") + ".. autosummary::\n\n" + "".join(f"   {n}\n" for n in functions) + "\n")
    out.append(heading("Classes", "-") + ".. autosummary::\n\n" + "".join(f"   {n}\n" for n in classes) + "\n")
    if data:
        out.append(heading("Constants", "-"))
        for n in data:
            obj = getattr(mounttune, n)
            module = mounttune._LAZY[n]
            out.append(f".. data:: {n}\n\n   Defined in ``{module}``; value ``{esc(_short_repr(obj))}``.\n\n")
    for n in functions:
        out.append(heading(n, "-") + f".. autofunction:: {n}\n\n")
    for n in classes:
        obj = getattr(mounttune, n)
        if issubclass(obj, BaseException):
            out.append(heading(n, "-") + f".. autoexception:: {n}\n\n")
        else:
            # a dataclass's fields are documented in its docstring's Attributes section, not again as members
            fields = [f.name for f in dataclasses.fields(obj)] if dataclasses.is_dataclass(obj) else []
            exclude = ", ".join(["__init__", "__new__", *fields])
            out.append(heading(n, "-") + f".. autoclass:: {n}\n   :members:\n   :exclude-members: {exclude}\n\n")
    _write(OUT / "api.rst", "".join(out))
    # the modules that define the public names: their docstrings state the conventions and the
    # accuracy that the names' docstrings refer to ("see the module docstring")
    modules = sorted(set(mounttune._LAZY.values()))
    page = [heading("Modules behind the API", "="),
            "The module docstrings of the modules that define the names of :doc:`api`: conventions, methods and accuracy.\n\n"]
    for m in modules:
        page.append(heading(m, "-") + f".. automodule:: {m}\n   :no-members:\n\n")
    _write(OUT / "modules.rst", "".join(page))


def _short_repr(obj: Any, limit: int = 200) -> str:
    if isinstance(obj, dict):
        text = "{" + ", ".join(repr(k) + ": ..." for k in obj) + "}"
    else:
        text = repr(obj)
    return text if len(text) <= limit else text[: limit - 3] + "..."


# ----- examples ---------------------------------------------------------------------------------
def write_examples() -> None:
    import jupytext

    d = OUT / "examples"
    d.mkdir(parents=True, exist_ok=True)
    files = sorted((ROOT / "examples").glob("*.py"))
    for path in files:
        nb = jupytext.read(path, fmt="py:percent")
        nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
        target = d / f"{path.stem}.ipynb"
        text = jupytext.writes(nb, fmt="ipynb")
        _write(target, text)
    # the examples open the repository's studies as ``studies/NAME.toml``: the notebooks run in this folder
    if (d / "studies").exists():
        shutil.rmtree(d / "studies")
    shutil.copytree(ROOT / "studies", d / "studies")
    index = [heading("Examples", "="),
             "Each example is a Python script under ``examples/`` (jupytext percent format: open it as a notebook, "
             "or run it with ``python examples/NAME.py`` from the repository root). The outputs below were computed "
             "when this site was built; the test suite runs every example (``tests/test_examples.py``).\n\n",
             ".. toctree::\n   :maxdepth: 1\n\n", *[f"   {p.stem}\n" for p in files]]
    _write(d / "index.rst", "".join(index))


def _write(path: Path, text: str) -> None:
    """Write only when changed, so that Sphinx rereads only what changed."""
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def generate(app: Any = None) -> None:
    OUT.mkdir(exist_ok=True)
    write_commands()
    write_studies()
    write_api()
    write_examples()


def setup(app: Any) -> dict[str, Any]:
    from pygments.lexers.special import TextLexer

    app.add_lexer("layers", TextLexer)  # the layer table of architecture.md (read by tests/test_layering.py)
    app.connect("builder-inited", generate)
    return {"parallel_read_safe": True, "version": "1"}
