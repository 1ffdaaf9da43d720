"""Session references and the library file, shared by the library's commands.

A session reference (``A``, ``B``, ``--session``) is a session file's path, a name or id in the
library (``--store PATH``, default :func:`rehab_dashboard.library.store.default_store_path`), or
``scenario:NAME`` for a named scenario run fresh.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from rehab_dashboard.cli.common import CommandError
from rehab_dashboard.core.config.fields import echo
from rehab_dashboard.library.scenarios import scenario_config

if TYPE_CHECKING:
    from rehab_dashboard.core.simulation import SessionResult
    from rehab_dashboard.library.io import SavedSession
    from rehab_dashboard.library.store import SessionStore

__all__ = [
    "add_store_argument",
    "known",
    "open_store",
    "print_recording",
    "recompute",
    "resolve",
    "write_report",
]


def open_store(args: argparse.Namespace) -> SessionStore:
    """The library named by ``--store`` (or the default one)."""
    from rehab_dashboard.library.store import SessionStore, StoreError

    try:
        return SessionStore(args.store) if args.store else SessionStore()
    except StoreError as exc:
        raise CommandError(f"--store: {exc}") from None


def add_store_argument(p: argparse.ArgumentParser) -> None:
    """``--store PATH``, for every command that reads or writes the library."""
    p.add_argument(
        "--store",
        metavar="PATH",
        help="the library file (default: sessions.sqlite3 in the user data directory, "
        "or $REHAB_DASHBOARD_STORE)",
    )


def resolve(ref: str, args: argparse.Namespace) -> SavedSession:
    """A session file path, ``scenario:NAME``, or a library name or id."""
    from rehab_dashboard.core.simulation import run_session
    from rehab_dashboard.library.io import SessionFileError, load_session, session_from_result
    from rehab_dashboard.library.store import StoreError

    if "\x00" in ref:
        raise CommandError(
            f"{echo(ref)}: holds a NUL byte; allowed: a session file, a library name or id, or "
            "scenario:NAME"
        )
    if ref.startswith("scenario:"):
        cfg = scenario_config(ref.removeprefix("scenario:"))
        return session_from_result(run_session(cfg), cfg.scenario)
    path = Path(ref)
    try:
        is_file = path.is_file()
    except (OSError, ValueError):  # a name too long to be a path is a library reference
        is_file = False
    if path.suffix.lower() == ".json" or is_file:
        try:
            return load_session(path)
        except SessionFileError as exc:
            raise CommandError(str(exc)) from None
    try:
        return open_store(args).load(ref)
    except StoreError as exc:
        raise CommandError(f"{exc} (nor is {ref!r} a session file)") from None


def recompute(saved: SavedSession) -> SessionResult:
    """The session computed again, with a warning when it no longer gives its saved numbers."""
    result = saved.result()
    if saved.reproduces(result) is False:
        print(
            f"rehab-dashboard: warning: {saved.name!r} no longer gives the numbers it was saved "
            f"with (saved by version {saved.software_version})",
            file=sys.stderr,
        )
    return result


def write_report(text: str, out: str) -> None:
    """Write an HTML report to ``--out``; a refusal names the file."""
    from rehab_dashboard.reporting.report import write_html

    try:
        write_html(text, out)
    except OSError as exc:
        raise CommandError(f"--out: cannot write {out!r}: {exc.strerror}") from None


def known(flag: bool | None) -> str:
    """yes / no, or — when a log cannot know."""
    return "—" if flag is None else ("yes" if flag else "no")


def print_recording(result: SessionResult) -> None:
    """The table of a recording's repetitions and the next recommended target."""
    from rehab_dashboard.library.evaluation import next_amplitude
    from rehab_dashboard.library.importer import RECORDED, next_target

    print(
        f"{'rep':>4} {'TTR':>7} {'F̄ [N·m]':>9} {'x_T':>7} {'x_F':>7} {'Δε':>7} "
        f"{'ε':>7} {'A_k [N·m]':>10} {'next [N·m]':>10} {'F RMS [N·m]':>12} {'spasm':>6}"
        f" {'SPARC':>7} {'LDLJ':>7} {'path ratio':>10}"
    )
    for m in result.runs[RECORDED].metrics:
        nxt = next_amplitude(m)
        print(
            f"{m.k:>4} {m.ttr:>7.4f} {m.mean_force:>9.4f} {m.x_t:>+7.3f} {m.x_f:>+7.3f} "
            f"{m.delta_epsilon:>+7.3f} {m.epsilon:>+7.3f} {m.target_amplitude:>10.3f} "
            f"{nxt:>10.3f} {m.force_rms:>12.4f} {known(m.spasm):>6}"
            f" {m.sparc:>7.3f} {m.ldlj:>7.2f} {m.path_length_ratio:>10.4f}"
        )
    print(f"recommended target for the next repetition: {next_target(result):.3f} N·m")
