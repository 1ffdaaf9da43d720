"""Edits of a fuzzy system's terms: each parameter's allowed range, a term's shape and parameters
changed, a term added or removed with the rules following (design section 9).

A variable is named by its index: 0 and 1 the inputs, 2 the output. The ranges a person may type
are those of :func:`param_range`: a position (a foot, a shoulder, a peak, a centre, a crossover)
within the variable's range and, for :data:`~.fuzzy_system.ORDERED_KINDS`, between its
neighbours (a ≤ b ≤ c (≤ d), the order :class:`~.fuzzy_system.Term` itself checks); a width
(:data:`~.fuzzy_system.WIDTHS`) in (0, the range's width]; a bell's slope in (0, 100]; a
sigmoid's slope within ±1000 per range width (steeper is a step); a Sugeno constant within the
output range, a plane's coefficients any number. A file may hold values outside these (a foot
beyond the range, as MATLAB users often write): they are kept as they are until edited. A
variable's range is edited by :mod:`.fuzzy_range`.

A removed term takes the rules that name it with it (they have no term to name any more; making
them "don't care" would widen them to every value of that input); the other rules keep their
terms, renumbered. Editing keeps between :data:`EDIT_TERMS` terms per variable.
"""

from __future__ import annotations

import dataclasses
import math

from rehab_dashboard.core.config.fuzzy_system import (
    BOUND,
    MF_PARAMS,
    ORDERED_KINDS,
    SUGENO_OUTPUTS,
    WIDTHS,
    FuzzySystem,
    Rule,
    Term,
    Variable,
)
from rehab_dashboard.core.errors import ConfigError

__all__ = [
    "EDIT_TERMS",
    "PARAM_NAMES",
    "added_term",
    "check_param",
    "kinds_of",
    "param_range",
    "range_text",
    "removed_term",
    "reshaped",
    "rules_naming",
    "term_place",
    "variable_of",
    "with_term",
    "with_variable",
]

EDIT_TERMS = (2, 9)
"""The fewest and most terms a variable keeps when terms are added or removed."""
PARAM_NAMES = {
    "trimf": ("a: left foot", "b: peak", "c: right foot"),
    "trapmf": ("a: left foot", "b: left shoulder", "c: right shoulder", "d: right foot"),
    "gaussmf": ("σ: width", "c: centre"),
    "gauss2mf": ("σ1: left width", "c1: left centre", "σ2: right width", "c2: right centre"),
    "gbellmf": ("a: width", "b: slope", "c: centre"),
    "sigmf": ("a: slope", "c: crossover"),
    "dsigmf": ("a1: slope 1", "c1: crossover 1", "a2: slope 2", "c2: crossover 2"),
    "psigmf": ("a1: slope 1", "c1: crossover 1", "a2: slope 2", "c2: crossover 2"),
    "pimf": ("a: left foot", "b: left shoulder", "c: right shoulder", "d: right foot"),
    "smf": ("a: foot", "b: shoulder"),
    "zmf": ("a: shoulder", "b: foot"),
    "constant": ("c: value",),
    "linear": ("p: × input 1", "q: × input 2", "r: constant"),
}
"""Each parameter of each kind, in MATLAB's order, as the editor names it."""
_SLOPES = {"sigmf": (0,), "dsigmf": (0, 2), "psigmf": (0, 2)}
_FREE = BOUND
"""The magnitude no parameter exceeds (the bound :class:`~.fuzzy_system.Term` checks)."""


def variable_of(system: FuzzySystem, v: int) -> Variable:
    """Variable ``v`` of ``system`` (0, 1: the inputs; 2: the output).

    Design section 9.

    Args:
        system: the fuzzy system.
        v: the variable's index.
    """
    return (*system.inputs, system.output)[v]


def kinds_of(system: FuzzySystem, v: int) -> dict[str, int]:
    """The kinds a term of variable ``v`` may take, with their parameter counts.

    Design section 9.

    Args:
        system: the fuzzy system.
        v: the variable's index.
    """
    return SUGENO_OUTPUTS if v == 2 and system.type == "sugeno" else MF_PARAMS


def param_range(
    kind: str, params: tuple[float, ...], i: int, span: tuple[float, float]
) -> tuple[float, float, bool]:
    """``(lo, hi, open)``: the values parameter ``i`` of a ``kind`` term may take, the others
    being ``params``, on a variable of range ``span`` (see the module's docstring); ``open``:
    ``lo`` itself is excluded (a width).

    Design section 9.

    Args:
        kind: the term's kind.
        params: its parameters now (MATLAB's order).
        i: the parameter's index.
        span: the variable's range.
    """
    lo, hi = span
    width = hi - lo
    if kind == "linear":
        return -_FREE, _FREE, False
    if i in WIDTHS.get(kind, ()):
        return 0.0, width, True
    if kind == "gbellmf" and i == 1:
        return 0.0, 100.0, True
    if i in _SLOPES.get(kind, ()):
        return -1000.0 / width, 1000.0 / width, False
    if kind in ORDERED_KINDS:
        below = max(lo, params[i - 1]) if i > 0 else lo
        above = min(hi, params[i + 1]) if i + 1 < MF_PARAMS[kind] else hi
        if below > above:  # neighbours outside the range: their order alone
            below = params[i - 1] if i > 0 else -_FREE
            above = params[i + 1] if i + 1 < MF_PARAMS[kind] else _FREE
        return below, above, False
    return lo, hi, False


