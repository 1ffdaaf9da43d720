"""Cohort runs: the same table on every scheduler, Ctrl-C and SIGKILL then --resume, a lost worker.

The cluster tests start real processes: ``dask scheduler`` and two ``dask worker`` on 127.0.0.1,
and the ``rehab-dashboard cohort`` command, which they stop with SIGINT or SIGKILL mid-run.
"""

from __future__ import annotations

import io
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from rehab_dashboard.library.cohort import CohortSpec, parse_spec
from rehab_dashboard.library.cohort_run import done_patients, run_cohort

ROOT = Path(__file__).resolve().parents[1]
DASK = Path(sys.executable).with_name("dask")


def small_spec(n: int = 10) -> CohortSpec:
    return parse_spec(
        {
            "scenario": "recovering-patient",
            "n": n,
            "seed": 11,
            "set": {"session.iterations": 2, "limb.spasm_iteration": 2},
            "vary": {
                "limb.recovery": {"dist": "uniform", "low": 0.1, "high": 0.9},
                "limb.stiffness": {"dist": "normal", "mean": 30, "std": 5, "low": 10, "high": 50},
                "controller.kp": {"grid": [8, 12]},
            },
        }
    )


SLOW_SPEC = """
scenario = "paper-variable-force"
n = {n}
seed = 4
[set]
"session.iterations" = 2
"session.substeps" = 100
[vary]
"limb.recovery" = {{ dist = "uniform", low = 0.2, high = 1.0 }}
"""
"""Patients of a few tenths of a second each (100 integrator sub-steps), so that a run can be
stopped mid-way even on a busy machine."""


