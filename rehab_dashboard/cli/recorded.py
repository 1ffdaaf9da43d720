"""``rehab-dashboard import LOG.csv``: evaluate recorded repetitions and save them as a session.

The CSV format is described in :mod:`rehab_dashboard.library.importer`; the session goes to the
library (:mod:`rehab_dashboard.cli.refs`) unless ``--no-save``.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from rehab_dashboard.cli.common import (
    CommandError,
    add_config_arguments,
    config_from_args,
    declare_outputs,
    megabytes,
    parse_sets,
)
from rehab_dashboard.cli.refs import add_store_argument, open_store, print_recording, write_report
from rehab_dashboard.core.words import numbered

__all__ = ["add_log_arguments", "add_parser", "import_options", "stated_target"]


def stated_target(args: argparse.Namespace) -> tuple[str, float] | None:
    """The target the user stated: ``--target`` and ``--amplitude``, or both ``exercise.target``
    and ``exercise.amplitude`` in ``--set``; None when neither; a refusal when half of it."""
    sets = parse_sets(args.set)
    profile = args.target or sets.get("exercise.target")
    amplitude = args.amplitude if args.amplitude is not None else sets.get("exercise.amplitude")
    if profile is None and amplitude is None:
        return None
    if profile is None or amplitude is None:
        missing = "--target constant|sinusoidal" if profile is None else "--amplitude A"
        raise CommandError(f"{missing}: a stated target needs both its profile and amplitude")
    try:
        value = float(amplitude)
    except ValueError:
        raise CommandError(f"--amplitude: {amplitude!r} is not a number of N·m") from None
    return str(profile), value


def import_options(args: argparse.Namespace) -> Any:
    """The :class:`~rehab_dashboard.library.csv_format.ImportOptions` of the unit options."""
    from rehab_dashboard.library.csv_format import ImportOptions

    return ImportOptions(
        time_unit=args.time_unit,
        angle_unit=args.angle_unit,
        speed_unit=args.speed_unit,
        torque_unit=args.torque_unit,
        period=args.period,
        max_bytes=int(args.max_mb * 2**20),
    )


def add_log_arguments(p: argparse.ArgumentParser) -> None:
    """The options of reading a CSV log: the stated target, the units, the period, the size."""
    p.add_argument(
        "--target",
        choices=("constant", "sinusoidal"),
        help="the target profile a log without Fkd1/Fkd2 columns ran at (with --amplitude)",
    )
    p.add_argument(
        "--amplitude", type=float, metavar="A", help="its amplitude at the first repetition [N·m]"
    )
    p.add_argument("--time-unit", default="s", help="unit of t when the header states none: s, ms")
    p.add_argument("--angle-unit", default="rad", help="unit of q: rad, deg")
    p.add_argument("--speed-unit", default=None, help="unit of q̇: rad/s, deg/s")
    p.add_argument("--torque-unit", default="N·m", help="unit of F and F_kd: N·m, N·cm, N·mm")
    p.add_argument("--period", type=float, help="without a repetition column: cut every P s")
    p.add_argument(
        "--max-mb", type=megabytes, default=50.0, help="refuse larger files (default 50)"
    )


def _cmd_import(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.importer import (
        RECORDED,
        MissingTarget,
        import_csv,
        next_target,
        recorded_target,
    )
    from rehab_dashboard.library.io import save_session
    from rehab_dashboard.library.recorded_target import describe_rules
    from rehab_dashboard.library.store import StoreError

    cfg = config_from_args(args, default_scenario="recovering-patient")
    target = stated_target(args)
    options = import_options(args)
    try:
        saved, result = import_csv(
            args.csv, cfg, name=args.name, note=args.note, options=options, target=target
        )
    except MissingTarget as exc:
        raise CommandError(f"{exc} (--target constant|sinusoidal --amplitude A)") from None
    run = result.runs[RECORDED]
    if saved.recording is None:  # pragma: no cover - an import always keeps its recording
        raise CommandError(f"{args.csv}: nothing was recorded")
    found = recorded_target(saved.recording, result.config)
    if found.from_file and target is not None:
        print(
            "rehab-dashboard: note: the file's Fkd1/Fkd2 columns give the target; the stated "
            "one is not used",
            file=sys.stderr,
        )
    rules = describe_rules(result.config)
    if args.json:
        rows = [m.to_dict() for m in run.metrics]
        doc = {
            "name": saved.name,
            "target": {
                "profile": found.profile,
                "nominal": found.nominal,
                "from_file": found.from_file,
                "source": found.describe(),
            },
            "rules": rules,
            "repetitions": rows,
            "next_target": next_target(result),
        }
        print(json.dumps(doc, ensure_ascii=False, default=lambda v: None))
    else:
        print(f"{saved.name}: {numbered(len(run.iterations), 'repetition')} from {args.csv}")
        print(f"{found.describe()}; judged by {rules}")
        print_recording(result)
    if args.out:
        save_session(saved, args.out)
        print(f"session file written to {args.out}", file=sys.stderr if args.json else sys.stdout)
    if args.report:
        from rehab_dashboard.reporting.report import session_html

        write_report(session_html(result, saved=saved), args.report)
    if not args.no_save:
        try:
            row = open_store(args).save(saved, on_conflict="replace" if args.replace else "error")
        except StoreError as exc:
            raise CommandError(f"{exc} (--name gives another, --replace overwrites)") from None
        msg = f"saved {row.name!r} as id {row.id} in {open_store(args).path}"
        print(msg, file=sys.stderr if args.json else sys.stdout)
    return 0


def add_parser(sub: Any) -> None:
    """Register ``import`` on the main parser's subparsers."""
    p = sub.add_parser("import", help="evaluate recorded repetitions from a CSV and save them")
    p.add_argument("csv", metavar="CSV", help="columns t, q1, q2, F1, F2 [, qdot1, qdot2, ...]")
    add_config_arguments(p, default_scenario="recovering-patient")
    add_log_arguments(p)
    p.add_argument("--name", help="the session's name (default: the file's name)")
    p.add_argument("--note", default="", help="a note kept with the session")
    p.add_argument("--out", metavar="FILE.json", help="also write the session file")
    p.add_argument("--report", metavar="FILE.html", help="also write an HTML report")
    p.add_argument("--no-save", action="store_true", help="do not save it in the library")
    p.add_argument("--replace", action="store_true", help="overwrite a session of that name")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_store_argument(p)
    p.set_defaults(func=_cmd_import)
    declare_outputs(p, out="file", report="file")
