"""Hostile input reaches a refusal (exit 2, one line naming the key, the value and the allowed
range), never an internal error; values at the edge of every range run the model."""

from __future__ import annotations

import json
import math

import pytest

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.library.scenarios import load_config
from rehab_dashboard.library.session import SessionFileError
from rehab_dashboard.library.session_read import session_from_bytes

BIG = "9" * 401
HUGE = "9" * 5000
DEEP = "[" * 10_000 + "]" * 10_000


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def refused(capsys, *args: str) -> str:
    code, _, err = run(capsys, *args)
    assert code == 2, err
    line = err.strip().splitlines()[-1]
    assert "allowed" in line, line
    assert "Traceback" not in err and "internal error" not in err
    assert len(line) < 400, line
    return line


CONFIGS = [
    ("big-state.toml", f"[exercise]\ninitial_state = [{BIG}, 0, 0, 0]\n", "initial_state"),
    ("huge-state.toml", f"[exercise]\ninitial_state = [{HUGE}, 0, 0, 0]\n", "initial_state"),
    ("deep-state.toml", f"[exercise]\ninitial_state = {DEEP}\n", "nested too deep"),
    ("big-kp.toml", f"[controller]\nkp = {BIG}\n", "controller.kp"),
    ("huge-kp.toml", f"[controller]\nkp = {HUGE}\n", "kp"),
    ("big-state.json", f'{{"exercise": {{"initial_state": [{BIG}, 0, 0, 0]}}}}', "initial_state"),
    ("huge-kp.json", f'{{"controller": {{"kp": {HUGE}}}}}', "controller.kp"),
    ("huge-seed.json", f'{{"session": {{"seed": {HUGE}}}}}', "session.seed"),
    ("big-seed.json", f'{{"session": {{"seed": {BIG}}}}}', "session.seed"),
    ("deep-state.json", f'{{"exercise": {{"initial_state": {DEEP}}}}}', "nested too deep"),
    ("string-kp.toml", '[controller]\nkp = "12"\n', "controller.kp: '12' is not a number"),
    ("string-kp.json", '{"controller": {"kp": "12"}}', "controller.kp: '12' is not a number"),
    ("string-on.toml", '[fuzzy]\nenabled = "true"\n', "fuzzy.enabled"),
    ("dup.json", '{"controller": {"kp": 1, "kp": 2}}', "'kp' appears twice"),
    ("dup.toml", "[controller]\nkp = 1\nkp = 2\n", "key 'kp'"),
    ("unknown.toml", "[controller]\nkpp = 1\n", "controller.kpp: unknown key"),
    ("unknown.json", '{"controler": {"kp": 1}}', "controler: unknown section"),
    ("nan.json", '{"controller": {"kp": NaN}}', "NaN"),
]


@pytest.mark.parametrize(("name", "text", "word"), CONFIGS, ids=[c[0] for c in CONFIGS])
def test_hostile_config_files_are_refused_naming_the_key(capsys, tmp_path, name, text, word):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    line = refused(capsys, "simulate", "--config", str(path), "--json")
    assert word in line, line


def test_a_session_file_with_a_huge_number_is_refused_naming_the_field(tmp_path):
    base = {
        "format": "rehab-dashboard-session",
        "schema_version": 1,
        "software_version": "0",
        "kind": "simulation",
        "name": "s",
        "note": "",
        "created": "2025-01-01T00:00:00+00:00",
        "config": {"controller": {"kp": 1}},
        "summary": {},
    }
    text = json.dumps(base)
    for bad, word in (
        (text.replace('"kp": 1', f'"kp": {HUGE}'), "controller.kp"),
        (text.replace('"kp": 1', f'"kp": {BIG}'), "controller.kp"),
        (text.replace('"kp": 1', '"kp": "1"'), "controller.kp"),
        (text.replace('"kp": 1', f'"kp": {DEEP}'), "nested too deep"),
        (text.replace('"summary": {}', f'"summary": {{"ilic": {{"force_rms": {HUGE}}}}}'),
         "force_rms"),
        (text.replace('"name": "s"', '"name": "s", "name": "t"'), "'name' appears twice"),
        (text.replace('"note": ""', '"note": "", "extra": 1'), "unknown field 'extra'"),
    ):  # fmt: skip
        with pytest.raises(SessionFileError) as exc:
            session_from_bytes(bad.encode())
        message = str(exc.value)
        assert word in message and "allowed" in message and len(message) < 400, message
    # the same file, with a byte-order mark, reads
    assert session_from_bytes(b"\xef\xbb\xbf" + text.encode()).config.controller.kp == 1


