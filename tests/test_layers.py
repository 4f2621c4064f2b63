"""The package's layers: every import of sidestep's own modules (at the top of a module, inside a
function, or for type checking only) points down the order below, and no modules import each
other in a circle. Read from the source with :mod:`ast`, so an import that runs only on one path
counts as much as one that always runs."""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
# bottom first; a layer may import those before it. The root package (sidestep/__init__, the
# deprecated aliases) gathers the public names and is imported by nothing inside.
LAYERS = [
    "data",
    "core",
    "world",
    "robot",
    "sensors",
    "planning",
    "perception",
    "controllers",
    "sim",
    "scenarios",
    "plot",
    "ros2",
    "logs",
    "bench",
    "envs",
    "tune",
    "cli",
]


def _modules() -> dict[str, tuple[Path, bool]]:
    out = {}
    for p in SRC.rglob("*.py"):
        parts = list(p.relative_to(SRC).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (p, is_pkg)
    return out


MODULES = _modules()


def _imports() -> dict[str, set[str]]:
    """Module → the sidestep modules it imports (a name imported from a package counts as the
    submodule of that name where there is one)."""
    edges: dict[str, set[str]] = defaultdict(set)
    for name, (path, is_pkg) in MODULES.items():
        package = name.split(".") if is_pkg else name.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package[: len(package) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    edges[name].add(sub if sub in MODULES else target)
            elif isinstance(node, ast.Import):
                edges[name].update(a.name for a in node.names)
    return {m: {t for t in ts if t in MODULES and t != m} for m, ts in edges.items()}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else "sidestep"


def test_every_folder_is_a_layer_of_the_order() -> None:
    folders = {p.name for p in (SRC / "sidestep").iterdir() if (p / "__init__.py").is_file()}
    assert folders == set(LAYERS)
    flat = {p.name for p in (SRC / "sidestep").glob("*.py")}
    assert flat == {"__init__.py", "__main__.py", "_compat.py"}, "modules outside a layer"


def test_imports_point_down_the_layers() -> None:
    rank = {name: i for i, name in enumerate(LAYERS)}
    upward = sorted(
        f"{a} imports {b}"
        for a, targets in _imports().items()
        for b in targets
        if _layer(a) in rank and (_layer(b) == "sidestep" or rank[_layer(b)] > rank[_layer(a)])
    )
    assert not upward, "\n".join(upward)


def test_no_modules_import_each_other_in_a_circle() -> None:
    graph = _imports()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in MODULES:
        if v not in index:
            visit(v)
    assert not circles, circles


@pytest.mark.parametrize("layer", LAYERS)
def test_each_layer_says_what_it_holds_and_what_it_may_import(layer: str) -> None:
    doc = ast.get_docstring(ast.parse((SRC / "sidestep" / layer / "__init__.py").read_text()))
    assert doc and ("May import" in doc or "may import" in doc), layer


def test_the_architecture_page_draws_the_arrows_of_the_code() -> None:
    """docs/architecture.md's diagram: the layer-to-layer imports, less those that others imply."""
    edges = {(_layer(a), _layer(b)) for a, targets in _imports().items() for b in targets}
    edges = {(a, b) for a, b in edges if a != b and a in LAYERS}
    below: dict[str, set[str]] = {}
    for layer in LAYERS:  # bottom first, so every layer's are known before those above it
        below[layer] = set().union(*({b} | below[b] for a, b in edges if a == layer))
    drawn = {
        (a, b) for a, b in edges if not any(b in below[c] for x, c in edges if x == a and c != b)
    }
    page = (SRC.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    diagram = page[page.index("```mermaid") :]
    diagram = diagram[: diagram.index("\n```\n")]
    arrows = set(re.findall(r"^\s*(\w+) --> (\w+)$", diagram, re.M))
    assert arrows == drawn, (sorted(drawn - arrows), sorted(arrows - drawn))


def test_no_module_is_over_400_lines() -> None:
    """A module holds one idea: none is over 400 lines (split by idea, not by line count)."""
    long = {
        str(p.relative_to(SRC)): n
        for p in (SRC / "sidestep").rglob("*.py")
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > 400
    }
    assert not long, long
