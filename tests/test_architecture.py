"""The package's modules import each other one way: no circle among their module-level
imports (a function may import what it needs when it runs)."""

from __future__ import annotations

import ast
from pathlib import Path

import railcrash

PACKAGE = Path(railcrash.__file__).parent


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package's modules that `name` imports at module level."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name in modules}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for a in node.names:
                if f"{target}.{a.name}" in modules:  # a submodule
                    out.add(f"{target}.{a.name}")
                elif target in modules and a.name != "_core":  # a name from the module
                    out.add(target)
    return out - {name}


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    found, done, path = [], set(), []

    def visit(m: str) -> None:
        path.append(m)
        for d in sorted(graph[m]):
            if d in path:
                found.append(path[path.index(d) :] + [d])
            elif d not in done:
                visit(d)
        path.pop()
        done.add(m)

    for m in sorted(graph):
        if m not in done:
            visit(m)
    return found


def test_no_module_imports_a_module_that_imports_it_back():
    modules = _modules()
    graph = {m: _imports(m, p, modules) for m, p in modules.items()}
    assert "railcrash.study.components" in graph["railcrash.study.calibration"], "the reader misses imports"
    assert _circles(graph) == []


def test_the_checker_finds_a_circle():
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == [["a", "b", "c", "a"]]
