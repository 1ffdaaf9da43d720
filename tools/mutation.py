"""Mutation testing: how many small faults in ``core/`` (or in the layers above it) do the tests
catch?

    .venv/bin/python tools/mutation.py [--sample 200] [--seed 0] [--jobs 2]
    .venv/bin/python tools/mutation.py --package library reporting dashboard [--budget 60]

Every module under ``rehab_dashboard/core/`` (or under the packages ``--package`` names) is
parsed and each place where a one-token fault fits
becomes a candidate mutant: an arithmetic operator swapped (``+``/``-``, ``*``/``/``, ``**`` to
``*``), a comparison loosened, tightened or inverted (``<``/``<=``, ``==``/``!=``, ``in``/``not
in``), ``and``/``or`` swapped, a unary minus or ``not`` dropped, a number changed (0 → 1, 1 → 0,
x → x + 1), ``True``/``False`` flipped, ``min``/``max`` swapped. A seeded random sample of them is
run: each mutant is written into a fresh copy of the package and its tests (in a temporary
directory), and the fast core tests run against it with a fresh, empty ``NUMBA_CACHE_DIR``, so
no compiled function of an earlier mutant, or of the real source, can be loaded in its place
(numba's cache does not notice a change in another file): every mutant compiles the kernel anew.
``--no-jit`` runs with ``NUMBA_DISABLE_JIT=1`` instead (slower here: the fuzzy surface tests then
run their loops in Python). A mutant is
*killed* when the tests fail (or it does not import, or it runs past the time limit), and
*survives* when they pass. The script prints the score and every survivor with its source line.

Outside the core (``library``, ``reporting``, ``dashboard``: sampled together, in proportion to
their candidates) a mutant runs against the tests that execute the mutated statement, not
against whole files, picked from a per-test coverage map (:mod:`mutation_cover`: measured once,
one pytest process per test file, ``-m "not browser and not slow"``, and measured again for a
test file only when it, the tests' shared modules or the package change); a statement that runs
at import (a constant, a default, a decorator) runs the tests that ran any line of its module.
Of those, the quickest run first, up to ``--budget`` seconds of the map's measured time; a
mutant's time limit is 60 s plus four times theirs. A line that only a child process runs (a
command run by a test, a cohort's workers) runs the tests of the files that import its module;
a line that no fast test runs survives without running. No compiled function changes there, so
numba's cache of the unmutated core is compiled once (kept in ``.mutation/numba/``) and shared.

The sample is stable under edits: a mutant is in it by a hash of its file's name, its line's text
and the fault (the ``--sample`` smallest hashes), not by its line number or by other files. Every
outcome is appended to ``--log`` (``.mutation/results.jsonl``); a later run takes a logged outcome
for as long as the mutated file is unchanged (a survivor only while the tests are unchanged too,
a timeout unless ``--retry-timeouts``) and runs the rest, so a run that was stopped continues,
and after an edit only the mutants of the edited files run again. ``--fresh`` runs them all.

Docstrings, strings, type annotations and ``__all__`` are not mutated. It is not part of CI: a run
of 200 mutants takes tens of minutes on two cores.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import os
import queue
import random
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import mutation_cover as cover

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "rehab_dashboard" / "core"
PACKAGES = ("core", "library", "reporting", "dashboard")
"""The packages ``--package`` takes: the core, or the layers above it (sampled together)."""
TESTS = [
    "tests/test_physics.py",
    "tests/test_controllers.py",
    "tests/test_limb_and_torque.py",
    "tests/test_oracle.py",
    "tests/test_simulation.py",
    "tests/test_metrics.py",
    "tests/test_smoothness.py",
    "tests/test_config.py",
    "tests/test_fuzzy.py",
    "tests/test_recovering_patient.py",
    "tests/test_mutation_kills.py",
    "tests/test_docs.py",
]
"""The fast core tests, the quickest to fail first (none of them uses conftest.py's fixtures)."""

FIRST = {
    "recovery.py": ["tests/test_fuzzy.py"],
    "adaptation.py": ["tests/test_recovering_patient.py", "tests/test_oracle.py"],
    "config.py": ["tests/test_config.py"],
    "metrics.py": ["tests/test_metrics.py"],
    "smoothness.py": ["tests/test_smoothness.py"],
    "simulation.py": ["tests/test_simulation.py", "tests/test_oracle.py"],
    "kernel.py": ["tests/test_oracle.py"],
    "limb.py": ["tests/test_limb_and_torque.py", "tests/test_oracle.py"],
}
"""Tests run first for a mutant of a module: those most likely to catch it (the same set runs)."""

_BINOPS: dict[type[ast.operator], type[ast.operator]] = {
    ast.Add: ast.Sub,
    ast.Sub: ast.Add,
    ast.Mult: ast.Div,
    ast.Div: ast.Mult,
    ast.FloorDiv: ast.Div,
    ast.Mod: ast.FloorDiv,
    ast.Pow: ast.Mult,
}
_CMPOPS: dict[type[ast.cmpop], tuple[type[ast.cmpop], ...]] = {
    ast.Lt: (ast.LtE, ast.Gt),
    ast.LtE: (ast.Lt, ast.Gt),
    ast.Gt: (ast.GtE, ast.Lt),
    ast.GtE: (ast.Gt, ast.Lt),
    ast.Eq: (ast.NotEq,),
    ast.NotEq: (ast.Eq,),
    ast.Is: (ast.IsNot,),
    ast.IsNot: (ast.Is,),
    ast.In: (ast.NotIn,),
    ast.NotIn: (ast.In,),
}
_SYMBOL = {
    ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.FloorDiv: "//", ast.Mod: "%",
    ast.Pow: "**", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==",
    ast.NotEq: "!=", ast.Is: "is", ast.IsNot: "is not", ast.In: "in", ast.NotIn: "not in",
}  # fmt: skip


@dataclass(frozen=True)
class Mutant:
    """One fault: the ``index``-th candidate of ``path`` (in the mutator's walk order)."""

    path: Path
    index: int
    line: int
    what: str

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT)}:{self.line}"

    @property
    def ident(self) -> str:
        """``path:index``, the name ``--only`` takes."""
        return f"{self.path.relative_to(ROOT)}:{self.index}"

    def key(self, seed: int) -> str:
        """The mutant's place in the sample: a hash of its file, its line's text and the fault.

        It does not depend on the line number or on any other file, so an edit elsewhere moves
        a mutant neither into nor out of the sample (the same fault on two equal lines of a file
        is told apart by how many came before it).
        """
        text = _source(self.path).splitlines()[self.line - 1].strip()
        rel = self.path.relative_to(ROOT).as_posix()
        same = sum(
            1 for m in _candidates_of(self.path)[: self.index]
            if m.what == self.what and _source(m.path).splitlines()[m.line - 1].strip() == text
        )  # fmt: skip
        return hashlib.sha256(f"{seed}|{rel}|{text}|{self.what}|{same}".encode()).hexdigest()


