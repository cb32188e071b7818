"""The extension's import graph has no cycle, and the core never reaches the Blender layer.

Built with ``ast`` from the source files alone (no bpy): every import, at module level or inside a
function, relative ones resolved. Importing ``a.b.c`` also runs the ``__init__`` of ``a`` and ``a.b``, so those
packages count as imported too (unless they are the importer's own, which are running already): a module
that imports a sibling package whose ``__init__`` imports it back is a cycle Python only survives by luck.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TOP = "ext"                                  # the extension package, whatever Blender names it
FOLDERS = ("operators", "panels", "emotional_avatar")
BLENDER_LAYER = ("operators", "panels", "properties")
#: a string naming a Blender-layer module ("operators.jobs", ".panels.status") in the core
LAYER_STRING = re.compile(r"^\.*(\w+\.)*(operators|panels)(\.\w+)*$")


def source_files() -> dict[str, Path]:
    """Dotted module name (``ext.operators.live``) -> file, for the whole extension."""
    files = {TOP: ROOT / "__init__.py", f"{TOP}.properties": ROOT / "properties.py"}
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            if "data" in path.relative_to(ROOT).parts:
                continue
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            files[".".join([TOP, *parts])] = path
    return files


def _package_of(name: str, path: Path) -> str:
    return name if path.name == "__init__.py" else name.rpartition(".")[0]


def imported_names(name: str, path: Path, modules) -> set[str]:
    """The extension's modules that ``name`` imports, anywhere in its file."""
    package = _package_of(name, path)
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        targets = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                       for alias in node.names]
        for target in targets:
            if target.split(".")[0] == "emotional_avatar":          # the core imported by its own name
                target = f"{TOP}.{target}"
            while target and target not in modules:                 # an attribute of a module: the module
                target = target.rpartition(".")[0]
            found.update(_with_packages(target, name) if target else ())
    found.discard(name)
    return found


def _with_packages(target: str, importer: str) -> set[str]:
    """``target`` and the packages above it whose ``__init__`` the import runs (not the importer's own)."""
    out = {target}
    parts = target.split(".")
    for k in range(1, len(parts)):
        package = ".".join(parts[:k])
        if not (importer == package or importer.startswith(package + ".")):
            out.add(package)
    return out


def import_graph() -> dict[str, set[str]]:
    files = source_files()
    return {name: imported_names(name, path, files) for name, path in files.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected component of more than one module (Tarjan), as one cycle through it."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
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
                out.append(_cycle_through(graph, set(component)))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _cycle_through(graph, component: set[str]) -> list[str]:
    """One concrete cycle inside ``component``: a shortest path from its first module back to it."""
    start = min(component)
    paths, seen = [[start]], {start}
    while paths:
        path = paths.pop(0)
        for w in sorted(graph[path[-1]] & component):
            if w == start:
                return path + [start]
            if w not in seen:
                seen.add(w)
                paths.append(path + [w])
    return sorted(component)


def test_the_graph_sees_the_imports_it_must():
    """A check that cannot pass on an empty graph: known edges, relative and in-function ones, are found."""
    graph = import_graph()
    assert f"{TOP}.operators" in graph[TOP] and f"{TOP}.panels" in graph[TOP]
    assert f"{TOP}.emotional_avatar.errors" in graph[f"{TOP}.operators.running"]
    assert len(graph) > 100 and sum(map(len, graph.values())) > 300


def test_cycles_are_found_and_named():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    found = cycles(import_graph())
    assert not found, "import cycles:\n" + "\n".join(" -> ".join(c) for c in found)


def test_the_core_never_imports_the_blender_layer():
    graph = import_graph()
    layer = tuple(f"{TOP}.{name}" for name in BLENDER_LAYER)
    wrong = {name: sorted(t for t in targets if t.startswith(layer) or t == TOP)
             for name, targets in graph.items() if name.startswith(f"{TOP}.emotional_avatar")}
    assert not {k: v for k, v in wrong.items() if v}


def test_the_core_names_no_blender_layer_module_in_a_string():
    """importlib strings such as "operators.jobs" reach the layer too, out of the graph's sight."""
    named = []
    for path in sorted((ROOT / "emotional_avatar").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and LAYER_STRING.match(node.value):
                named.append(f"{path.relative_to(ROOT)}:{node.lineno}: {node.value!r}")
    for path in sorted((ROOT / "emotional_avatar").rglob("*.py")):       # and f-strings ending so
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.JoinedStr):
                text = "".join(v.value for v in node.values if isinstance(v, ast.Constant))
                if re.search(r"(^|\.)(operators|panels)(\.|$)", text):
                    named.append(f"{path.relative_to(ROOT)}:{node.lineno}: f-string {text!r}")
    assert not named, "\n".join(named)


def test_the_adapters_never_import_an_operator():
    """The lower floor (operators/adapters) reads and writes Blender data; operators sit above it."""
    graph = import_graph()
    floor = f"{TOP}.operators.adapters"
    allowed = {floor}
    wrong = {name: sorted(t for t in targets if t.startswith(f"{TOP}.operators") and not t.startswith(floor + ".")
                          and t not in allowed)
             for name, targets in graph.items() if name.startswith(floor)}
    assert not {k: v for k, v in wrong.items() if v}
