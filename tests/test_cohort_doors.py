"""The cohort's directory doors: ``--out`` and ``--resume`` write only into a folder the command
made (or a new or empty one), never over a user's files, refuse a file, ``/dev/null`` or a
``/proc`` path before the run; a run whose parent is killed with SIGKILL leaves no worker
process and no temporary file, and ``--resume`` then gives the uninterrupted table bit for bit."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from test_cohort_run import SLOW_SPEC, _chunks, _start_cli, env, quiet, same, small_spec, wait_for

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.library.cohort_run import done_patients, run_cohort

SPEC = "examples/cohort.toml"


def refused(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    code = main(list(args))
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("resume", [False, True])
def test_an_out_that_is_not_a_folder_is_refused_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], resume: bool
) -> None:
    mine = tmp_path / "notes.txt"
    mine.write_text("mine", encoding="utf-8")
    extra = ["--resume"] if resume else []
    for out, expected in (
        (str(mine), "is a regular file; allowed: a folder"),
        ("/dev/null", "is a character device; allowed: a folder"),
        ("/proc/self/cohort", "allowed: a folder"),
    ):
        line = refused(capsys, "cohort", SPEC, "--out", out, *extra)
        assert line.startswith(f"rehab-dashboard: error: --out '{out}': "), line
        assert expected in line, line
    assert mine.read_text(encoding="utf-8") == "mine"


def test_resume_on_a_folder_the_command_did_not_make_overwrites_nothing(tmp_path: Path) -> None:
    out = tmp_path / "results"
    out.mkdir()
    mine = {"cohort.csv": "my,table\n", "cohort.parquet": "not parquet", "report.html": "<p>"}
    for name, text in mine.items():
        (out / name).write_text(text, encoding="utf-8")
    for resume in (False, True):
        with pytest.raises(ConfigError, match="is not empty and holds no cohort"):
            run_cohort(small_spec(3), out=out, workers=1, resume=resume, **quiet())
    (out / "manifest.json").write_text('{"format": "something else"}', encoding="utf-8")
    with pytest.raises(ConfigError, match=r"holds a manifest\.json that is not a cohort.s"):
        run_cohort(small_spec(3), out=out, workers=1, resume=True, **quiet())
    assert {p.name for p in out.iterdir()} == {*mine, "manifest.json"}
    for name, text in mine.items():
        assert (out / name).read_text(encoding="utf-8") == text


def test_a_new_or_empty_folder_is_started_in_and_continued(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    first = run_cohort(small_spec(3), out=empty, workers=1, **quiet())
    again = run_cohort(small_spec(3), out=empty, workers=1, resume=True, **quiet())
    same(first, again)
    fresh = run_cohort(small_spec(3), out=tmp_path / "new" / "dir", workers=1, resume=True,
                       **quiet())  # fmt: skip
    same(first, fresh)


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry))
    return out


def _descendants(pid: int) -> list[int]:
    """Its children, theirs, and so on (a fork server's workers are its grandchildren)."""
    out, todo = [], [pid]
    while todo:
        kids = _children(todo.pop())
        out += kids
        todo += kids
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("scheduler", ["local", "dask"])
def test_killing_the_parent_leaves_no_worker_and_no_temporary_file(
    tmp_path: Path, scheduler: str
) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(SLOW_SPEC.format(n=40), encoding="utf-8")
    out = tmp_path / "run"
    proc = _start_cli(spec, out, "--workers", "2", "--scheduler", scheduler)
    wait_for(lambda: _chunks(out) >= 3 or proc.poll() is not None)
    workers = _descendants(proc.pid)
    assert len(workers) >= 2, workers  # the worker processes (and the pool's helpers)
    os.kill(proc.pid, signal.SIGKILL)  # the parent only, as `kill -9 PID` does
    try:
        proc.wait(timeout=30)
        deadline = time.monotonic() + 10
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [w for w in workers if _alive(w)]
    finally:
        for w in workers:  # never leave them to the next test
            if _alive(w):
                os.kill(w, signal.SIGKILL)
        for pipe in (proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()
    assert not left, f"worker processes outlived their parent: {left}"
    temporary = [p.name for p in out.rglob("*") if p.name.startswith(".") or "tmp" in p.name]
    assert temporary == [], temporary
    done_before = done_patients(out)
    assert 3 <= len(done_before) < 40
    resumed = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", "cohort", str(spec), "--out", str(out),
         "--resume", "--workers", "2", "--quiet"],
        capture_output=True, text=True, env=env(), timeout=600,
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    same(run_cohort(spec, workers=2, **quiet()), pd.read_parquet(out / "cohort.parquet"))
