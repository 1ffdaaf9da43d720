"""``rehab-dashboard tune SPEC.toml --out DIR``: search a fuzzy system for the best outcome over a
cohort.

See :mod:`rehab_dashboard.library.tune_spec` for the spec and :mod:`rehab_dashboard.library.tune`
for the search and the directory it writes. A bad spec is refused in one line naming the key
(exit 2); Ctrl-C keeps the finished trials and says how to continue (exit 130).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from rehab_dashboard.cli.common import declare_outputs

__all__ = ["add_parser"]


def add_parser(subparsers: Any) -> None:
    """Register ``tune`` on the ``rehab-dashboard`` command line."""
    p = subparsers.add_parser(
        "tune",
        help="search the fuzzy rules and terms for the best outcome over a cohort",
        description=(
            "Search the rule table and/or the Gaussian terms of the cohort's fuzzy system with "
            "Optuna (seeded) for the lowest objective of the spec, and write best.fis, "
            "trials.parquet and report.html (the best against the start on a held-out "
            "validation cohort) into DIR."
        ),
    )
    p.add_argument("spec", metavar="SPEC.toml", help="the tuning spec")
    p.add_argument("--out", required=True, metavar="DIR", help="the directory to write")
    p.add_argument("--trials", type=int, metavar="N", help="trials in all (default: the spec's)")
    p.add_argument(
        "--scheduler",
        default="local",
        metavar="local|dask|tcp://HOST:PORT",
        help="where each trial's patients run: local cores (default), a local Dask cluster, or "
        "a running Dask scheduler",
    )
    p.add_argument(
        "--workers", type=int, metavar="N", help="workers for local and dask (default: cores)"
    )
    p.add_argument("--resume", action="store_true", help="continue a search stopped in DIR")
    p.add_argument(
        "--quiet", action="store_true", help="no progress bar: a line every 10 %% instead"
    )
    p.set_defaults(func=_cmd_tune)
    declare_outputs(p, out="dir")


def _cmd_tune(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.tune import TuneInterrupted, run_tune
    from rehab_dashboard.library.tune_spec import load_tune_spec
    from rehab_dashboard.reporting.tune_report import write_tune_report

    start = time.perf_counter()
    spec, _text = load_tune_spec(args.spec)
    try:
        result = run_tune(
            spec, args.out, trials=args.trials, scheduler=args.scheduler, workers=args.workers,
            resume=args.resume, quiet=args.quiet, report=write_tune_report,
        )  # fmt: skip
    except TuneInterrupted as exc:
        print(f"rehab-dashboard: {exc}", file=sys.stderr)
        return 130
    v = result.validation
    done = int((result.trials["state"] == "COMPLETE").sum())
    print(
        f"{done} trials in {time.perf_counter() - start:.1f} s; validation objective: start "
        f"{v['start']['objective']:.5g}, best {v['best']['objective']:.5g}: "
        f"{args.out}/best.fis, trials.parquet, report.html"
    )
    return 0
