"""The public API is documented, in the manner of python-control's ``docstrings_test.py``.

- Every public function and class of the core, the library and :mod:`rehab_dashboard.api` (the
  names of each module's ``__all__`` defined there, which include every name the package root
  exports), and every public method of those classes, has a docstring.
- Every parameter of those functions and methods (and of a class's ``__init__``) is named in its
  docstring: as an entry of a Google-style ``Args:`` section (``name: what it is``) or in the
  prose between double backticks, the codebase's usual form (see :data:`_WITH_UNIT`). A
  docstring with an ``Args:`` section lists every parameter there. ``self``, ``cls`` and
  ``_``-names are exempt; ``*args`` and ``**kwargs`` are not.
- No docstring names a parameter the function does not have: every ``Args:`` entry, and every
  name in double backticks followed by a unit in brackets, is one of its parameters (stale
  documentation).
- Every field of a public dataclass or named tuple has a docstring under it (a config key carries
  its description in the field's metadata instead, the one source of ``docs/parameters.md``).
- Every public function of the core names what it implements: an equation of the paper
  (``eq. 4``, ``eqs. 5–6``) or a section of the design (``design section 7``, ``DESIGN §7``).
- Every parameter of a core function that is a physical quantity, known by its name in
  :data:`UNITS`, has its unit written in the docstring in brackets (``t [s]``, ``q [rad]``).
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import itertools
import pkgutil
import re
import textwrap
from collections.abc import Callable, Iterator
from typing import Any

import pytest

import rehab_dashboard as rd

CITATION = re.compile(r"\beqs?\.\s*\d+|\bdesign\s+sections?\s+\d+|\bDESIGN\s*§\s*\d+", re.I)
"""An equation of the paper or a section of the design."""

UNITS: dict[str, tuple[str, ...]] = {
    **dict.fromkeys(("t", "t0", "d", "dt", "filter_tau", "spasm_start", "spasm_duration"), ("s",)),
    **dict.fromkeys(("q", "q1", "q2", "x1", "x2", "d1", "d2"), ("rad",)),
    **dict.fromkeys(("qdot", "qd_dot", "qd1", "qd2", "xd1", "xd2", "dd1", "dd2"), ("rad/s",)),
    "qd": ("rad", "rad/s"),  # q_d in the metrics, q̇ in the dynamics
    **dict.fromkeys(("qdd_d1", "qdd_d2"), ("rad/s²",)),
    **dict.fromkeys(
        (
            "tau",
            "torque_max",
            "limit",
            "f",
            "fkd",
            "f0",
            "f1",
            "f2",
            "fe",
            "fe1",
            "fe2",
            "amplitude",
            "nominal",
            "mean_force",
            "dist_amp",
            "g1",
            "g2",
            "cq1",
            "cq2",
        ),
        ("N·m",),
    ),
    **dict.fromkeys(("fs", "cutoff"), ("Hz",)),
}
"""Parameter names that are physical quantities in the core, and their units."""


def _modules(prefix: str) -> Iterator[Any]:
    for info in pkgutil.walk_packages(rd.__path__, "rehab_dashboard."):
        parts = info.name.split(".")
        if info.name.startswith(prefix) and not any(p.startswith("_") for p in parts):
            yield importlib.import_module(info.name)


def _own(mod: Any) -> Iterator[tuple[str, Any]]:
    """The functions and classes of the module's ``__all__`` that it defines itself."""
    for name in mod.__all__:
        obj = getattr(mod, name)
        obj = getattr(obj, "py_func", obj)  # a numba dispatcher: the Python function
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and obj.__module__ == mod.__name__:
            yield f"{mod.__name__}.{name}", obj


