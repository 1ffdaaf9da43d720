"""Which fast test runs which line: the map that picks the tests of a mutant outside the core.

``tools/mutation.py --package library reporting dashboard`` runs each mutant against the tests
that execute the mutated statement, not against whole test files: the layers' fast tests take
tens of minutes together, one mutant's take seconds. The map is measured with coverage.py, one
pytest process per test file (``-m "not browser and not slow"``), this module loaded as a pytest
plugin (``-p mutation_cover``) switching coverage's context to the test running:

- lines run while a test is set up, called or torn down belong to that test;
- lines run while a fixture broader than a function (module, session) is set up belong to every
  test of the file that uses the fixture, since only the first of them sets it up;
- lines run at import, outside any test, belong to none (see :func:`tests_for`).

Each test file's map is kept in ``.mutation/cover/`` with a digest of that test file, the tests'
shared modules (``conftest.py``, helpers), ``pyproject.toml`` and the package's sources; it is
measured again only when one of those changes. Threads started by a test are measured with it
(coverage follows threads); child processes (the CLI run as a command, a cohort's workers) are
not, so a line that only a child process runs is mapped to the test files that import its
module (:func:`importing_files`).
"""

from __future__ import annotations

import ast
import hashlib
import json
import os
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any

OUT_ENV = "REHAB_MUTATION_COVER_OUT"
"""The plugin writes its tests (durations, outcomes, fixtures) to the file this names."""

SKIP_FILES = ("tests/test_bench_load.py",)
"""Test files left out of the map: a benchmark, not a test of what the code says."""


# -- the pytest plugin ----------------------------------------------------------------------------
class _Recorder:
    """Switches coverage's context per test and per shared fixture; records every test."""

    def __init__(self, out: Path) -> None:
        import coverage

        cov = coverage.Coverage.current()
        if cov is None:
            raise RuntimeError("mutation_cover: run pytest under `coverage run`")
        self.cov = cov
        self.out = out
        self.current = ""
        self.stack: list[str] = []
        self.tests: dict[str, dict[str, Any]] = {}

    def _switch(self, context: str) -> None:
        self.cov.switch_context(context)

    def pytest_runtest_logstart(self, nodeid: str, location: object) -> None:
        self.current = nodeid
        self.tests.setdefault(nodeid, {"seconds": 0.0, "ok": True, "fixtures": []})
        self._switch(nodeid)

    def pytest_runtest_logfinish(self, nodeid: str, location: object) -> None:
        self.current = ""
        self._switch("")

    def pytest_runtest_setup(self, item: Any) -> None:
        self.tests[item.nodeid]["fixtures"] = sorted(getattr(item, "fixturenames", ()))

    def pytest_runtest_logreport(self, report: Any) -> None:
        row = self.tests.setdefault(report.nodeid, {"seconds": 0.0, "ok": True, "fixtures": []})
        row["seconds"] += float(report.duration)
        if report.failed or (report.when == "call" and report.skipped):
            row["ok"] = False
        if report.when == "setup" and report.skipped:
            row["ok"] = False

    def pytest_sessionfinish(self, session: Any, exitstatus: int) -> None:
        self._switch("")
        self.out.write_text(json.dumps(self.tests), encoding="utf-8")


def _fixture_wrapper(recorder: _Recorder) -> Any:
    import pytest

    class _Fixtures:
        @pytest.hookimpl(wrapper=True)
        def pytest_fixture_setup(self, fixturedef: Any, request: Any) -> Any:
            if fixturedef.scope == "function":
                return (yield)
            context = f"fixture:{fixturedef.argname}"
            recorder.stack.append(context)
            recorder._switch(context)
            try:
                return (yield)
            finally:
                recorder.stack.pop()
                recorder._switch(recorder.stack[-1] if recorder.stack else recorder.current)

    return _Fixtures()


def pytest_configure(config: Any) -> None:
    """Register the recorder when the map asks for it (``REHAB_MUTATION_COVER_OUT`` set)."""
    out = os.environ.get(OUT_ENV)
    if out:
        recorder = _Recorder(Path(out))
        config.pluginmanager.register(recorder, "mutation_cover_recorder")
        config.pluginmanager.register(_fixture_wrapper(recorder), "mutation_cover_fixtures")


