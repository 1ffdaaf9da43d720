"""Fuzz: every config key, session files, CSV logs, .fis files and cohort specs, through the
command line in this process (and a few cases in a subprocess). See ``tests/fuzz.py`` for the
profiles (``HYPOTHESIS_PROFILE=long`` for 10,000 cases a test) and the property."""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fuzz import (
    HOSTILE_TEXTS,
    PROFILE,
    check_outcome,
    deep,
    library_bytes,
    run_cli,
    scalars,
    toml_value,
    values,
)
from hypothesis import given
from hypothesis import strategies as st

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.library.cohort_spec import load_spec
from rehab_dashboard.library.fis import fis_text
from rehab_dashboard.library.loaders import FILE_KEYS

KEYS = sorted(Config().to_flat())
LIST_KEYS = [k for k in KEYS if isinstance(Config().get(k), list | tuple)]
"""Every key whose value is a list (the state, the terms, the rules)."""
PATH_KEYS = list(FILE_KEYS)
"""Every key whose value names a file."""
FAST = ["--set", "session.iterations=1"]
TARGET = ["--target", "constant", "--amplitude", "1"]
_ROOT: list[Path] = []


@pytest.fixture(scope="module", autouse=True)
def _one_folder() -> Iterator[None]:
    """Every file a case writes goes into one folder, removed after the module (hypothesis runs
    hundreds of cases: one folder each would stay behind in the system's temporary folder)."""
    root = Path(tempfile.mkdtemp(prefix="fuzz-"))
    _ROOT.append(root)
    yield
    _ROOT.remove(root)
    _library.cache_clear()
    shutil.rmtree(root, ignore_errors=True)


def _tmp() -> Path:
    if not _ROOT:  # a case run on its own, outside pytest's fixtures
        _ROOT.append(Path(tempfile.mkdtemp(prefix="fuzz-")))
    return Path(tempfile.mkdtemp(dir=_ROOT[-1]))


@functools.cache
def _session_text() -> str:
    from rehab_dashboard.core.simulation import run_session
    from rehab_dashboard.library.io import session_from_result

    cfg = Config().with_overrides({"session.iterations": 1})
    return session_from_result(run_session(cfg), "fuzzed", note="n").to_json()


@functools.cache
def _library() -> Path:
    path = _tmp() / "lib.sqlite3"
    code, err = run_cli(["sessions", "save", "seed", "--store", str(path), *FAST])
    assert code == 0, err
    return path


def _refusal_leaves_library(args: list[str], store: Path) -> None:
    before = library_bytes(store)
    code, err = run_cli([*args, "--store", str(store)])
    check_outcome(code, err)
    if code == 2:
        assert library_bytes(store) == before, "a refusal changed the library"


# -- every config key, in a JSON file, a TOML file and on the command line -----------------------


@PROFILE
@given(key=st.sampled_from(KEYS), value=values)
def test_any_value_of_any_key_in_a_json_config(key: str, value: Any) -> None:
    group, name = key.split(".", 1)
    path = _tmp() / "c.json"
    try:
        path.write_text(json.dumps({group: {name: value}}), encoding="utf-8")
    except (ValueError, OverflowError):  # not writable as JSON (an integer over 4,300 digits)
        return
    check_outcome(*run_cli(["simulate", "--config", str(path), "--json", *FAST]))


@PROFILE
@given(key=st.sampled_from(KEYS), value=st.one_of(scalars, st.lists(scalars, max_size=6)))
def test_any_value_of_any_key_in_a_toml_config(key: str, value: Any) -> None:
    group, name = key.split(".", 1)
    text = toml_value(value)
    if text is None:
        return
    path = _tmp() / "c.toml"
    path.write_text(f"[{group}]\n{name} = {text}\n", encoding="utf-8")
    check_outcome(*run_cli(["simulate", "--config", str(path), "--json", *FAST]))


@PROFILE
@given(
    key=st.one_of(st.sampled_from(KEYS), st.text(max_size=40), st.sampled_from(HOSTILE_TEXTS)),
    text=st.one_of(st.text(max_size=60), st.sampled_from(HOSTILE_TEXTS)),
)
def test_any_text_of_any_key_on_the_command_line(key: str, text: str) -> None:
    check_outcome(*run_cli(["simulate", "--json", *FAST, "--set", f"{key}={text}"]))