def range_text(bounds: tuple[float, float, bool]) -> str:
    """``[lo, hi]`` (``(lo, hi]`` when ``lo`` is excluded; ``any number`` when unbounded).

    Design section 9.

    Args:
        bounds: what :func:`param_range` returns.
    """
    lo, hi, open_ = bounds
    if lo <= -_FREE and hi >= _FREE:
        return "any number"
    return f"{'(' if open_ else '['}{lo:.6g}, {hi:.6g}]"


def check_param(where: str, bounds: tuple[float, float, bool], value: float) -> float:
    """``value`` if it is within ``bounds`` (:func:`param_range`), else :class:`ConfigError`
    in one line naming ``where`` (the field), the value and the range.

    Design section 9.

    Args:
        where: the field, as the refusal names it.
        bounds: its allowed range.
        value: the value typed.
    """
    lo, hi, open_ = bounds
    inside = math.isfinite(value) and (lo < value if open_ else lo <= value) and value <= hi
    if not inside:
        raise ConfigError(f"{where}: {value:.6g} is out of range; allowed: {range_text(bounds)}")
    return value


def with_term(system: FuzzySystem, v: int, t: int, term: Term) -> FuzzySystem:
    """``system`` with term ``t`` (0-based) of variable ``v`` replaced by ``term`` (checked as
    any system is).

    Design section 9.

    Args:
        system: the fuzzy system.
        v: the variable's index.
        t: the term's index.
        term: the new term.
    """
    var = variable_of(system, v)
    terms = (*var.terms[:t], term, *var.terms[t + 1 :])
    return with_variable(system, v, dataclasses.replace(var, terms=terms), system.rules)


def with_variable(
    system: FuzzySystem, v: int, var: Variable, rules: tuple[Rule, ...]
) -> FuzzySystem:
    """``system`` with variable ``v`` replaced by ``var`` and its rules by ``rules`` (checked as
    any system is).

    Design section 9.

    Args:
        system: the fuzzy system.
        v: the variable's index.
        var: the new variable.
        rules: the new rules.
    """
    inputs = list(system.inputs)
    if v < 2:
        inputs[v] = var
    output = var if v == 2 else system.output
    return dataclasses.replace(system, inputs=(inputs[0], inputs[1]), output=output, rules=rules)


def term_place(kind: str, params: tuple[float, ...]) -> tuple[float, float]:
    """(centre, spread) of a term: where it peaks (a sigmoid's crossover, a constant's value, a
    plane's constant) and how far from there μ is about ½.

    Design section 9.

    Args:
        kind: the term's kind.
        params: its parameters (MATLAB's order, as many as the kind takes).
    """
    p = params
    if kind in ("trimf", "gbellmf"):
        c = p[1] if kind == "trimf" else p[2]
        return c, ((p[2] - p[0]) / 4 if kind == "trimf" else p[0])
    if kind in ("trapmf", "pimf"):
        return (p[1] + p[2]) / 2, ((p[2] + p[3]) - (p[0] + p[1])) / 4
    if kind == "gaussmf":
        return p[1], 1.1774 * p[0]
    if kind == "gauss2mf":
        return (p[1] + p[3]) / 2, abs(p[3] - p[1]) / 2 + 1.1774 * (p[0] + p[2]) / 2
    if kind in ("dsigmf", "psigmf", "smf", "zmf"):
        c1, c2 = (p[1], p[3]) if kind in ("dsigmf", "psigmf") else (p[0], p[1])
        return (c1 + c2) / 2, abs(c2 - c1) / 2
    if kind == "linear":
        return p[2], 0.0
    return p[-1] if kind == "sigmf" else p[0], 0.0  # sigmf's crossover, a constant's value


def _is_position(kind: str, i: int) -> bool:
    """Whether parameter ``i`` of a ``kind`` term is a place on the variable's axis."""
    return not (
        kind == "linear"
        or i in WIDTHS.get(kind, ())
        or i in _SLOPES.get(kind, ())
        or (kind == "gbellmf" and i == 1)
    )


def _nice(x: float, width: float) -> float:
    step = 10.0 ** (math.floor(math.log10(width)) - 3)
    return float(f"{round(x / step) * step:.12g}")


