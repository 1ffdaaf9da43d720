"""``rehab-dashboard fit RECORDING``: fit a patient twin to a recording and write it as a session.

The fit is :func:`rehab_dashboard.library.twin.fit_twin`; the recording is a CSV log (read as
``import`` reads it) or a recording's session file. ``--out twin.json`` writes the twin, which
``simulate --config twin.json`` replays and a cohort spec can start from.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from rehab_dashboard.cli.common import CommandError, add_config_arguments, config_from_args
from rehab_dashboard.cli.recorded import add_log_arguments, import_options, stated_target

__all__ = ["add_parser", "print_fit"]


def _recording(args: argparse.Namespace) -> Any:
    from rehab_dashboard.library.importer import read_recording
    from rehab_dashboard.library.io import load_session

    path = Path(args.recording)
    if path.suffix.lower() == ".json":
        saved = load_session(path)
        if saved.recording is None:
            raise CommandError(f"{path}: a simulated session, not a recording; fit a recording")
        return saved.recording
    return read_recording(path, import_options(args))


def _pm(value: float, se: float) -> str:
    return f"{value:>10.4g} {se:>10.3g}" if math.isfinite(se) else f"{value:>10.4g} {'—':>10}"


def print_fit(fit: Any) -> None:
    """The fit as a person reads it: estimates, correlations, goodness, warnings, repetitions."""
    from rehab_dashboard.library.twin_model import BLOCK_S

    s = fit.stats
    print(f"{fit.target.describe()}")
    print(f"{'parameter':<16} {'estimate':>10} {'std. err.':>10} {'95 % interval':>23}  unit")
    for e in s.estimates:
        span = f"{e.low:.4g} – {e.high:.4g}" if math.isfinite(e.se) else "—"
        unit = "" if e.unit == "1" else e.unit
        print(f"{e.key:<16} {_pm(e.value, e.se)} {span:>23}  {unit}")
    names = [k[:9] for k in s.keys]
    print("correlation " + " ".join(f"{n:>9}" for n in names))
    for n, row in zip(names, s.correlation, strict=True):
        print(
            f"{n:<11} " + " ".join(f"{c:>+9.3f}" if math.isfinite(c) else f"{'—':>9}" for c in row)
        )
    for j in range(2):
        print(f"joint {j + 1}: RMS residual {s.rms[j]:.4g} N·m, R² {s.r2[j]:.4f}")
    print(f"({s.samples} means over {BLOCK_S:g} s each; fitted in {fit.seconds:.2f} s)")
    for w in fit.warnings:
        print(f"warning: {w}")
    if fit.repetitions:
        print("per repetition: estimate ± 95 % half-width")
        print(f"{'rep':>4} " + " ".join(f"{k:>18}" for k in s.keys))
        for r in fit.repetitions:
            cells = [
                f"{e.value:>9.4g} ± {1.96 * e.se:<6.2g}"
                if math.isfinite(e.se)
                else f"{e.value:>18.4g}"
                for e in r.stats.estimates[: len(s.keys)]
            ]
            print(f"{r.k:>4} " + " ".join(cells) + ("  *" if r.warnings else ""))
        for r in fit.repetitions:
            for w in r.warnings:
                print(f"  repetition {r.k}: {w}")
    for b in fit.bursts:
        print(b.describe())
    for n in fit.notes[1:]:
        print(f"twin: {n}")


def _cmd_fit(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.importer import MissingTarget
    from rehab_dashboard.library.io import save_session
    from rehab_dashboard.library.twin import fit_twin

    cfg = config_from_args(args, default_scenario=None)
    recording = _recording(args)
    try:
        fit = fit_twin(
            recording, cfg, keys=args.fit, per_repetition=args.per_repetition,
            target=stated_target(args),
        )  # fmt: skip
    except MissingTarget as exc:
        raise CommandError(f"{exc} (--target constant|sinusoidal --amplitude A)") from None
    session = fit.session(args.name)
    out = sys.stderr if args.json else sys.stdout
    if args.json:
        print(json.dumps(fit.to_dict(), ensure_ascii=False, allow_nan=False))
    else:
        print(f"{session.name}: {len(recording.repetitions)} repetitions from {args.recording}")
        print_fit(fit)
    if args.out:
        save_session(session, args.out)
        print(
            f"twin written to {args.out} (rehab-dashboard simulate --config {args.out})", file=out
        )
    if args.report:
        from rehab_dashboard.cli.refs import write_report
        from rehab_dashboard.reporting.twin_report import twin_html

        write_report(twin_html(fit, recording), args.report)
    return 0


def add_parser(sub: Any) -> None:
    """Register ``fit`` on the main parser's subparsers."""
    p = sub.add_parser("fit", help="fit a patient twin (the limb model) to a recording")
    p.add_argument("recording", metavar="RECORDING", help="a CSV log or a recording's session file")
    p.add_argument(
        "--fit",
        metavar="KEYS",
        help="what to estimate: stiffness,damping,rom,effort (default), rest1, rest2, rest, all",
    )
    p.add_argument(
        "--per-repetition", action="store_true", help="also fit each repetition; find spasms"
    )
    p.add_argument("--out", metavar="FILE.json", help="write the twin as a session file")
    p.add_argument("--report", metavar="FILE.html", help="write an HTML report with residual plots")
    p.add_argument("--name", help="the twin's name (default: twin of RECORDING)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_log_arguments(p)
    add_config_arguments(p, default_scenario=None)
    p.set_defaults(func=_cmd_fit)
