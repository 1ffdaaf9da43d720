"""What every command of the command line shares: the config arguments and the one-line refusal.

A :class:`CommandError` (or a :class:`~rehab_dashboard.core.config.ConfigError`) raised by a
command is printed by :func:`rehab_dashboard.cli.main.main` as one line, with the exit code
:data:`EXIT_BAD_INPUT`.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

from rehab_dashboard.core.config import SCENARIOS, Config, ConfigError
from rehab_dashboard.core.config.fields import echo
from rehab_dashboard.core.errors import RehabError
from rehab_dashboard.library.scenarios import load_config, scenario_config

__all__ = [
    "EXIT_BAD_INPUT",
    "MAX_MB",
    "OUTPUT_KINDS",
    "CommandError",
    "add_config_arguments",
    "check_outputs",
    "config_from_args",
    "declare_outputs",
    "megabytes",
    "parse_sets",
]

EXIT_BAD_INPUT = 2
"""The exit code of a refused command."""


class CommandError(RehabError):
    """A refusal to print as one line, with the exit code 2."""


def add_config_arguments(p: argparse.ArgumentParser, *, default_scenario: str | None) -> None:
    """``--scenario`` / ``--config`` / ``--set``, shared by every command that builds a config."""
    src = p.add_mutually_exclusive_group()
    src.add_argument(
        "--scenario",
        metavar="NAME",
        help=f"a named scenario: {', '.join(SCENARIOS)}"
        + (f" (default {default_scenario})" if default_scenario else ""),
    )
    src.add_argument("--config", metavar="FILE", help="a TOML/JSON config or a session file")
    p.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override one parameter (repeatable); keys as in --show-config",
    )


MAX_MB = 10_000.0
"""The largest size limit in MB an option accepts (``--max-mb``)."""


def megabytes(text: str) -> float:
    """An argparse ``type``: a size in MB, finite and in (0, :data:`MAX_MB`] (not nan, not inf)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 < value <= MAX_MB):
        raise argparse.ArgumentTypeError(
            f"{echo(text)} is not allowed; allowed: a number of MB in (0, {MAX_MB:g}]"
        )
    return value


def parse_sets(items: Sequence[str]) -> dict[str, str]:
    """``["a.b=1", ...]`` as a dict; refuses an item without ``=``."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(
                f"--set: {echo(item)} is not KEY=VALUE; allowed: KEY=VALUE (e.g. controller.kp=12)"
            )
        out[key.strip()] = value
    return out


def config_from_args(args: argparse.Namespace, *, default_scenario: str | None) -> Config:
    """The config named by ``--scenario``/``--config``, with the ``--set`` overrides applied."""
    if getattr(args, "config", None):
        cfg = load_config(args.config)
    elif getattr(args, "scenario", None) or default_scenario:
        cfg = scenario_config(str(args.scenario or default_scenario))
    else:
        cfg = Config()
    from rehab_dashboard.library.loaders import expand_file_keys

    return cfg.with_overrides(expand_file_keys(parse_sets(args.set)))


OUTPUT_KINDS = ("file", "dir")
"""What an output option names: a file, or a folder the command writes files into."""


def declare_outputs(p: argparse.ArgumentParser, **kinds: str) -> None:
    """Name the options of a command that it writes to: ``out="file"`` (a regular file or a new
    path) or ``csv="dir"`` (a folder or a new path); :func:`check_outputs` checks them before
    the command runs. ``--store``, where a command has it, is always checked."""
    for kind in kinds.values():
        if kind not in OUTPUT_KINDS:
            raise ValueError(f"{kind!r}: allowed: {' | '.join(OUTPUT_KINDS)}")
    p.set_defaults(outputs=kinds)


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse, in one line and before anything is computed or written, an output that is not
    a regular file or a new path (a device node, a FIFO, a folder), an output folder that is a
    file, and a library file that is not one (:mod:`rehab_dashboard.library.files`)."""
    from rehab_dashboard.library import files
    from rehab_dashboard.library.store_rows import check_store_path

    for attr, kind in getattr(args, "outputs", {}).items():
        value = getattr(args, attr, None)
        if not value:
            continue
        flag = "--" + attr.replace("_", "-")
        if kind == "file":
            files.check_target(value, flag, CommandError)
        else:
            files.check_out_dir(value, flag, CommandError)
    store = getattr(args, "store", None)
    if store:
        check_store_path(store)
