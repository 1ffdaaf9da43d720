"""Commands that judge sessions: ``compare`` two, write a ``report`` of one, ``reproduce`` the
paper's experiments.

Sessions are named as in :mod:`rehab_dashboard.cli.refs`. plotly loads when a command runs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from rehab_dashboard.cli.common import (
    CommandError,
    add_config_arguments,
    config_from_args,
    declare_outputs,
)
from rehab_dashboard.cli.refs import add_store_argument, recompute, resolve, write_report

__all__ = ["add_parsers"]


def _cmd_compare(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.compare import compare, comparison_dict, format_comparison

    a, b = resolve(args.a, args), resolve(args.b, args)
    if args.iteration is not None and args.iteration < 1:
        raise CommandError(f"--iteration: {args.iteration} must be 1 or more")
    cmp = compare(a.name, recompute(a), b.name, recompute(b), iteration=args.iteration)
    if args.out:
        from rehab_dashboard.reporting.report import comparison_html

        write_report(comparison_html(cmp), args.out)
    if args.json:
        print(json.dumps(comparison_dict(cmp), ensure_ascii=False, allow_nan=False))
    else:
        print(format_comparison(cmp))
        if args.out:
            print(f"\nreport written to {args.out}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from rehab_dashboard.core.simulation import run_session
    from rehab_dashboard.library.io import session_from_result
    from rehab_dashboard.reporting.report import session_html

    if args.session:
        if args.scenario or args.config or args.set:
            raise CommandError("--session: give a session or --scenario/--config/--set, not both")
        saved = resolve(args.session, args)
        result = recompute(saved)
    else:
        cfg = config_from_args(args, default_scenario="paper-variable-force")
        result = run_session(cfg)
        saved = session_from_result(result, args.name or cfg.scenario)
    write_report(session_html(result, saved=saved), args.out)
    print(f"report of {saved.name!r} written to {args.out}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.files import write_text_atomic
    from rehab_dashboard.library.io import save_session, session_from_result
    from rehab_dashboard.reporting.report import reproduction_html, write_html
    from rehab_dashboard.reporting.reproduce import PAPER, run_reproduction, summary

    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CommandError(f"--out: cannot create {str(out)!r}: {exc.strerror}") from None
    rep = run_reproduction()
    try:
        write_html(reproduction_html(rep), out / "reproduce.html")
        doc = rep.to_dict()
        text = json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False)
        write_text_atomic(out / "claims.json", text + "\n", "--out", CommandError)
        for res in (rep.constant, rep.variable):
            name = res.config.scenario
            save_session(session_from_result(res, name), out / f"{name}.json")
    except OSError as exc:
        raise CommandError(f"--out: cannot write into {str(out)!r}: {exc.strerror}") from None
    if args.json:
        print(json.dumps(doc, ensure_ascii=False, allow_nan=False))
        return 0
    print(f"{PAPER['title']}: {summary(rep.claims)}\n")
    every = rep.claims + rep.checks
    w = max(len(c.quantity) for c in every)
    for c in every:
        print(f"{c.figures:<10} {c.quantity:<{w}}  {c.verdict}")
        print(f"{'':<10} paper: {c.paper}; measured: {c.measured}")
    print(f"\nreport written to {out / 'reproduce.html'}")
    return 0


def add_parsers(sub: Any) -> None:
    """Register ``compare``, ``report`` and ``reproduce`` on the main parser's subparsers."""
    p = sub.add_parser("compare", help="compare two sessions: config differences and metrics")
    p.add_argument("a", metavar="A", help="name, id, session file or scenario:NAME")
    p.add_argument("b", metavar="B", help="name, id, session file or scenario:NAME")
    p.add_argument("--iteration", type=int, metavar="K", help="iteration of the traces compared")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="FILE.html", help="also write an HTML comparison report")
    add_store_argument(p)
    p.set_defaults(func=_cmd_compare)
    declare_outputs(p, out="file")

    p = sub.add_parser("report", help="write a self-contained HTML report of a session")
    add_config_arguments(p, default_scenario="paper-variable-force")
    p.add_argument("--session", metavar="SESSION", help="name, id or session file instead")
    p.add_argument("--name", help="the title of a simulated session (default: the scenario)")
    p.add_argument("--out", metavar="FILE.html", required=True)
    add_store_argument(p)
    p.set_defaults(func=_cmd_report)
    declare_outputs(p, out="file")

    p = sub.add_parser("reproduce", help="run the paper's experiments and judge its claims")
    p.add_argument("--out", metavar="DIR", required=True, help="writes reproduce.html, claims.json")
    p.add_argument("--json", action="store_true", help="print the claims as JSON")
    p.set_defaults(func=_cmd_reproduce)
    declare_outputs(p, out="dir")
