"""Reading MATLAB's .fis text (Fuzzy Logic Toolbox) into a :class:`FuzzySystem`.

The format, as MATLAB's ``writefis`` and Fuzzy Logic Designer save it::

    [System]    Name, Type ('mamdani' | 'sugeno'), Version, NumInputs, NumOutputs, NumRules,
                AndMethod, OrMethod, ImpMethod, AggMethod, DefuzzMethod
    [Input1]    Name, Range=[lo hi], NumMFs=N, MF1='name':'trimf',[a b c] ... MFN
    [Input2]    the same
    [Output1]   the same (a Sugeno output's terms are 'constant',[c] or 'linear',[p q r])
    [Rules]     "a1 a2, c (weight) : connection" per rule: term numbers from 1, negative for
                NOT, 0 for "don't care"; connection 1 AND, 2 OR

Only two inputs and one output are taken; anything else is refused in one line naming the part of
the file and what is allowed (:class:`Refusal`, turned into a ``FisError`` by the caller). Method
and membership names are case-insensitive, as MATLAB reads them. Values the system itself refuses
(a ``trimf`` whose a > b, a rule naming a term that does not exist) come from
:class:`~rehab_dashboard.core.config.fuzzy_system.FuzzySystem`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fields import echo
from rehab_dashboard.core.config.fuzzy_system import FuzzySystem, Rule, Term, Variable
from rehab_dashboard.core.words import numbered

__all__ = ["Refusal", "parse_fis"]


class Refusal(Exception):
    """A reason the text is not a usable .fis (the message is one line)."""


def parse_fis(text: str) -> FuzzySystem:
    """The two-input, one-output system of a .fis text; :class:`Refusal` (one line) otherwise.

    Design section 9 (the evaluator of any such system).

    Args:
        text: the whole file's text.
    """
    sections = _sections(text)
    system = _fields("System", sections["System"])
    kind = _string(system.get("Type", "")).lower()
    if kind not in ("mamdani", "sugeno"):
        raise Refusal(f"Type={echo(kind)}; allowed: 'mamdani' | 'sugeno'")
    n_in, n_out = _int("System", system, "NumInputs"), _int("System", system, "NumOutputs")
    inputs = sorted(s for s in sections if re.fullmatch(r"Input\d+", s))
    outputs = sorted(s for s in sections if re.fullmatch(r"Output\d+", s))
    if (n_in, n_out) != (2, 1) or (len(inputs), len(outputs)) != (2, 1):
        raise Refusal(
            f"{numbered(max(n_in, len(inputs)), 'input')} and "
            f"{numbered(max(n_out, len(outputs)), 'output')}; allowed: "
            "2 inputs (ΔTTR, ΔF̄) and 1 output (Δε)"
        )
    defaults = ("min", "max", "min", "max", "centroid")
    if kind == "sugeno":
        defaults = ("prod", "probor", "prod", "sum", "wtaver")
    keys = ("AndMethod", "OrMethod", "ImpMethod", "AggMethod", "DefuzzMethod")
    methods = [_string(system.get(k, d)).lower() for k, d in zip(keys, defaults, strict=True)]
    variables = [_variable(sections, name) for name in ("Input1", "Input2", "Output1")]
    rules = _rules(sections.get("Rules", []), _int("System", system, "NumRules"))
    try:
        return FuzzySystem.build(
            _string(system.get("Name", "fis")), kind, methods, variables[:2], variables[2], rules
        )
    except ConfigError as exc:
        raise Refusal(str(exc).removeprefix("fuzzy.system: ")) from None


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
                raise Refusal(f"section [{m.group(1)}] appears twice; allowed: each section once")
            current = sections.setdefault(m.group(1), [])
        elif current is None:
            raise Refusal(
                f"{echo(line, 40)} before the first [section]: not a .fis file; allowed: a .fis "
                "file ([System] ...)"
            )
        else:
            current.append(line)
    if "System" not in sections:
        raise Refusal("no [System] section; allowed: a .fis file ([System] ...)")
    return sections


def _fields(section: str, lines: Sequence[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for line in lines:
        key, sep, value = line.partition("=")
        if not sep:
            raise Refusal(f"[{section}]: {echo(line, 40)} is not KEY=VALUE; allowed: KEY=VALUE")
        if key.strip() in out:
            raise Refusal(
                f"[{section}]: key {echo(key.strip())} appears twice; allowed: each key once"
            )
        out[key.strip()] = value.strip()
    return out


def _string(value: str) -> str:
    v = value.strip()
    return v[1:-1] if len(v) >= 2 and v[0] == v[-1] == "'" else v


def _int(section: str, fields: dict[str, str], key: str) -> int:
    if key not in fields:
        raise Refusal(f"[{section}] has no {key}; allowed: a [{section}] with {key}=N")
    text = fields[key]
    if len(text) > 10 or not re.fullmatch(r"[+-]?\d+", text.strip()):
        raise Refusal(f"[{section}] {key}={echo(text)} is not allowed; allowed: a whole number")
    return int(text)


def _numbers(section: str, what: str, text: str) -> list[float]:
    inner = text.strip()
    if not (inner.startswith("[") and inner.endswith("]")) or len(inner) > 2000:
        raise Refusal(
            f"[{section}] {what}={echo(text)} is not allowed; allowed: a [list] of numbers"
        )
    try:
        return [float(v) for v in inner[1:-1].replace(",", " ").split()]
    except ValueError:
        raise Refusal(
            f"[{section}] {what}={echo(text)} is not allowed; allowed: a [list] of numbers"
        ) from None


_MF = re.compile(r"'([^']*)'\s*:\s*'([^']*)'\s*,\s*(\[.*\])")


def _variable(sections: dict[str, list[str]], section: str) -> Variable:
    if section not in sections:
        raise Refusal(f"no [{section}] section; allowed: a .fis with [{section}]")
    fields = _fields(section, sections[section])
    rng = _numbers(section, "Range", fields.get("Range", "[]"))
    if len(rng) != 2:
        raise Refusal(f"[{section}] Range={echo(fields.get('Range'))}; allowed: [lo hi]")
    n = _int(section, fields, "NumMFs")
    mfs = [k for k in fields if re.fullmatch(r"MF\d+", k)]
    if n != len(mfs):
        raise Refusal(f"[{section}] NumMFs={n} but {numbered(len(mfs), 'term')}; allowed: equal")
    terms = []
    for i in range(1, n + 1):
        spec = fields.get(f"MF{i}")
        if spec is None:
            raise Refusal(f"[{section}] has no MF{i}; allowed: MF1 to MF{n}")
        m = _MF.fullmatch(spec)
        if not m:
            raise Refusal(f"[{section}] MF{i}={echo(spec)}; allowed: 'name':'type',[params]")
        name, kind, params = m.groups()
        terms.append(Term(name, kind.lower(), tuple(_numbers(section, f"MF{i}", params))))
    return Variable(_string(fields.get("Name", section)), (rng[0], rng[1]), tuple(terms))


_RULE = re.compile(
    r"(-?\d{1,9})\s+(-?\d{1,9})\s*,\s*(-?\d{1,9})\s*\(\s*([-+.\deE]{1,40})\s*\)\s*:\s*(\d{1,9})"
)
"""A rule line; its numbers have at most 9 digits (a longer one is refused with the line, not
converted: Python refuses integers over 4,300 digits)."""


def _rules(lines: Sequence[str], declared: int) -> tuple[Rule, ...]:
    if declared != len(lines):
        raise Refusal(
            f"{numbered(len(lines), 'rule')} (NumRules={declared}); allowed: as many as NumRules"
        )
    out = []
    for n, line in enumerate(lines, 1):
        m = _RULE.fullmatch(line)
        if not m:
            raise Refusal(f"rule {n} {echo(line)}; allowed: 'i j, k (weight) : connective'")
        a1, a2, c, conn = (int(g) for g in m.group(1, 2, 3, 5))
        try:
            weight = float(m.group(4))
        except ValueError:
            raise Refusal(
                f"rule {n} weight {echo(m.group(4))}; allowed: a number in [0, 1]"
            ) from None
        out.append(Rule((a1, a2), c, weight, conn))
    return tuple(out)