def quiet(**kw):
    return {"quiet": True, "stream": io.StringIO(), **kw}


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join([str(ROOT), e.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return e


def same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal bit for bit (NaN equal to NaN)."""
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def wait_for(predicate, timeout: float = 120.0, step: float = 0.02):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f"not met within {timeout} s")
        time.sleep(step)


def test_local_tables_are_identical_for_one_and_two_workers_and_threads():
    spec = small_spec()
    one = run_cohort(spec, workers=1, **quiet())
    two = run_cohort(spec, workers=2, chunk_size=3, **quiet())
    threads = run_cohort(spec, workers=2, local_mode="threads", chunk_size=1, **quiet())
    assert len(one) == spec.patients * 2 * 2 and one["patient"].nunique() == 20
    same(one, two)
    same(one, threads)


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_table(tmp_path):
    spec = small_spec()
    local = run_cohort(spec, workers=1, **quiet())
    dask = run_cohort(spec, scheduler="dask", workers=2, chunk_size=2, out=tmp_path, **quiet())
    same(local, dask)
    same(local, pd.read_parquet(tmp_path / "cohort.parquet"))


def _worker_settings() -> tuple[str | None, bool, bool, bool]:
    import sys

    import dask

    kernel = sys.modules.get("rehab_dashboard.core.iterations")
    lanes = sys.modules.get("rehab_dashboard.core.lane_iterations")
    return (
        os.environ.get("MALLOC_TRIM_THRESHOLD_"),
        dask.config.get("distributed.worker.profile.enabled"),
        # before any task: the compiled kernels loaded, and the task's module imported
        bool(kernel and kernel.run_iterations.signatures and lanes and lanes.run_lanes.signatures),
        "rehab_dashboard.library._cohort_worker" in sys.modules,  # the fork server's preload
    )


@pytest.mark.slow
def test_a_local_dask_clusters_workers_keep_the_c_librarys_trim_and_no_profiler():
    # Dask's MALLOC_TRIM_THRESHOLD_=65536 put each patient's arrays on fresh pages (40 % more
    # CPU a patient); its sampling profiler interrupts the worker's thread every 10 ms. The
    # workers are forked from a fork server that loaded the kernel and the task's module once
    # (a spawned worker imported and loaded both anew: some 1.3 s of CPU each).
    import dask
    import distributed  # noqa: F401  (its config)

    from rehab_dashboard.library.cohort_pools import DaskPool

    method = dask.config.get("distributed.worker.multiprocessing-method")
    pool = DaskPool(None, 2)
    try:
        settings = pool.client.run(_worker_settings)
        pool.client.restart()  # the nannies start their workers again, as after a crash
        again = pool.client.run(_worker_settings)
    finally:
        pool.close(cancel=True)
    assert len(settings) == len(again) == 2
    for got in (settings, again):
        assert all(v == (None, False, True, True) for v in got.values()), got
    assert dask.config.get("distributed.worker.multiprocessing-method") == method  # restored


def _start_cli(spec: Path, out: Path, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "rehab_dashboard", "cohort", str(spec), "--out", str(out),
         "--chunk", "1", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(),
        start_new_session=True,  # its own process group, as a terminal's job
        preexec_fn=_default_sigint,
    )  # fmt: skip


def _default_sigint() -> None:
    """Ctrl-C as a terminal gives it: a SIGINT ignored in the test process (a library may set
    that) would be inherited, and Python keeps an inherited SIG_IGN instead of raising
    KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _chunks(out: Path) -> int:
    return len(done_patients(out))


@pytest.mark.slow
def test_sigkill_mid_run_then_resume_loses_and_repeats_no_patient(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SLOW_SPEC.format(n=40), encoding="utf-8")
    out = tmp_path / "run"
    proc = _start_cli(spec, out, "--workers", "1")
    wait_for(lambda: _chunks(out) >= 3 or proc.poll() is not None)
    os.killpg(proc.pid, signal.SIGKILL)  # the command and its worker processes, no clean-up
    proc.communicate(timeout=30)
    done_before = done_patients(out)
    assert 3 <= len(done_before) < 40, "the run should have been killed mid-way"
    assert not (out / "cohort.parquet").exists()
    resumed = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", "cohort", str(spec), "--out", str(out),
         "--resume", "--workers", "2", "--quiet"],
        capture_output=True, text=True, env=env(), timeout=600,
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    table = pd.read_parquet(out / "cohort.parquet")
    assert table.groupby("patient").size().tolist() == [4] * 40  # 2 controllers × 2 iterations
    assert not table.duplicated(["patient", "controller", "k"]).any()
    # the chunks kept from before the kill are still the ones used, and the whole table is the
    # one an uninterrupted run gives
    assert set(done_before) <= set(done_patients(out))
    fresh = run_cohort(spec, workers=2, **quiet())
    same(fresh, table)


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_chunks_and_says_how_to_continue(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SLOW_SPEC.format(n=40), encoding="utf-8")
    out = tmp_path / "run"
    proc = _start_cli(spec, out, "--workers", "2")
    wait_for(lambda: _chunks(out) >= 2 or proc.poll() is not None)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal sends to the job
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("rehab-dashboard: stopped: ") and last.endswith(
        "continue with --resume"
    ), err
    kept = _chunks(out)
    assert 2 <= kept < 40
    assert f"stopped: {kept} of 40 patients done" in last
    table = run_cohort(spec, out=out, resume=True, workers=2, **quiet())
    assert (
        table["patient"].tolist() == sorted(table["patient"]) and table["patient"].nunique() == 40
    )


# -- an existing Dask scheduler ------------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Cluster:
    """``dask scheduler`` and ``dask worker`` processes on 127.0.0.1."""

    def __init__(self, workers: int) -> None:
        self.port = _free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.procs: list[subprocess.Popen[bytes]] = []
        self.scheduler = self._start(
            "scheduler", "--host", "127.0.0.1", "--port", str(self.port), "--no-dashboard"
        )
        self.workers = [
            self._start(
                "worker",
                self.address,
                "--nthreads",
                "1",
                "--no-nanny",
                "--no-dashboard",
                "--host",
                "127.0.0.1",
            )
            for _ in range(workers)
        ]
        from distributed import Client

        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(workers, timeout=120)

    def _start(self, *args: str) -> subprocess.Popen[bytes]:
        proc = subprocess.Popen(
            [str(DASK), *args], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env()
        )
        self.procs.append(proc)
        return proc

    def close(self) -> None:
        for proc in reversed(self.procs):
            if proc.poll() is None:
                proc.terminate()
        for proc in self.procs:
            try:
                proc.wait(20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)


@pytest.mark.slow
def test_an_existing_scheduler_with_two_workers_gives_the_same_table(tmp_path):
    spec = small_spec()
    cluster = Cluster(2)
    try:
        remote = run_cohort(spec, scheduler=cluster.address, chunk_size=2, **quiet())
    finally:
        cluster.close()
    same(run_cohort(spec, workers=1, **quiet()), remote)


@pytest.mark.slow
def test_a_worker_lost_mid_run_is_retried_and_the_run_finishes(tmp_path):
    spec_path = tmp_path / "spec.toml"
    spec_path.write_text(SLOW_SPEC.format(n=40), encoding="utf-8")
    out = tmp_path / "run"
    cluster = Cluster(2)
    killed_at: list[int] = []

    def kill_one_worker() -> None:
        wait_for(lambda: _chunks(out) >= 4)
        cluster.workers[0].kill()  # SIGKILL: the worker's running chunk is lost with it
        killed_at.append(_chunks(out))

    killer = threading.Thread(target=kill_one_worker, daemon=True)
    killer.start()
    try:
        table = run_cohort(spec_path, out=out, scheduler=cluster.address, chunk_size=1, **quiet())
    finally:
        killer.join(30)
        cluster.close()
    assert killed_at and killed_at[0] < 40, "the worker should have been killed mid-run"
    assert cluster.workers[0].returncode == -signal.SIGKILL
    assert table.groupby("patient").size().tolist() == [4] * 40
    same(run_cohort(spec_path, workers=2, **quiet()), table)


FUZZY = """
import sys
import numpy as np
from rehab_dashboard.core.recovery import evaluate
x = np.random.default_rng(0).uniform(-1, 1, size=(400, 2))
z = np.array([evaluate(a, b) for a, b in x])
sys.stdout.write(z.tobytes().hex())
"""


def test_fuzzy_results_are_the_same_freshly_compiled_and_loaded_from_the_cache(tmp_path):
    """A worker that compiles the code and one that loads it from numba's cache agree bit for bit
    (the kernel and the fuzzy centroid use no fastmath reassociation)."""
    e = env() | {"NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    fresh, cached = (
        subprocess.run(
            [sys.executable, "-c", FUZZY],
            capture_output=True,
            text=True,
            env=e,
            check=True,
            timeout=300,
        ).stdout
        for _ in range(2)
    )
    assert any((tmp_path / "numba").rglob("*.nbc")), "the first run should have filled the cache"
    assert fresh == cached