# -- measuring and reading the map ----------------------------------------------------------------
def _sha(paths: Iterable[Path], root: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(paths):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def test_files(root: Path) -> list[str]:
    """The test files the map measures (every ``tests/test_*.py`` but :data:`SKIP_FILES`)."""
    return [
        f.relative_to(root).as_posix()
        for f in sorted((root / "tests").glob("test_*.py"))
        if f.relative_to(root).as_posix() not in SKIP_FILES
    ]


def shared_digest(root: Path) -> str:
    """The package's sources, the tests' shared modules and pytest's settings."""
    shared = [
        *(root / "rehab_dashboard").rglob("*.py"),
        *(f for f in (root / "tests").glob("*.py") if not f.name.startswith("test_")),
        root / "pyproject.toml",
    ]
    return _sha(shared, root)


def measure(
    work: Path, test_file: str, packages: list[str], cache: Path, shared: str, timeout: float
) -> dict[str, Any]:
    """The map of one test file, run in the tree ``work`` (its own copy); kept in ``cache``."""
    key = f"{shared}-{_sha([work / test_file], work)}-{','.join(packages)}"
    path = cache / (test_file.replace("/", "__") + ".json")
    if path.exists():
        kept = json.loads(path.read_text(encoding="utf-8"))
        if kept.get("key") == key:
            return dict(kept)
    data_file = work / ".mutation-coverage"
    tests_out = work / ".mutation-tests.json"
    for f in (data_file, tests_out):
        f.unlink(missing_ok=True)
    source = ",".join(f"rehab_dashboard.{p}" for p in packages)
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", **{OUT_ENV: str(tests_out)})
    env["PYTHONPATH"] = os.pathsep.join([str(work), str(work / "tools")])
    cmd = [sys.executable, "-m", "coverage", "run", "--rcfile=/dev/null",
           f"--data-file={data_file}", f"--source={source}", "-m", "pytest", "-q",
           "-p", "no:cacheprovider", "-p", "mutation_cover", "-m", "not browser and not slow",
           test_file]  # fmt: skip
    try:
        p = subprocess.run(cmd, cwd=work, env=env, capture_output=True, timeout=timeout)
        note = "" if p.returncode in (0, 1, 5) else p.stdout.decode()[-2000:]
    except subprocess.TimeoutExpired:
        note = f"timed out after {timeout:.0f} s"
    tests: dict[str, dict[str, Any]] = (
        json.loads(tests_out.read_text(encoding="utf-8")) if tests_out.exists() else {}
    )
    lines = _read_lines(data_file, work, tests) if data_file.exists() else {}
    result = {"key": key, "file": test_file, "note": note, "tests": tests, "lines": lines}
    cache.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result), encoding="utf-8")
    return result


def _read_lines(
    data_file: Path, work: Path, tests: dict[str, dict[str, Any]]
) -> dict[str, dict[str, list[str]]]:
    """``{source file: {line: [test ids]}}``, a shared fixture's lines given to its tests."""
    from coverage import CoverageData

    data = CoverageData(basename=str(data_file))
    data.read()
    users: dict[str, list[str]] = {}
    for nodeid, row in tests.items():
        for name in row.get("fixtures", ()):
            users.setdefault(f"fixture:{name}", []).append(nodeid)
    out: dict[str, dict[str, list[str]]] = {}
    for measured in data.measured_files():
        try:
            rel = Path(measured).resolve().relative_to(work.resolve()).as_posix()
        except ValueError:
            continue
        by_line: dict[str, list[str]] = {}
        for line, contexts in data.contexts_by_lineno(measured).items():
            ids: set[str] = set()
            for c in contexts:
                if c.startswith("fixture:"):
                    ids.update(users.get(c, ()))
                elif c in tests:
                    ids.add(c)
            if ids:
                by_line[str(line)] = sorted(ids)
        if by_line:
            out[rel] = by_line
    return out


def conftest_fixtures(root: Path) -> set[str]:
    """The names of the fixtures ``tests/conftest.py`` defines."""
    path = root / "tests" / "conftest.py"
    if not path.exists():
        return set()
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.FunctionDef):
            for d in node.decorator_list:
                call = d if isinstance(d, ast.Call) else None
                target = call.func if call else d
                if isinstance(target, ast.Attribute) and target.attr == "fixture":
                    named = [k.value for k in (call.keywords if call else []) if k.arg == "name"]
                    given = named[0].value if named and isinstance(named[0], ast.Constant) else None
                    names.add(str(given or node.name))
    return names


