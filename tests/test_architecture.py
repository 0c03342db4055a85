"""The shape of the code base (issue 28): no import cycles between the project's modules, counting
imports inside functions; the core imports no plugin module except the list of built-ins; small
modules and a thin command line."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from conftest import REPO

PACKAGES = {"gbc_framework": REPO / "gbc_framework", "gbc_plugins": REPO / "plugins"}
MAX_MODULE_LINES = 400
MAX_CLI_MODULE_LINES = 300


def _modules() -> dict[str, Path]:
    found = {}
    for package, root in PACKAGES.items():
        for path in root.rglob("*.py"):
            parts = [package, *path.relative_to(root).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Project modules ``name`` imports anywhere in its file (functions and TYPE_CHECKING blocks too)."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[: len(package) - node.level + 1] + ([node.module] if node.module else []))
            # ``from pkg import module`` depends on the module; ``from module import name`` on the module
            submodules = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in modules]
            targets = submodules if len(submodules) == len(node.names) else [base, *submodules]
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name:
                out.add(target)
    return out


GRAPH = {name: _imports(name, path, _modules()) for name, path in _modules().items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles():
    assert _cycles(GRAPH) == []


def test_the_core_imports_only_the_list_of_builtin_plugins():
    core_to_plugins = {
        (m, t) for m, ts in GRAPH.items() if m.startswith("gbc_framework") for t in ts if t.startswith("gbc_plugins")
    }
    assert core_to_plugins == {("gbc_framework.manager", "gbc_plugins")}


@pytest.mark.parametrize("name", sorted(_modules()))
def test_modules_are_small(name):
    path = _modules()[name]
    limit = MAX_CLI_MODULE_LINES if name.startswith("gbc_framework.cli") else MAX_MODULE_LINES
    assert len(path.read_text().splitlines()) <= limit, f"{path.relative_to(REPO)} is over {limit} lines"


def test_the_readme_is_one_page():
    assert len((REPO / "README.md").read_text().splitlines()) <= 300
