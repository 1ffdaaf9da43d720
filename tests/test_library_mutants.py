"""What a person reads from the library's readers, store and cohort runs, checked against the
README, the file's own content or a second computation: the size refusals of a session file, a
.fis and a CSV log (their MB from the README), a TOML error's key on its first and last line, a
recording's digest and traces, a cohort's progress line and its directory kept on --resume.
"""

from __future__ import annotations

import io
import math
import re
import time
from pathlib import Path

import numpy as np
import pytest
from test_cohort import spec_of
from test_tune import SPEC as TUNE_SPEC

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.library import csv_format, fis, session, strict_read
from rehab_dashboard.library.cohort_dir import MANIFEST, prepare_dir
from rehab_dashboard.library.cohort_progress import Progress
from rehab_dashboard.library.cohort_run import run_cohort
from rehab_dashboard.library.csv_read import read_recording
from rehab_dashboard.library.evaluation import evaluate_recording
from rehab_dashboard.library.importer import parse_recording
from rehab_dashboard.library.session_read import session_from_bytes
from rehab_dashboard.library.summary import results_digest
from rehab_dashboard.library.tune import TuneInterrupted, apply_params, run_tune, start_params
from rehab_dashboard.library.tune_spec import parse_tune_spec

ROOT = Path(__file__).resolve().parents[1]
MB = 2**20


def readme_limits_mb() -> dict[str, int]:
    """The file limits the README states, in MB: ``small`` (a config, a URDF, a .fis, a cohort
    spec), ``csv`` and ``session``."""
    text = " ".join(ROOT.joinpath("README.md").read_text(encoding="utf-8").split())
    m = re.search(
        r"\((\d+) MB for a config, a URDF, a \.fis or a cohort spec, (\d+) MB for a CSV log by "
        r"default, (\d+) MB for a session file\)",
        text,
    )
    assert m, "the README's sentence on file limits"
    return dict(zip(("small", "csv", "session"), map(int, m.groups()), strict=True))


# -- size refusals -------------------------------------------------------------------------------
def test_a_session_file_of_the_readmes_limit_is_read_and_one_byte_more_refused() -> None:
    """An upload or a library row (bytes, not a file): a real session file padded with JSON
    whitespace to exactly the README's limit is read, one byte more is refused naming it."""
    from rehab_dashboard.library.io import session_from_result

    limit_mb = readme_limits_mb()["session"]
    result = run_session(Config().with_overrides({"session.iterations": 1}), ("ilic",))
    text = session_from_result(result, "Monday").to_json().encode("utf-8")
    data = text + b" " * (limit_mb * MB - len(text))
    assert session_from_bytes(data, source="upload.json").name == "Monday"
    with pytest.raises(session.SessionFileError) as err:
        session_from_bytes(data + b" ", source="upload.json")
    assert str(err.value) == f"upload.json: over the limit; allowed: at most {limit_mb} MB"


def test_a_fis_text_just_over_the_limit_is_refused_with_both_sizes_in_mb() -> None:
    limit_mb = readme_limits_mb()["small"]
    data = b" " * (limit_mb * MB + 1)
    with pytest.raises(fis.FisError) as err:
        fis.fis_system(data, source="big.fis")
    size = f"{(limit_mb * MB + 1) / MB:.1f}"
    assert f"big.fis: {size} MB; allowed: at most {limit_mb} MB" in str(err.value)
    # one byte less is read (and refused for what it is, not for its size)
    with pytest.raises(fis.FisError) as under:
        fis.fis_system(data[:-1], source="big.fis")
    assert " MB" not in str(under.value)


def test_a_csv_log_just_over_the_limit_is_refused_with_both_sizes_in_mb(tmp_path) -> None:
    limit_mb = readme_limits_mb()["csv"]
    assert csv_format.ImportOptions().max_bytes == limit_mb * MB
    big = tmp_path / "log.csv"
    with big.open("wb") as fh:  # sparse: nothing written
        fh.truncate(limit_mb * MB + 1)
    with pytest.raises(csv_format.CSVImportError) as err:
        read_recording(big)
    size = f"{(limit_mb * MB + 1) / MB:.1f}"
    assert f"the file is {size} MB; the limit is {limit_mb} MB (--max-mb)" in str(err.value)


