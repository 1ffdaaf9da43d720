"""The house drawn from the imports: rehab_dashboard's layers, bottom-up, and what each imports.

The import graph is read from the source with :mod:`ast`, not by importing anything: every
``import`` and ``from ... import`` counts, at module level, inside functions and under
``if TYPE_CHECKING``, relative ones resolved, and so does ``importlib.import_module``: with a
literal name, that module; with a computed one, every string of the module that names one of the
package's modules (or one beside it). ``from pkg import name`` is an edge to ``pkg.name`` when
that is a module, else to ``pkg``. Only edges inside the package are kept.

Run ``python tools/house.py`` to print the house; ``tests/test_architecture.py`` checks it.
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

__all__ = [
    "LAYERS",
    "PACKAGE",
    "ROOMS",
    "ROOT",
    "cycles",
    "house",
    "import_graph",
    "layer_graph",
    "layer_of",
    "main",
    "module_lines",
    "modules",
    "room_graph",
    "room_of",
    "rooms",
]

ROOT = Path(__file__).resolve().parents[1]
"""The repository."""
PACKAGE = "rehab_dashboard"
LAYERS = ("core", "library", "reporting", "dashboard", "cli")
"""The layers, bottom first: each may import only the layers below it."""
ROOMS = ("server", "session", "scene", "panel", "tabs", "app")
"""The dashboard's rooms, bottom first: its subpackages, and its two root modules, ``session``
(one tab's state, which the rooms share) and ``app`` (the composition root)."""


def modules(root: Path = ROOT, package: str = PACKAGE) -> dict[str, Path]:
    """``{dotted name: file}`` of every module of the package (a package is its ``__init__``)."""
    out: dict[str, Path] = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, level: int, name: str | None) -> str:
    """The absolute name of ``from {'.' * level}{name} import ...`` written in ``module``."""
    if level == 0:
        return name or ""
    parts = module.split(".")
    base = parts if is_package else parts[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join([*base, name] if name else base)


def _is_import_module(node: ast.AST) -> bool:
    """Whether ``node`` is a call of ``importlib.import_module`` (or a bare ``import_module``)."""
    if not isinstance(node, ast.Call) or not node.args:
        return False
    f = node.func
    return (isinstance(f, ast.Attribute) and f.attr == "import_module") or (
        isinstance(f, ast.Name) and f.id == "import_module"
    )


def _imported(tree: ast.AST, module: str, is_package: bool, known: Iterable[str]) -> set[str]:
    known = set(known)
    found: set[str] = set()
    computed = False

    def add(name: str) -> None:
        # the longest known module that ``name`` is or lies in
        while name and name not in known:
            name = name.rpartition(".")[0]
        if name:
            found.add(name)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, is_package, node.level, node.module)
            for alias in node.names:
                full = f"{base}.{alias.name}"
                add(full if full in known else base)
        elif _is_import_module(node):
            assert isinstance(node, ast.Call)
            arg = node.args[0]
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                add(arg.value)
            else:
                computed = True
    if computed:
        # a name computed at run time: any string of this module that names a module, or a
        # module of the same package (``f"{__package__}.{name}"``), may be what is imported
        package = module if is_package else module.rpartition(".")[0]
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                for name in (node.value, f"{package}.{node.value}"):
                    if name in known:
                        found.add(name)
    found.discard(module)
    return found


def import_graph(root: Path = ROOT, package: str = PACKAGE) -> dict[str, set[str]]:
    """``{module: the package's modules it imports}``, read from the source."""
    mods = modules(root, package)
    graph: dict[str, set[str]] = {}
    for name, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        graph[name] = _imported(tree, name, path.name == "__init__.py", mods)
    return graph


