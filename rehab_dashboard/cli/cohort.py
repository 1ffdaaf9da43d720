"""``rehab-dashboard cohort SPEC.toml --out DIR``: run a cohort of virtual patients.

See :mod:`rehab_dashboard.library.cohort` for the spec and
:mod:`rehab_dashboard.library.cohort_run` for the
schedulers and the directory it writes. A bad spec is refused in one line naming the key (exit
2); Ctrl-C keeps the finished patients and says how to continue (exit 130).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from rehab_dashboard.cli.common import declare_outputs
from rehab_dashboard.core.words import numbered

__all__ = ["add_parser"]


def add_parser(subparsers: Any) -> None:
    """Register ``cohort`` on the ``rehab-dashboard`` command line."""
    p = subparsers.add_parser(
        "cohort",
        help="run a cohort of virtual patients from a spec and write its table and report",
        description=(
            "Run every patient of a cohort spec (TOML: a base scenario or config, n, seed, "
            "[set], [vary], controllers) and write cohort.parquet, cohort.csv, spec.toml and "
            "report.html into DIR. Patient i depends only on (seed, i): the table is the same "
            "whatever the scheduler and the number of workers."
        ),
    )
    p.add_argument("spec", metavar="SPEC.toml", help="the cohort spec")
    p.add_argument("--out", required=True, metavar="DIR", help="the directory to write")
    p.add_argument(
        "--scheduler",
        default="local",
        metavar="local|dask|tcp://HOST:PORT",
        help="local (this machine's cores, default), dask (a local Dask cluster) or the address "
        "of a running Dask scheduler",
    )
    p.add_argument(
        "--workers", type=int, metavar="N", help="workers for local and dask (default: cores)"
    )
    p.add_argument("--resume", action="store_true", help="continue a run stopped in DIR")
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar: a line every 10 %% instead"
    )
    p.add_argument(
        "--chunk", type=int, metavar="N", help="patients per task (default: from n and workers)"
    )
    p.set_defaults(func=_cmd_cohort)
    declare_outputs(p, out="dir")


def _cmd_cohort(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.cohort_run import CohortInterrupted, run_cohort
    from rehab_dashboard.reporting.cohort_report import write_cohort_report

    start = time.perf_counter()
    try:
        table = run_cohort(
            args.spec,
            out=args.out,
            scheduler=args.scheduler,
            workers=args.workers,
            resume=args.resume,
            quiet=args.quiet,
            chunk_size=args.chunk,
            report=write_cohort_report,
        )
    except CohortInterrupted as exc:
        print(f"rehab-dashboard: {exc}", file=sys.stderr)
        return 130
    patients = int(table["patient"].nunique()) if len(table) else 0
    print(
        f"{numbered(patients, 'patient')}, {numbered(len(table), 'row')} in "
        f"{time.perf_counter() - start:.1f} s: "
        f"{args.out}/cohort.parquet, cohort.csv, spec.toml, report.html"
    )
    return 0
