"""CSV import of recorded repetitions: a simulated session written as a log comes back exactly."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.library.importer import (
    MIN_SAMPLES,
    RECORDED,
    CSVImportError,
    ImportOptions,
    MissingTarget,
    import_bytes,
    import_csv,
    next_target,
    parse_recording,
    read_recording,
    split_header,
    write_recording_csv,
)
from rehab_dashboard.library.io import load_session, save_session
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.store import SessionStore

SCENARIO = "recovering-patient"


@pytest.fixture(scope="module")
def simulated() -> SessionResult:
    return run_session(scenario_config(SCENARIO).with_overrides({"session.iterations": 5}))


@pytest.fixture(scope="module")
def log_file(tmp_path_factory: pytest.TempPathFactory, simulated: SessionResult) -> Path:
    return write_recording_csv(simulated.ilic, tmp_path_factory.mktemp("log") / "patient.csv")


def test_import_gives_back_the_sessions_ttr_and_mean_force(
    log_file: Path, simulated: SessionResult
) -> None:
    saved, result = import_csv(log_file, simulated.config, note="from the clinic")
    run = result.runs[RECORDED]
    assert [it.k for it in run.iterations] == [1, 2, 3, 4, 5]
    for sim, rec in zip(simulated.ilic.metrics, run.metrics, strict=True):
        assert rec.ttr == sim.ttr
        assert rec.mean_force == sim.mean_force
        assert rec.force_rms == sim.force_rms
        assert rec.epsilon == pytest.approx(sim.epsilon, abs=1e-12)
        assert rec.target_amplitude == pytest.approx(sim.target_amplitude, abs=1e-12)
        assert math.isnan(rec.energy)
    assert any(m.epsilon != 0 for m in run.metrics), "the fuzzy rules made no recommendation"
    last = simulated.ilic.metrics[-1]
    assert next_target(result) == pytest.approx(last.target_amplitude * (1 + last.epsilon))
    assert saved.kind == "recording"
    assert saved.name == "patient"
    assert saved.note == "from the clinic"
    assert saved.recording is not None and saved.recording.qdot_recorded


def test_what_a_log_cannot_know_is_unknown(
    tmp_path: Path, log_file: Path, simulated: SessionResult, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    from rehab_dashboard.cli.main import main

    saved, result = import_csv(log_file, simulated.config)
    assert result.elapsed_s is None
    for m in result.runs[RECORDED].metrics:
        assert m.spasm is None and m.learning_frozen is None and m.torque_limit_exceeded is None
        d = m.to_dict()
        for key in ("spasm", "learning_frozen", "torque_limit_exceeded", "peak_torque",
                    "torque_rms", "chatter", "saturation", "energy"):  # fmt: skip
            assert d[key] is None, key
    text = json.dumps(result.to_dict(), allow_nan=False)  # null, never NaN
    assert '"spasm": null' in text and '"torque_limit_exceeded": null' in text
    path = save_session(saved, tmp_path / "rec.json")
    assert main(["sessions", "show", str(path), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["results"][RECORDED]["iterations"][0]["learning_frozen"] is None
    assert main(["sessions", "show", str(path)]) == 0
    out = capsys.readouterr().out
    assert "spasm" in out and "—" in out and "False" not in out


def test_recording_round_trips_through_file_and_library(
    tmp_path: Path, log_file: Path, simulated: SessionResult
) -> None:
    saved, result = import_csv(log_file, simulated.config, name="clinic day 1")
    loaded = load_session(save_session(saved, tmp_path / "rec.json"))
    assert loaded.kind == "recording"
    assert loaded.reproduces() is True
    store = SessionStore(tmp_path / "lib.sqlite3")
    row = store.save(saved)
    assert row.kind == "recording"
    assert row.headline()["ttr"] == result.runs[RECORDED].metrics[-1].ttr
    again = store.load("clinic day 1").result()
    assert again.runs[RECORDED].to_dict() == result.runs[RECORDED].to_dict()


def test_without_speeds_q_is_differentiated(tmp_path: Path, simulated: SessionResult) -> None:
    full = write_recording_csv(simulated.ilic, tmp_path / "full.csv")
    lines = full.read_text(encoding="utf-8").splitlines()
    keep = [0, 1, 2, 5, 6, 9]  # t q1 q2 F1 F2 repetition
    text = "\n".join(",".join(line.split(",")[i] for i in keep) for line in lines)
    path = tmp_path / "no_speed.csv"
    path.write_text(text + "\n", encoding="utf-8")
    ex = simulated.config.exercise
    _, result = import_csv(path, simulated.config, target=(ex.target, ex.amplitude))
    for sim, rec in zip(simulated.ilic.metrics, result.runs[RECORDED].metrics, strict=True):
        assert rec.ttr == pytest.approx(sim.ttr, rel=2e-3)
        assert rec.mean_force == sim.mean_force


def test_units_from_header_and_options(tmp_path: Path) -> None:
    t = np.arange(20) * 2.0  # ms
    q1 = np.degrees(np.sin(2 * np.pi * t / 1000))
    rows = ["time [ms],q1 [deg],q2,F1 [N·mm],F2 [Nm],rep"]
    rows += [f"{a},{b},{b},{1000 * b},{b},3" for a, b in zip(t, q1, strict=True)]
    data = ("\n".join(rows) + "\n").encode()
    rec = parse_recording(data, source="u.csv", options=ImportOptions(angle_unit="deg"))
    (rep,) = rec.repetitions
    assert rep.k == 3
    assert rep.t[1] == pytest.approx(0.002)
    assert rep.q[5, 0] == pytest.approx(math.radians(q1[5]))
    assert rep.q[5, 1] == pytest.approx(math.radians(q1[5]))  # the option's unit
    assert rep.F[5, 0] == pytest.approx(q1[5])
    assert rec.units == {"t": "ms", "q1": "deg", "q2": "deg", "F1": "N·mm", "F2": "N·m"}
    assert not rec.qdot_recorded


def test_period_splits_a_continuous_log(tmp_path: Path) -> None:
    t = np.arange(3000) * 0.001
    rows = ["t,q1,q2,F1,F2"] + [f"{float(x)!r},0,1,0.5,0.5" for x in t]
    rec = parse_recording(("\n".join(rows)).encode(), options=ImportOptions(period=1.0))
    assert [r.k for r in rec.repetitions] == [1, 2, 3]
    assert [r.t.size for r in rec.repetitions] == [1000, 1000, 1000]
    assert rec.repetitions[1].t[0] == 0.0
    assert rec.repetitions[1].first_row == 1002


def test_a_log_without_fkd_needs_a_stated_target_never_the_configs() -> None:
    t = np.arange(100) * 0.01
    rows = ["t,q1,q2,F1,F2"] + [f"{float(x)!r},{math.sin(6.283 * x)},1,1,1" for x in t]
    data = "\n".join(rows).encode()
    cfg = scenario_config("paper-variable-force")  # sinusoidal 1 N·m: not what the log ran at
    with pytest.raises(MissingTarget, match=r"^upload\.csv: no Fkd1/Fkd2 columns"):
        import_bytes(data, cfg, source="upload.csv")
    saved, result = import_bytes(data, cfg, source="upload.csv", target=("constant", 2.0))
    (it,) = result.runs[RECORDED].iterations
    assert np.all(it.trace.Fkd == 2.0)
    assert (saved.config.exercise.target, saved.config.exercise.amplitude) == ("constant", 2.0)
    assert saved.name == "upload"


# -- bad files ---------------------------------------------------------------------------------
GOOD_HEADER = "t,q1,q2,F1,F2,repetition"


def _rows(n: int = 15, rep: int = 1, t0: float = 0.0, dt: float = 0.01) -> list[str]:
    return [f"{t0 + i * dt!r},0.1,1.0,0.5,0.5,{rep}" for i in range(n)]


def _refused(lines: list[str], *, options: ImportOptions | None = None) -> str:
    data = ("\n".join(lines) + "\n").encode()
    with pytest.raises(CSVImportError) as info:
        parse_recording(data, source="log.csv", options=options)
    assert isinstance(info.value, ConfigError)
    msg = str(info.value)
    assert msg.startswith("log.csv: ")
    assert "\n" not in msg
    return msg


def test_good_file_passes() -> None:
    rec = parse_recording(("\n".join([GOOD_HEADER, *_rows()])).encode())
    assert len(rec.repetitions) == 1


def test_refuses_missing_columns() -> None:
    msg = _refused(["t,q1,F1,F2", "0,0,0,0"])
    assert "line 1" in msg
    assert "missing column q2" in msg
    msg = _refused(["time,angle", "0,0"])
    assert "missing columns q1, q2, F1, F2" in msg


def test_refuses_half_a_pair() -> None:
    msg = _refused(["t,q1,q2,F1,F2,qdot1", "0,0,0,0,0,0"])
    assert "column qdot2 is missing" in msg


def test_refuses_duplicate_columns() -> None:
    assert "both give q1" in _refused(["t,q1,Q1,q2,F1,F2", "0,0,0,0,0,0"])


def test_refuses_unknown_units() -> None:
    msg = _refused(["t [fortnight],q1,q2,F1,F2", "0,0,0,0,0"])
    assert "line 1, column 1 ('t [fortnight]')" in msg
    assert "allowed: s, ms" in msg
    with pytest.raises(CSVImportError, match="--angle-unit"):
        ImportOptions(angle_unit="grad")


def test_refuses_non_increasing_time() -> None:
    rows = _rows()
    rows[7] = rows[6]
    msg = _refused([GOOD_HEADER, *rows])
    assert "line 9, column t" in msg
    assert "does not increase" in msg


def test_refuses_nan_and_text() -> None:
    rows = _rows()
    rows[4] = "0.04,nan,1.0,0.5,0.5,1"
    msg = _refused([GOOD_HEADER, *rows])
    assert "line 6, column 'q1'" in msg
    assert "finite" in msg
    rows[4] = "0.04,0.1,1.0,,0.5,1"
    assert "line 6, column 'F1': empty cell" in _refused([GOOD_HEADER, *rows])
    rows[4] = "0.04,0.1,1.0,abc,0.5,1"
    assert "'abc' is not a number" in _refused([GOOD_HEADER, *rows])
    rows[4] = "0.04,0.1,1.0,0.5,0.5,1.5"
    assert "not an integer" in _refused([GOOD_HEADER, *rows])


def test_refuses_ragged_rows() -> None:
    rows = _rows()
    rows[2] = "0.02,0.1,1.0,0.5"
    assert "line 4: 4 cells, the header has 6" in _refused([GOOD_HEADER, *rows])


def test_refuses_mixed_sampling_rates() -> None:
    rows = _rows(15, 1, dt=0.01) + _rows(15, 2, dt=0.02)
    msg = _refused([GOOD_HEADER, *rows])
    assert "line 18, column t" in msg
    assert "mixed sampling rates" in msg


def test_refuses_empty_and_short_repetitions() -> None:
    msg = _refused([GOOD_HEADER, *_rows(15, 1), *_rows(15, 3)])
    assert "repetition 2 is empty" in msg
    assert "line 17" in msg
    msg = _refused([GOOD_HEADER, *_rows(15, 1), *_rows(3, 2)])
    assert f"repetition 2 has 3 samples; at least {MIN_SAMPLES}" in msg
    assert "lines 17–19" in msg
    msg = _refused([GOOD_HEADER, *_rows(15, 2), *_rows(15, 1)])
    assert "1 after 2" in msg


def test_refuses_empty_files() -> None:
    assert "empty" in _refused([])
    assert "no data rows" in _refused([GOOD_HEADER])


def test_refuses_files_over_the_size_limit(tmp_path: Path) -> None:
    path = tmp_path / "big.csv"
    path.write_text("\n".join([GOOD_HEADER, *_rows(3000)]), encoding="utf-8")
    with pytest.raises(CSVImportError, match=r"big\.csv: the file is 0\.1 MB; the limit is"):
        read_recording(path, ImportOptions(max_bytes=50_000))
    assert read_recording(path).repetitions[0].t.size == 3000


def test_refuses_not_utf8() -> None:
    with pytest.raises(CSVImportError, match="UTF-8"):
        parse_recording(b"t,q1\xff\n", source="log.csv")


# -- the header parser is linear ------------------------------------------------------------
_OLD_HEADER = re.compile(
    r"^\s*(?P<name>[^\[\(]*?)\s*(?:[\[\(]\s*(?P<unit>[^\]\)]*?)\s*[\]\)])?\s*$"
)


@given(st.text(alphabet=" \tx[]()ab°/·", max_size=12))
def test_split_header_reads_what_the_header_pattern_read(cell: str) -> None:
    """On short cells, where the pattern's backtracking is cheap, the two agree."""
    m = _OLD_HEADER.match(cell)
    expected = (m.group("name"), m.group("unit") or None) if m else None
    assert split_header(cell) == expected


def test_a_header_with_an_unclosed_bracket_and_many_spaces_imports_at_once(tmp_path) -> None:
    """``x [`` + spaces + ``y`` made the header pattern backtrack cubically (minutes at 3,000)."""
    path = tmp_path / "bad.csv"
    path.write_text("t [s], q1, q2, F1, F2, x [" + " " * 100_000 + "y\n0, 0, 0, 0, 0, 0\n")
    code = (
        "import sys, time\n"
        "from rehab_dashboard.library.importer import read_recording, CSVImportError\n"
        "t = time.perf_counter()\n"
        "try:\n"
        f"    read_recording({str(path)!r})\n"
        "except CSVImportError as e:\n"
        "    print('refused', e)\n"
        "print(time.perf_counter() - t)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr  # with the pattern, this ran for hours; the timeout fails it