def cycles(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """One cycle of every strongly connected component that has one, as ``[a, b, ..., a]``.

    Tarjan's components; in each, a shortest cycle through its first module (breadth-first).
    """
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    comps: list[list[str]] = []
    counter = 0

    def connect(v: str) -> None:
        nonlocal counter
        work = [(v, iter(sorted(graph.get(v, ()))))]
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == node:
                        break
                if len(comp) > 1 or node in graph.get(node, ()):
                    comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    out = []
    for comp in sorted(comps):
        members = set(comp)
        start = comp[0]
        parent: dict[str, str] = {}
        frontier = [start]
        found = None
        while frontier and found is None:
            nxt = []
            for node in frontier:
                for child in sorted(graph.get(node, ())):
                    if child not in members:
                        continue
                    if child == start:
                        found = node
                        break
                    if child not in parent:
                        parent[child] = node
                        nxt.append(child)
                if found is not None:
                    break
            frontier = nxt
        path = [start]
        node = found or start
        while node != start:
            path.append(node)
            node = parent[node]
        out.append([start, *reversed(path[1:]), start])
    return out


def layer_of(module: str, package: str = PACKAGE) -> str | None:
    """The layer a module is in, or None for the package's root modules (api, _version, ...)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


def _part_graph(
    graph: Mapping[str, Iterable[str]], names: Iterable[str], part_of: Callable[[str], str | None]
) -> dict[str, set[str]]:
    """``{part: the other parts its modules import}``, a part being what ``part_of`` names."""
    out: dict[str, set[str]] = {name: set() for name in names}
    for module, imported in graph.items():
        src = part_of(module)
        if src is None:
            continue
        for other in imported:
            dst = part_of(other)
            if dst is not None and dst != src:
                out[src].add(dst)
    return out


def layer_graph(graph: Mapping[str, Iterable[str]]) -> dict[str, set[str]]:
    """``{layer: the other layers its modules import}``."""
    return _part_graph(graph, LAYERS, layer_of)


def module_lines(root: Path = ROOT, package: str = PACKAGE) -> dict[str, int]:
    """``{module: number of lines}``."""
    return {
        name: len(path.read_text(encoding="utf-8").splitlines())
        for name, path in modules(root, package).items()
    }


def room_of(module: str, package: str = PACKAGE) -> str | None:
    """The dashboard room a module is in (None outside the dashboard or at its root)."""
    parts = module.split(".")
    if len(parts) > 2 and parts[1] == "dashboard" and parts[2] in ROOMS:
        return parts[2]
    return None


def room_graph(graph: Mapping[str, Iterable[str]]) -> dict[str, set[str]]:
    """``{room: the other dashboard rooms its modules import}``."""
    return _part_graph(graph, ROOMS, room_of)


def rooms(graph: Mapping[str, Iterable[str]]) -> str:
    """The dashboard's rooms, the composition root (``app``) first, each with the rooms it
    imports."""
    edges = room_graph(graph)
    width = max(len(room) for room in ROOMS)
    lines = []
    for room in reversed(ROOMS):
        used = [x for x in ROOMS if x in edges[room]]
        lines.append(f"dashboard/{room:<{width}}  imports {', '.join(used) if used else 'nothing'}")
    return "\n".join(lines)


def house(graph: Mapping[str, Iterable[str]]) -> str:
    """The layers as a house, the roof (the top layers) first and the core at the bottom, each
    with the layers it imports."""
    layers = layer_graph(graph)
    width = max(len(layer) for layer in LAYERS)
    lines = []
    for layer in reversed(LAYERS):
        below = [x for x in LAYERS if x in layers[layer]]
        lines.append(f"{layer:<{width}}  imports {', '.join(below) if below else 'nothing'}")
    return "\n".join(lines)


def main() -> int:
    """Print the house, then the cycles and the layer breaches if there are any."""
    graph = import_graph()
    print(house(graph))
    print()
    print(rooms(graph))
    status = 0
    for cycle in cycles(graph):
        print("cycle: " + " -> ".join(cycle))
        status = 1
    layers = layer_graph(graph)
    for layer, imported in layers.items():
        above = [x for x in imported if LAYERS.index(x) > LAYERS.index(layer)]
        for x in above:
            print(f"breach: {layer} imports {x}, a layer above it")
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main())