@pytest.mark.parametrize("key", LIST_KEYS)
def test_every_list_key_with_hostile_items(key: str) -> None:
    n = len(Config().get(key))
    group, name = key.split(".", 1)
    for item in HOSTILE_TEXTS:
        for first in (item, json.dumps(item)):  # as typed, and as a quoted text
            items = ", ".join([first, *["0"] * (n - 1)])
            code, err = run_cli(["simulate", "--json", *FAST, "--set", f"{key}=[{items}]"])
            check_outcome(code, err)
            assert code == 2, (key, item[:20], err[-300:])
            assert "\x1b" not in err.splitlines()[-1]
            path = _tmp() / "c.json"
            path.write_text(f'{{"{group}": {{"{name}": [{items}]}}}}', encoding="utf-8")
            code, err = run_cli(["simulate", "--config", str(path), "--json", *FAST])
            check_outcome(code, err)


@pytest.mark.parametrize("key", PATH_KEYS)
def test_every_path_key_with_hostile_paths(key: str) -> None:
    folder = _tmp()
    os.mkfifo(folder / "pipe")
    group, name = key.split(".", 1)
    for path in [*HOSTILE_TEXTS, str(folder / "pipe"), str(folder), str(folder / "missing")]:
        code, err = run_cli(["simulate", "--json", *FAST, "--set", f"{key}={path}"])
        check_outcome(code, err)
        assert code == 2, (key, path[:30], err[-300:])  # nothing there is a URDF or a .fis
        config = folder / "c.json"
        config.write_text(json.dumps({group: {name: path}}), encoding="utf-8")
        check_outcome(*run_cli(["simulate", "--config", str(config), "--json", *FAST]))


@PROFILE
@given(
    key=st.sampled_from([k for k in KEYS if not k.startswith(("fuzzy.", "session."))]),
    value=st.floats(min_value=0, max_value=1e4),
)
def test_in_range_values_run_the_model(key: str, value: float) -> None:
    # a value the ranges accept must run (no singular M(q), no NaN), or be refused: never exit 1
    check_outcome(*run_cli(["simulate", "--json", *FAST, "--set", f"{key}={value!r}"]))


def test_deep_and_huge_values_of_every_key_are_refused() -> None:
    for key in KEYS:
        group, name = key.split(".", 1)
        for raw in ("[" * 10_000 + "]" * 10_000, "9" * 5000, json.dumps(deep(40))):
            path = _tmp() / "c.json"
            path.write_text(f'{{"{group}": {{"{name}": {raw}}}}}', encoding="utf-8")
            code, err = run_cli(["simulate", "--config", str(path), "--json", *FAST])
            assert code == 2, (key, err[-300:])
            check_outcome(code, err)


# -- session files ---------------------------------------------------------------------------------


def _paths(doc: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(doc, list) and doc:
        out += _paths(doc[0], (*prefix, 0))
    return out


@functools.cache
def _session_paths() -> list[tuple[Any, ...]]:
    return [p for p in _paths(json.loads(_session_text())) if p]


@PROFILE
@given(data=st.data(), value=values)
def test_a_session_file_with_any_field_changed(data: st.DataObject, value: Any) -> None:
    doc = json.loads(_session_text())
    where = data.draw(st.sampled_from(_session_paths()))
    node = doc
    for k in where[:-1]:
        node = node[k]
    if data.draw(st.booleans()) and isinstance(node, dict):
        del node[where[-1]]
    else:
        node[where[-1]] = value
    path = _tmp() / "s.json"
    try:
        path.write_text(json.dumps(doc), encoding="utf-8")
    except (ValueError, OverflowError):
        return
    _refusal_leaves_library(["sessions", "save", "--from", str(path), "--replace"], _library())


@PROFILE
@given(cut=st.integers(0, 10**6), junk=st.binary(max_size=40))
def test_a_session_file_cut_short_or_with_junk(cut: int, junk: bytes) -> None:
    data = _session_text().encode()
    path = _tmp() / "s.json"
    path.write_bytes(data[: cut % (len(data) + 1)] + junk)
    _refusal_leaves_library(["sessions", "save", "--from", str(path)], _library())


# -- CSV logs --------------------------------------------------------------------------------------

HEADERS = ["t", "q1", "q2", "F1", "F2", "repetition", "qdot1", "qdot2", "Fkd1", "Fkd2",
           "t [ms]", "q1 [deg]", "F1 [N·cm]", "x [", "", "t"]  # fmt: skip
cells = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-3, 1000).map(str),
    st.sampled_from(["", " ", "nan", "1e400", "x", '"', "1,2", "#", "9" * 5000, "\x00"]),
    st.text(max_size=12),
)


