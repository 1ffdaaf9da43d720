"""The keys' metadata and their validation: unit, allowed range and description of each field.

Every parameter is a dataclass field made by :func:`param` whose metadata holds its unit, its
range (``lo``/``hi``, ``lo_open``), its choices and its description; :class:`ParamGroup` checks
every field against that metadata where the value is set, and a bad value raises
:class:`ConfigError` naming the key, the value and the allowed range. :func:`parse_value` turns
the text form of a value (``"12"``, ``"true"``, ``"[0, 1]"``, ``"none"``) into the field's type.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Any

from rehab_dashboard.core.config.text import (
    ECHO_LIMIT,
    cut,
    cut_middle,
    echo,
    echo_path,
    printable,
)
from rehab_dashboard.core.errors import ConfigError
from rehab_dashboard.core.words import numbered

__all__ = [
    "ECHO_LIMIT",
    "LABELS",
    "MAX_DIGITS",
    "MAX_TEXT",
    "TINY",
    "ParamGroup",
    "ParamInfo",
    "allowed_text",
    "check_field",
    "check_rules",
    "cut",
    "cut_middle",
    "echo",
    "echo_path",
    "field_kind",
    "param",
    "parse_value",
    "printable",
]

TINY = sys.float_info.min
"""A nonzero number nearer zero than this (a subnormal, 5e-324 say) is refused for every key:
arithmetic on subnormals loses its precision, and no physical value of these keys is one."""

MAX_TEXT = 4096
"""The longest text value (a file path) a key accepts."""

LABELS = ("NB", "NS", "ZE", "PS", "PB")
"""The linguistic terms of the fuzzy rule table, from negative big to positive big."""


def param(
    default: Any,
    unit: str,
    doc: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    choices: tuple[Any, ...] | None = None,
    optional: bool = False,
    allowed: str | None = None,
    max_length: int | None = None,
) -> Any:
    """A dataclass field with the value ``default`` carrying its ``unit`` (``"1"``: none) and its
    description ``doc`` (one lower-case phrase) as metadata, and its range.

    ``optional`` lets the key be none (off); ``lo``/``hi`` (``lo_open``: ``lo`` excluded) bound a
    number, or each number of a list; ``choices`` are a text's allowed values, or each label (or
    number) of a list; ``allowed`` replaces a text's "a file path, or empty" in messages and
    tables (what it holds where it is not a file path). A text key is at most ``max_length``
    characters (default :data:`MAX_TEXT`). The allowed text of messages and tables
    (:func:`allowed_text`) and the checks come from these, one source. Design section 12.
    """
    meta = {
        "unit": unit,
        "doc": doc,
        "lo": lo,
        "hi": hi,
        "lo_open": lo_open,
        "choices": choices,
        "optional": optional,
        "allowed": allowed,
        "max_length": max_length or MAX_TEXT,
        "length": len(default) if isinstance(default, list | tuple) else None,
    }
    if isinstance(default, list | tuple):
        return field(default=tuple(default), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class ParamInfo:
    """One key as the parameter table lists it: value, unit, allowed values, description, and
    what a person reads for it (:mod:`~rehab_dashboard.core.config.texts`)."""

    key: str
    """The dotted key, ``group.name``."""
    value: Any
    """The key's value in the config listed."""
    unit: str
    """Its unit (``"1"``: a ratio; empty for a text)."""
    allowed: str
    """Its allowed values, as a refusal names them (:func:`allowed_text`)."""
    doc: str
    """Its description, from the field's metadata."""
    label: str = ""
    """The key's label (without its unit)."""
    help: str = ""
    """Its meaning and what raising it does, in plain words."""


def _range_text(meta: Mapping[str, Any]) -> str:
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta["lo_open"] else "["
    return (
        f"{left}{_fmt(lo) if lo is not None else '-inf'}, {_fmt(hi) if hi is not None else 'inf'}]"
    )


def allowed_text(meta: Mapping[str, Any], kind: type) -> str:
    """The allowed values of a parameter as printed in messages and tables, from its metadata
    ``meta`` (see :func:`param`) and the ``kind`` of its values (:func:`field_kind`); design
    section 12."""
    if kind is tuple:
        n = meta["length"]
        choices = meta["choices"]
        if choices and all(isinstance(c, str) for c in choices):
            return f"{n} of " + " ".join(choices)
        if choices:
            return f"{n} numbers, each " + " or ".join(_fmt(c) for c in choices)
        return f"{n} numbers in {_range_text(meta)}"
    if meta["choices"]:
        return " | ".join(meta["choices"])
    if kind is bool:
        return "true | false"
    if kind is str:
        return meta.get("allowed") or "a file path, or empty"
    text = _range_text(meta)
    if meta["optional"]:
        text += " or none"
    return text


