"""The library commands: save, sessions, compare, report, import; refusals exit 2 in one line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.library.importer import write_recording_csv
from rehab_dashboard.library.io import load_session
from rehab_dashboard.library.scenarios import scenario_config


@pytest.fixture
def store(tmp_path: Path) -> str:
    return str(tmp_path / "lib.sqlite3")


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def refused(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    code, out, err = run(capsys, *args)
    assert code == 2, (args, out, err)
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def test_save_writes_a_session_file_that_simulate_reads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "monday.json"
    code, out, _ = run(
        capsys,
        "save",
        "--out",
        str(path),
        "--name",
        "Monday",
        "--note",
        "n",
        "--scenario",
        "paper-constant-force",
        "--set",
        "controller.kp=11",
    )
    assert code == 0 and "Monday" in out
    saved = load_session(path)
    assert saved.name == "Monday" and saved.note == "n"
    assert saved.config.controller.kp == 11
    assert saved.reproduces() is True
    code, out, _ = run(capsys, "simulate", "--config", str(path), "--json")
    assert code == 0
    assert json.loads(out)["config"]["controller.kp"] == 11


def test_sessions_lifecycle(tmp_path: Path, store: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "sessions", "save", "Monday", "--note", "first", "--store", store)[0] == 0
    assert (
        run(
            capsys,
            "sessions",
            "save",
            "Tuesday",
            "--scenario",
            "paper-constant-force",
            "--store",
            store,
        )[0]
        == 0
    )
    code, out, _ = run(capsys, "sessions", "list", "--store", store)
    assert code == 0
    lines = out.strip().splitlines()
    assert "Tuesday" in lines[0] and "paper-constant-force" in lines[0]
    assert "Monday" in lines[1] and "first" in lines[1] and "F RMS 0.01" in lines[1]
    code, out, _ = run(capsys, "sessions", "list", "--json", "--store", store)
    rows = json.loads(out)
    assert [r["name"] for r in rows] == ["Tuesday", "Monday"]
    assert rows[1]["summary"]["ilic"]["k"] == 8
    code, out, _ = run(capsys, "sessions", "show", "Monday", "--store", store)
    assert code == 0 and "reproduced bit for bit: yes" in out and "ILIC" in out
    code, out, _ = run(capsys, "sessions", "show", "1", "--json", "--store", store)
    assert json.loads(out)["reproduces"] is True
    target = tmp_path / "out.json"
    assert run(capsys, "sessions", "load", "Monday", "--out", str(target), "--store", store)[0] == 0
    assert load_session(target).name == "Monday"
    code, out, _ = run(capsys, "sessions", "load", "Monday", "--store", store)
    assert json.loads(out)["name"] == "Monday"
    csv_dir = tmp_path / "csv"
    assert run(capsys, "sessions", "load", "2", "--csv", str(csv_dir), "--store", store)[0] == 0
    assert (csv_dir / "metrics_ilic.csv").read_text(encoding="utf-8").startswith("k [1],")
    assert run(capsys, "sessions", "rename", "Tuesday", "Wednesday", "--store", store)[0] == 0
    assert run(capsys, "sessions", "note", "Wednesday", "moved", "--store", store)[0] == 0
    code, out, _ = run(capsys, "sessions", "list", "wed", "--store", store)
    assert "Wednesday" in out and "moved" in out and "Monday" not in out
    assert run(capsys, "sessions", "delete", "Wednesday", "--store", store)[0] == 0
    code, out, _ = run(capsys, "sessions", "list", "--json", "--store", store)
    assert [r["name"] for r in json.loads(out)] == ["Monday"]
    # a session file goes into the library with its name and note
    assert (
        run(capsys, "sessions", "save", "--from", str(target), "--store", store, "--replace")[0]
        == 0
    )
    assert "first" in run(capsys, "sessions", "list", "--store", store)[1]


def test_sessions_refusals(tmp_path: Path, store: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "sessions", "save", "Monday", "--store", store)[0] == 0
    assert "already saved" in refused(capsys, "sessions", "save", "monday", "--store", store)
    assert "no saved session named 'Sunday'" in refused(
        capsys, "sessions", "show", "Sunday", "--store", store
    )
    assert "id 42" in refused(capsys, "sessions", "delete", "42", "--store", store)
    assert "not both" in refused(
        capsys,
        "sessions",
        "save",
        "x",
        "--from",
        "a.json",
        "--scenario",
        "paper-constant-force",
        "--store",
        store,
    )
    junk = tmp_path / "junk.sqlite3"
    junk.write_bytes(b"not a database at all" * 50)
    assert "--store" in refused(capsys, "sessions", "list", "--store", str(junk))
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema_version": 99, "software_version": "9"}', encoding="utf-8")
    assert "newer" in refused(capsys, "sessions", "show", str(bad), "--store", store)
    assert "newer" in refused(capsys, "report", "--session", str(bad), "--out", "x.html")


def test_compare(tmp_path: Path, store: str, capsys: pytest.CaptureFixture[str]) -> None:
    run(capsys, "sessions", "save", "last week", "--store", store)
    run(capsys, "sessions", "save", "today", "--set", "controller.kp=14", "--store", store)
    code, out, _ = run(capsys, "compare", "last week", "today", "--store", store)
    assert code == 0
    assert "controller.kp" in out and "10" in out and "14" in out
    assert "ilic: per iteration" in out and "impedance: per iteration" in out
    html = tmp_path / "cmp.html"
    code, out, _ = run(
        capsys,
        "compare",
        "1",
        "scenario:paper-constant-force",
        "--iteration",
        "3",
        "--json",
        "--out",
        str(html),
        "--store",
        store,
    )
    doc = json.loads(out)
    assert doc["iteration"] == 3
    assert {c["key"] for c in doc["config_changes"]} >= {"exercise.target", "controller.kp"}
    assert len(doc["runs"][0]["curves"]["force_rms"]["a"]) == 8
    assert html.stat().st_size > 3_000_000
    assert "must be 1 or more" in refused(
        capsys, "compare", "1", "2", "--iteration", "0", "--store", store
    )


def test_report(tmp_path: Path, store: str, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.html"
    assert run(capsys, "report", "--scenario", "paper-constant-force", "--out", str(out))[0] == 0
    assert "<h1>paper-constant-force</h1>" in out.read_text(encoding="utf-8")
    run(capsys, "sessions", "save", "Monday", "--store", store)
    assert run(capsys, "report", "--session", "Monday", "--out", str(out), "--store", store)[0] == 0
    assert "<h1>Monday</h1>" in out.read_text(encoding="utf-8")
    assert "not both" in refused(
        capsys,
        "report",
        "--session",
        "Monday",
        "--scenario",
        "paper-constant-force",
        "--out",
        str(out),
        "--store",
        store,
    )
    assert "cannot write" in refused(capsys, "report", "--out", str(tmp_path / "no" / "r.html"))


def test_import(tmp_path: Path, store: str, capsys: pytest.CaptureFixture[str]) -> None:
    result = run_session(scenario_config("recovering-patient"))
    log = write_recording_csv(result.ilic, tmp_path / "clinic.csv")
    report = tmp_path / "clinic.html"
    code, out, _ = run(
        capsys,
        "import",
        str(log),
        "--name",
        "clinic 1",
        "--note",
        "real robot",
        "--report",
        str(report),
        "--store",
        store,
    )
    assert code == 0
    assert "12 repetitions" in out and "recommended target" in out
    assert report.stat().st_size > 3_000_000
    code, out, _ = run(capsys, "sessions", "list", "--json", "--store", store)
    (row,) = json.loads(out)
    assert row["kind"] == "recording" and row["note"] == "real robot"
    assert row["summary"]["recorded"]["ttr"] == result.ilic.metrics[-1].ttr
    code, out, _ = run(capsys, "sessions", "show", "clinic 1", "--store", store)
    assert code == 0
    assert "recorded from clinic.csv" in out and "reproduced bit for bit: yes" in out
    code, out, _ = run(
        capsys, "compare", "clinic 1", "scenario:recovering-patient", "--store", store
    )
    assert code == 0 and "recorded vs ilic" in out
    code, out, _ = run(capsys, "import", str(log), "--json", "--no-save", "--store", store)
    doc = json.loads(out)
    assert [r["mean_force"] for r in doc["repetitions"]] == list(result.ilic.metric("mean_force"))
    assert "already saved" in refused(
        capsys, "import", str(log), "--name", "clinic 1", "--store", store
    )
    bad = tmp_path / "bad.csv"
    bad.write_text("t,q1,q2,F1\n0,0,0,0\n", encoding="utf-8")
    msg = refused(capsys, "import", str(bad), "--store", store)
    assert "line 1" in msg and "missing column F2" in msg
    assert "--angle-unit" in refused(capsys, "import", str(log), "--angle-unit", "grad")
    assert "--max-mb" in refused(capsys, "import", str(log), "--max-mb", "0.001")


def test_library_commands_do_not_load_plotly_for_simulate() -> None:
    code = (
        "import sys; from rehab_dashboard.cli.main import build_parser; build_parser();"
        "mods = ('plotly', 'viser', 'rehab_dashboard.library.store',"
        " 'rehab_dashboard.reporting.report');"
        "sys.stderr.write(repr([m for m in mods if m in sys.modules]))"
    )
    # sqlite3 itself is not asked about: numba loads it through coverage when that is installed
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stderr.strip() == "[]", p.stderr


@pytest.mark.parametrize(
    "name",
    [
        "rehab_dashboard.library.io",
        "rehab_dashboard.library.store",
        "rehab_dashboard.library.importer",
        "rehab_dashboard.library.compare",
        "rehab_dashboard.reporting.reproduce",
        "rehab_dashboard.reporting.report",
        "rehab_dashboard.cli.library",
        "rehab_dashboard.dashboard.tabs.sessions",
    ],
)
def test_public_names_exist(name: str) -> None:
    import importlib

    mod = importlib.import_module(name)
    assert len(set(mod.__all__)) == len(mod.__all__)
    for n in mod.__all__:
        assert hasattr(mod, n), (name, n)


def test_import_without_targets_needs_one_stated_never_a_default(
    tmp_path: Path, store: str, capsys: pytest.CaptureFixture[str]
) -> None:
    result = run_session(scenario_config("paper-variable-force"))
    full = write_recording_csv(result.ilic, tmp_path / "full.csv")
    lines = full.read_text(encoding="utf-8").splitlines()
    header = lines[0].split(",")
    keep = [i for i, h in enumerate(header) if not h.startswith("Fkd")]
    bare = tmp_path / "bare.csv"
    bare.write_text(
        "\n".join(",".join(row.split(",")[i] for i in keep) for row in lines) + "\n",
        encoding="utf-8",
    )
    args = ["import", str(bare), "--no-save", "--json", "--store", store]
    msg = refused(capsys, *args)
    assert msg == (
        "rehab-dashboard: error: bare.csv: no Fkd1/Fkd2 columns, so the target it ran at is not "
        "known; state it: its profile (constant or sinusoidal) and amplitude [N·m] "
        "(--target constant|sinusoidal --amplitude A)"
    )
    assert "--amplitude A" in refused(capsys, *args, "--target", "sinusoidal")
    assert "exercise.amplitude" in refused(
        capsys, *args, "--target", "sinusoidal", "--amplitude", "-1"
    )
    for stated in (
        ["--target", "sinusoidal", "--amplitude", "1"],
        ["--set", "exercise.target=sinusoidal", "--set", "exercise.amplitude=1"],
    ):
        code, out, err = run(capsys, *args, *stated)
        assert code == 0 and err == ""
        doc = json.loads(out)
        assert doc["target"]["from_file"] is False
        assert doc["target"]["source"].startswith(
            "target stated for this log (it has no Fkd1/Fkd2 columns): sinusoidal, 1.000 N·m"
        )
        reps = doc["repetitions"]
        # the first repetition runs at the nominal target; later ones at the recommended amplitude
        assert reps[0]["force_rms"] == pytest.approx(result.ilic.metrics[0].force_rms)
        rms = [r["force_rms"] for r in reps]
        assert rms == pytest.approx(list(result.ilic.metric("force_rms")), rel=0.1)
    code, out, err = run(capsys, "import", str(full), "--no-save", "--json", "--store", store)
    assert code == 0 and err == "" and json.loads(out)["target"]["from_file"] is True
    code, _, err = run(capsys, "import", str(full), "--no-save", "--target", "constant",
                       "--amplitude", "2", "--store", store)  # fmt: skip
    assert code == 0 and "the file's Fkd1/Fkd2 columns give the target" in err