@PROFILE
@given(
    header=st.lists(st.sampled_from(HEADERS), min_size=1, max_size=8),
    rows=st.lists(st.lists(cells, min_size=1, max_size=8), max_size=30),
    bom=st.booleans(),
)
def test_any_csv_log(header: list[str], rows: list[list[str]], bom: bool) -> None:
    text = ",".join(header) + "\n" + "\n".join(",".join(r) for r in rows) + "\n"
    path = _tmp() / "log.csv"
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode("utf-8", "surrogatepass"))
    _refusal_leaves_library(["import", str(path), "--name", "fuzz", *FAST], _library())


@PROFILE
@given(period=st.floats(0.5, 2.0), n=st.integers(2, 400), noise=st.floats(0, 1e3))
def test_well_formed_csv_logs_import_or_are_refused(period: float, n: int, noise: float) -> None:
    lines = ["t,q1,q2,F1,F2"]
    for i in range(n):
        t = i * 0.01
        lines.append(f"{t:.3f},{noise * (i % 3):.4f},{(-noise) * (i % 5):.4f},0.5,0.5")
    path = _tmp() / "log.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    args = ["import", str(path), "--period", repr(period), "--no-save", *TARGET, *FAST]
    check_outcome(*run_cli(args))


# -- .fis files ------------------------------------------------------------------------------------


@PROFILE
@given(data=st.data(), replacement=st.one_of(st.text(max_size=40), cells))
def test_a_fis_file_with_any_line_changed(data: st.DataObject, replacement: str) -> None:
    lines = fis_text(Config().fuzzy).splitlines()
    i = data.draw(st.integers(0, len(lines) - 1))
    key = lines[i].split("=", 1)[0] if "=" in lines[i] else ""
    lines[i] = data.draw(st.sampled_from([replacement, f"{key}={replacement}", ""]))
    path = _tmp() / "f.fis"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8", errors="surrogatepass")
    args = ["simulate", "--json", *FAST, "--set", f"fuzzy.fis={path}", "--set", "fuzzy.enabled=1"]
    check_outcome(*run_cli(args))


# -- cohort specs (read by the cohort command; running patients is not fuzzed) ---------------------

SPEC = """n = 2
seed = 1
controllers = ["ilic"]
[set]
session.iterations = 1
[vary]
"limb.recovery" = {dist = "uniform", low = 0.2, high = 0.8}
"limb.damping" = {choice = [0.1, 0.5]}
"""


@PROFILE
@given(data=st.data(), value=st.one_of(scalars, st.lists(scalars, max_size=4)))
def test_a_cohort_spec_with_any_value_changed(data: st.DataObject, value: Any) -> None:
    text = toml_value(value)
    if text is None:
        return
    lines = SPEC.splitlines()
    i = data.draw(st.sampled_from([0, 1, 2, 4, 6, 7]))
    key = lines[i].split("=", 1)[0].strip()
    if i in (6, 7):
        field = data.draw(st.sampled_from(["low", "high", "choice", "dist", "std", "grid"]))
        lines[i] = f"{key} = {{{field} = {text}}}"
    else:
        lines[i] = f"{key} = {text}"
    path = _tmp() / "spec.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    try:
        load_spec(path)
    except ConfigError as exc:
        message = str(exc)
        assert len(message) < 1000 and "\n" not in message, message[:300]


# -- a few cases in a subprocess, through the installed entry point --------------------------------


def test_a_few_cases_in_a_subprocess(tmp_path: Path) -> None:
    cases = [
        ("c.json", '{"controller": {"kp": ' + "9" * 5000 + "}}"),
        ("c.toml", "[exercise]\ninitial_state = " + "[" * 3000 + "]" * 3000 + "\n"),
        ("c.toml", '[controller]\nkp = "12"\n'),
    ]
    for name, text in cases:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        proc = subprocess.run(
            [sys.executable, "-m", "rehab_dashboard.cli.main", "simulate", "--config", str(path)],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert proc.returncode == 2, proc.stderr[-500:]
        check_outcome(proc.returncode, proc.stderr)
    proc = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard.cli.main", "simulate", "--config", "/dev/zero"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and "allowed" in proc.stderr
