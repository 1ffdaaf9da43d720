"""The design's 5×5 system as a :class:`FuzzySystem`, and back (design section 9).

:func:`design_system` writes the rules and Gaussian terms of a config's ``fuzzy`` group as the
general system MATLAB would hold; :func:`design_form` recognises such a system (five ``gaussmf``
terms per variable on the ranges [-1, 1], [-1, 1], [-0.5, 0.5], min/max/min/max/centroid, 25 AND
rules of weight 1, one per cell, no NOT, no "don't care") and gives back its rules and terms, so
the evaluator keeps its exact compiled centroid for it. :func:`system_of` is the system a config
runs: ``fuzzy.system`` when set, else the design's one from ``fuzzy.rules`` and the terms.
"""

from __future__ import annotations

import functools

from rehab_dashboard.core.config import FuzzyParams
from rehab_dashboard.core.config.fuzzy_system import (
    FuzzySystem,
    Rule,
    Term,
    Variable,
    parse_system,
)
from rehab_dashboard.core.recovery.terms import LABELS, Terms, fuzzy_terms

__all__ = ["DESIGN_METHODS", "DESIGN_VARIABLES", "design_form", "design_system", "system_of"]

DESIGN_VARIABLES = (("dTTR", (-1.0, 1.0)), ("dFmean", (-1.0, 1.0)), ("depsilon", (-0.5, 0.5)))
"""The names the design's variables are written with, and their ranges."""
DESIGN_METHODS = ("min", "max", "min", "max", "centroid")
"""AND, OR, implication, aggregation, defuzzification of the design's system."""
_SIGMA_RANGE = (1e-6, 10.0)


@functools.lru_cache(maxsize=64)
def design_system(
    rules: tuple[str, ...], terms: Terms, name: str = "rehab_recovery"
) -> FuzzySystem:
    """The design's system with ``rules`` (25 labels, row-major) and ``terms`` (design section 9).

    Args:
        rules: the 25 labels of the rule table (rows ΔTTR, columns ΔF̄, NB → PB).
        terms: the Gaussian terms of the three variables.
        name: the system's name.
    """
    pairs = (
        (terms.ttr_centres, terms.ttr_sigmas),
        (terms.force_centres, terms.force_sigmas),
        (terms.output_centres, terms.output_sigmas),
    )
    variables = [
        Variable(
            var,
            rng,
            tuple(Term(lab, "gaussmf", (s, c)) for lab, c, s in zip(LABELS, cs, ss, strict=True)),
        )
        for (var, rng), (cs, ss) in zip(DESIGN_VARIABLES, pairs, strict=True)
    ]
    table = tuple(
        Rule((i + 1, j + 1), LABELS.index(rules[5 * i + j]) + 1) for i in range(5) for j in range(5)
    )
    return FuzzySystem.build(name, "mamdani", DESIGN_METHODS, variables[:2], variables[2], table)


def design_form(s: FuzzySystem) -> tuple[tuple[str, ...], Terms] | None:
    """``(rules, terms)`` when ``s`` is the design's shape (see the module's docstring), else
    None (design section 9).

    Args:
        s: the fuzzy system.
    """
    methods = (s.and_method, s.or_method, s.imp_method, s.agg_method, s.defuzz_method)
    if s.type != "mamdani" or methods != DESIGN_METHODS or len(s.rules) != 25:
        return None
    cols: list[tuple[float, ...]] = []
    for var, (_name, rng) in zip((*s.inputs, s.output), DESIGN_VARIABLES, strict=True):
        if var.range != rng or len(var.terms) != 5:
            return None
        if any(t.kind != "gaussmf" for t in var.terms):
            return None
        sig = tuple(t.params[0] for t in var.terms)
        cen = tuple(t.params[1] for t in var.terms)
        if not all(rng[0] <= c <= rng[1] for c in cen):
            return None
        if not all(_SIGMA_RANGE[0] <= v <= _SIGMA_RANGE[1] for v in sig):
            return None
        cols += [cen, sig]
    table: list[str | None] = [None] * 25
    for r in s.rules:
        (i, j), k = r.antecedent, r.consequent
        if r.weight != 1.0 or r.connection != 1 or min(i, j, k) < 1:
            return None
        if table[5 * (i - 1) + (j - 1)] is not None:
            return None
        table[5 * (i - 1) + (j - 1)] = LABELS[k - 1]
    return tuple(t for t in table if t is not None), Terms(*cols)


def system_of(p: FuzzyParams | None) -> FuzzySystem:
    """The system a config's ``fuzzy`` group runs (design section 9).

    Args:
        p: the ``fuzzy`` group (None: the defaults).
    """
    if p is not None and p.system:
        return parse_system(p.system)
    rules = tuple(p.rules) if p is not None else tuple(FuzzyParams().rules)
    return design_system(rules, fuzzy_terms(p))