def _methods(cls: type) -> Iterator[tuple[str, Callable[..., Any]]]:
    """The public methods and properties of ``cls``, its own and those it inherits from a base
    of it in the package (a private base of two public classes, say), each once."""
    seen: set[str] = set()
    for name, member in (
        item
        for owner in cls.__mro__
        if owner is cls or owner.__module__.startswith("rehab_dashboard.")
        for item in vars(owner).items()
    ):
        if name.startswith("_") or name in seen:
            continue
        seen.add(name)
        if isinstance(member, property):
            member = member.fget
        elif isinstance(member, classmethod | staticmethod):
            member = member.__func__
        if inspect.isfunction(member):
            yield name, member


API = sorted(
    (name, obj)
    for prefix in ("rehab_dashboard.core", "rehab_dashboard.library", "rehab_dashboard.api")
    for mod in _modules(prefix)
    for name, obj in _own(mod)
)
CORE_FUNCTIONS = [
    (name, obj)
    for name, obj in API
    if name.startswith("rehab_dashboard.core.") and inspect.isfunction(obj)
]


def _fields(cls: type) -> list[str]:
    """The fields of a dataclass or a named tuple (empty for another class)."""
    if dataclasses.is_dataclass(cls):
        return [f.name for f in dataclasses.fields(cls)]
    return list(getattr(cls, "_fields", ()))


def _callables(name: str, obj: Any) -> Iterator[tuple[str, Callable[..., Any], str]]:
    """``(name, function, docstring)`` of every function whose parameters are to be documented:
    a function, a class's own public methods and, unless the class is a dataclass or a named
    tuple (its fields are its parameters), its ``__init__`` with the class docstring."""
    if not inspect.isclass(obj):
        yield name, obj, inspect.getdoc(obj) or ""
        return
    init = vars(obj).get("__init__")
    if inspect.isfunction(init) and not _fields(obj):
        yield f"{name}.__init__", init, f"{inspect.getdoc(obj) or ''}\n\n{init.__doc__ or ''}"
    for method, fn in _methods(obj):
        yield f"{name}.{method}", fn, inspect.getdoc(fn) or ""


FUNCTIONS = [item for name, obj in API for item in _callables(name, obj)]
CLASSES_WITH_FIELDS = [(name, obj) for name, obj in API if inspect.isclass(obj) and _fields(obj)]


def test_the_api_is_found() -> None:
    names = {name for name, _ in API}
    assert "rehab_dashboard.core.kernel.run_trial" in names
    assert "rehab_dashboard.api.make_config" in names
    assert "rehab_dashboard.library.store.SessionStore" in names
    assert len(CORE_FUNCTIONS) > 40
    assert len(FUNCTIONS) > 250 and len(CLASSES_WITH_FIELDS) > 25
    assert "rehab_dashboard.library.store.SessionStore.rename" in {n for n, _, _ in FUNCTIONS}