class _Mutator(ast.NodeTransformer):
    """Walks a module; counts the candidates, and applies the ``target``-th if asked."""

    def __init__(self, target: int = -1) -> None:
        self.target = target
        self.found: list[tuple[int, str]] = []
        self.applied = False

    def _candidate(self, node: ast.AST, what: str) -> bool:
        """Record a candidate; True when it is the one to apply."""
        self.found.append((getattr(node, "lineno", 0), what))
        hit = len(self.found) - 1 == self.target
        self.applied |= hit
        return hit

    # what is not code to mutate ----------------------------------------------------------------
    def visit_Expr(self, node: ast.Expr) -> ast.AST:
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return node  # a docstring
        return self.generic_visit(node)

    def visit_Assign(self, node: ast.Assign) -> ast.AST:
        if any(isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets):
            return node
        return self.generic_visit(node)

    def visit_AnnAssign(self, node: ast.AnnAssign) -> ast.AST:
        if node.value is not None:
            node.value = self.visit(node.value)
        return node

    def visit_arg(self, node: ast.arg) -> ast.AST:
        return node

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.AST:
        node.args = self.visit(node.args)
        node.body = [self.visit(s) for s in node.body]
        node.decorator_list = [self.visit(d) for d in node.decorator_list]
        return node

    def visit_If(self, node: ast.If) -> ast.AST:
        if isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            return node
        return self.generic_visit(node)

    # the faults --------------------------------------------------------------------------------
    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        new = _BINOPS.get(type(node.op))
        if new and self._candidate(node, f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[new]}"):
            node.op = new()
        return node

    def visit_AugAssign(self, node: ast.AugAssign) -> ast.AST:
        self.generic_visit(node)
        new = _BINOPS.get(type(node.op))
        if new and self._candidate(node, f"{_SYMBOL[type(node.op)]}= -> {_SYMBOL[new]}="):
            node.op = new()
        return node

    def visit_Compare(self, node: ast.Compare) -> ast.AST:
        self.generic_visit(node)
        for i, op in enumerate(node.ops):
            for new in _CMPOPS.get(type(op), ()):
                if self._candidate(node, f"{_SYMBOL[type(op)]} -> {_SYMBOL[new]}"):
                    node.ops[i] = new()
        return node

    def visit_BoolOp(self, node: ast.BoolOp) -> ast.AST:
        self.generic_visit(node)
        new = ast.Or if isinstance(node.op, ast.And) else ast.And
        if self._candidate(node, "and -> or" if new is ast.Or else "or -> and"):
            node.op = new()
        return node

    def visit_UnaryOp(self, node: ast.UnaryOp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.op, ast.USub | ast.Not):
            name = "-" if isinstance(node.op, ast.USub) else "not "
            if self._candidate(node, f"drop unary {name.strip()}"):
                return node.operand
        return node

    def visit_Constant(self, node: ast.Constant) -> ast.AST:
        v = node.value
        if isinstance(v, bool):
            if self._candidate(node, f"{v} -> {not v}"):
                return ast.copy_location(ast.Constant(not v), node)
        elif isinstance(v, int | float):
            new = 1 if v == 0 else 0 if v == 1 else v + 1
            new = type(v)(new)
            if self._candidate(node, f"{v!r} -> {new!r}"):
                return ast.copy_location(ast.Constant(new), node)
        return node

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.func, ast.Name) and node.func.id in ("min", "max"):
            new = "max" if node.func.id == "min" else "min"
            if self._candidate(node, f"{node.func.id} -> {new}"):
                node.func = ast.copy_location(ast.Name(new, ast.Load()), node.func)
        return node