def test_a_byte_order_mark_is_read_in_toml_and_json_configs(tmp_path):
    for name, text in (
        ("a.toml", "[controller]\nkp = 12\n"),
        ("a.json", '{"controller": {"kp": 12}}'),
    ):
        path = tmp_path / name
        path.write_bytes(b"\xef\xbb\xbf" + text.encode())
        assert load_config(path).controller.kp == 12


def test_an_endless_config_is_refused_without_reading_it(capsys, tmp_path):
    line = refused(capsys, "simulate", "--config", "/dev/zero")
    assert "'/dev/zero': is a character device; allowed: a regular file" in line, line
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (2 * 2**20))
    line = refused(capsys, "simulate", "--config", str(big))
    assert "larger than the limit; allowed: at most 1 MB" in line, line


def test_a_refusal_echoes_at_most_80_characters_of_the_value():
    for value in ("x" * 100_000, [1.0] * 100_000, 10**5000):
        with pytest.raises(ConfigError) as exc:
            Config().with_overrides({"controller.kp": value})
        assert len(str(exc.value)) < 200, str(exc.value)[:300]
    with pytest.raises(ConfigError) as exc:
        Config().with_overrides({"controller.kp": "1" * 100_000})
    assert "allowed" in str(exc.value) and len(str(exc.value)) < 200


def test_a_long_csv_cell_is_refused_naming_the_line(capsys, tmp_path):
    path = tmp_path / "log.csv"
    path.write_text("t,q1,q2,F1,F2\n0,0,0,0,0\n" + "1" * 140_000 + ",0,0,0,0\n", encoding="utf-8")
    line = refused(capsys, "import", str(path), "--no-save")
    assert "line 3" in line and "131072" in line


@pytest.mark.parametrize("value", ["nan", "inf", "-1", "0", "1e400", "x"])
def test_import_max_mb_must_be_a_finite_positive_size(capsys, tmp_path, value):
    path = tmp_path / "log.csv"
    path.write_text("t,q1,q2,F1,F2\n0,0,0,0,0\n", encoding="utf-8")
    with pytest.raises(SystemExit) as exc:
        main(["import", str(path), "--no-save", "--max-mb", value])
    assert exc.value.code == 2
    assert "--max-mb" in capsys.readouterr().err


# -- values the model cannot run are outside the ranges; values at the floors run ---------------


@pytest.mark.parametrize(
    ("key", "value", "word"),
    [
        ("robot.I2", "0", "[1e-06, 100]"),
        ("robot.I1", "0", "[1e-06, 100]"),
        ("sensing.filter_tau", "1e-300", "[0.0001, 1]"),
        ("robot.m1", "5e-324", "robot.m1"),
        ("robot.lc2", "5e-324", "too small"),
        ("controller.kd", "5e-324", "controller.kd"),
        ("exercise.amplitude", "1e-300", "exercise.amplitude"),
    ],
)
def test_values_the_model_cannot_run_are_refused(capsys, key, value, word):
    line = refused(capsys, "simulate", "--json", "--set", f"{key}={value}")
    assert key in line and word in line, line


def test_a_singular_mass_matrix_cannot_be_configured_and_the_floor_runs(capsys):
    # I2 = lc2 = 0 made M(q) singular (a ZeroDivisionError in the model); at the floor it runs.
    code, out, err = run(
        capsys, "simulate", "--json", "--set", "session.iterations=2", "--set", "robot.lc2=0",
        "--set", "robot.I2=1e-6", "--set", "robot.lc1=0", "--set", "robot.I1=1e-6",
    )  # fmt: skip
    assert code == 0, err
    json.loads(out)


def test_the_least_filter_time_constant_runs_finite(capsys):
    # filter_tau = 1e-300 gave NaN and --json exited 1; the floor (1e-4 s) runs at the longest dt.
    code, out, err = run(
        capsys, "simulate", "--json", "--set", "session.iterations=2", "--set",
        "sensing.filter_tau=1e-4", "--set", "session.dt=0.01",
    )  # fmt: skip
    assert code == 0, err
    doc = json.loads(out)
    assert doc


@pytest.mark.parametrize("key", ["robot.m1", "robot.m2", "robot.l1", "robot.l2",
                                 "controller.kd", "controller.delta", "exercise.amplitude",
                                 "fuzzy.ttr_scale", "fuzzy.force_scale", "robot.torque_max",
                                 "session.torque_limit"])  # fmt: skip
