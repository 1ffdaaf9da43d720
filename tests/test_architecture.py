"""The shape of the package, read from its source: no import cycles, small modules, a house of
layers that reads bottom-up (core, library, reporting, then dashboard and cli).

The graph comes from ``tools/house.py`` (ast, nothing imported); the README's Layout section
shows the house it draws.
"""

from __future__ import annotations

import importlib.util
import sys
import textwrap
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 400


def _load_house() -> ModuleType:
    spec = importlib.util.spec_from_file_location("house", ROOT / "tools" / "house.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("house", module)
    spec.loader.exec_module(module)
    return module


house = _load_house()


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return house.import_graph(ROOT)


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")


def test_the_graph_sees_lazy_relative_and_computed_imports(tmp_path: Path) -> None:
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/a.py": "from . import b\n",
            "pkg/b.py": "def f():\n    from .sub.c import x\n",
            "pkg/sub/__init__.py": "",
            "pkg/sub/c.py": (
                "from typing import TYPE_CHECKING\n"
                "if TYPE_CHECKING:\n    from ..a import thing\nx = 1\n"
            ),
            "pkg/d.py": "from pkg.sub import c\nimport pkg.e\n",
            "pkg/e.py": (
                "import importlib\n"
                "NAMES = ['d']\n"
                "def load(n):\n    return importlib.import_module(f'{__package__}.{n}')\n"
            ),
            "pkg/f.py": "import importlib\nimportlib.import_module('pkg.a')\nimport os.path\n",
        },
    )
    g = house.import_graph(tmp_path, "pkg")
    assert g["pkg.a"] == {"pkg.b"}  # ``from . import b``: b is a module
    assert g["pkg.b"] == {"pkg.sub.c"}  # inside a function
    assert g["pkg.sub.c"] == {"pkg.a"}  # two levels up, under TYPE_CHECKING
    assert g["pkg.d"] == {"pkg.sub.c", "pkg.e"}
    assert g["pkg.e"] == {"pkg.d"}  # a computed name, one of the strings beside it
    assert g["pkg.f"] == {"pkg.a"}  # a literal name; os.path is outside the package
    found = house.cycles(g)
    assert ["pkg.a", "pkg.b", "pkg.sub.c", "pkg.a"] in found
    assert ["pkg.d", "pkg.e", "pkg.d"] in found
    assert len(found) == 2


def test_cycles_are_named_one_per_tangle() -> None:
    g = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": {"d"}, "e": {"a"}, "f": set()}
    assert house.cycles(g) == [["a", "b", "c", "a"], ["d", "d"]]
    assert house.cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles(graph: dict[str, set[str]]) -> None:
    assert len(graph) > 40, "the package's modules should all be read"
    found = house.cycles(graph)
    assert not found, "import cycles:\n" + "\n".join(" -> ".join(c) for c in found)


def test_no_module_is_over_400_lines() -> None:
    lines = house.module_lines(ROOT)
    over = sorted(((n, m) for m, n in lines.items() if n > MAX_LINES), reverse=True)
    assert not over, f"modules over {MAX_LINES} lines:\n" + "\n".join(
        f"{n:>5}  {m}" for n, m in over
    )


def test_every_layer_imports_only_layers_below_it(graph: dict[str, set[str]]) -> None:
    layers = house.layer_graph(graph)
    order = list(house.LAYERS)
    assert order == ["core", "library", "reporting", "dashboard", "cli"]
    for module in graph:
        parts = module.split(".")
        if len(parts) > 2:
            assert parts[1] in order, f"{module} is in no layer"
    breaches = [
        f"{layer} imports {other}"
        for layer, imported in layers.items()
        for other in imported
        if order.index(other) >= order.index(layer)
    ]
    assert not breaches, "layers importing upwards: " + "; ".join(breaches)
    assert layers["core"] == set()
    assert layers["library"] == {"core"}


def test_readme_shows_the_house(graph: dict[str, set[str]]) -> None:
    drawn = house.house(graph)
    print(drawn)
    lines = drawn.splitlines()
    assert [line.split()[0] for line in lines] == [
        "cli",
        "dashboard",
        "reporting",
        "library",
        "core",
    ]
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    layout = readme.split("## Layout", 1)[1].split("\n## ", 1)[0]
    assert drawn in layout, "the README's Layout section should show `python tools/house.py`"


def test_readme_shows_the_rooms(graph: dict[str, set[str]]) -> None:
    drawn = house.rooms(graph)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    layout = readme.split("## Layout", 1)[1].split("\n## ", 1)[0]
    assert drawn in layout, "the README's Layout section should show the dashboard's rooms"


def test_every_dashboard_module_is_in_a_room(graph: dict[str, set[str]]) -> None:
    inside = [m for m in graph if m.startswith("rehab_dashboard.dashboard.")]
    homeless = [m for m in inside if house.room_of(m) is None and not m.endswith("__init__")]
    assert len(inside) > 20
    assert not homeless, f"dashboard modules in no room: {homeless}"


def test_the_rooms_import_only_rooms_below_them(graph: dict[str, set[str]]) -> None:
    order = list(house.ROOMS)
    edges = house.room_graph(graph)
    upward = [
        f"{room} imports {other}"
        for room, imported in edges.items()
        for other in imported
        if order.index(other) >= order.index(room)
    ]
    assert not upward, "rooms importing upwards: " + "; ".join(upward)
    assert edges["server"] == set() and edges["scene"] == set()
    assert edges["app"] == set(order) - {"app"}


PRIVATE_ATTRIBUTES = ("_websock_", "_incoming_handlers", "_current_file_upload_states")


def _private_uses(path: Path) -> list[str]:
    """viser's or websockets' private names that a module uses: imports of ``viser._*``,
    ``viser.infra`` or ``websockets``, and attributes of viser's internals."""
    import ast

    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "websockets" or (
                parts[0] == "viser" and any(p.startswith("_") or p == "infra" for p in parts[1:])
            ):
                found.append(f"l.{node.lineno}: {name}")
        if isinstance(node, ast.Attribute) and node.attr.startswith(PRIVATE_ATTRIBUTES):
            found.append(f"l.{node.lineno}: .{node.attr}")
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            if node.value.startswith(PRIVATE_ATTRIBUTES):
                found.append(f"l.{node.lineno}: {node.value!r}")
    return found


def test_only_the_server_room_touches_viser_internals() -> None:
    package = ROOT / "rehab_dashboard"
    server = package / "dashboard" / "server"
    breaches = {
        str(path.relative_to(ROOT)): uses
        for path in sorted(package.rglob("*.py"))
        if server not in path.parents and (uses := _private_uses(path))
    }
    assert not breaches, f"viser's or websockets' internals outside dashboard/server/: {breaches}"
    # and the scan sees them where they are
    assert _private_uses(server / "guards.py") and _private_uses(server / "uploads.py")