def _source(path: Path) -> str:
    return (SNAPSHOT / path.relative_to(ROOT)).read_text(encoding="utf-8")


_BY_FILE: dict[Path, list[Mutant]] = {}


def _candidates_of(path: Path) -> list[Mutant]:
    if path not in _BY_FILE:
        m = _Mutator()
        m.visit(ast.parse(_source(path)))
        _BY_FILE[path] = [Mutant(path, i, line, what) for i, (line, what) in enumerate(m.found)]
    return _BY_FILE[path]


def candidates(packages: Sequence[str] = ("core",)) -> Iterator[Mutant]:
    """Every candidate mutant of ``packages``, in a stable order."""
    for name in packages:
        for path in sorted(
            ROOT / f.relative_to(SNAPSHOT)
            for f in (SNAPSHOT / "rehab_dashboard" / name).rglob("*.py")
        ):
            yield from _candidates_of(path)


def _in_core(path: Path) -> bool:
    return path.is_relative_to(CORE)


def _digest(paths: list[Path]) -> str:
    h = hashlib.sha256()
    for f in paths:
        h.update(f.relative_to(SNAPSHOT).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def _tests_digest() -> str:
    """The tests and pytest's settings: a survivor is run again when these change."""
    return _digest([*sorted((SNAPSHOT / "tests").rglob("*.py")), SNAPSHOT / "pyproject.toml"])


def _read_log(path: Path) -> dict[str, dict[str, object]]:
    """The outcomes logged so far, the last one of each mutant (by its key)."""
    out: dict[str, dict[str, object]] = {}
    if path.exists():
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.strip():
                row = json.loads(line)
                out[row["key"]] = row
    return out


def mutated_source(mutant: Mutant) -> str:
    """The module's source with the mutant applied."""
    tree = ast.parse(_source(mutant.path))
    m = _Mutator(mutant.index)
    tree = ast.fix_missing_locations(m.visit(tree))
    assert m.applied, mutant
    return ast.unparse(tree) + "\n"


def _copy_tree(src: Path, dest: Path) -> None:
    """The package, its tests, the files they read (docs, tools, assets, examples, benchmarks,
    README.md, Dockerfile), and pyproject.toml (pytest's settings), with modification times."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis", ".mutation")
    for name in ("rehab_dashboard", "tests", "docs", "tools", "assets", "examples", "benchmarks"):
        if (src / name).is_dir():
            shutil.copytree(src / name, dest / name, ignore=ignore)
    for name in ("pyproject.toml", "README.md", "Dockerfile"):
        if (src / name).is_file():
            shutil.copy2(src / name, dest / name)


SNAPSHOT: Path = ROOT
"""The tree the mutants are made from: a copy taken at the start, so edits during a run of
tens of minutes change nothing in it."""


def _module_of(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """The package's modules that a core file imports (absolute, relative, in functions too)."""
    module = _module_of(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(_source(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package
            for _ in range(max(node.level - 1, 0)):
                base = base.rpartition(".")[0]
            target = (
                (f"{base}.{node.module}" if node.module else base)
                if node.level
                else (node.module or "")
            )
            out.add(target)
            out.update(f"{target}.{a.name}" for a in node.names)
    return {m for m in out if m.startswith("rehab_dashboard.")}


def dependents(path: Path) -> set[Path]:
    """``path`` and every core file that imports it, directly or not.

    numba compiles a function's callees into its cached machine code, so when a module changes,
    the caches of every module importing it (transitively) are stale; numba only checks the
    cached function's own file.
    """
    files = sorted(
        ROOT / f.relative_to(SNAPSHOT) for f in (SNAPSHOT / CORE.relative_to(ROOT)).rglob("*.py")
    )
    by_module = {_module_of(f): f for f in files}
    importers: dict[Path, set[Path]] = {f: set() for f in files}
    for f in files:
        for m in _imports(f):
            while m and m not in by_module:  # ``from pkg import name``: the module is pkg
                m = m.rpartition(".")[0]
            if m in by_module:
                importers[by_module[m]].add(f)
                parent = m.rpartition(".")[0]  # importing a submodule runs its package
                while parent in by_module:
                    importers[by_module[parent]].add(f)
                    parent = parent.rpartition(".")[0]
    todo, seen = [path], {path}
    while todo:
        for f in importers.get(todo.pop(), ()):
            if f not in seen:
                seen.add(f)
                todo.append(f)
    return seen


def _caches(work: Path) -> list[Path]:
    return sorted(p for p in (work / "rehab_dashboard").rglob("__pycache__/*") if p.suffix in
                  (".nbi", ".nbc"))  # fmt: skip


class Worker:
    """A fixed directory with a copy of the tree and numba's cache of the unmutated source.

    Before a mutant of the core the sources and the caches are put back as they were after the
    unmutated run; then the caches of the mutated module and of every module importing it are
    deleted, so those are compiled anew from the mutant and the rest load from the cache. A
    mutant outside the core changes no compiled function: the caches stay (those compiled by its
    tests too), unless a mutant of the core ran last.
    """

    def __init__(self, base: Path, i: int, jit: bool) -> None:
        self.work = base / f"worker{i}"
        self.pristine = base / f"worker{i}-cache"
        self.jit = jit
        _copy_tree(SNAPSHOT, self.work)
        self.changed: Path | None = None
        self.cache_clean = True
        """Whether every cached function was compiled from the unmutated core."""
        self.conftest = True

    def _reset(self, keep_cache: bool) -> None:
        if self.changed is not None:
            shutil.copy2(SNAPSHOT / self.changed.relative_to(ROOT), self.changed_in_work)
            self.changed = None
        shutil.rmtree(self.work / ".hypothesis", ignore_errors=True)
        if keep_cache and self.cache_clean:
            return
        for f in _caches(self.work):
            f.unlink()
        if self.pristine.exists():
            for f in self.pristine.rglob("*"):
                if f.is_file():
                    dest = self.work / f.relative_to(self.pristine)
                    dest.parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(f, dest)
        self.cache_clean = True

    @property
    def changed_in_work(self) -> Path:
        assert self.changed is not None
        return self.work / self.changed.relative_to(ROOT)

    def env(self) -> dict[str, str]:
        env = dict(os.environ, PYTHONPATH=str(self.work), PYTHONDONTWRITEBYTECODE="1")
        for key in ("NUMBA_DISABLE_JIT", "NUMBA_CACHE_DIR"):
            env.pop(key, None)  # caches beside the sources of this worker's copy
        if not self.jit:
            env["NUMBA_DISABLE_JIT"] = "1"
        return env

    def warm(self, store: Path, others: Sequence[Worker]) -> None:
        """Compile (or load) the session kernels in this copy and give them to ``others``, so no
        mutant's run pays for it; ``store`` keeps them for the next run (by the core's digest:
        numba checks each cached function's source file by its time stamp and size, and the
        copies keep both)."""
        self._reset(keep_cache=True)
        kept = store / _digest(sorted((SNAPSHOT / "rehab_dashboard" / "core").rglob("*.py")))
        if kept.is_dir():
            shutil.copytree(kept, self.work, dirs_exist_ok=True)
        code = ("from rehab_dashboard.dashboard.app import warm_up; "
                "from rehab_dashboard.core.config import Config; warm_up(Config())")  # fmt: skip
        subprocess.run([sys.executable, "-c", code], cwd=self.work, env=self.env(),
                       capture_output=True, timeout=3600, check=True)  # fmt: skip
        shutil.rmtree(kept, ignore_errors=True)
        for dest in [kept, *(w.work for w in others)]:
            for f in _caches(self.work):
                to = dest / f.relative_to(self.work)
                to.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(f, to)

    def run(
        self,
        mutant: Mutant | None,
        timeout: float,
        tests: Sequence[str] = (),
        conftest: bool = True,
    ) -> tuple[str, float]:
        """('killed' | 'survived' | 'timeout', seconds) of the fast core tests, or of ``tests``
        (pytest node ids) for a mutant outside the core (``conftest``: whether one of them uses
        a fixture of ``tests/conftest.py``; without, pytest starts quicker)."""
        self.conftest = conftest
        core = mutant is None or _in_core(mutant.path)
        self._reset(keep_cache=not core)
        if mutant is not None:
            self.changed = mutant.path
            self.changed_in_work.write_text(mutated_source(mutant), encoding="utf-8")
            if core:
                self.cache_clean = False
                for f in dependents(mutant.path):
                    pycache = self.work / f.relative_to(ROOT).parent / "__pycache__"
                    for c in pycache.glob(f"{f.stem}.*.nb[ic]"):
                        c.unlink()
        if core:
            first = FIRST.get(mutant.path.name, []) if mutant is not None else []
            chosen = [t for t in first + [t for t in TESTS if t not in first]
                      if (self.work / t).exists()]  # fmt: skip
            options = ["--noconftest"]  # none of the core's tests uses its fixtures
        else:
            chosen, options = list(tests), [] if self.conftest else ["--noconftest"]
        cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *options,
               "-m", "not browser and not slow", *chosen]  # fmt: skip
        t0 = time.perf_counter()
        try:
            p = subprocess.run(cmd, cwd=self.work, env=self.env(), capture_output=True,
                               timeout=timeout)  # fmt: skip
        except subprocess.TimeoutExpired:
            return "timeout", time.perf_counter() - t0
        took = time.perf_counter() - t0
        if mutant is None:
            if p.returncode != 0:
                sys.exit("the tests fail on the unmutated source:\n" + p.stdout.decode()[-3000:])
            for f in _caches(self.work):  # the cache of the unmutated source, kept
                dest = self.pristine / f.relative_to(self.work)
                dest.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(f, dest)
        return ("survived" if p.returncode == 0 else "killed"), took


def _build_map(
    workers: list[Worker], packages: list[str], cache: Path, files: list[str]
) -> cover.CoverMap:
    """The per-test coverage map of ``packages`` by the test ``files``, measured in the workers'
    copies (one pytest process per test file, as many at once as workers), or taken from
    ``cache``."""
    shared = cover.shared_digest(SNAPSHOT)
    free: queue.Queue[Worker] = queue.Queue()
    for w in workers:
        free.put(w)
    done: list[dict[str, object]] = []

    def one(test_file: str) -> dict[str, object]:
        worker = free.get()
        try:
            worker._reset(keep_cache=True)
            t0 = time.perf_counter()
            part = cover.measure(worker.work, test_file, packages, cache, shared, 3600)
        finally:
            free.put(worker)
        done.append(part)
        took = time.perf_counter() - t0
        note = f"  ({part['note'].splitlines()[-1][:80]})" if part["note"] else ""
        print(f"[map {len(done):2d}/{len(files)}] {test_file}: {len(part['tests'])} tests, "
              f"{took:.0f} s{note}", flush=True)  # fmt: skip
        return part

    with ThreadPoolExecutor(max_workers=len(workers)) as pool:
        parts = list(pool.map(one, files))
    return cover.CoverMap(parts)


def _choose(
    m: Mutant, cmap: cover.CoverMap, budget: float, files: list[str]
) -> tuple[list[str], str]:
    """The tests (node ids) a mutant outside the core runs against, and how they were chosen."""
    rel = m.path.relative_to(ROOT).as_posix()
    found = cover.tests_for(cmap, rel, _source(m.path), m.line)
    how = "run the line"
    if not found:  # run only in a child process (a CLI command, a cohort's worker), or by none
        importing = cover.importing_files(SNAPSHOT, rel, files)
        found = {t for t in cmap.tests_in(importing) if cmap.ok.get(t, False)}
        budget, how = 3 * budget, "import the module"
    return cover.ordered(cmap, found, budget), how


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--package", nargs="+", choices=PACKAGES, default=["core"],
                    help="the packages to mutate (the core by default)")  # fmt: skip
    ap.add_argument("--sample", type=int, default=200, help="mutants to run (0: all)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sample")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="mutants at once")
    ap.add_argument("--only", nargs="*", default=[], help="run these (path:index) instead")
    ap.add_argument("--list", action="store_true", help="list the sample and stop")
    ap.add_argument("--no-jit", action="store_true", help="run with NUMBA_DISABLE_JIT=1")
    ap.add_argument("--log", type=Path, default=ROOT / ".mutation" / "results.jsonl",
                    help="outcomes are appended here, one JSON line per mutant")  # fmt: skip
    ap.add_argument("--fresh", action="store_true", help="run every mutant, even if logged")
    ap.add_argument("--retry-timeouts", action="store_true",
                    help="run a logged timeout again (a busy machine can cause one)")  # fmt: skip
    ap.add_argument("--budget", type=float, default=60.0,
                    help="outside the core: a mutant runs the quickest of its tests, up to this "
                         "many seconds of the map's measured time [s]")  # fmt: skip
    ap.add_argument(
        "--tests",
        nargs="+",
        default=[],
        help="outside the core: the test files to choose from (default: all)",
    )
    ap.add_argument("--map", type=Path, default=ROOT / ".mutation" / "cover",
                    help="where the per-test coverage maps are kept")  # fmt: skip
    args = ap.parse_args()
    packages = list(dict.fromkeys(args.package))
    layers = [p for p in packages if p != "core"]

    global SNAPSHOT
    snapshot = tempfile.TemporaryDirectory(prefix="rehab-mutation-source-")
    SNAPSHOT = Path(snapshot.name)
    _copy_tree(ROOT, SNAPSHOT)
    every = list(candidates(packages))
    keys = {m: m.key(args.seed) for m in every}
    if args.only:
        wanted = set(args.only)
        sample = [m for m in every if m.ident in wanted]
    elif args.sample and args.sample < len(every):
        sample = sorted(sorted(every, key=keys.__getitem__)[: args.sample],
                        key=lambda m: (str(m.path), m.index))  # fmt: skip
        random.Random(args.seed).shuffle(sample)  # the run order: not one module at a time
    else:
        sample = every
    where = ", ".join(f"rehab_dashboard/{p}" for p in packages)
    print(f"{len(every)} candidate mutants in {where}; sample of {len(sample)}"
          f" (seed {args.seed})")  # fmt: skip
    if args.list:
        for m in sample:
            print(f"  {m.ident}  line {m.line}: {m.what}")
        return
    # A logged outcome stands while the mutated file is unchanged: a killed mutant for good (the
    # tests only grow), a timeout too (a hang; --retry-timeouts runs it again), a survivor only
    # while the tests are unchanged too.
    tests_sha = _tests_digest()
    logged = {} if args.fresh else _read_log(args.log)
    outcome: dict[Mutant, str] = {}
    for m in sample:
        row = logged.get(keys[m])
        if (
            row
            and row["file"] == _digest([SNAPSHOT / m.path.relative_to(ROOT)])
            and (
                row["status"] == "killed"
                or (row["status"] == "timeout" and not args.retry_timeouts)
                or (row["status"] == "survived" and row["tests"] == tests_sha)
            )
        ):
            outcome[m] = str(row["status"])
    todo = [m for m in sample if m not in outcome]
    print(f"{len(outcome)} taken from {args.log} (unchanged since logged); running {len(todo)}")
    args.log.parent.mkdir(parents=True, exist_ok=True)
    for m in sample:
        compile(mutated_source(m), str(m.path), "exec")  # every mutant is valid Python
    base_dir = tempfile.TemporaryDirectory(prefix="rehab-mutation-")
    jobs = args.jobs if todo else 0
    workers = [Worker(Path(base_dir.name), i, not args.no_jit) for i in range(jobs)]
    timeout = 0.0
    if any(_in_core(m.path) for m in todo):
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            base = max(t for _, t in pool.map(lambda w: w.run(None, 3600), workers))
        timeout = max(60.0, 4 * base)
        print(f"unmutated: the tests pass in {base:.0f} s; time limit per mutant {timeout:.0f} s")
    plan: dict[Mutant, tuple[list[str], str]] = {}
    cmap: cover.CoverMap | None = None
    shared: set[str] = set()
    if any(not _in_core(m.path) for m in todo):
        workers[0].warm(args.map.parent / "numba", workers[1:])
        files = args.tests or cover.test_files(SNAPSHOT)
        cmap = _build_map(workers, layers, args.map, files)
        for f, note in cmap.notes.items():
            print(f"  map of {f}: {note.splitlines()[-1][:100] if note else ''}")
        plan = {m: _choose(m, cmap, args.budget, files) for m in todo if not _in_core(m.path)}
        shared = cover.conftest_fixtures(SNAPSHOT)
        sizes = sorted(len(t) for t, _ in plan.values())
        print(f"outside the core: tests per mutant {sizes[0]}–{sizes[-1]} (median "
              f"{sizes[len(sizes) // 2]}); time limit 60 s + 4 × their measured time")  # fmt: skip
    free: queue.Queue[Worker] = queue.Queue()
    for w in workers:
        free.put(w)
    printing = threading.Lock()

    def one(m: Mutant) -> None:
        tests, how = plan.get(m, ([], "core"))
        if not _in_core(m.path) and not tests:
            status, took, how = "survived", 0.0, "no fast test runs it"
        else:
            limit = timeout
            if cmap is not None and not _in_core(m.path):
                limit = 60.0 + 4 * sum(cmap.seconds.get(t, 0.0) for t in tests)
            worker = free.get()
            try:
                uses = any(cmap.fixtures.get(t, set()) & shared for t in tests) if cmap else True
                status, took = worker.run(m, limit, tests, conftest=uses)
            finally:
                free.put(worker)
        outcome[m] = status
        row = {"key": keys[m], "file": _digest([SNAPSHOT / m.path.relative_to(ROOT)]),
               "tests": tests_sha, "status": status, "seconds": round(took, 1),
               "mutant": m.ident, "line": m.line, "what": m.what, "ran": len(tests),
               "chosen": how}  # fmt: skip
        with args.log.open("a", encoding="utf-8") as log:
            log.write(json.dumps(row) + "\n")
        line = _source(m.path).splitlines()[m.line - 1].strip()
        ran = "" if _in_core(m.path) else f" {len(tests):3d} tests"
        with printing:
            print(f"[{len(outcome):3d}/{len(sample)}] {status:8s} {took:5.0f} s{ran}"
                  f"  {m.ident}  line {m.line}: {m.what}   | {line}", flush=True)  # fmt: skip

    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        list(pool.map(one, todo))
    killed = sum(s != "survived" for s in outcome.values())
    survivors = sorted((m for m, s in outcome.items() if s == "survived"),
                       key=lambda m: (str(m.path), m.index))  # fmt: skip
    print(f"\nmutation score: {killed}/{len(sample)} killed = {100 * killed / len(sample):.1f} %")
    for name in packages:
        mine = [s for m, s in outcome.items() if m.path.is_relative_to(ROOT / "rehab_dashboard"
                                                                         / name)]  # fmt: skip
        if mine and len(packages) > 1:
            dead = sum(s != "survived" for s in mine)
            print(f"  {name}: {dead}/{len(mine)} killed")
    print(f"survivors ({len(survivors)}):")
    for m in survivors:
        line = _source(m.path).splitlines()[m.line - 1].strip()
        print(f"  {m.ident}  line {m.line}: {m.what}   | {line}")
    timeouts = sum(s == "timeout" for s in outcome.values())
    if timeouts:
        print(f"{timeouts} timed out (counted as killed; --retry-timeouts runs them again)")


if __name__ == "__main__":
    main()
