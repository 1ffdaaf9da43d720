"""Commands of the session library: ``save`` and ``sessions`` (list, show, save, load, rename,
note, delete).

Sessions are named as in :mod:`rehab_dashboard.cli.refs`. Modules are imported when a command
runs, so ``simulate`` does not load plotly.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from rehab_dashboard.cli.common import (
    CommandError,
    add_config_arguments,
    config_from_args,
    declare_outputs,
)
from rehab_dashboard.cli.refs import (
    add_store_argument,
    open_store,
    print_recording,
    recompute,
    resolve,
)
from rehab_dashboard.core.controllers import LEARNER

if TYPE_CHECKING:
    from rehab_dashboard.core.simulation import SessionResult

__all__ = [
    "add_parsers",
]

_PrintTable = Callable[["SessionResult", Any], None]


def _headline(summary: dict[str, Any]) -> str:
    run = summary.get(LEARNER) or summary.get("recorded") or {}
    if not isinstance(run, dict) or not run:
        return ""

    def f(key: str, spec: str) -> str:
        v = run.get(key)
        return "—" if v is None else format(v, spec)

    return (
        f"F RMS {f('force_rms', '.4f')} N·m  band {f('force_band', '.3f')}  "
        f"q RMS {f('position_rms', '.5f')} rad  TTR {f('ttr', '.3f')}  F̄ {f('mean_force', '.3f')}"
    )


# -- save ------------------------------------------------------------------------------------------
def _cmd_save(args: argparse.Namespace) -> int:
    from rehab_dashboard.core.simulation import run_session
    from rehab_dashboard.library.io import SessionFileError, save_session, session_from_result

    cfg = config_from_args(args, default_scenario="paper-variable-force")
    result = run_session(cfg)
    saved = session_from_result(result, args.name or cfg.scenario, note=args.note)
    try:
        save_session(saved, args.out)
    except SessionFileError as exc:
        raise CommandError(str(exc)) from None
    print(f"saved {saved.name!r} ({cfg.scenario}, seed {cfg.session.seed}) to {args.out}")
    return 0


# -- sessions --------------------------------------------------------------------------------------
def _cmd_list(args: argparse.Namespace) -> int:
    store = open_store(args)
    rows = store.list(args.search or "")
    for why in store.skipped:
        print(f"rehab-dashboard: skipped a damaged library row, {why}", file=sys.stderr)
    if args.json:
        print(json.dumps([dataclasses.asdict(r) for r in rows], ensure_ascii=False))
        return 0
    if not rows:
        print(f"no saved sessions in {open_store(args).path}")
        return 0
    wn = max(len(r.name) for r in rows)
    ws = max(len(r.scenario) for r in rows)
    for r in rows:
        note = f"  — {r.note[:40]}" if r.note else ""
        print(
            f"{r.id:>4}  {r.name:<{wn}}  {r.created[:16].replace('T', ' ')}  {r.scenario:<{ws}}  "
            f"{r.kind:<10} k={r.iterations:<3} {_headline(r.summary)}{note}"
        )
    return 0


def _cmd_show(args: argparse.Namespace, *, print_table: _PrintTable) -> int:
    saved = resolve(args.ref, args)
    result = recompute(saved)
    if args.json:
        doc = saved.to_document() | {"results": result.to_dict()["runs"]}
        doc["reproduces"] = saved.reproduces(result)
        print(json.dumps(doc, ensure_ascii=False, allow_nan=False, default=str))
        return 0
    print(f"{saved.name}  ({saved.kind}, created {saved.created})")
    if saved.note:
        print(f"note: {saved.note}")
    same = saved.reproduces(result)
    if same is not None:
        print(f"results reproduced bit for bit: {'yes' if same else 'NO'}")
    if saved.recording is not None:
        from rehab_dashboard.library.recorded_target import describe_rules, recorded_target

        found = recorded_target(saved.recording, saved.config)
        print(f"recorded from {saved.recording.source}; {found.describe()}")
        print(f"judged by {describe_rules(saved.config)}")
        print_recording(result)
    else:
        print_table(result, sys.stdout)
    return 0


def _cmd_sessions_save(args: argparse.Namespace) -> int:
    from rehab_dashboard.core.simulation import run_session
    from rehab_dashboard.library.io import SessionFileError, load_session, session_from_result
    from rehab_dashboard.library.store import StoreError

    if args.from_file:
        if args.scenario or args.config or args.set:
            raise CommandError("--from: give a session file or --scenario/--config/--set, not both")
        try:
            saved = load_session(args.from_file)
        except SessionFileError as exc:
            raise CommandError(str(exc)) from None
        result = saved.result()
        saved = session_from_result(
            result,
            args.name or saved.name,
            note=saved.note if args.note is None else args.note,
            created=saved.created,
            recording=saved.recording,
        )
    else:
        cfg = config_from_args(args, default_scenario="paper-variable-force")
        result = run_session(cfg)
        saved = session_from_result(result, args.name or cfg.scenario, note=args.note or "")
    try:
        row = open_store(args).save(saved, on_conflict="replace" if args.replace else "error")
    except StoreError as exc:
        raise CommandError(f"{exc} (--replace overwrites it)") from None
    print(f"saved {row.name!r} as id {row.id} in {open_store(args).path}")
    return 0


def _cmd_load(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.io import SessionFileError, save_session

    saved = resolve(args.ref, args)
    if args.csv:
        from rehab_dashboard.library.export import write_csv_dir

        try:
            paths = write_csv_dir(recompute(saved), args.csv)
        except OSError as exc:
            raise CommandError(f"--csv: cannot write to {args.csv!r}: {exc.strerror}") from None
        print(f"wrote {len(paths)} CSV files to {args.csv}/")
    if args.out:
        try:
            save_session(saved, args.out)
        except SessionFileError as exc:
            raise CommandError(str(exc)) from None
        print(f"wrote {saved.name!r} to {args.out}")
    if not args.out and not args.csv:
        sys.stdout.write(saved.to_json())
    return 0


def _cmd_rename(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.store import StoreError

    try:
        row = open_store(args).rename(args.ref, args.new_name)
    except StoreError as exc:
        raise CommandError(str(exc)) from None
    print(f"renamed id {row.id} to {row.name!r}")
    return 0


def _cmd_note(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.store import StoreError

    try:
        row = open_store(args).set_note(args.ref, args.note)
    except StoreError as exc:
        raise CommandError(str(exc)) from None
    print(f"note of {row.name!r} set")
    return 0


def _cmd_delete(args: argparse.Namespace) -> int:
    from rehab_dashboard.library.store import StoreError

    try:
        row = open_store(args).delete(args.ref)
    except StoreError as exc:
        raise CommandError(str(exc)) from None
    print(f"deleted {row.name!r} (id {row.id})")
    return 0


# -- registration ----------------------------------------------------------------------------------
def add_parsers(sub: Any, *, print_table: _PrintTable) -> None:
    """Register ``save`` and ``sessions`` on the main parser's subparsers; ``sessions show``
    prints a simulated session with ``print_table`` (the table of ``simulate``)."""
    p = sub.add_parser("save", help="simulate a session and write it to a session file")
    add_config_arguments(p, default_scenario="paper-variable-force")
    p.add_argument("--out", metavar="FILE.json", required=True, help="the session file to write")
    p.add_argument("--name", help="the session's name (default: the scenario)")
    p.add_argument("--note", default="", help="a note kept with the session")
    p.set_defaults(func=_cmd_save)
    declare_outputs(p, out="file")

    p = sub.add_parser("sessions", help="the session library: list, show, save, load, ...")
    ss = p.add_subparsers(dest="sessions_command", metavar="ACTION", required=True)
    q = ss.add_parser("list", help="saved sessions, newest first")
    q.add_argument("search", nargs="?", help="only those whose name, note or scenario has this")
    q.add_argument("--json", action="store_true", help="print one JSON list")
    q.set_defaults(func=_cmd_list)
    q = ss.add_parser("show", help="a session's identity and metrics (recomputed)")
    q.add_argument("ref", metavar="SESSION", help="name, id, session file or scenario:NAME")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.set_defaults(func=functools.partial(_cmd_show, print_table=print_table))
    q = ss.add_parser("save", help="simulate (or read a session file) and save it in the library")
    q.add_argument("name", metavar="NAME", nargs="?", help="default: the scenario's name")
    add_config_arguments(q, default_scenario="paper-variable-force")
    q.add_argument("--from", dest="from_file", metavar="FILE.json", help="a session file to add")
    q.add_argument("--note", default=None, help="a note kept with the session")
    q.add_argument("--replace", action="store_true", help="overwrite a session of that name")
    q.set_defaults(func=_cmd_sessions_save)
    q = ss.add_parser("load", help="write a saved session to a session file (or stdout) or CSV")
    q.add_argument("ref", metavar="SESSION", help="name or id")
    q.add_argument("--out", metavar="FILE.json", help="the session file to write")
    q.add_argument("--csv", metavar="DIR", help="write its metrics and traces as CSV into DIR")
    q.set_defaults(func=_cmd_load)
    declare_outputs(q, out="file", csv="dir")
    q = ss.add_parser("rename", help="rename a saved session")
    q.add_argument("ref", metavar="SESSION", help="name or id")
    q.add_argument("new_name", metavar="NEW_NAME")
    q.set_defaults(func=_cmd_rename)
    q = ss.add_parser("note", help="replace a saved session's note")
    q.add_argument("ref", metavar="SESSION", help="name or id")
    q.add_argument("note", metavar="TEXT")
    q.set_defaults(func=_cmd_note)
    q = ss.add_parser("delete", help="delete a saved session")
    q.add_argument("ref", metavar="SESSION", help="name or id")
    q.set_defaults(func=_cmd_delete)
    for q in ss.choices.values():
        add_store_argument(q)
