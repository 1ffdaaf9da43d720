"""Where a cohort's chunks run: this machine's cores, a local Dask cluster, or a Dask scheduler.

Each pool submits chunks (:func:`~rehab_dashboard.library.cohort_dir.chunk_frame`), yields them
as they finish and closes; the choice of scheduler is described in
:mod:`rehab_dashboard.library.cohort_run`.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import logging
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, wait
from typing import Any

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.library.cohort import CohortSpec
from rehab_dashboard.library.cohort_dir import chunk_frame

__all__ = ["WATCH_S", "DaskPool", "LocalPool", "make_pool"]


_PR_SET_PDEATHSIG = 1


def _end_with(parent: int) -> None:
    """End this process when ``parent`` ends, however it ends (``kill -9`` included).

    On Linux the kernel sends SIGKILL at the parent's death (``PR_SET_PDEATHSIG``); a thread
    that checks every second whether the parent is still this process's parent backs that up
    (and is the only guard elsewhere). A parent already gone ends the process at once.
    """
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_S)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


WATCH_S = 1.0
"""How often a worker process checks that its parent still runs [s]."""


_WORKER = "rehab_dashboard.library._cohort_worker"
"""The module a fork server loads for its workers: the compiled kernels and the task's module."""


def _worker_start(parent: int | None) -> None:
    """Worker processes leave Ctrl-C to the client, which stops them cleanly, and end with their
    parent (``parent``: its pid when known, else the parent at start)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _end_with(parent if parent is not None else os.getppid())


class LocalPool:
    """This machine's cores: ``workers`` worker processes (or threads), each running chunks.

    ``mode`` is ``processes`` or ``threads`` (``local_mode`` of :func:`make_pool`).
    """

    def __init__(self, workers: int, mode: str) -> None:
        from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

        self.executor: Executor
        if mode == "threads":
            self.executor = ThreadPoolExecutor(workers, thread_name_prefix="cohort")
        else:
            import multiprocessing

            # fork when this process has one thread (the command line; most scripts): the
            # workers start at once. Otherwise a fork server, started single-threaded, that has
            # loaded the kernel once (scripts then need the ``if __name__ == "__main__"`` guard).
            methods = multiprocessing.get_all_start_methods()
            ctx: Any
            if "fork" in methods and threading.active_count() == 1:
                ctx = multiprocessing.get_context("fork")
            elif "forkserver" in methods:
                ctx = multiprocessing.get_context("forkserver")
                ctx.set_forkserver_preload([_WORKER])
            else:
                ctx = multiprocessing.get_context("spawn")
            # a forked worker's parent is this process; a fork server's worker's is the server
            parent = os.getpid() if ctx.get_start_method() == "fork" else None
            self.executor = ProcessPoolExecutor(
                workers, mp_context=ctx, initializer=_worker_start, initargs=(parent,)
            )

    def submit(self, spec: CohortSpec, first: int, stop: int) -> Any:
        """Start the chunk of patients ``first`` … ``stop`` − 1 of ``spec``; its future."""
        return self.executor.submit(chunk_frame, spec, first, stop)

    def completed(self, futures: set[Any]) -> Iterator[Any]:
        """The ``futures`` as they finish."""
        pending = set(futures)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            yield from done

    def close(self, *, cancel: bool) -> None:
        """Stop the workers (``cancel``: drop the chunks not started)."""
        self.executor.shutdown(wait=True, cancel_futures=cancel)


_TRIM = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"
"""The Dask setting of the environment its nanny gives a worker process for glibc's trim."""
_METHOD = "distributed.worker.multiprocessing-method"
"""The Dask setting of how a nanny starts its worker process (Dask's default: spawn)."""
_PRELOAD = ["distributed", _WORKER]
"""What the fork server loads once for every worker process forked from it."""


