"""Reading a user's JSON and TOML files strictly and within limits, one way for every reader.

* Only a regular file is read, up to a byte limit, never more (``--config /dev/zero`` is
  refused, not read).
* A UTF-8 byte-order mark is dropped, in every reader alike; other bytes must be UTF-8.
* JSON: a duplicate key is refused with its name; ``NaN``/``Infinity`` are refused; a whole
  number of more than :data:`MAX_DIGITS` digits is read as a :class:`TooLong` number (an infinite
  float that prints as "a 5000-digit number"), so the check of the key it belongs to refuses it,
  naming the key. TOML refuses duplicate keys itself; its over-long integers are refused here.
* Nesting deeper than :data:`MAX_DEPTH` is refused (not a ``RecursionError``).
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path
from typing import Any

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fields import MAX_DIGITS, echo
from rehab_dashboard.library.files import read_regular

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_DEPTH",
    "MAX_DIGITS",
    "TooLong",
    "check_depth",
    "decode_text",
    "parse_json",
    "parse_toml",
    "read_limited",
]

MAX_CONFIG_BYTES = 1024 * 1024
"""The largest config, cohort spec or .fis file read (1 MB; the shipped ones are under 4 KB)."""

MAX_DEPTH = 32
"""The deepest nesting of lists and tables accepted in a file."""


class TooLong(float):
    """An over-long whole number of a JSON file: infinite, so every range check refuses it."""

    digits: int

    def __new__(cls, digits: int) -> TooLong:
        obj = super().__new__(cls, math.inf)
        obj.digits = digits
        return obj

    def __repr__(self) -> str:
        return f"a {self.digits}-digit number"


def read_limited(
    path: str | Path,
    limit: int,
    what: str,
    error: type[Exception] = ConfigError,
    *,
    allow_more: bool = False,
) -> bytes:
    """At most ``limit`` bytes of the regular file ``path``; a larger file (or an endless one, a
    device, a FIFO) is refused, an ``error`` naming ``what``
    (:func:`~rehab_dashboard.library.files.read_regular`).

    With ``allow_more`` the first ``limit + 1`` bytes are returned instead (the caller decides).
    """
    return read_regular(path, limit, what, error, allow_more=allow_more)


def decode_text(data: bytes, where: str, error: type[Exception] = ConfigError) -> str:
    """``data`` as UTF-8 text without a byte-order mark; other bytes are refused with their offset
    (an ``error`` naming ``where``)."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"{where} is not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset "
            f"{exc.start}); allowed: UTF-8 text"
        ) from None


def _no_duplicates(where: str, error: type[Exception]) -> Any:
    def hook(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in pairs:
            if key in out:
                raise error(f"{where}: key {echo(key)} appears twice; allowed: each key once")
            out[key] = value
        return out

    return hook


def _parse_int(text: str) -> int | float:
    return TooLong(len(text.lstrip("-"))) if len(text) > MAX_DIGITS else int(text)


def _refuse_constant(where: str, error: type[Exception]) -> Any:
    def hook(name: str) -> Any:
        raise error(f"{where}: {name} is not allowed; allowed: finite numbers")

    return hook


def parse_json(text: str, where: str, error: type[Exception] = ConfigError) -> Any:
    """The JSON ``text`` parsed, duplicate keys, non-finite constants and deep nesting refused
    (an ``error`` naming ``where``)."""
    try:
        doc = json.loads(
            text,
            object_pairs_hook=_no_duplicates(where, error),
            parse_int=_parse_int,
            parse_constant=_refuse_constant(where, error),
        )
    except json.JSONDecodeError as exc:
        raise error(
            f"{where} is not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}"
        ) from None
    except RecursionError:
        raise error(f"{where}: nested too deep; allowed: at most {MAX_DEPTH} levels") from None
    check_depth(doc, where, error)
    return doc


_LONG_INT = re.compile(rf"[0-9_]{{{MAX_DIGITS + 1},}}")


def parse_toml(text: str, where: str, error: type[Exception] = ConfigError) -> dict[str, Any]:
    """The TOML ``text`` parsed (the parser refuses duplicates), over-long numbers and deep
    nesting refused (an ``error`` naming ``where``)."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{where} is not valid TOML: {_toml_reason(exc, text)}") from None
    except ValueError:  # an integer over Python's 4,300 digits
        m = _LONG_INT.search(text)
        line = text.count("\n", 0, m.start()) + 1 if m else 0
        key = (
            text[text.rfind("\n", 0, m.start()) + 1 : m.start()].split("=")[0].strip() if m else ""
        )
        raise error(
            f"{where}: line {line}: {echo(key)}: a number of {len(m.group()) if m else 'many'} "
            f"digits; allowed: at most {MAX_DIGITS} digits"
        ) from None
    except RecursionError:
        raise error(f"{where}: nested too deep; allowed: at most {MAX_DEPTH} levels") from None
    check_depth(doc, where, error)
    return doc


def _toml_reason(exc: Exception, text: str) -> str:
    """The parser's reason, with the key of the line it names, and what is allowed."""
    reason = str(exc)
    m = re.search(r"at line (\d+)", reason)
    if m:
        lines = text.splitlines()
        n = int(m.group(1))
        if 1 <= n <= len(lines) and "=" in lines[n - 1]:
            key = lines[n - 1].split("=", 1)[0].strip()
            reason += f"; key {echo(key)}"
    return f"{echo(reason, 160)}; allowed: TOML text, each key once"


def check_depth(doc: Any, where: str, error: type[Exception] = ConfigError) -> None:
    """Refuse the parsed document ``doc`` if its lists and tables nest deeper than
    :data:`MAX_DEPTH` (an ``error`` naming ``where``)."""
    stack: list[tuple[Any, int]] = [(doc, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise error(f"{where}: nested too deep; allowed: at most {MAX_DEPTH} levels")
        if isinstance(node, dict):
            stack.extend((v, depth + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, depth + 1) for v in node if isinstance(v, dict | list))
