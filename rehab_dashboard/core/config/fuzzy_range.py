"""The range [lo, hi] of a fuzzy system's variable, edited one end at a time (design section 9).

A variable is named by its index, as in :mod:`.fuzzy_edit` (0 and 1 the inputs, 2 the output).
An end may take any finite value within ±:data:`~.fuzzy_system.BOUND` that keeps lo < hi and the
range at least :data:`~.fuzzy_system.MIN_WIDTH` wide (the checks :class:`~.fuzzy_system.Variable`
makes).
The terms' parameters are kept as they are, as MATLAB keeps them when a range changes: a system
is valid with parameters beyond its ranges (a foot outside the range is common in MATLAB's own
files), the evaluator clips each input to its range and samples a Mamdani output on its range,
so a new range neither changes nor refuses any term. What changes is what the fields allow
(:func:`~.fuzzy_edit.param_range` is relative to the range) and what is drawn;
:func:`beyond_range` names the terms whose place then lies outside the range (a term wholly
outside an input's range never fires; outside a Mamdani output's range it adds nothing), so the
editor can say so.
"""

from __future__ import annotations

import dataclasses
import math

from rehab_dashboard.core.config.fuzzy_edit import (
    PARAM_NAMES,
    term_place,
    variable_of,
    with_variable,
)
from rehab_dashboard.core.config.fuzzy_system import BOUND, MIN_WIDTH, FuzzySystem, Variable
from rehab_dashboard.core.errors import ConfigError

__all__ = ["MIN_WIDTH", "RANGE_ENDS", "beyond_range", "end_range", "with_range"]

RANGE_ENDS = ("lo", "hi")
"""The names of a range's two ends, as the editor's fields and refusals give them."""


def end_range(span: tuple[float, float], end: int) -> str:
    """The values end ``end`` (0: lo, 1: hi) of a range ``span`` may take, the other end kept:
    ``[-1e+12, hi), at least 1e-09 below hi`` for lo, ``(lo, 1e+12], at least 1e-09 above lo``
    for hi (:data:`MIN_WIDTH`).

    Design section 9.

    Args:
        span: the variable's range now.
        end: 0 for lo, 1 for hi.
    """
    lo, hi = span
    if end == 0:
        return f"[{-BOUND:.6g}, {hi:.6g}), at least {MIN_WIDTH:g} below hi"
    return f"({lo:.6g}, {BOUND:.6g}], at least {MIN_WIDTH:g} above lo"


def with_range(system: FuzzySystem, v: int, end: int, value: float) -> FuzzySystem:
    """``system`` with end ``end`` of variable ``v``'s range at ``value``, every term and rule
    kept as it is (see the module's docstring); :class:`ConfigError` in one line naming the
    variable's end, the value and :func:`end_range` when ``value`` is not finite, beyond the
    bound or not :data:`MIN_WIDTH` or more on its side of the other end.

    Design section 9.

    Args:
        system: the fuzzy system.
        v: the variable's index.
        end: 0 for lo, 1 for hi.
        value: the new end, in the variable's unit.
    """
    var = variable_of(system, v)
    lo, hi = var.range
    a, b = (value, hi) if end == 0 else (lo, value)
    inside = math.isfinite(value) and -BOUND <= value <= BOUND and b - a >= MIN_WIDTH
    if not inside:
        raise ConfigError(
            f"{var.name} range {RANGE_ENDS[end]}: {value:.6g} is out of range; allowed: "
            f"{end_range(var.range, end)}"
        )
    span = (float(a), float(b))
    return with_variable(system, v, dataclasses.replace(var, range=span), system.rules)


def beyond_range(var: Variable) -> list[str]:
    """The names of ``var``'s terms whose place (a peak, a centre, a crossover, a constant;
    :func:`~.fuzzy_edit.term_place`) lies outside its range, in term order; a ``linear`` output
    term has no place on the range.

    Design section 9.

    Args:
        var: the variable.
    """
    lo, hi = var.range
    out = []
    for t in var.terms:
        centre = term_place(t.kind, t.params[: len(PARAM_NAMES[t.kind])])[0]
        if t.kind != "linear" and not lo <= centre <= hi:
            out.append(t.name)
    return out
