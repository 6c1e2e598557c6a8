"""The package's modules import each other without a cycle, counting imports inside functions.

A cycle hidden in function-local imports works only as long as nobody moves an import to the top
of a module; the graph is read from the source with ``ast``, so every import statement counts
wherever it is (and ``importlib.import_module`` of a constant name of the package).
"""

from __future__ import annotations

import ast
from importlib import resources
from pathlib import Path

PACKAGE = "wheelflat_rs"


def _modules(root: Path) -> dict[str, Path]:
    """Module name -> source file (``__init__.py`` is the package itself)."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join([PACKAGE, *parts])] = path
    return out


def _compiled(root: Path) -> set[str]:
    """Extension modules (``_core``): nodes without imports of their own."""
    names = set()
    for path in root.rglob("*"):
        if path.suffix in (".so", ".pyd"):
            rel = path.relative_to(root)
            names.add(".".join([PACKAGE, *rel.parent.parts, rel.name.split(".")[0]]))
    return names


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]  # a module's relative imports start from its package
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(root: Path) -> dict[str, set[str]]:
    """Edges module -> modules of the package it imports (anywhere in its source)."""
    mods = _modules(root)
    known = set(mods) | _compiled(root)
    graph: dict[str, set[str]] = {m: set() for m in known}

    def add(src: str, target: str) -> None:
        # the longest known prefix: ``wheelflat_rs.dynamics.Track`` is the module dynamics
        parts = target.split(".")
        while parts and ".".join(parts) not in known:
            parts.pop()
        if parts and ".".join(parts) != src:
            graph[src].add(".".join(parts))

    for name, path in mods.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text("utf-8"), filename=str(path))):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.split(".")[0] == PACKAGE:
                        add(name, alias.name)
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(name, is_package, node)
                if base.split(".")[0] != PACKAGE:
                    continue
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    # ``from . import geometry`` imports the module, ``from . import X`` the package
                    add(name, sub if sub in known else base)
            elif (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "import_module"
                and node.args
                and isinstance(node.args[0], ast.Constant)
                and isinstance(node.args[0].value, str)
                and node.args[0].value.split(".")[0] == PACKAGE
            ):
                add(name, node.args[0].value)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle as a path ``[a, b, ..., a]``, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def _root() -> Path:
    return Path(str(resources.files(PACKAGE)))


def test_the_package_has_no_import_cycle():
    graph = import_graph(_root())
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_sweeps_sit_above_the_model_and_the_engine():
    graph = import_graph(_root())
    assert {"wheelflat_rs.dynamics", "wheelflat_rs._engine"} <= graph["wheelflat_rs.sweeps"]
    for low in ("wheelflat_rs.dynamics", "wheelflat_rs._engine"):
        assert "wheelflat_rs.sweeps" not in graph[low]
        assert "wheelflat_rs.distributed" not in graph[low]
        assert "wheelflat_rs._study_runner" not in graph[low]


def test_the_graph_sees_function_local_and_relative_imports(tmp_path):
    pkg = tmp_path / PACKAGE
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("def f():\n    from .sub import b\n    return b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text(
        "import importlib\n\ndef g():\n    from .. import a\n    return a\n"
        "def h():\n    return importlib.import_module('wheelflat_rs.a')\n"
    )
    (pkg / "_core.abi3.so").write_bytes(b"")
    (pkg / "c.py").write_text("from . import _core\nfrom . import f\n")
    graph = import_graph(pkg)
    assert graph["wheelflat_rs.a"] == {"wheelflat_rs.sub.b"}
    assert graph["wheelflat_rs.sub.b"] == {"wheelflat_rs.a"}
    assert graph["wheelflat_rs.c"] == {"wheelflat_rs._core", "wheelflat_rs"}
    assert find_cycle(graph) == ["wheelflat_rs.a", "wheelflat_rs.sub.b", "wheelflat_rs.a"]
