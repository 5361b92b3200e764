"""The package imports in one direction: no circle among the modules of `src/kazakami`, and the
layers below the renderer and the CLI never import them.

The graph comes from `ast`, not from importing: every `import` and `from ... import` counts,
at module level and inside functions alike (an import inside a function that closes a circle
only moves the circle to run time; those kept for start-up cost close none). Imports under
`if TYPE_CHECKING:` are left out: they never run. Importing `a.b.c` also runs the `__init__` of
`a.b` and `a`, so those count too, except the importer's own packages (already running).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

# Layers that must not import the ones above them (the renderer, the exporters, the CLI).
BELOW_RENDER = ("faces", "numbers", "particles", "lattice", "neighbors", "physics", "boundaries",
                "settle", "scene", "io", "timestep", "stability", "explosions", "simulation")
ABOVE = ("render", "export", "cli", "cli_errors")


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST):
    """Every Import / ImportFrom node outside `if TYPE_CHECKING:` blocks."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node):
            stack.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def import_graph(root: Path, package: str) -> dict[str, set[str]]:
    """Module -> the modules of `package` (under `root`) that it imports."""
    files = {module_name(p, root): p for p in (root / package).rglob("*.py")}
    graph: dict[str, set[str]] = {name: set() for name in files}
    for name, path in files.items():
        is_package = path.name == "__init__.py"
        here = name.split(".") if is_package else name.split(".")[:-1]
        for node in _imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = here[: len(here) - node.level + 1] if node.level else []
                stem = ".".join([*base, *(node.module.split(".") if node.module else [])])
                # `from pkg import mod` imports the module pkg.mod where there is one
                targets = [f"{stem}.{a.name}" if f"{stem}.{a.name}" in files else stem
                           for a in node.names]
            for target in targets:
                parts = target.split(".")
                for k in range(1, len(parts) + 1):
                    mod = ".".join(parts[:k])
                    if mod in files and mod != name and not name.startswith(mod + "."):
                        graph[name].add(mod)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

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


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_the_package_has_no_import_circle():
    assert circles(import_graph(SRC, "kazakami")) == []


def test_the_layers_below_the_renderer_do_not_import_it_or_the_cli():
    graph = import_graph(SRC, "kazakami")
    upward = sorted(f"{a} -> {b}" for a, targets in graph.items() for b in targets
                    if _layer(a) in BELOW_RENDER and _layer(b) in ABOVE)
    assert upward == []


def test_the_face_geometry_and_the_rules_do_not_import_the_scene_schema():
    graph = import_graph(SRC, "kazakami")
    for module in ("kazakami.faces", "kazakami.lattice", "kazakami.io.steplog",
                   "kazakami.settle.atmosphere", "kazakami.boundaries.base"):
        assert "kazakami.scene.schema" not in graph[module], module


def test_a_circle_is_found_at_module_level_and_inside_a_function(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub import b\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from ..a import x\n")
    (pkg / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                              "    from . import a\n")
    graph = import_graph(tmp_path, "pkg")
    assert circles(graph) == [["pkg.a", "pkg.sub.b"]]
    assert graph["pkg.c"] == set()  # TYPE_CHECKING imports never run
