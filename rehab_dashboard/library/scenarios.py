"""Configs from files: the named scenarios installed with the package, and TOML or JSON files.

The core's :class:`~rehab_dashboard.core.config.Config` holds values and reads nothing; these read
the files and hand the tables to :meth:`Config.from_mapping`, which checks every key.
"""

from __future__ import annotations

import functools
import tomllib
from importlib import resources
from pathlib import Path

from rehab_dashboard.core.config import SCENARIOS, Config, ConfigError
from rehab_dashboard.core.config.fields import echo
from rehab_dashboard.library.io import load_session
from rehab_dashboard.library.strict_read import (
    MAX_CONFIG_BYTES,
    decode_text,
    parse_json,
    parse_toml,
    read_limited,
)

__all__ = ["load_config", "scenario_config"]


@functools.cache
def scenario_config(name: str) -> Config:
    """One of the named scenarios of :data:`~rehab_dashboard.core.config.SCENARIOS` (their TOML
    files are in ``rehab_dashboard/assets/scenarios/``; each is read once, a Config is frozen)."""
    if name not in SCENARIOS:
        raise ConfigError(f"scenario: {name!r} is not known; known: {', '.join(SCENARIOS)}")
    text = resources.files("rehab_dashboard").joinpath(f"assets/scenarios/{name}.toml")
    return Config.from_mapping(tomllib.loads(text.read_text(encoding="utf-8")), scenario=name)


def load_config(path: str | Path) -> Config:
    """A config from the TOML or JSON file ``path`` (a session file's ``config`` is also accepted).

    Read strictly (:mod:`~rehab_dashboard.library.strict_read`): at most
    :data:`~rehab_dashboard.library.strict_read.MAX_CONFIG_BYTES` (a session file may be as large
    as a session file may be), a byte-order mark dropped, duplicate keys refused, values as typed.
    """
    p = Path(path)
    where = f"config file {echo(str(p))}"
    head = read_limited(p, MAX_CONFIG_BYTES, "config file", allow_more=True)
    if _looks_like_session(head):
        return load_session(p).config
    if len(head) > MAX_CONFIG_BYTES:
        raise ConfigError(
            f"{where}: larger than the limit; allowed: at most {MAX_CONFIG_BYTES // 2**20} MB"
        )
    text = decode_text(head, where)
    if p.suffix.lower() == ".json":
        data = parse_json(text, where)
    else:
        data = parse_toml(text, where)
    if not isinstance(data, dict):
        raise ConfigError(f"{where} does not hold a table of sections; allowed: a table")
    if "schema_version" in data or "format" in data:  # a session file: its own checks
        return load_session(p).config
    if isinstance(data.get("config"), dict):
        data = data["config"]
    return Config.from_mapping(data)


def _looks_like_session(head: bytes) -> bool:
    """A session file (JSON with ``"format": "rehab-dashboard-session"``) near its start."""
    return (
        head.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"{") and b'"schema_version"' in head[:4096]
    )