def _fmt(x: float) -> str:
    if float(x).is_integer() and abs(x) < 1e10:
        return str(int(x))
    return f"{x:g}"


class ParamGroup:
    """Shared validation of a parameter group: every field is checked against its metadata."""

    _prefix: str = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            checked = check_field(f"{self._prefix}.{f.name}", value, f)
            object.__setattr__(self, f.name, checked)


def field_kind(f: dataclasses.Field[Any]) -> type:
    """The type of a parameter's values (bool, int, float, str or tuple), from the default of its
    field ``f`` (design section 12).
    """
    default = f.default
    if isinstance(default, bool):
        return bool
    if isinstance(default, int):
        return int
    if isinstance(default, float) or default is None:
        return float
    if isinstance(default, str):
        return str
    return tuple


@cache
def _kind_and_allowed(f: dataclasses.Field[Any]) -> tuple[type, str]:
    """:func:`field_kind` and :func:`allowed_text` of the field ``f``: its metadata never
    changes, so once per field (a field is hashed by identity)."""
    kind = field_kind(f)
    return kind, allowed_text(f.metadata, kind)


def check_field(key: str, value: Any, f: dataclasses.Field[Any]) -> Any:
    """``value`` of the field ``f`` of the key ``key`` as the group keeps it, or a refusal
    naming the key, the value and the allowed range (design section 12)."""
    meta = f.metadata
    kind, allowed = _kind_and_allowed(f)
    if value is None:
        if meta["optional"]:
            return None
        raise ConfigError(f"{key}: a value is required; allowed: {allowed}")
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: {echo(value)} is not a boolean; allowed: {allowed}")
        return value
    if kind is str:
        if not isinstance(value, str) or (meta["choices"] and value not in meta["choices"]):
            raise ConfigError(f"{key}: {echo(value)} is not allowed; allowed: {allowed}")
        limit = meta.get("max_length", MAX_TEXT)
        if len(value) > limit:
            raise ConfigError(
                f"{key}: {len(value)} characters; allowed: at most {limit} characters"
            )
        if "\x00" in value:  # no system call takes it: not a path
            raise ConfigError(f"{key}: {echo(value)} holds a NUL byte; allowed: {allowed}")
        return value
    if kind is tuple:
        return _check_tuple(key, value, f)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{key}: {echo(value)} is not a number; allowed: {allowed}")
    if isinstance(value, int) and abs(value) > 1e300:  # float() would overflow
        raise ConfigError(f"{key}: {echo(value)} is out of range; allowed: {allowed}")
    if not math.isfinite(value):
        raise ConfigError(f"{key}: {echo(value)} is not a finite number; allowed: {allowed}")
    if kind is int:
        if isinstance(value, float):
            if not value.is_integer():
                raise ConfigError(f"{key}: {echo(value)} is not an integer; allowed: {allowed}")
            value = int(value)
    else:
        value = float(value)
    _check_range(key, value, meta, allowed)
    return value


def _check_range(key: str, value: float, meta: Mapping[str, Any], allowed: str) -> None:
    if value != 0 and abs(value) < TINY:
        raise ConfigError(
            f"{key}: {echo(value)} is too small (subnormal) to be a physical value; allowed: "
            f"{allowed}, with 0 or |x| ≥ {TINY:.4g}"
        )
    lo, hi = meta["lo"], meta["hi"]
    too_low = lo is not None and (value <= lo if meta["lo_open"] else value < lo)
    if too_low or (hi is not None and value > hi):
        raise ConfigError(f"{key}: {echo(value)} is out of range; allowed: {allowed}")


def _check_tuple(key: str, value: Any, f: dataclasses.Field[Any]) -> tuple[Any, ...]:
    meta = f.metadata
    if meta["choices"] == LABELS and meta["length"] == 25:
        return check_rules(key, value)
    n = meta["length"]
    allowed = allowed_text(meta, tuple)
    item = _range_text(meta)
    if isinstance(value, str) or not isinstance(value, Sequence) or len(value) != n:
        raise ConfigError(f"{key}: {echo(value)} must be a list of {n} numbers; allowed: {allowed}")
    out = []
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ConfigError(f"{key}[{i}]: {echo(v)} is not a number; allowed: {allowed}")
        if isinstance(v, float) and not math.isfinite(v):
            raise ConfigError(f"{key}[{i}]: {echo(v)} is not a finite number; allowed: {allowed}")
        lo, hi = meta["lo"], meta["hi"]
        too_low = lo is not None and (v <= lo if meta["lo_open"] else v < lo)
        if too_low or (hi is not None and v > hi):
            raise ConfigError(f"{key}[{i}]: {echo(v)} is out of range; allowed: {item}")
        if meta["choices"] and v not in meta["choices"]:
            raise ConfigError(f"{key}[{i}]: {echo(v)} is not allowed; allowed: {allowed}")
        out.append(float(v))
    return tuple(out)