def reshaped(term: Term, kind: str, span: tuple[float, float]) -> Term:
    """``term`` as a ``kind`` term at about the same place and of about the same width (on a
    variable of range ``span``; positions kept within it).

    Design section 9.

    Args:
        term: the term now.
        kind: its new kind (a key of :data:`PARAM_NAMES`).
        span: the variable's range.
    """
    lo, hi = span
    width = hi - lo
    m, s = term_place(term.kind, term.params[: len(PARAM_NAMES[term.kind])])
    m = min(max(m, lo), hi)
    s = min(max(s, width / 50), width / 2)
    a = 4.0 / s  # a sigmoid rising from μ ≈ 0.12 to 0.88 over m ± s/2
    new = {
        "trimf": (m - 2 * s, m, m + 2 * s),
        "trapmf": (m - 1.5 * s, m - 0.5 * s, m + 0.5 * s, m + 1.5 * s),
        "gaussmf": (s / 1.1774, m),
        "gauss2mf": (s / 2.3548, m - s / 2, s / 2.3548, m + s / 2),
        "gbellmf": (s, 2.0, m),
        "sigmf": (a, m),
        "dsigmf": (a, m - s, a, m + s),
        "psigmf": (a, m - s, -a, m + s),
        "pimf": (m - 1.5 * s, m - 0.5 * s, m + 0.5 * s, m + 1.5 * s),
        "smf": (m - s, m + s),
        "zmf": (m - s, m + s),
        "constant": (m,),
        "linear": (0.0, 0.0, m),
    }[kind]
    positions = [i for i in range(len(new)) if _is_position(kind, i)]
    out = [_nice(x, width) for x in new]  # positions within the range, after rounding
    return Term(term.name, kind, tuple(min(max(x, lo), hi) if i in positions else x
                                       for i, x in enumerate(out)))  # fmt: skip


def rules_naming(system: FuzzySystem, v: int, t: int) -> list[int]:
    """The indices of the rules that name term ``t`` of variable ``v`` (NOT that term too).

    Design section 9.

    Args:
        system: the fuzzy system.
        v: the variable's index.
        t: the term's index.
    """
    return [n for n, r in enumerate(system.rules) if abs((*r.antecedent, r.consequent)[v]) == t + 1]


def _count(system: FuzzySystem, v: int, n: int, verb: str) -> None:
    var = variable_of(system, v)
    fewest, most = EDIT_TERMS
    if not fewest <= n <= most:
        raise ConfigError(
            f"{var.name}: {verb} a term leaves {n} term{'' if n == 1 else 's'}; allowed: "
            f"{fewest} to {most} terms per variable"
        )


def added_term(system: FuzzySystem, v: int) -> FuzzySystem:
    """``system`` with a new last term on variable ``v``: a ``trimf`` peaking in the middle of
    its range, half its width wide at the foot (a Sugeno output: a constant at the middle),
    named ``T<n>``; no rule names it yet.

    Design section 9.

    Args:
        system: the fuzzy system.
        v: the variable's index.
    """
    var = variable_of(system, v)
    _count(system, v, len(var.terms) + 1, "adding")
    names = {t.name for t in var.terms}
    k = len(var.terms) + 1
    while f"T{k}" in names:
        k += 1
    lo, hi = var.range
    mid = (lo + hi) / 2
    if kinds_of(system, v) is SUGENO_OUTPUTS:
        term = Term(f"T{k}", "constant", (_nice(mid, hi - lo),))
    else:
        q = (hi - lo) / 4
        term = Term(f"T{k}", "trimf", tuple(_nice(x, hi - lo) for x in (mid - q, mid, mid + q)))
    grown = dataclasses.replace(var, terms=(*var.terms, term))
    return with_variable(system, v, grown, system.rules)


def removed_term(system: FuzzySystem, v: int, t: int) -> FuzzySystem:
    """``system`` without term ``t`` of variable ``v`` and without the rules that name it (see
    the module's docstring); the other rules' terms of ``v`` renumbered.

    Design section 9.

    Args:
        system: the fuzzy system.
        v: the variable's index.
        t: the term's index.
    """
    var = variable_of(system, v)
    _count(system, v, len(var.terms) - 1, "removing")
    gone = set(rules_naming(system, v, t))
    if len(gone) == len(system.rules):
        raise ConfigError(
            f"{var.name}: removing {var.terms[t].name!r} would remove every rule (each names "
            "it); allowed: a term some rule does not name"
        )

    def shift(k: int) -> int:
        return k - 1 if k > t + 1 else (k + 1 if k < -(t + 1) else k)

    rules = []
    for n, r in enumerate(system.rules):
        if n in gone:
            continue
        a1, a2, c = (shift(k) if i == v else k for i, k in enumerate((*r.antecedent, r.consequent)))
        rules.append(dataclasses.replace(r, antecedent=(a1, a2), consequent=c))
    kept = dataclasses.replace(var, terms=var.terms[:t] + var.terms[t + 1 :])
    return with_variable(system, v, kept, tuple(rules))
