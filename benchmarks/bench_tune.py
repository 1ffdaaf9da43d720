"""Speed of ``rehab-dashboard tune``: trials of a cohort, against one plain cohort run.

    python benchmarks/bench_tune.py [--patients N] [--trials T] [--workers W]

Prints, measured in this run:

- the baseline: one ``run_cohort`` of the search cohort (N patients of the recovering-patient
  scenario, recovery and stiffness varied, ILIC, 8 iterations, fuzzy adaptation on) with the
  default system, on W local workers: wall time and ms per patient;
- ``run_tune`` of T trials on the same cohort and workers (the first trial is the default system),
  with its validation runs: wall time, seconds per trial (Optuna's timing of each), and the ratio
  of a trial to the baseline (the baseline starts its worker pool, a trial reuses the search's);
- the time 200 trials of a 200-patient cohort take at that rate, the fixed part (pool start,
  validation, outputs) included,
  and the load average (the machine is shared: wall figures are bound by the load).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import os
import tempfile
import time
from pathlib import Path

from rehab_dashboard.library.cohort_run import run_cohort
from rehab_dashboard.library.tune import run_tune
from rehab_dashboard.library.tune_spec import parse_tune_spec


def _spec(patients: int, trials: int) -> dict[str, object]:
    cohort = {
        "name": "bench",
        "scenario": "recovering-patient",
        "n": patients,
        "seed": 1,
        "controllers": ["ilic"],
        "set": {"session.iterations": 8, "fuzzy.enabled": True},
        "vary": {
            "limb.recovery": {"dist": "uniform", "low": 0.1, "high": 1.0},
            "limb.stiffness": {"dist": "normal", "mean": 30, "std": 8, "low": 5, "high": 60},
        },
    }
    return {
        "cohort": cohort, "search": ["rules"], "seed": 0, "trials": trials,
        "objective": {"force_rms_last": 1.0, "peak_torque_last": 0.01},
        "validation": {"seed": 2, "n": patients},
    }  # fmt: skip


def main() -> None:
    """Run the benchmark and print its figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--patients", type=int, default=200)
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    spec = parse_tune_spec(_spec(args.patients, args.trials))
    quiet = io.StringIO()
    run_cohort(dataclasses.replace(spec.cohort, n=2), workers=1, quiet=True, stream=quiet)
    t0 = time.perf_counter()
    run_cohort(spec.cohort, workers=args.workers, quiet=True, stream=quiet)
    base = time.perf_counter() - t0
    print(f"load average: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(
        f"baseline: one cohort run, {args.patients} patients on {args.workers} workers: "
        f"{base:.2f} s ({1e3 * base / args.patients:.1f} ms per patient)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result = run_tune(spec, Path(tmp) / "run", workers=args.workers, quiet=True, stream=quiet)
        wall = time.perf_counter() - t0
    per_trial = float(result.trials["seconds"].mean())  # Optuna's own timing of each trial
    print(
        f"tune: {args.trials} trials + validation: {wall:.2f} s; {per_trial:.2f} s per trial, "
        f"{per_trial / base:.2f}× the baseline"
    )
    full = (200 * per_trial + (wall - args.trials * per_trial)) * 200 / args.patients
    print(f"200 trials of a 200-patient cohort at this rate: {full / 60:.1f} min")


if __name__ == "__main__":
    main()