# -- a TOML error names the key of its line --------------------------------------------------------
@pytest.mark.parametrize(
    "text", ["speed = \n", "a = 1\nb = 2\na = 3\n"], ids=["first line", "last line"]
)
def test_a_toml_error_on_the_first_or_last_line_names_that_lines_key(text: str) -> None:
    with pytest.raises(ConfigError) as err:
        strict_read.parse_toml(text, "config.toml")
    msg = str(err.value)
    m = re.search(r"at line (\d+)", msg)
    assert m, msg
    line = text.splitlines()[int(m.group(1)) - 1]
    assert f"key '{line.split('=')[0].strip()}'" in msg


# -- a recording's evaluation ----------------------------------------------------------------------
def _log(shift: float = 0.0) -> bytes:
    t = np.arange(300) * 1e-3
    rows = ["t,q1,q2,F1,F2,Fkd1,Fkd2"] + [
        f"{x!r},{0.1 * x!r},1,{0.4 + shift * (i == 7)!r},0.4,0.5,0.5"
        for i, x in enumerate(t.tolist())
    ]
    return ("\n".join(rows) + "\n").encode()


def test_a_recordings_digest_is_taken_over_its_nan_measures() -> None:
    """A log has no torque: its evaluation's E_k and |τ| are NaN, and its digest (kept in the
    session file) is still taken, the same for the same log and another for another sample."""
    result = evaluate_recording(parse_recording(_log()), Config())
    metrics = result.runs["recorded"].iterations[0].metrics
    assert math.isnan(metrics.energy) and math.isnan(metrics.peak_torque)
    digest = results_digest(result)
    assert re.fullmatch(r"[0-9a-f]{64}", digest)
    assert results_digest(evaluate_recording(parse_recording(_log()), Config())) == digest
    assert results_digest(evaluate_recording(parse_recording(_log(0.1)), Config())) != digest


def test_a_recordings_traces_have_the_columns_of_a_simulations() -> None:
    """Every signal of a recording's trace is per joint as in a simulation (its exported columns
    are the same names), the unknown ones NaN."""
    rec = evaluate_recording(parse_recording(_log()), Config())
    tr = rec.runs["recorded"].iterations[0].trace
    sim = run_session(Config().with_overrides({"session.iterations": 1}), ("ilic",))
    assert list(tr.columns()) == list(sim.runs["ilic"].iterations[0].trace.columns())
    assert np.isnan(tr.saturated).all()


# -- a cohort's progress and directory -------------------------------------------------------------
def test_the_progress_line_gives_the_time_left_from_the_rate() -> None:
    p = Progress(1000, 0, bar=False, stream=io.StringIO())
    time.sleep(0.2)
    p.update(1)
    text = p.line()
    m = re.fullmatch(r"cohort: 0 % \(1/1000 patients\), ([\d.]+) patients/s, (\d+) s left", text)
    assert m, text
    rate, left = float(m.group(1)), int(m.group(2))
    assert 0 < rate < 10 and left == pytest.approx(999 / rate, rel=0.05, abs=1)


def test_resuming_a_cohort_keeps_its_files_and_drops_only_stale_temporaries(tmp_path) -> None:
    spec = spec_of(n=4)
    out = tmp_path / "run"
    prepare_dir(out, spec, None, resume=False)
    kept = sorted(p.relative_to(out) for p in out.rglob("*"))
    assert Path(MANIFEST) in kept and Path("chunks") in kept
    chunk = out / "chunks" / "00000-00002.parquet"  # a finished chunk (any name but a temporary)
    chunk.write_bytes(b"not read here")
    stale = [out / ".manifest.json.x1.tmp", out / "chunks" / ".00002-00004.parquet.y2.tmp"]
    for p in stale:
        p.write_bytes(b"left by a killed run")
    prepare_dir(out, spec, None, resume=True)
    assert not any(p.exists() for p in stale)
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == sorted(
        [*kept, chunk.relative_to(out)]
    )
    with pytest.raises(ConfigError, match="already holds a cohort"):
        prepare_dir(out, spec, None, resume=False)


class Plain:
    """A stream with no ``isatty`` (a logger's writer, a socket's file)."""

    def __init__(self) -> None:
        self.parts: list[str] = []

    def write(self, s: str) -> int:
        self.parts.append(s)
        return len(s)

    def flush(self) -> None:
        pass