def test_every_floor_runs_the_model(capsys, key):
    code, out, err = run(
        capsys, "simulate", "--json", "--set", "session.iterations=2", "--set", f"{key}=1e-6",
        "--set", "fuzzy.enabled=true",
    )  # fmt: skip
    assert code == 0, err
    assert json.loads(out)


def test_floats_nearer_zero_than_the_floor_are_refused_for_every_key():
    for key, value in Config().to_flat().items():
        if isinstance(value, float) and not isinstance(value, bool):
            with pytest.raises(ConfigError) as exc:
                Config().with_overrides({key: 5e-324})
            assert key in str(exc.value) and "allowed" in str(exc.value)
    assert math.isfinite(Config().with_overrides({"robot.lc2": 0.0}).robot.lc2)


@pytest.mark.parametrize("host", ["192.0.2.1", "nosuch.invalid", ""])
def test_serve_refuses_an_address_that_is_not_this_machines(capsys, host):
    # before the check the server hung silently on such an address
    line = refused(capsys, "serve", "--host", host, "--port", "0")
    assert "--host" in line and "this machine" in line


def test_serve_accepts_this_machines_addresses():
    from rehab_dashboard.cli.serve import check_host

    for host in ("127.0.0.1", "localhost", "0.0.0.0"):
        check_host(host)


# -- the library: notes once, documents compressed, old rows still read -------------------------


def _session(name: str, note: str = ""):
    from rehab_dashboard.core.simulation import run_session
    from rehab_dashboard.library.io import session_from_result
    from rehab_dashboard.library.scenarios import scenario_config

    cfg = scenario_config("paper-variable-force").with_overrides({"session.iterations": 2})
    return session_from_result(run_session(cfg), name, note=note)


def test_a_note_is_stored_once_and_the_document_compressed(tmp_path):
    import sqlite3

    from rehab_dashboard.library.store import SessionStore

    store = SessionStore(tmp_path / "lib.sqlite3")
    note = "Patient J. D., left arm. " * 40_000  # 1 MB
    saved = _session("a", note)
    store.save(saved)
    with sqlite3.connect(store.path) as con:
        doc, col = con.execute("SELECT document, note FROM sessions").fetchone()
    con.close()
    assert isinstance(doc, bytes) and col == note
    assert len(doc) < len(saved.to_json()) / 3  # compressed, without the note
    assert note.encode() not in doc
    loaded = store.load("a")
    assert loaded.note == note and loaded.config == saved.config
    store.set_note("a", "short")
    assert store.load("a").note == "short"
    store.rename("a", "b")
    assert store.load("b").note == "short" and store.load("b").name == "b"


def test_a_note_over_the_limit_is_refused_and_the_library_is_unchanged(tmp_path):
    from rehab_dashboard.library.session_read import MAX_NOTE
    from rehab_dashboard.library.store import SessionStore, StoreError

    store = SessionStore(tmp_path / "lib.sqlite3")
    store.save(_session("a"))
    before = store.path.read_bytes()
    with pytest.raises(StoreError, match="allowed: at most"):
        store.save(_session("b", "x" * (MAX_NOTE + 1)))
    with pytest.raises(StoreError, match="allowed: at most"):
        store.set_note("a", "x" * (MAX_NOTE + 1))
    assert store.path.read_bytes() == before and len(store) == 1


def test_a_version_1_library_reads_and_its_rows_are_rewritten_on_change(tmp_path):
    import hashlib
    import sqlite3

    from rehab_dashboard.library.store import SessionStore
    from rehab_dashboard.library.store_rows import SCHEMA

    path = tmp_path / "old.sqlite3"
    saved = _session("old", "a note")
    text = saved.to_json()
    con = sqlite3.connect(path)
    con.execute(SCHEMA)
    con.execute("PRAGMA user_version=1")
    con.execute(
        "INSERT INTO sessions (name, note, created, saved, scenario, kind, iterations,"
        " schema_version, software_version, summary, document, sha256)"
        " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
        ("old", "a note", saved.created, saved.created, saved.config.scenario, saved.kind, 2,
         1, saved.software_version, json.dumps(saved.summary), text,
         hashlib.sha256(text.encode()).hexdigest()),
    )  # fmt: skip
    con.commit()
    con.close()
    store = SessionStore(path)
    assert [r.name for r in store.list()] == ["old"]
    assert store.load("old").note == "a note" and store.load("old").config == saved.config
    store.set_note("old", "new note")
    with sqlite3.connect(path) as con:
        doc = con.execute("SELECT document FROM sessions").fetchone()[0]
    con.close()
    assert isinstance(doc, bytes)
    assert store.load("old").note == "new note"
