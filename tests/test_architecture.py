"""The import contract of docs/architecture.md: layers, side entries, no circles.

Every ``import`` in ``python/totter`` counts, also the ones inside functions and under
``TYPE_CHECKING``: a lazy import is still a dependency. The rules:

- a core package imports only the packages its row of :data:`ALLOWED` names (the layers
  below it), never a side entry and never the command line;
- a side entry (``web``, ``browser``, ``envs``, ``render``, ``fidelity``,
  ``distributed``) may use the core and other side entries, never the command line;
- no two files import each other, directly or round a circle.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "totter"

#: Modules everything may use: the package root (the native engine), units, and
#: small helpers with no domain.
FOUNDATION = {
    "totter",
    "totter.units",
    "totter.errors",
    "totter.atomic",
    "totter.cma_strategy",
    "totter.outputs",
    "totter.closing",
    "totter.locking",
    "totter.nesting",
    "totter.scene",
    "totter.signals",
}
#: Each core package and the packages it may import (beside itself and the foundation).
ALLOWED: dict[str, set[str]] = {
    "totter.game": set(),
    "totter.fitness": set(),
    "totter.gaits": {"totter.game"},
    "totter.evaluation": {"totter.game", "totter.gaits", "totter.fitness"},
    "totter.ga": {"totter.gaits", "totter.fitness"},  # genomes, never the game
    "totter.search": {"totter.game", "totter.gaits"},
    "totter.policy": {"totter.game", "totter.gaits", "totter.search"},
    "totter.experiments": {
        "totter.game",
        "totter.gaits",
        "totter.fitness",
        "totter.evaluation",
        "totter.ga",
    },
}
SIDE_ENTRIES = {
    "totter.web",
    "totter.browser",
    "totter.envs",
    "totter.render",
    "totter.fidelity",
    "totter.distributed",
}
COMMAND_LINE = "totter.cli"
#: Breaks known and not yet mended (docs/architecture.md says which); each must still
#: exist, so that this list only shrinks.
KNOWN_BREAKS: set[tuple[str, str]] = set()


def module_files(root: Path = PACKAGE) -> dict[str, Path]:
    """Every module of the package, by dotted name."""
    out = {}
    for path in root.rglob("*.py"):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def import_graph(files: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the package modules it imports (anywhere in the file)."""

    def resolve(name: str) -> str | None:
        while name and name not in files:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = defaultdict(set)
    for module, path in files.items():
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package
                    for _ in range(node.level - 1):
                        up = up.rpartition(".")[0]
                    base = f"{up}.{base}" if base else up
                names = [base, *(f"{base}.{alias.name}" for alias in node.names)]
            else:
                continue
            for name in names:
                target = resolve(name) if name.startswith("totter") else None
                if target is not None and target != module:
                    graph[module].add(target)
    return graph


def package_of(module: str) -> str:
    """``totter.x.y`` -> ``totter.x``; a top-level module is its own package."""
    return ".".join(module.split(".")[:2])


def layer_breaks(graph: dict[str, set[str]]) -> set[tuple[str, str]]:
    """The imports that break the layer rules."""
    bad = set()
    for module, targets in graph.items():
        mine = package_of(module)
        for target in targets:
            theirs = package_of(target)
            if theirs == mine or target in FOUNDATION:
                continue
            if mine in ALLOWED:
                if theirs not in ALLOWED[mine]:
                    bad.add((module, target))
            elif mine in SIDE_ENTRIES and theirs == COMMAND_LINE:
                bad.add((module, target))
    return bad


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Groups of modules that import each other round a circle (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(module_files())


def test_every_package_is_placed_in_a_layer(graph):
    packages = {package_of(m) for m in module_files()}
    placed = set(ALLOWED) | SIDE_ENTRIES | FOUNDATION | {COMMAND_LINE}
    assert packages <= placed, packages - placed


def test_the_layers_hold(graph):
    assert layer_breaks(graph) == KNOWN_BREAKS
    for module, target in KNOWN_BREAKS:  # a mended break leaves the list
        assert target in graph[module]


def test_no_two_files_import_each_other(graph):
    assert circles(graph) == []


def test_a_planted_back_import_is_caught():
    """The checks fail on the breaks they are for (a core file reaching a side entry,
    a side entry reaching the command line, a circle)."""
    planted = {
        "totter.experiments.trial": {"totter.browser.evaluator"},
        "totter.web.app": {"totter.cli.errors"},
        "totter.ga.base": {"totter.game"},
        "totter.gaits.files": {"totter.gaits.base"},
        "totter.gaits.base": {"totter.gaits.files"},
    }
    assert layer_breaks(planted) == {
        ("totter.experiments.trial", "totter.browser.evaluator"),
        ("totter.web.app", "totter.cli.errors"),
        ("totter.ga.base", "totter.game"),
    }
    assert circles(planted) == [["totter.gaits.base", "totter.gaits.files"]]


def test_the_ga_loads_without_the_game():
    code = (
        "import sys, totter.ga; "
        "bad = [m for m in sys.modules if m in ('totter.game', 'totter._engine')]; "
        "assert not bad, bad"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
