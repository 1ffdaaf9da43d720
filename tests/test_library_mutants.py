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
def test_an_uploaded_session_just_over_the_limit_is_refused_naming_the_readmes_mb() -> None:
    limit_mb = readme_limits_mb()["session"]
    data = bytes(limit_mb * MB + 1)  # an upload or a library row: bytes, not a file
    with pytest.raises(session.SessionFileError) as err:
        session_from_bytes(data, source="upload.json")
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
