"""The package's layering, read from its imports.

The layer order is written once, in the ```layers block of docs/architecture.md; this test parses
that block, reads every module under src/mounttune with ``ast`` (every ``import`` and ``from ...
import``, also inside functions and under ``TYPE_CHECKING``) and fails on

* a module that no layer names (a new package must be placed in the doc first),
* an upward import (a module may import its own layer and lower layers only),
* an import a layer's ``[may import: ...]`` list does not allow (``optimize`` is generic), and
* an import circle (a strongly connected component of more than one module).

Edges: an import of ``mounttune.a.b`` is an edge to ``mounttune.a.b``, plus an edge to each parent
package ``__init__`` that itself imports a mounttune module (importing a submodule runs it) and is
not a parent of the importing module (that one is already being imported). Dynamic imports
(``importlib.import_module``) are not seen; only the CLI uses them, at the top layer.

The checker is tested on synthetic module graphs too, so that it cannot silently pass.
"""

from __future__ import annotations

import ast
import fnmatch
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = ROOT / "src" / "mounttune"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
PACKAGE = "mounttune"


# ----- the layer table -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Layer:
    name: str
    rank: int  # 0 = lowest
    patterns: tuple[str, ...]  # exact module names, or "pkg.*" for every module below pkg
    may_import: frozenset[str] | None  # lower layers this one may import; None = all lower ones

    def covers(self, module: str) -> bool:
        return any(fnmatch.fnmatchcase(module, p) for p in self.patterns)


_LINE = re.compile(r"^(?P<name>[\w-]+)\s*:\s*(?P<mods>[^\[]*?)\s*(\[\s*may import\s*:(?P<may>[^\]]*)\])?\s*$")


def parse_layers(markdown: str) -> list[Layer]:
    """Layers from the single ```layers fenced block of ``markdown``, lowest first."""
    blocks = re.findall(r"^```layers[ \t]*\n(.*?)^```", markdown, flags=re.MULTILINE | re.DOTALL)
    if len(blocks) != 1:
        raise ValueError(f"expected exactly one ```layers block, found {len(blocks)}")
    layers: list[Layer] = []
    for raw in blocks[0].splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        m = _LINE.match(line)
        if m is None:
            raise ValueError(f"cannot parse layers line {raw!r}")
        patterns = tuple(m["mods"].split())
        if not patterns:
            raise ValueError(f"layer {m['name']!r} names no module")
        may = None if m["may"] is None else frozenset(m["may"].replace(",", " ").split())
        layers.append(Layer(m["name"], len(layers), patterns, may))
    names = [layer.name for layer in layers]
    if len(set(names)) != len(names):
        raise ValueError(f"layer names repeat: {names}")
    for layer in layers:
        for other in layer.may_import or ():
            if other not in names or names.index(other) >= layer.rank:
                raise ValueError(f"layer {layer.name!r} may import {other!r}, which is not a lower layer")
    return layers


# ----- the import graph ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Source:
    text: str
    is_package: bool  # an __init__.py


def read_package(package_dir: Path = PACKAGE_DIR, package: str = PACKAGE) -> dict[str, Source]:
    """Every module of the package by dotted name (``pkg`` for ``pkg/__init__.py``)."""
    modules: dict[str, Source] = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = path.relative_to(package_dir).with_suffix("").parts
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        modules[".".join((package, *parts))] = Source(path.read_text(encoding="utf-8"), is_package)
    return modules


def imported_modules(module: str, source: Source, modules: Mapping[str, Source], package: str = PACKAGE) -> set[str]:
    """The package's modules that ``module`` imports, anywhere in its body.

    ``import a.b`` and ``from a.b import f`` name ``a.b``; ``from a import b`` names ``a.b`` when
    that is a module, else ``a`` (an attribute of ``a``'s ``__init__``).
    """
    current_package = module if source.is_package else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(source.text, filename=module)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = current_package.split(".")
                if node.level > len(parts):
                    raise ValueError(f"{module}: relative import beyond the top-level package")
                base = ".".join(parts[: len(parts) - (node.level - 1)])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.add(sub if sub in modules else base)
    return {n for n in found if n == package or n.startswith(package + ".")}


