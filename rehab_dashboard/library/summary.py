"""A session's headline metrics and the fingerprint of every number it computed.

Stored beside a session's config (see :mod:`rehab_dashboard.library.io`), they let a reader list
a file without running it and check that loading it gives the same numbers. Their shape is checked
on reading by :func:`rehab_dashboard.library.session_read.check_summary`.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from rehab_dashboard.core.controllers import CONTROLLERS

if TYPE_CHECKING:
    from rehab_dashboard.core.simulation import SessionResult

__all__ = [
    "SUMMARY_COUNTS",
    "SUMMARY_KEYS",
    "SUMMARY_RUNS",
    "json_safe",
    "results_digest",
    "summarise",
]

SUMMARY_KEYS = (
    "k",
    "force_rms",
    "force_band",
    "position_rms",
    "ttr",
    "mean_force",
    "epsilon",
    "target_amplitude",
    "settling_time",
    "overshoot_pct",
)
"""The headline metrics of a session: those of each run's last iteration."""
SUMMARY_RUNS = (*CONTROLLERS, "recorded")
"""The runs a summary may name: every controller's and a recording's."""
SUMMARY_COUNTS = ("k", "iterations", "diverged_at")
"""The entries of a summary's row that are whole numbers."""


def results_digest(result: SessionResult) -> str:
    """SHA-256 over every metric and every trace sample of every run of ``result`` (exact
    bits)."""
    h = hashlib.sha256()
    for name in sorted(result.runs):
        run = result.runs[name]
        h.update(name.encode())
        h.update(json.dumps(run.to_dict(), sort_keys=True, allow_nan=True).encode())
        for it in run.iterations:
            for col in it.trace.columns().values():
                h.update(np.ascontiguousarray(col, dtype="<f8").tobytes())
    return h.hexdigest()


def summarise(result: SessionResult) -> dict[str, Any]:
    """``{run: {metric: value of the last iteration, ..., "diverged_at": k | None}}`` of each
    run of ``result``."""
    out: dict[str, Any] = {}
    for name, run in result.runs.items():
        row: dict[str, Any] = {"iterations": len(run.iterations), "diverged_at": run.diverged_at}
        if run.iterations:
            d = run.iterations[-1].metrics.to_dict()
            row |= {k: d[k] for k in SUMMARY_KEYS}
        out[name] = json_safe(row)
    return out


def json_safe(v: Any) -> Any:
    """``v`` with non-finite floats as None, numpy scalars as Python numbers, tuples as lists."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, Mapping):
        return {str(k): json_safe(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [json_safe(x) for x in v]
    if isinstance(v, np.generic):
        return json_safe(v.item())
    return v