def _preload_fork_server() -> None:
    """Have the fork server load Dask and the compiled kernel once (:data:`_PRELOAD`), so that
    each worker forked from it starts with them, where a spawned worker imports both anew.

    Dask names its own list on its first use of the fork server; it is asked first, then this
    list replaces it. A fork server already running (one a local pool of this process started)
    keeps what it loaded and the environment it started with (without the variables Dask sets
    for its workers, such as ``OMP_NUM_THREADS=1``); its workers then import Dask themselves."""
    import multiprocessing

    from distributed.utils import get_mp_context

    get_mp_context()
    multiprocessing.get_context("forkserver").set_forkserver_preload(_PRELOAD)


class DaskPool:
    """A Dask cluster: a local one of ``workers`` processes, or the scheduler at ``address``."""

    def __init__(self, address: str | None, workers: int) -> None:
        import multiprocessing

        import dask
        from distributed import Client, LocalCluster

        self.cluster: Any = None
        self._settings: Any = None
        if address is None:
            # Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536, which hands every freed
            # block past 64 kB back to the system: each patient's arrays then come on fresh
            # pages, 40 % more CPU a patient (benchmarks/bench_cohort.py). The workers of this
            # cluster keep the C library's own threshold. On Linux they are forked from a fork
            # server that has loaded Dask and the kernel once (:func:`_preload_fork_server`),
            # unless the user's Dask config names a start method of its own. The settings hold
            # until the cluster closes: a worker that a nanny starts again (after a crash) is
            # started as the first ones were.
            settings: dict[str, Any] = {_TRIM: None, "distributed.worker.profile.enabled": False}
            forks = (
                sys.platform.startswith("linux")
                and "forkserver" in multiprocessing.get_all_start_methods()
                and dask.config.get(_METHOD, "spawn") == "spawn"
            )
            if forks:
                settings[_METHOD] = "forkserver"
            self._settings = dask.config.set(settings)
            try:
                if forks:
                    _preload_fork_server()
                self.cluster = LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True,
                    dashboard_address=None, silence_logs=logging.ERROR,
                )  # fmt: skip
            except BaseException:
                self._settings.__exit__(None, None, None)
                raise
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(address, timeout=10)
            except OSError as exc:
                raise ConfigError(f"--scheduler: cannot reach {address}: {exc}") from None
        self._spec: Any = None
        self._spec_of: CohortSpec | None = None

    def submit(self, spec: CohortSpec, first: int, stop: int) -> Any:
        """Start the chunk of patients ``first`` … ``stop`` − 1 of ``spec``; its future."""
        if self._spec is None or self._spec_of is not spec:  # a tuning sends a spec per trial
            self._spec = self.client.scatter(spec, broadcast=True)
            self._spec_of = spec
        return self.client.submit(
            chunk_frame, self._spec, first, stop, retries=3, pure=False,
            key=f"cohort-{first}-{stop}-{os.getpid()}-{id(self)}",
        )  # fmt: skip

    def completed(self, futures: set[Any]) -> Iterator[Any]:
        """The ``futures`` as they finish."""
        from distributed import as_completed

        yield from as_completed(futures)

    def close(self, *, cancel: bool) -> None:
        """Stop the workers (``cancel``: drop the chunks not started)."""
        try:
            self.client.close()
        finally:
            try:
                if self.cluster is not None:
                    self.cluster.close()
            finally:
                if self._settings is not None:
                    self._settings.__exit__(None, None, None)
                    self._settings = None


def make_pool(scheduler: str, workers: int, local_mode: str) -> LocalPool | DaskPool:
    """The pool of ``workers`` named by ``scheduler`` (``--scheduler``): ``local``, ``dask`` or
    ``tcp://HOST:PORT``; ``local_mode`` is ``processes`` or ``threads`` (``local`` only)."""
    if scheduler == "local":
        if local_mode not in ("processes", "threads"):
            raise ConfigError(f"local_mode: {local_mode!r} is not allowed; allowed: processes | "
                              "threads")  # fmt: skip
        return LocalPool(workers, local_mode)
    if scheduler == "dask":
        return DaskPool(None, workers)
    if re.fullmatch(r"tcp://[^\s/:]+:\d{1,5}", scheduler):
        return DaskPool(scheduler, workers)
    raise ConfigError(
        f"--scheduler: {scheduler!r} is not allowed; allowed: local | dask | tcp://HOST:PORT"
    )