def test_the_package_root_exports_only_checked_names() -> None:
    checked = {id(obj) for _, obj in API}
    for name in rd.__all__:
        obj = getattr(rd, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            assert id(obj) in checked, f"rehab_dashboard.{name} is outside the checked modules"


@pytest.mark.parametrize("name,obj", API, ids=[name for name, _ in API])
def test_documented(name: str, obj: Any) -> None:
    assert inspect.getdoc(obj), f"{name} has no docstring"
    if inspect.isclass(obj):
        undocumented = [m for m, f in _methods(obj) if not inspect.getdoc(f)]
        assert not undocumented, f"{name}: methods without a docstring: {undocumented}"


@pytest.mark.parametrize("name,fn", CORE_FUNCTIONS, ids=[name for name, _ in CORE_FUNCTIONS])
def test_core_function_names_what_it_implements(name: str, fn: Callable[..., Any]) -> None:
    doc = inspect.getdoc(fn) or ""
    assert CITATION.search(doc), (
        f"{name}: name the equation (eq. N) or design section it implements"
    )


def _numeric(annotation: Any) -> bool:
    """Whether a parameter holds numbers (a float or an array), so a unit applies."""
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", "")
    return annotation is inspect.Parameter.empty or "float" in text or "ndarray" in text


@pytest.mark.parametrize("name,fn", CORE_FUNCTIONS, ids=[name for name, _ in CORE_FUNCTIONS])
def test_core_function_gives_units_of_physical_parameters(
    name: str, fn: Callable[..., Any]
) -> None:
    doc = inspect.getdoc(fn) or ""
    missing = [
        f"{p} [{'|'.join(UNITS[p])}]"
        for p, par in inspect.signature(fn).parameters.items()
        if p in UNITS and _numeric(par.annotation) and not any(f"[{u}]" in doc for u in UNITS[p])
    ]
    assert not missing, f"{name}: write the units of {missing}"


_ARGS = re.compile(r"^(?P<indent>[ \t]*)Args:[ \t]*$", re.M)
_ENTRY = re.compile(r"(?P<name>\*{0,2}\w+)(?:\s*\([^)]*\))?:(?:\s|$)")
_WITH_UNIT = re.compile(
    r"((?:``\*{0,2}\w+``(?:,\s*|\s+and\s+))*``\*{0,2}\w+``)\s*(?:=\s*[^\[\];,.`]{0,20}?)?\s*\["
)
"""A parameter named in the prose with its unit, as the dynamics write ``q2`` [rad] and
``qd1``, ``qd2`` = q̇ [rad/s], each name between double backticks."""


def args_entries(doc: str) -> list[str] | None:
    """The names of the entries of the docstring's Google-style ``Args:`` section (None if it has
    none): the lines indented one step under ``Args:``, up to the first line back at its level."""
    header = _ARGS.search(doc)
    if header is None:
        return None
    names: list[str] = []
    step = None
    for line in doc[header.end() :].splitlines()[1:]:
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip())
        if indent <= len(header["indent"]):
            break
        step = indent if step is None else step
        entry = _ENTRY.match(line.strip())
        if indent == step and entry:
            names.append(entry["name"].lstrip("*"))
    return names


def _named(p: str, doc: str) -> bool:
    return any(f"``{star}{p}``" in doc for star in ("", "*", "**"))


def _parameters(fn: Callable[..., Any]) -> list[str]:
    return [
        p
        for p in inspect.signature(fn).parameters
        if p not in ("self", "cls") and not p.startswith("_")
    ]


@pytest.mark.parametrize("name,fn,doc", FUNCTIONS, ids=[name for name, _, _ in FUNCTIONS])
def test_every_parameter_is_documented(name: str, fn: Callable[..., Any], doc: str) -> None:
    params = _parameters(fn)
    entries = args_entries(doc)
    if entries is None:
        missing = [p for p in params if not _named(p, doc)]
    else:
        missing = [p for p in params if p not in entries]
    assert not missing, (
        f"{name}: document {missing} (an Args: entry, or ``name`` in the prose)"
        if entries is None
        else f"{name}: its Args: section leaves out {missing}"
    )


@pytest.mark.parametrize("name,fn,doc", FUNCTIONS, ids=[name for name, _, _ in FUNCTIONS])
def test_no_documented_parameter_is_stale(name: str, fn: Callable[..., Any], doc: str) -> None:
    params = set(inspect.signature(fn).parameters)
    stale = [p for p in args_entries(doc) or [] if p not in params]
    stale += [
        p.lstrip("*")
        for m in _WITH_UNIT.finditer(doc)
        for p in re.findall(r"``(\*{0,2}\w+)``", m[1])
        if p.lstrip("*") not in params
    ]
    assert not stale, f"{name}: documents {stale}, which are not its parameters"


def field_docstrings(cls: type) -> set[str]:
    """The fields of ``cls`` (or of a base of it in the package) that have a docstring under
    them, or a ``doc`` in their metadata."""
    found: set[str] = set()
    for owner in cls.__mro__:
        if owner is not cls and not owner.__module__.startswith("rehab_dashboard."):
            continue
        tree = ast.parse(textwrap.dedent(inspect.getsource(owner)))
        body = next(n for n in tree.body if isinstance(n, ast.ClassDef)).body
        found |= {
            a.target.id
            for a, b in itertools.pairwise(body)
            if isinstance(a, ast.AnnAssign)
            and isinstance(a.target, ast.Name)
            and isinstance(b, ast.Expr)
            and isinstance(b.value, ast.Constant)
            and isinstance(b.value.value, str)
        }
    if dataclasses.is_dataclass(cls):
        found |= {f.name for f in dataclasses.fields(cls) if f.metadata.get("doc")}
    return found