def check_rules(key: str, value: Any) -> tuple[str, ...]:
    """Accept 25 labels (flat, 5×5 nested, or one string), case-insensitive: ``value`` for the key
    ``key`` (named in a refusal), as upper-case labels.

    The rule table of design section 9.
    """
    if isinstance(value, str):
        cells: list[Any] = value.replace(",", " ").split()
    elif isinstance(value, Sequence):
        rows = list(value)
        if rows and all(isinstance(r, Sequence) and not isinstance(r, str) for r in rows):
            if len(rows) != 5 or any(len(r) != 5 for r in rows):
                shape = f"{len(rows)} rows of {echo(sorted({len(r) for r in rows}))} labels"
                raise ConfigError(f"{key}: got {shape}; allowed: a 5×5 table of labels")
            cells = [c for r in rows for c in r]
        else:
            cells = rows
    else:
        raise ConfigError(f"{key}: {echo(value)} is not a rule table; allowed: 25 labels (5×5)")
    if len(cells) != 25:
        raise ConfigError(
            f"{key}: got {numbered(len(cells), 'label')}; allowed: 25 labels (a 5×5 table)"
        )
    out = []
    for i, c in enumerate(cells):
        label = c.strip().upper() if isinstance(c, str) else c
        if label not in LABELS:
            row, col = LABELS[i // 5], LABELS[i % 5]
            raise ConfigError(
                f"{key}: cell (ΔTTR={row}, ΔF̄={col}) is {echo(c)}; allowed: {' '.join(LABELS)}"
            )
        out.append(label)
    return tuple(out)


MAX_DIGITS = 400
"""Whole numbers with more digits than this are refused where they are read (no key allows
more than 1e300; Python itself refuses to convert more than 4,300)."""


def _list_int(key: str, allowed: str) -> Any:
    """json's ``parse_int`` for a list typed as text: an over-long whole number is refused
    naming the key (json would raise a bare ValueError past 4,300 digits)."""

    def parse(text: str) -> int:
        digits = len(text.lstrip("-"))
        if digits > MAX_DIGITS:
            raise ConfigError(
                f"{key}: a {digits}-digit number in the list; allowed: "
                f"{allowed or f'at most {MAX_DIGITS} digits'}"
            )
        return int(text)

    return parse


def parse_value(
    key: str,
    text: str,
    kind: type,
    *,
    optional: bool = False,
    is_rules: bool = False,
    allowed: str = "",
) -> Any:
    """Parse the text form of a value (as typed on a command line or in a dashboard field) for a
    field of type ``kind``: ``text`` for the key ``key``. With ``optional``, ``none``, ``null`` or
    nothing is None; with ``is_rules`` a list is kept as text, for :func:`check_rules`.

    Surrounding spaces are ignored; a number may use scientific notation (``1e-3``) and a single
    decimal comma (``45,5`` is 45.5); ``1_000`` is refused. An integer field refuses a fraction.
    A refusal names the key, the text and, when given, the ``allowed`` range.

    Design section 12.
    """
    tail = f"; allowed: {allowed}" if allowed else "; allowed: a number"
    s = text.strip()
    if optional and s.lower() in ("none", "null", ""):
        return None
    if kind is bool:
        low = s.lower()
        if low in ("true", "1", "yes", "on"):
            return True
        if low in ("false", "0", "no", "off"):
            return False
        raise ConfigError(f"{key}: {echo(text)} is not a boolean; allowed: true | false")
    if kind is str:
        return s
    if kind is tuple:
        if is_rules:
            return s
        try:
            parsed = json.loads(
                s if s.startswith("[") else f"[{s}]", parse_int=_list_int(key, allowed)
            )
        except json.JSONDecodeError:
            raise ConfigError(
                f"{key}: {echo(text)} is not a list of numbers; allowed: [x, y, ...]"
            ) from None
        except RecursionError:
            raise ConfigError(
                f"{key}: {echo(text)} is nested too deep; allowed: a flat list of numbers"
            ) from None
        return parsed
    if s.count(",") == 1 and "." not in s:
        s = s.replace(",", ".")  # a decimal comma
    try:
        if "_" in s:  # float() would read "1_000" as 1000
            raise ValueError(s)
        number = float(s)
    except ValueError:
        raise ConfigError(f"{key}: {echo(text)} is not a number{tail}") from None
    if kind is int:
        if not math.isfinite(number) or not number.is_integer():
            raise ConfigError(f"{key}: {echo(text)} is not an integer{tail}")
        return int(number)
    return number
