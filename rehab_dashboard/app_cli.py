"""``rehab-dashboard serve``: start the browser dashboard.

viser and plotly are imported inside the command, so the other commands never load them.
"""

from __future__ import annotations

import argparse
from typing import Any

from .cli import add_config_arguments, config_from_args
from .config import ConfigError

__all__ = ["DEFAULT_PORT", "DEFAULT_SCENARIO", "add_parser"]

DEFAULT_SCENARIO = "paper-variable-force"
DEFAULT_PORT = 8080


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
        "--store",
        metavar="PATH",
        help="the session library's SQLite file (default: in the user data directory)",
    )
    p.set_defaults(func=_cmd_serve)


def _cmd_serve(args: argparse.Namespace) -> int:
    if not 0 <= args.port <= 65535:
        raise ConfigError(f"--port: {args.port} is out of range; allowed: [0, 65535]")
    config = config_from_args(args, default_scenario=DEFAULT_SCENARIO)
    from .app import serve  # viser and plotly load here only

    if args.store:
        from .gui_sessions import configure

        configure(store_path=args.store)

    return serve(config, host=args.host, port=args.port)