def test_a_stream_that_cannot_say_it_is_a_terminal_gets_lines_not_a_bar() -> None:
    stream = Plain()
    run_cohort(spec_of(n=2), workers=1, local_mode="threads", stream=stream)
    text = "".join(stream.parts)
    assert "\r" not in text
    assert text.splitlines()[-1].startswith("cohort: 100 % (2/2 patients)")


def test_the_fork_servers_warm_up_module_imports_and_runs_a_valid_session() -> None:
    """A cohort run from a program with threads (a dashboard, a notebook) starts its workers
    from a fork server that first imports this module by name: its one-iteration warm-up
    session must be a config the model accepts, or every worker fails to start."""
    import importlib
    import sys

    sys.modules.pop("rehab_dashboard.library._cohort_worker", None)
    importlib.import_module("rehab_dashboard.library._cohort_worker")


# -- a tuning ------------------------------------------------------------------------------------
def test_a_tunings_rule_parameters_are_named_by_the_output_terms_they_conclude() -> None:
    spec = parse_tune_spec({**TUNE_SPEC, "search": ["rules"]})
    s = spec.system
    names = [t.name for t in s.output.terms]
    assert len(set(names)) == len(names)  # unique names: a person reads them in the trials
    params = start_params(spec)
    assert list(params.values()) == [names[abs(r.consequent) - 1] for r in s.rules if r.consequent]
    assert apply_params(s, params) == s


class _CtrlC(io.StringIO):
    """Progress output where the first line is met by a Ctrl-C."""

    def write(self, s: str) -> int:
        raise KeyboardInterrupt


def test_ctrl_c_after_a_trial_says_how_many_trials_the_journal_keeps(tmp_path) -> None:
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    spec = parse_tune_spec({**TUNE_SPEC, "search": ["rules"], "trials": 3})
    with pytest.raises(TuneInterrupted) as err:
        run_tune(spec, tmp_path / "t", workers=1, quiet=True, stream=_CtrlC())
    storage = JournalStorage(JournalFileBackend(str(tmp_path / "t" / "study.journal")))
    trials = optuna.load_study(study_name="tune", storage=storage).trials
    kept = sum(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert kept >= 1
    assert str(err.value).startswith(f"stopped: {kept} of 3 trials done and kept in")


# -- the library file ----------------------------------------------------------------------------
def test_a_library_row_read_back_from_its_sqlite_file_cannot_be_changed(tmp_path) -> None:
    """The row a tab shows is the file's: reading it again gives the same, and the one in hand
    cannot be edited in place (a change goes through the store)."""
    import dataclasses

    from rehab_dashboard.library.io import session_from_result
    from rehab_dashboard.library.store import SessionStore

    result = run_session(Config().with_overrides({"session.iterations": 1}), ("ilic",))
    path = tmp_path / "lib.sqlite3"
    row = SessionStore(path).save(session_from_result(result, "Monday"))
    again = SessionStore(path).entry("Monday")
    assert again == row and again.name == "Monday"
    with pytest.raises(dataclasses.FrozenInstanceError):
        again.name = "Tuesday"  # type: ignore[misc]
    assert SessionStore(path).entry(row.id).name == "Monday"


# -- a URDF's ignored joint dynamics ---------------------------------------------------------------
def test_a_joint_with_damping_only_or_friction_only_is_said_to_be_ignored(caplog) -> None:
    import logging

    from test_urdf import arm_urdf

    from rehab_dashboard.library import urdf

    text = (
        arm_urdf()
        .replace('<parent link="base"/>', '<parent link="base"/><dynamics damping="0.3"/>', 1)
        .replace('<parent link="upper"/>', '<parent link="upper"/><dynamics friction="0.2"/>', 1)
    )
    with caplog.at_level(logging.WARNING, logger=urdf.__name__):
        urdf.urdf_values(text.encode(), source="arm.urdf")
    said = caplog.text
    assert "joint 'shoulder': damping 0.3 N·m·s/rad and friction 0 N·m are not in the model" in said
    assert "joint 'elbow': damping 0 N·m·s/rad and friction 0.2 N·m are not in the model" in said