@pytest.mark.parametrize(
    "name,cls", CLASSES_WITH_FIELDS, ids=[name for name, _ in CLASSES_WITH_FIELDS]
)
def test_every_field_is_documented(name: str, cls: type) -> None:
    documented = field_docstrings(cls)
    missing = [f for f in _fields(cls) if not f.startswith("_") and f not in documented]
    assert not missing, f"{name}: write a docstring under the fields {missing}"


def test_the_checks_catch_what_they_look_for() -> None:
    def bare(t: float, q: float) -> float:
        """The position at a time."""
        return t + q

    assert not CITATION.search(inspect.getdoc(bare) or "")
    with pytest.raises(AssertionError, match=r"t \[s\].*q \[rad\]"):
        test_core_function_gives_units_of_physical_parameters("bare", bare)
    assert CITATION.search("τ of eq. 5") and CITATION.search("see DESIGN §4")
    with pytest.raises(AssertionError, match=r"document \['t', 'q'\]"):
        test_every_parameter_is_documented("bare", bare, inspect.getdoc(bare) or "")


def test_the_parameter_checks_read_both_forms() -> None:
    def args_form(q: float, *, dt: float = 0.1, **keys: Any) -> float:
        """The next angle.

        Args:
            q: the angle [rad], read
              over two lines.
            dt (float): the step [s].
            **keys: anything else.

        Returns:
            ``q``.
        """
        return q

    def prose_form(q2: float, qd1: float, qd2: float, *rows: float) -> float:
        """Eq. 4; ``q2`` [rad], ``qd1``, ``qd2`` = q̇ [rad/s], ``*rows`` unused."""
        return q2

    for fn in (args_form, prose_form):
        doc = inspect.getdoc(fn) or ""
        test_every_parameter_is_documented(fn.__name__, fn, doc)
        test_no_documented_parameter_is_stale(fn.__name__, fn, doc)
    assert args_entries(inspect.getdoc(args_form) or "") == ["q", "dt", "keys"]
    assert args_entries(inspect.getdoc(prose_form) or "") is None

    def renamed(angle: float, qd1: float, qd2: float, *rows: float) -> float:
        return angle

    renamed.__doc__ = prose_form.__doc__
    doc = inspect.getdoc(renamed) or ""
    with pytest.raises(AssertionError, match=r"document \['angle'\]"):
        test_every_parameter_is_documented("renamed", renamed, doc)
    with pytest.raises(AssertionError, match=r"documents \['q2'\]"):
        test_no_documented_parameter_is_stale("renamed", renamed, doc)

    def half(q: float, dt: float) -> float:
        """The next angle; ``dt`` [s].

        Args:
            q: the angle [rad].
            qdot: its speed [rad/s].
        """
        return q

    doc = inspect.getdoc(half) or ""
    with pytest.raises(AssertionError, match=r"Args: section leaves out \['dt'\]"):
        test_every_parameter_is_documented("half", half, doc)
    with pytest.raises(AssertionError, match=r"documents \['qdot'\]"):
        test_no_documented_parameter_is_stale("half", half, doc)


def test_the_field_check_reads_field_docstrings() -> None:
    @dataclasses.dataclass(frozen=True)
    class Point:
        """A point."""

        x: float
        """Horizontal [m]."""
        y: float
        label: str = dataclasses.field(default="", metadata={"doc": "its name"})

    assert field_docstrings(Point) == {"x", "label"}
    with pytest.raises(AssertionError, match=r"fields \['y'\]"):
        test_every_field_is_documented("Point", Point)