class CoverMap:
    """The measured maps of every test file, merged."""

    def __init__(self, parts: list[dict[str, Any]]) -> None:
        self.seconds: dict[str, float] = {}
        self.ok: dict[str, bool] = {}
        self.fixtures: dict[str, set[str]] = {}
        self.lines: dict[str, dict[int, set[str]]] = {}
        self.notes = {p["file"]: p["note"] for p in parts if p.get("note")}
        for part in parts:
            for nodeid, row in part["tests"].items():
                self.seconds[nodeid] = float(row["seconds"])
                self.ok[nodeid] = bool(row["ok"])
                self.fixtures[nodeid] = set(row.get("fixtures", ()))
            for rel, by_line in part["lines"].items():
                mine = self.lines.setdefault(rel, {})
                for line, ids in by_line.items():
                    mine.setdefault(int(line), set()).update(ids)

    def tests_of_file(self, rel: str) -> set[str]:
        """Every test that ran a line of ``rel`` (at import too, if a test imported it)."""
        return set().union(*self.lines.get(rel, {}).values())

    def tests_in(self, files: Iterable[str]) -> set[str]:
        """Every test of these test files that ran."""
        wanted = set(files)
        return {t for t in self.seconds if _file_of(t) in wanted}

    def tests_of_lines(self, rel: str, lines: Iterable[int]) -> set[str]:
        by_line = self.lines.get(rel, {})
        return set().union(*(by_line.get(n, set()) for n in lines))


def statement_of(source: str, line: int) -> tuple[range, bool]:
    """The lines of the statement a fault at ``line`` is in (a compound statement's header only),
    and whether that statement runs when a function is called (not at import)."""
    tree = ast.parse(source)
    best: tuple[range, bool] = (range(line, line + 1), False)

    def walk(node: ast.AST, in_function: bool) -> None:
        nonlocal best
        for child in ast.iter_child_nodes(node):
            inside = in_function or (
                isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and child in node.body
            )
            if isinstance(child, ast.stmt) and child.lineno <= line <= (child.end_lineno or line):
                end = child.end_lineno or child.lineno
                body = getattr(child, "body", None)
                if isinstance(body, list) and body and isinstance(body[0], ast.stmt):
                    end = max(child.lineno, body[0].lineno - 1)
                if line <= end:
                    best = (range(child.lineno, end + 1), inside)
            walk(child, inside)

    walk(tree, False)
    return best


def tests_for(cover: CoverMap, rel: str, source: str, line: int) -> set[str]:
    """The tests that can see a fault at ``line`` of ``rel``, among those that pass unmutated.

    A statement in a function's body: the tests that ran it. A statement that runs at import (a
    constant, a default, a decorator, a class body): every test that ran any line of the module.
    """
    lines, at_call = statement_of(source, line)
    found = cover.tests_of_lines(rel, lines) if at_call else cover.tests_of_file(rel)
    return {t for t in found if cover.ok.get(t, False)}


def _module_of(rel: str) -> str:
    parts = list(Path(rel).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def importing_files(root: Path, rel: str, files: list[str]) -> list[str]:
    """The test files among ``files`` that import the module ``rel`` by name (or a name from it)."""
    module = _module_of(rel)
    out = []
    for f in files:
        tree = ast.parse((root / f).read_text(encoding="utf-8"))
        names: set[str] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                names.add(node.module)
                names.update(f"{node.module}.{a.name}" for a in node.names)
        if module in names:
            out.append(f)
    return out


def ordered(cover: CoverMap, tests: set[str], budget: float) -> list[str]:
    """The quickest of ``tests`` up to ``budget`` seconds (at least one), grouped by file in the
    file's order, so a module's fixtures are set up once."""
    chosen: list[str] = []
    total = 0.0
    for t in sorted(tests, key=lambda t: (cover.seconds.get(t, 0.0), t)):
        s = cover.seconds.get(t, 0.0)
        if chosen and total + s > budget:
            break
        chosen.append(t)
        total += s
    order = {t: i for i, t in enumerate(cover.seconds)}  # the order the tests ran in
    per_file: dict[str, float] = {}
    for t in chosen:
        per_file[_file_of(t)] = per_file.get(_file_of(t), 0.0) + cover.seconds.get(t, 0.0)
    return sorted(chosen, key=lambda t: (per_file[_file_of(t)], _file_of(t), order.get(t, 0)))


def _file_of(nodeid: str) -> str:
    return nodeid.split("::", 1)[0]
