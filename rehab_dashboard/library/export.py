"""Results out as CSV: per-iteration metrics and per-sample traces, with units in the headers."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fields import echo
from rehab_dashboard.core.simulation import METRIC_UNITS, ControllerRun, SessionResult
from rehab_dashboard.library.files import check_out_dir, write_csv_atomic

__all__ = ["write_csv_dir", "write_metrics_csv", "write_traces_csv"]


def _cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ""
    return v


def write_metrics_csv(run: ControllerRun, path: str | Path) -> Path:
    """Write to ``path`` the measures of ``run``: one row per iteration, one column per measure,
    ``name [unit]`` headers."""
    rows = [m.to_dict() for m in run.metrics]
    keys = list(rows[0]) if rows else list(METRIC_UNITS)

    def write(w: Any) -> None:
        w.writerow([f"{k} [{METRIC_UNITS.get(k, '1')}]" for k in keys])
        for r in rows:
            w.writerow([_cell(r[k]) for k in keys])

    return write_csv_atomic(path, write, "--csv")


def write_traces_csv(run: ControllerRun, path: str | Path) -> Path:
    """Write to ``path`` every sample of every iteration of ``run``: a ``k`` column, then
    ``t [s]``, ``q1 [rad]``, ..."""

    def write(w: Any) -> None:
        header_done = False
        for it in run.iterations:
            cols = it.trace.columns()
            if not header_done:
                w.writerow(["k [1]", *cols])
                header_done = True
            arrays = list(cols.values())
            for i in range(arrays[0].shape[0]):
                w.writerow([it.k, *(repr(float(a[i])) for a in arrays)])

    return write_csv_atomic(path, write, "--csv")


def write_csv_dir(result: SessionResult, directory: str | Path) -> list[Path]:
    """Write ``metrics_<controller>.csv`` and ``traces_<controller>.csv`` of each run of
    ``result`` into ``directory``."""
    d = check_out_dir(directory, "--csv")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--csv {echo(str(d))}: cannot create it: {exc.strerror}") from None
    written = []
    for name, run in result.runs.items():
        written.append(write_metrics_csv(run, d / f"metrics_{name}.csv"))
        written.append(write_traces_csv(run, d / f"traces_{name}.csv"))
    return written
