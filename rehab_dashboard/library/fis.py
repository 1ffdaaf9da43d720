"""The fuzzy recovery evaluator as a MATLAB .fis file (Fuzzy Logic Toolbox, text format).

:func:`fis_text` writes the system of paper section 2.1 (design section 9) as MATLAB's Fuzzy
Logic Designer saves a Mamdani system::

    [System]    Type='mamdani', 2 inputs, 1 output, 25 rules, AndMethod='min', OrMethod='max',
                ImpMethod='min', AggMethod='max', DefuzzMethod='centroid'
    [Input1]    dTTR, Range=[-1 1]: five gaussmf terms NB … PB, parameters [σ c]
    [Input2]    dFmean, Range=[-1 1]: the same for the relative ΔF̄
    [Output1]   depsilon, Range=[-0.5 0.5]: the terms of Δε
    [Rules]     "i j, k (1) : 1" — if ΔTTR is term i and ΔF̄ is term j then Δε is term k,
                weight 1, AND; row-major over the rule table (rows ΔTTR, columns ΔF̄)

Numbers are written in the shortest form that reads back to the same float, so
export → import → export gives the same bytes.

:func:`fis_values` reads such a file back into config values: ``fuzzy.rules`` and the term
parameters ``fuzzy.ttr_centres`` … ``fuzzy.output_sigmas``. The evaluator has a fixed shape, so a
file is refused, with the reason, unless it is a Mamdani system with two inputs and one output,
five ``gaussmf`` terms per variable (taken in file order as NB … PB), the design's ranges and
methods (min, max, min, max, centroid), and 25 AND rules of weight 1, one per cell of the table,
naming only terms that exist.

Reading a file is the I/O layer's job (:mod:`rehab_dashboard.library.loaders`); ``fuzzy.fis``
records
the file the values came from.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rehab_dashboard.core.config import ConfigError, FuzzyParams
from rehab_dashboard.core.config.fields import cut, echo
from rehab_dashboard.core.words import numbered
from rehab_dashboard.library.files import check_path, write_text_atomic
from rehab_dashboard.library.strict_read import read_limited

__all__ = ["MAX_BYTES", "FisError", "fis_text", "fis_values", "read_fis", "write_fis"]

_LABELS = ("NB", "NS", "ZE", "PS", "PB")
_VARIABLES = (
    # (section, name written, config prefix, range)
    ("Input1", "dTTR", "ttr", (-1.0, 1.0)),
    ("Input2", "dFmean", "force", (-1.0, 1.0)),
    ("Output1", "depsilon", "output", (-0.5, 0.5)),
)
_METHODS = (
    ("AndMethod", "min"),
    ("OrMethod", "max"),
    ("ImpMethod", "min"),
    ("AggMethod", "max"),
    ("DefuzzMethod", "centroid"),
)
MAX_BYTES = 1024 * 1024
"""Larger .fis files are refused unread."""


class FisError(ConfigError):
    """A .fis file the evaluator cannot use; the message names the file and the reason."""


def _num(x: float) -> str:
    """The shortest text that reads back as ``x`` (integers without a decimal point)."""
    x = float(x)
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def fis_text(p: FuzzyParams, *, name: str = "rehab_recovery") -> str:
    """The MATLAB .fis text of the fuzzy system of ``p`` (its rules and terms), named ``name``."""
    lines = [
        "[System]",
        f"Name='{name}'",
        "Type='mamdani'",
        "Version=2.0",
        "NumInputs=2",
        "NumOutputs=1",
        "NumRules=25",
        *(f"{key}='{value}'" for key, value in _METHODS),
    ]
    for section, var, prefix, (lo, hi) in _VARIABLES:
        centres = getattr(p, f"{prefix}_centres")
        sigmas = getattr(p, f"{prefix}_sigmas")
        lines += ["", f"[{section}]", f"Name='{var}'", f"Range=[{_num(lo)} {_num(hi)}]", "NumMFs=5"]
        for i, (label, c, sd) in enumerate(zip(_LABELS, centres, sigmas, strict=True), 1):
            lines.append(f"MF{i}='{label}':'gaussmf',[{_num(sd)} {_num(c)}]")
    lines += ["", "[Rules]"]
    for cell, label in enumerate(p.rules):
        i, j = divmod(cell, 5)
        lines.append(f"{i + 1} {j + 1}, {_LABELS.index(label) + 1} (1) : 1")
    return "\n".join(lines) + "\n"


def write_fis(p: FuzzyParams, path: str | Path) -> Path:
    """Write :func:`fis_text` of the fuzzy group ``p`` to ``path``; refuses an unwritable path in
    one line."""
    return write_text_atomic(path, fis_text(p), "--export-fis", FisError, encoding="ascii")


def read_fis(path: str | Path) -> dict[str, Any]:
    """The config values of the .fis file at ``path`` (with ``fuzzy.fis`` set to it)."""
    p = check_path(path, "fuzzy.fis", FisError)
    data = read_limited(p, MAX_BYTES, "fuzzy.fis: file", FisError)
    values = fis_values(data, source=str(path))
    values["fuzzy.fis"] = str(p.resolve())
    return values


class _Refusal(Exception):
    pass


def fis_values(data: bytes | str, *, source: str = ".fis") -> dict[str, Any]:
    """``fuzzy.rules`` and the term parameters of the .fis text ``data``; :class:`FisError`,
    naming ``source``, if unusable (a text over :data:`MAX_BYTES` is refused before it is
    read)."""
    if len(data) > MAX_BYTES:
        raise FisError(
            f"fuzzy.fis: {cut(source)}: {len(data) / 2**20:.1f} MB; allowed: at most "
            f"{MAX_BYTES / 2**20:g} MB"
        )
    try:
        text = data.decode("utf-8-sig") if isinstance(data, bytes) else data
    except UnicodeDecodeError as exc:
        raise FisError(
            f"fuzzy.fis: {source}: not a text file (byte {exc.start}); allowed: UTF-8 text"
        ) from None
    try:
        return _values(_sections(text))
    except _Refusal as exc:
        raise FisError(f"fuzzy.fis: {cut(source)}: {exc}") from None


def _sections(text: str) -> dict[str, list[str]]:
    sections: dict[str, list[str]] = {}
    current: list[str] | None = None
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith(("%", "#")):
            continue
        m = re.fullmatch(r"\[(\w+)\]", line)
        if m:
            if m.group(1) in sections:
                raise _Refusal(f"section [{m.group(1)}] appears twice; allowed: each section once")
            current = sections.setdefault(m.group(1), [])
        elif current is None:
            raise _Refusal(
                f"{echo(line, 40)} before the first [section]: not a .fis file; allowed: a .fis "
                "file ([System] ...)"
            )
        else:
            current.append(line)
    if "System" not in sections:
        raise _Refusal("no [System] section; allowed: a .fis file ([System] ...)")
    return sections


def _fields(section: str, lines: Sequence[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for line in lines:
        key, sep, value = line.partition("=")
        if not sep:
            raise _Refusal(f"[{section}]: {echo(line, 40)} is not KEY=VALUE; allowed: KEY=VALUE")
        if key.strip() in out:
            raise _Refusal(
                f"[{section}]: key {echo(key.strip())} appears twice; allowed: each key once"
            )
        out[key.strip()] = value.strip()
    return out


def _string(value: str) -> str:
    v = value.strip()
    return v[1:-1] if len(v) >= 2 and v[0] == v[-1] == "'" else v


def _int(section: str, fields: dict[str, str], key: str) -> int:
    if key not in fields:
        raise _Refusal(f"[{section}] has no {key}; allowed: a [{section}] with {key}=N")
    text = fields[key]
    if len(text) > 10 or not re.fullmatch(r"[+-]?\d+", text.strip()):
        raise _Refusal(f"[{section}] {key}={echo(text)} is not allowed; allowed: a whole number")
    return int(text)


def _numbers(section: str, what: str, text: str) -> list[float]:
    inner = text.strip()
    if not (inner.startswith("[") and inner.endswith("]")):
        raise _Refusal(
            f"[{section}] {what}={echo(text)} is not allowed; allowed: a [list] of numbers"
        )
    try:
        return [float(v) for v in inner[1:-1].replace(",", " ").split()]
    except ValueError:
        raise _Refusal(
            f"[{section}] {what}={echo(text)} is not allowed; allowed: a [list] of numbers"
        ) from None


def _values(sections: dict[str, list[str]]) -> dict[str, Any]:
    system = _fields("System", sections["System"])
    kind = _string(system.get("Type", "")).lower()
    if kind != "mamdani":
        what = "a Sugeno system" if kind == "sugeno" else f"Type={echo(kind)}"
        raise _Refusal(f"{what}; allowed: a Mamdani system (Type='mamdani')")
    n_in, n_out = _int("System", system, "NumInputs"), _int("System", system, "NumOutputs")
    inputs = sorted(s for s in sections if re.fullmatch(r"Input\d+", s))
    outputs = sorted(s for s in sections if re.fullmatch(r"Output\d+", s))
    if (n_in, n_out) != (2, 1) or (len(inputs), len(outputs)) != (2, 1):
        raise _Refusal(
            f"{numbered(max(n_in, len(inputs)), 'input')} and "
            f"{numbered(max(n_out, len(outputs)), 'output')}; allowed: "
            "2 inputs (ΔTTR, ΔF̄) and 1 output (Δε)"
        )
    for key, want in _METHODS:
        got = _string(system.get(key, want)).lower()
        if got != want:
            raise _Refusal(f"{key}={echo(got)}; allowed: {want!r}")
    out: dict[str, Any] = {}
    for section, _var, prefix, (lo, hi) in _VARIABLES:
        if section not in sections:
            raise _Refusal(f"no [{section}] section; allowed: a .fis with [{section}]")
        fields = _fields(section, sections[section])
        rng = _numbers(section, "Range", fields.get("Range", "[]"))
        if rng != [lo, hi]:
            raise _Refusal(
                f"[{section}] Range={echo(fields.get('Range'))}; allowed: "
                f"[{_num(lo)} {_num(hi)}] (normalised inputs, Δε)"
            )
        n = _int(section, fields, "NumMFs")
        mfs = [k for k in fields if re.fullmatch(r"MF\d+", k)]
        if n != 5 or len(mfs) != 5:
            raise _Refusal(f"[{section}] has {max(n, len(mfs))} terms; allowed: 5 (NB NS ZE PS PB)")
        centres, sigmas = [], []
        for i in range(1, 6):
            spec = fields.get(f"MF{i}")
            if spec is None:
                raise _Refusal(f"[{section}] has no MF{i}; allowed: MF1 to MF5")
            m = re.fullmatch(r"'([^']*)'\s*:\s*'([^']*)'\s*,\s*(\[.*\])", spec)
            if not m:
                raise _Refusal(f"[{section}] MF{i}={echo(spec)}; allowed: 'name':'type',[params]")
            term, mf_type, params = m.groups()
            if mf_type != "gaussmf":
                raise _Refusal(
                    f"[{section}] term {i} ({echo(term)}) is {echo(mf_type)}; allowed: only "
                    "gaussmf terms"
                )
            ps = _numbers(section, f"MF{i}", params)
            if len(ps) != 2:
                raise _Refusal(
                    f"[{section}] MF{i} gaussmf has {len(ps)} parameters; allowed: [σ c]"
                )
            sigma, centre = ps
            if not sigma > 0:
                raise _Refusal(
                    f"[{section}] MF{i} ({echo(term)}) has σ = {sigma:g}; allowed: (0, 10]"
                )
            if not lo <= centre <= hi:
                raise _Refusal(
                    f"[{section}] MF{i} ({echo(term)}) is centred at {centre:g}; "
                    f"allowed: [{_num(lo)}, {_num(hi)}]"
                )
            centres.append(centre)
            sigmas.append(sigma)
        out[f"fuzzy.{prefix}_centres"] = tuple(centres)
        out[f"fuzzy.{prefix}_sigmas"] = tuple(sigmas)
    out["fuzzy.rules"] = _rules(sections.get("Rules", []), _int("System", system, "NumRules"))
    return out


_RULE = re.compile(
    r"(-?\d{1,9})\s+(-?\d{1,9})\s*,\s*(-?\d{1,9})\s*\(\s*([-+.\deE]{1,40})\s*\)\s*:\s*(\d{1,9})"
)
"""A rule line; its numbers have at most 9 digits (a longer one is refused with the line, not
converted: Python refuses integers over 4,300 digits)."""


def _rules(lines: Sequence[str], declared: int) -> tuple[str, ...]:
    if declared != len(lines) or len(lines) != 25:
        raise _Refusal(
            f"{len(lines)} rules (NumRules={declared}); allowed: 25, one per "
            "combination of the 5 ΔTTR and 5 ΔF̄ terms"
        )
    table: list[str | None] = [None] * 25
    for n, line in enumerate(lines, 1):
        m = _RULE.fullmatch(line)
        if not m:
            raise _Refusal(f"rule {n} {echo(line)}; allowed: 'i j, k (weight) : connective'")
        i, j, k = (int(g) for g in m.groups()[:3])
        weight, connective = float(m.group(4)), int(m.group(5))
        for var, idx in (("Input1", i), ("Input2", j), ("Output1", k)):
            if not 1 <= idx <= 5:
                what = "no term (0)" if idx == 0 else f"term {idx}"
                raise _Refusal(f"rule {n} names {what} of {var}; allowed: terms 1 to 5")
        if weight != 1.0:
            raise _Refusal(f"rule {n} has weight {weight:g}; allowed: 1")
        if connective != 1:
            raise _Refusal(f"rule {n} joins its inputs with OR (2); allowed: AND (1)")
        cell = 5 * (i - 1) + (j - 1)
        if table[cell] is not None:
            raise _Refusal(f"rule {n} repeats the cell (Input1 term {i}, Input2 term {j})")
        table[cell] = _LABELS[k - 1]
    return tuple(label for label in table if label is not None)
