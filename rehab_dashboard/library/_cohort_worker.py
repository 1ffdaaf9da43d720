"""Imported once by the cohort's fork server: loads the compiled kernel (numba's cache) there, so
every worker process forked from it (a local pool's or a local Dask cluster's) starts with the
kernel ready instead of loading it: the single session's and the lanes' of a batch of patients;
and the module of the workers' task (:func:`~rehab_dashboard.library.cohort_dir.chunk_frame`,
with pandas), which each would import at its first chunk."""

from __future__ import annotations

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.session_batch import batch_metrics
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.library.cohort_dir import chunk_frame

__all__ = ["chunk_frame"]

_SMALL = Config().with_overrides({"session.iterations": 1, "session.dt": 0.01})
try:  # a fork server whose preload raised would start no worker; a worker reports the error
    run_session(_SMALL)
    batch_metrics([_SMALL])
except Exception:
    pass
