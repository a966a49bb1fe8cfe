"""The shape of the source tree: functions of one job, and layers that import one way.

Both checks read ``src/`` statically with :mod:`ast`, so they see imports inside functions
(a lazy import is still a dependency) and need nothing imported.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
MAX_FUNCTION_LINES = 80

LONG_FUNCTIONS: dict[str, int] = {}
"""Functions over the limit that are still to be split, with their length now: each entry
fails the test when the function grows, shrinks under the limit or disappears, so the list
can only get shorter."""


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _function_lengths() -> dict[str, int]:
    lengths = {}
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text(), str(path))
        stack: list[tuple[ast.AST, str]] = [(tree, module)]
        while stack:
            node, prefix = stack.pop()
            for child in ast.iter_child_nodes(node):
                name = prefix
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    name = f"{prefix}.{child.name}"
                    if not isinstance(child, ast.ClassDef):
                        lengths[name] = child.end_lineno - child.lineno + 1
                stack.append((child, name))
    return lengths


def _imports(module: str, path: Path) -> set[str]:
    """The modules of ``src/`` that ``module`` imports (anywhere in it)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name in MODULES}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            for alias in node.names:
                full = f"{base}.{alias.name}"
                found.add(full if full in MODULES else base)
    return (found & set(MODULES)) - {module}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_function_is_longer_than_the_limit():
    lengths = _function_lengths()
    too_long = {
        name: n
        for name, n in lengths.items()
        if n > MAX_FUNCTION_LINES and name not in LONG_FUNCTIONS
    }
    assert too_long == {}, f"functions over {MAX_FUNCTION_LINES} lines: {too_long}"
    stale = {
        name: lengths.get(name) for name, n in LONG_FUNCTIONS.items() if lengths.get(name) != n
    }
    assert stale == {}, f"LONG_FUNCTIONS is out of date (now {stale}): update or drop the entries"


def test_no_import_cycle_in_src():
    graph = {m: _imports(m, p) for m, p in MODULES.items()}
    assert _cycles(graph) == []


def test_the_checks_see_what_they_look_for():
    # The cycle finder finds a cycle, and the import reader sees a lazy import.
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert "safeland.sim.scenes.spec" in _imports(
        "safeland.sim.scenes.make", MODULES["safeland.sim.scenes.make"]
    )
    assert "safeland.train.callbacks" in _imports(
        "safeland.train.run", MODULES["safeland.train.run"]
    )
    assert _function_lengths()["safeland.envs.core.LandingCore.step"] > 10
