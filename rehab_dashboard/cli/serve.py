"""``rehab-dashboard serve``: start the browser dashboard.

viser and plotly are imported inside the command, so the other commands never load them.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from typing import Any

from rehab_dashboard.cli.common import add_config_arguments, config_from_args
from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.dashboard.server.address import (
    DEFAULT_MAX_ITERATIONS,
    MAX_ITERATIONS,
    check_host,
)
from rehab_dashboard.dashboard.server.pool import DEFAULT_MAX_STEPS

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_PORT",
    "DEFAULT_SCENARIO",
    "MAX_ITERATIONS",
    "MAX_STEPS",
    "add_parser",
    "check_host",
]

DEFAULT_SCENARIO = "paper-variable-force"
DEFAULT_PORT = 8080
MAX_STEPS = 10**12
"""The largest ``--max-steps`` (more than any config can ask)."""
_TOKEN = re.compile(r"[A-Za-z0-9._~-]{8,256}")
_ORIGIN = re.compile(
    r"https?://[A-Za-z0-9.-]{1,253}(:[0-9]{1,5})?|https?://\[[0-9A-Fa-f:.]{2,45}\](:[0-9]{1,5})?"
)


def add_parser(subparsers: Any) -> None:
    """Register ``serve`` on the ``rehab-dashboard`` command line."""
    p = subparsers.add_parser(
        "serve",
        help="start the browser dashboard",
        description=(
            "Start the dashboard: a 3D view of robot and limb, the therapist's controls, the "
            "fuzzy rule editor and plots. Open the URL it prints; every browser tab is its own "
            "session, starting from the scenario given here. Stop with Ctrl-C."
        ),
    )
    add_config_arguments(p, default_scenario=DEFAULT_SCENARIO)
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1: this machine only; 0.0.0.0: every "
        "network interface)",
    )
    p.add_argument("--port", type=int, default=DEFAULT_PORT, help="port (default 8080)")
    p.add_argument(
        "--max-iterations",
        type=int,
        default=DEFAULT_MAX_ITERATIONS,
        metavar="N",
        help=f"the most iterations one client may ask for (default {DEFAULT_MAX_ITERATIONS}; "
        f"the config allows up to {MAX_ITERATIONS}): every client's recomputes share the cores",
    )
    p.add_argument(
        "--max-steps",
        type=int,
        default=DEFAULT_MAX_STEPS,
        metavar="N",
        help=f"the most integrator steps one recompute may run (iterations × samples × "
        f"sub-steps × controllers; default {DEFAULT_MAX_STEPS:,}, about 3 s of a core); a "
        "config that asks for more is refused",
    )
    p.add_argument(
        "--store",
        metavar="PATH",
        help="the session library's SQLite file (default: in the user data directory)",
    )
    p.add_argument(
        "--library",
        choices=("shared", "per-tab", "read-only"),
        default="shared",
        help="how tabs use the session library: shared (default; every tab sees and changes "
        "the same one), per-tab (each tab has its own, in memory, downloadable), read-only "
        "(load and compare; no save, rename or delete)",
    )
    p.add_argument(
        "--library-warn-mb",
        type=float,
        default=500.0,
        metavar="MB",
        help="the Sessions tab warns when the library file is larger (default 500)",
    )
    access = p.add_mutually_exclusive_group()
    access.add_argument(
        "--token",
        help="the access token in the printed URL (default: a new random one at every start)",
    )
    access.add_argument(
        "--no-token",
        action="store_true",
        help="ask for no token: any program that can reach the port may use the dashboard "
        "(pages of other sites are still refused)",
    )
    p.add_argument(
        "--classroom",
        action="store_true",
        help="a class: print the teacher's address and the students' (another token, with a QR "
        "code); the teacher's tab can make students follow it, hand out a session, collect "
        "hand-ins and lock controls",
    )
    p.add_argument(
        "--student-token",
        help="with --classroom: the students' token (default: a new random one at every start)",
    )
    p.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="another origin (scheme://host:port, or *) whose pages may open the dashboard, "
        "e.g. behind a proxy; repeatable",
    )
    p.set_defaults(func=_cmd_serve)


def _check_access_arguments(args: argparse.Namespace) -> None:
    if args.student_token is not None and not args.classroom:
        raise ConfigError("--student-token: only with --classroom")
    for option, token in (("--student-token", args.student_token), ("--token", args.token)):
        if token is not None and not _TOKEN.fullmatch(token):
            shown = token if len(token) <= 40 else token[:40] + "…"
            raise ConfigError(
                f"{option}: {shown!r} is not a valid token; allowed: 8 to 256 characters of "
                "A-Z a-z 0-9 - _ . ~"
            )
    if args.student_token is not None and args.student_token == args.token:
        raise ConfigError("--student-token: the same as --token; allowed: a different token")
    token = args.token
    if token is not None and not _TOKEN.fullmatch(token):
        shown = token if len(token) <= 40 else token[:40] + "…"
        raise ConfigError(
            f"--token: {shown!r} is not a valid token; allowed: 8 to 256 characters of "
            "A-Z a-z 0-9 - _ . ~"
        )
    for origin in args.allow_origin:
        if origin != "*" and not _ORIGIN.fullmatch(origin):
            shown = origin if len(origin) <= 60 else origin[:60] + "…"
            raise ConfigError(
                f"--allow-origin: {shown!r} is not an origin; allowed: scheme://host[:port] "
                "(e.g. https://lab.example.org) or *"
            )


def _cmd_serve(args: argparse.Namespace) -> int:
    if not 0 <= args.port <= 65535:
        raise ConfigError(f"--port: {args.port} is out of range; allowed: [0, 65535]")
    check_host(args.host)
    if not 1 <= args.max_iterations <= MAX_ITERATIONS:
        raise ConfigError(
            f"--max-iterations: {args.max_iterations} is out of range; allowed: "
            f"[1, {MAX_ITERATIONS}]"
        )
    if not 1 <= args.max_steps <= MAX_STEPS:
        raise ConfigError(
            f"--max-steps: {args.max_steps} is out of range; allowed: [1, {MAX_STEPS:.0e}]"
        )
    _check_access_arguments(args)
    config = config_from_args(args, default_scenario=DEFAULT_SCENARIO)
    warn = args.library_warn_mb
    if not (math.isfinite(warn) and 0 < warn <= 10**7):
        raise ConfigError(f"--library-warn-mb: {warn!r} is out of range; allowed: (0, 10000000] MB")
    _system_allocator(args)
    from rehab_dashboard.dashboard.app import serve  # viser and plotly load here only
    from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings

    library = LibrarySettings.from_options(store=args.store, library=args.library, warn_mb=warn)
    save = _hand_in_saver(args.store or None) if args.classroom else None

    return serve(
        config,
        host=args.host,
        port=args.port,
        token=args.token,
        no_token=args.no_token,
        allow_origins=args.allow_origin,
        max_iterations=args.max_iterations,
        classroom=args.classroom,
        student_token=args.student_token,
        save_hand_in=save,
        max_steps=args.max_steps,
        library=library,
    )


def _system_allocator(args: argparse.Namespace) -> None:
    """``serve --classroom``, run as the command, starts itself again with ``PYTHONMALLOC=malloc``
    (unless PYTHONMALLOC is set): with Python's own small-object allocator a class of 30 tabs
    that came and went leaves the server about 30 MB larger (its arenas are given back only when
    wholly empty), with glibc's about 16 MB; README "In the classroom" has the figures."""
    argv = getattr(args, "command_line", None)
    if not args.classroom or argv is None or "PYTHONMALLOC" in os.environ or os.name != "posix":
        return
    sys.stdout.flush()
    sys.stderr.flush()
    env = {**os.environ, "PYTHONMALLOC": "malloc"}
    os.execve(sys.executable, [sys.executable, "-m", "rehab_dashboard", *argv], env)


def _hand_in_saver(store: str | None) -> Any:
    """Keep each hand-in in the session library (``--store``, or the default one)."""
    from rehab_dashboard.library.session import session_from_result
    from rehab_dashboard.library.store import SessionStore

    def save(name: str, result: Any) -> object:
        return SessionStore(store).save(session_from_result(result, name), on_conflict="rename")

    return save
