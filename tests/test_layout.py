"""The library's layout: no import circle, and the engine stands below the public modules.

The import graph is read from the source (every ``import`` statement, at module level or inside
functions; those under ``if TYPE_CHECKING:`` are annotations only and never run). Importing a
submodule also runs its parent package's ``__init__``; those implicit edges are not counted, as
import linters do not count them.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = {"dhkin": ROOT / "src" / "dhkin", "dhkin_envs": ROOT / "envs" / "dhkin_envs"}


def _modules(top: str) -> dict[str, Path]:
    base = PACKAGES[top]
    out = {}
    for path in base.rglob("*.py"):
        parts = [top, *path.relative_to(base).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    found: list[ast.Import | ast.ImportFrom] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def _graph(top: str) -> dict[str, set[str]]:
    mods = _modules(top)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in _imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                if node.level:
                    parts = package.split(".")
                    base = ".".join(parts[: len(parts) - node.level + 1])
                    mod = f"{base}.{node.module}" if node.module else base
                else:
                    mod = node.module or ""
                targets = [
                    f"{mod}.{a.name}" if f"{mod}.{a.name}" in mods else mod for a in node.names
                ]
            graph[name].update(t for t in targets if t in mods and t != name)
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                return [*stack[stack.index(v) :], v]
            if v not in state and (found := dfs(v)):
                return found
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state and (found := dfs(u)):
            return found
    return None


@pytest.mark.parametrize("top", sorted(PACKAGES))
def test_no_import_circle(top: str) -> None:
    cycle = _cycle(_graph(top))
    assert cycle is None, " -> ".join(cycle or [])


def test_engine_imports_no_public_module() -> None:
    graph = _graph("dhkin")
    allowed = {"dhkin._checks", "dhkin.errors"}  # leaf modules: they import nothing of dhkin
    for name, targets in graph.items():
        if name.startswith("dhkin._engine"):
            bad = {t for t in targets if not t.startswith("dhkin._engine") and t not in allowed}
            assert not bad, f"{name} imports {sorted(bad)}"
    assert graph["dhkin._checks"] <= {"dhkin.errors"} and not graph["dhkin.errors"]


def test_public_names_are_not_shadowed_modules() -> None:
    import dhkin.ik

    for name in ("analytic", "solve", "gradient"):
        assert callable(getattr(dhkin.ik, name)), name
        assert not (PACKAGES["dhkin"] / "ik" / f"{name}.py").exists(), name


def test_the_graph_reader_sees_a_circle() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None