def build_graph(modules: Mapping[str, Source], package: str = PACKAGE) -> dict[str, set[str]]:
    """Module → the package modules it depends on (see the module docstring for the edges)."""
    direct = {m: imported_modules(m, s, modules, package) for m, s in modules.items()}
    graph: dict[str, set[str]] = {}
    for module, targets in direct.items():
        edges = {t for t in targets if t in modules}
        # importing a.b.c runs a/__init__ and a/b/__init__: add those that import something,
        # except the importer's own parent packages (already being imported when it runs)
        own_parents = set(_parents(module))
        for target in list(edges):
            for parent in _parents(target):
                if parent not in own_parents and parent in modules and direct[parent]:
                    edges.add(parent)
        edges.discard(module)
        graph[module] = edges
    return graph


def _parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


# ----- the checks ----------------------------------------------------------------------------------
def strongly_connected(graph: Mapping[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components (iterative), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    result: list[list[str]] = []
    counter = 0
    nodes = sorted(set(graph) | {t for ts in graph.values() for t in ts})
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    result.append(sorted(component))
    return result


def layer_of(module: str, layers: list[Layer]) -> Layer | None:
    matches = [layer for layer in layers if layer.covers(module)]
    if len(matches) > 1:
        raise ValueError(f"{module} is in several layers: {[m.name for m in matches]}")
    return matches[0] if matches else None


def violations(graph: Mapping[str, set[str]], layers: list[Layer]) -> list[str]:
    """Every unplaced module, upward or disallowed import and import circle, as readable lines."""
    problems: list[str] = []
    placed: dict[str, Layer] = {}
    for module in sorted(set(graph) | {t for ts in graph.values() for t in ts}):
        try:
            layer = layer_of(module, layers)
        except ValueError as exc:
            problems.append(str(exc))
            continue
        if layer is None:
            problems.append(f"{module} is in no layer of docs/architecture.md")
        else:
            placed[module] = layer
    for module in sorted(graph):
        src = placed.get(module)
        for target in sorted(graph[module]):
            dst = placed.get(target)
            if src is None or dst is None or dst.rank == src.rank:
                continue
            if dst.rank > src.rank:
                problems.append(f"upward import: {module} ({src.name}) imports {target} ({dst.name})")
            elif src.may_import is not None and dst.name not in src.may_import:
                allowed = ", ".join(sorted(src.may_import)) or "nothing below it"
                problems.append(
                    f"disallowed import: {module} ({src.name}, may import {allowed}) imports {target} ({dst.name})"
                )
    for component in strongly_connected(graph):
        if len(component) > 1:
            problems.append("import circle: " + " <-> ".join(component))
    return problems


# ----- the package as it is ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def layers() -> list[Layer]:
    return parse_layers(ARCHITECTURE.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return build_graph(read_package())


def test_layer_block_is_the_documented_order(layers: list[Layer]) -> None:
    names = [layer.name for layer in layers]
    assert names[0] == "core" and names[-1] == "api"
    for lower, upper in [("models", "metrics"), ("metrics", "optimize"), ("optimize", "design"), ("design", "report"), ("report", "commands")]:
        assert names.index(lower) < names.index(upper)
    optimize = next(layer for layer in layers if layer.name == "optimize")
    assert optimize.may_import == frozenset({"core"})
    assert layer_of(PACKAGE, layers) is not None and layer_of(PACKAGE, layers).name == "api"  # type: ignore[union-attr]


def test_the_package_was_read(graph: dict[str, set[str]]) -> None:
    # guards against a wrong path making every other check vacuous
    assert {"mounttune", "mounttune.errors", "mounttune.models.network", "mounttune.optimize.contract", "mounttune.cli"} <= set(graph)
    assert "mounttune.models.network" in graph["mounttune.models.quarter"]


def test_every_module_is_in_a_layer(graph: dict[str, set[str]], layers: list[Layer]) -> None:
    unplaced = [p for p in violations(graph, layers) if "in no layer" in p or "several layers" in p]
    assert not unplaced, "\n".join(unplaced)


def test_no_upward_or_disallowed_import(graph: dict[str, set[str]], layers: list[Layer]) -> None:
    bad = [p for p in violations(graph, layers) if p.startswith(("upward", "disallowed"))]
    assert not bad, "\n".join(bad)


def test_no_import_circle(graph: dict[str, set[str]], layers: list[Layer]) -> None:
    circles = [p for p in violations(graph, layers) if p.startswith("import circle")]
    assert not circles, "\n".join(circles)


# ----- the checker itself, on synthetic packages ---------------------------------------------------
SYNTHETIC_LAYERS = parse_layers(
    """
```layers
core: pkg.errors
low:  pkg.low pkg.low.*
gen:  pkg.gen pkg.gen.*   [may import: core]
high: pkg.high pkg.high.*
api:  pkg
```
"""
)


def _graph(files: dict[str, str]) -> dict[str, set[str]]:
    """Synthetic package from {"pkg/low/a.py": source, ...}."""
    modules: dict[str, Source] = {}
    for path, text in files.items():
        parts = Path(path).with_suffix("").parts
        is_package = parts[-1] == "__init__"
        modules[".".join(parts[:-1] if is_package else parts)] = Source(text, is_package)
    return build_graph(modules, package="pkg")


CLEAN = {
    "pkg/__init__.py": "from .high.c import run\n",
    "pkg/errors.py": "",
    "pkg/low/__init__.py": "",
    "pkg/low/a.py": "from ..errors import E\n",
    "pkg/low/b.py": "from . import a\n",
    "pkg/gen/__init__.py": "",
    "pkg/gen/g.py": "from pkg.errors import E\n",
    "pkg/high/__init__.py": "",
    "pkg/high/c.py": "from ..low.b import f\nfrom ..gen import g\n",
}


def test_checker_passes_a_clean_package() -> None:
    graph = _graph(CLEAN)
    assert graph["pkg.low.b"] == {"pkg.low.a"}
    assert graph["pkg.high.c"] == {"pkg.low.b", "pkg.gen.g"}
    assert violations(graph, SYNTHETIC_LAYERS) == []


def test_checker_finds_an_upward_import_inside_a_function() -> None:
    graph = _graph({**CLEAN, "pkg/low/a.py": "def f():\n    from ..high import c\n"})
    assert "upward import: pkg.low.a (low) imports pkg.high.c (high)" in violations(graph, SYNTHETIC_LAYERS)


def test_checker_finds_an_upward_import_under_type_checking() -> None:
    src = "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import pkg.high.c\n"
    graph = _graph({**CLEAN, "pkg/errors.py": src})
    assert "upward import: pkg.errors (core) imports pkg.high.c (high)" in violations(graph, SYNTHETIC_LAYERS)


def test_checker_finds_an_import_of_the_facade() -> None:
    graph = _graph({**CLEAN, "pkg/low/a.py": "from .. import run\n"})
    assert "upward import: pkg.low.a (low) imports pkg (api)" in violations(graph, SYNTHETIC_LAYERS)


def test_checker_finds_a_disallowed_downward_import() -> None:
    graph = _graph({**CLEAN, "pkg/gen/g.py": "from ..low.a import E\n"})
    assert any(p.startswith("disallowed import: pkg.gen.g (gen") and p.endswith("imports pkg.low.a (low)")
               for p in violations(graph, SYNTHETIC_LAYERS))


def test_checker_finds_a_two_cycle_within_a_layer() -> None:
    graph = _graph({**CLEAN, "pkg/low/a.py": "from .b import f\n"})
    assert "import circle: pkg.low.a <-> pkg.low.b" in violations(graph, SYNTHETIC_LAYERS)


def test_checker_finds_a_cycle_through_a_package_init() -> None:
    # importing pkg.low.a runs pkg/low/__init__, which imports pkg.low.b, which imports pkg.high.c:
    # pkg.high.c -> pkg.low.a -> (pkg.low init) -> ... and pkg.low.b -> pkg.high.c is upward too
    files = {**CLEAN, "pkg/low/__init__.py": "from .b import f\n", "pkg/high/c.py": "from ..low.a import E\n",
             "pkg/low/b.py": "import pkg.high.c\n"}
    graph = _graph(files)
    assert "pkg.low" in graph["pkg.high.c"]
    problems = violations(graph, SYNTHETIC_LAYERS)
    assert any(p.startswith("import circle:") and "pkg.high.c" in p and "pkg.low.b" in p for p in problems)


def test_checker_finds_an_unplaced_module() -> None:
    graph = _graph({**CLEAN, "pkg/extra/__init__.py": "", "pkg/extra/x.py": "from ..errors import E\n"})
    problems = violations(graph, SYNTHETIC_LAYERS)
    assert "pkg.extra is in no layer of docs/architecture.md" in problems
    assert "pkg.extra.x is in no layer of docs/architecture.md" in problems


@pytest.mark.parametrize(
    "block, message",
    [
        ("low: pkg.low\n", "exactly one"),
        ("```layers\nlow pkg.low\n```\n", "cannot parse"),
        ("```layers\na: pkg.a  [may import: b]\nb: pkg.b\n```\n", "not a lower layer"),
        ("```layers\na: pkg.a\na: pkg.b\n```\n", "repeat"),
    ],
)
def test_bad_layer_blocks_are_rejected(block: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        parse_layers(block)
