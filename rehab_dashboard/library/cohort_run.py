"""Running a cohort: chunks of patients on a scheduler, streamed to a directory, resumable.

The patients are cut into chunks of consecutive indices. Each chunk is one task: a worker runs
its patients (:func:`~rehab_dashboard.library.cohort.run_patients`) and sends back only their
metric rows;
the traces never leave the worker. The client writes every finished chunk at once to
``DIR/chunks/p<first>-<last>.parquet`` (a file without a name until it is whole, so a chunk file is
either whole or absent), which is what makes a run resumable after Ctrl-C or SIGKILL: ``resume``
reads which patients the chunk files hold and runs only the others. When all are done the rows
are put in patient order and written to ``cohort.parquet`` and ``cohort.csv`` with ``spec.toml``
(the spec as given), ``manifest.json`` (the spec as parsed) and ``report.html``.

Schedulers:

- ``local``: this machine's cores, in worker processes (:data:`LOCAL_MODE`; the kernel also
  releases the GIL, so ``local_mode="threads"`` works, and ``benchmarks/bench_cohort.py``
  measures the two);
- ``dask``: a ``distributed.LocalCluster`` of ``workers`` single-threaded worker processes;
- ``tcp://HOST:PORT``: an existing Dask scheduler and its workers, which must be able to import
  this package. A worker lost mid-run has its chunks run again elsewhere (Dask's own rescheduling,
  plus ``retries``).

Every patient's rows depend on (spec, patient index) only, so the table is the same bit for bit
whatever the scheduler, the number of workers and the chunking.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any

import pandas as pd

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.library.cohort import CohortSpec, load_spec, parse_spec
from rehab_dashboard.library.cohort_dir import (
    MANIFEST,
    assemble,
    chunk_frame,
    chunk_name,
    done_patients,
    missing_ranges,
    parquet_writer,
    prepare_dir,
    read_chunks,
    read_cohort,
    write_atomic,
)
from rehab_dashboard.library.cohort_pools import make_pool
from rehab_dashboard.library.cohort_progress import Progress

__all__ = [
    "LOCAL_MODE",
    "MANIFEST",
    "CohortInterrupted",
    "Progress",
    "chunk_frame",
    "done_patients",
    "read_chunks",
    "read_cohort",
    "run_cohort",
]

LOCAL_MODE = "processes"
"""How ``local`` runs its workers: ``processes`` or ``threads`` (the faster measured here)."""


class CohortInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run: the finished chunks are kept; ``done`` of ``total`` patients, in the
    directory ``out`` (None: none, the rows are lost)."""

    def __init__(self, done: int, total: int, out: Path | None) -> None:
        self.done, self.total, self.out = done, total, out
        where = f" and kept in {out}; continue with --resume" if out else ""
        super().__init__(f"stopped: {done} of {total} patients done{where}")


def _as_spec(spec: CohortSpec | str | Path | Mapping[str, Any]) -> tuple[CohortSpec, str | None]:
    if isinstance(spec, CohortSpec):
        return spec, None
    if isinstance(spec, Mapping):
        return parse_spec(spec), None
    return load_spec(spec)


def _default_chunk(total: int, workers: int) -> int:
    return max(1, min(64, math.ceil(total / (8 * workers))))


def run_cohort(
    spec: CohortSpec | str | Path | Mapping[str, Any],
    *,
    out: str | Path | None = None,
    scheduler: str = "local",
    workers: int | None = None,
    resume: bool = False,
    quiet: bool = False,
    chunk_size: int | None = None,
    local_mode: str = LOCAL_MODE,
    stream: IO[str] | None = None,
    report: Callable[[pd.DataFrame, CohortSpec, Path], object] | None = None,
) -> pd.DataFrame:
    """Run every patient of a cohort; return its table (one row per patient × controller × k).

    ``spec`` is a spec file, its parsed tables, or a
    :class:`~rehab_dashboard.library.cohort.CohortSpec`.
    With ``out``, the rows stream into that directory as chunks finish and the outputs listed in
    the module docstring are written there; ``resume`` continues a run stopped there. ``workers``
    defaults to the cores of this machine; ``scheduler`` is ``local``, ``dask`` or
    ``tcp://HOST:PORT`` (see the module docstring) and ``local_mode`` how ``local`` runs its
    workers (:data:`LOCAL_MODE`). ``chunk_size`` patients go to one task (None: about eight
    chunks per worker, at most 64 patients each). Progress goes to ``stream`` (stderr): a bar on
    a terminal unless ``quiet``, else a line every 10 %. ``report``, when given, writes the HTML
    report from the table, the spec and the path ``out``/report.html. Ctrl-C raises
    :class:`CohortInterrupted` after keeping the finished chunks.
    """
    parsed, text = _as_spec(spec)
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    if not 1 <= n_workers <= 1024:
        raise ConfigError(f"--workers: {n_workers} is out of range; allowed: [1, 1024]")
    size = chunk_size if chunk_size is not None else _default_chunk(parsed.patients, n_workers)
    if not 1 <= size <= 100_000:
        raise ConfigError(f"chunk_size: {size} is out of range; allowed: [1, 100000]")
    if resume and out is None:
        raise ConfigError("--resume: needs --out, the directory of the run to continue")
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        prepare_dir(out_dir, parsed, text, resume=resume)
    total = parsed.patients
    done = done_patients(out_dir) if out_dir is not None else []
    todo = missing_ranges(total, done, size)
    frames: dict[int, pd.DataFrame] = {}
    err = stream if stream is not None else sys.stderr
    bar = not quiet and bool(getattr(err, "isatty", lambda: False)())
    progress = Progress(total, total - sum(b - a for a, b in todo), bar=bar, stream=err)
    if todo:
        pool = make_pool(scheduler, n_workers, local_mode)
        cancel = True
        try:
            ranges: dict[Any, tuple[int, int]] = {}
            for first, stop in todo:
                ranges[pool.submit(parsed, first, stop)] = (first, stop)
            for fut in pool.completed(set(ranges)):
                first, stop = ranges.pop(fut)
                frame = fut.result()
                if out_dir is not None:
                    path = out_dir / "chunks" / chunk_name(first, stop)
                    write_atomic(path, parquet_writer(frame))
                else:
                    frames[first] = frame
                progress.update(stop - first)
            cancel = False
        except KeyboardInterrupt:
            progress.close()
            with contextlib.suppress(Exception):
                pool.close(cancel=True)
            # the chunks on disk: a Ctrl-C between a chunk's write and its count is counted
            on_disk = done_patients(out_dir) if out_dir is not None else None
            kept = progress.done if on_disk is None else sum(b - a for a, b in on_disk)
            raise CohortInterrupted(kept, total, out_dir) from None
        finally:
            progress.close()
            if not cancel:
                pool.close(cancel=False)
    if out_dir is None:
        table = assemble([frames[k] for k in sorted(frames)], parsed)
        return table
    table = read_chunks(out_dir, parsed)
    write_atomic(out_dir / "cohort.parquet", parquet_writer(table))
    write_atomic(out_dir / "cohort.csv", lambda fh: table.to_csv(fh, index=False))
    if report is not None:
        report(table, parsed, out_dir / "report.html")  # a writer that replaces it whole
    return table
