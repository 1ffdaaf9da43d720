"""The reference evaluator: the same Mamdani system through ``skfuzzy.control`` (slow; for checks).

Built on the very same sampled universes and terms as
:func:`~rehab_dashboard.core.recovery.evaluate`, which agrees with it to rounding error
(measured ≤ 2e-14).
"""

from __future__ import annotations

import functools
import threading
from typing import Any

from skfuzzy import gaussmf

from rehab_dashboard.core.recovery.terms import (
    DEFAULT_RULES,
    DEFAULT_TERMS,
    INPUT_UNIVERSE,
    LABELS,
    OUTPUT_UNIVERSE,
    Terms,
    fuzzy_terms,
    inputs,
    validate_rules,
)

__all__ = ["evaluate_reference"]

_REFERENCE_LOCK = threading.Lock()


@functools.lru_cache(maxsize=16)
def _reference_system(rules: tuple[str, ...], terms: Terms = DEFAULT_TERMS) -> Any:
    """The same system as a ``skfuzzy.control.ControlSystem`` on the same sampled universes."""
    from skfuzzy import control as ctrl  # imported here: it pulls in networkx

    t = ctrl.Antecedent(INPUT_UNIVERSE, "d_ttr")
    f = ctrl.Antecedent(INPUT_UNIVERSE, "d_force")
    out = ctrl.Consequent(OUTPUT_UNIVERSE, "d_epsilon", defuzzify_method="centroid")
    for i, label in enumerate(LABELS):
        t[label] = gaussmf(INPUT_UNIVERSE, terms.ttr_centres[i], terms.ttr_sigmas[i])
        f[label] = gaussmf(INPUT_UNIVERSE, terms.force_centres[i], terms.force_sigmas[i])
        out[label] = gaussmf(OUTPUT_UNIVERSE, terms.output_centres[i], terms.output_sigmas[i])
    table = [
        ctrl.Rule(t[row] & f[col], out[rules[5 * i + j]])
        for i, row in enumerate(LABELS)
        for j, col in enumerate(LABELS)
    ]
    return ctrl.ControlSystem(table)


def evaluate_reference(
    x_t: float, x_f: float, rules: Any = DEFAULT_RULES, *, terms: Any = None
) -> float:
    """:func:`evaluate` of the scalar inputs ``x_t``, ``x_f`` with the rule table ``rules`` and
    the ``terms`` through ``skfuzzy.control`` (slow; for checking).

    Inputs are clipped to [-1, 1] (skfuzzy's ``clip_to_bounds``). The control system is built
    once per rule table.

    Design section 9.
    """
    from skfuzzy import control as ctrl

    table = validate_rules(rules)
    xt, xf, shape = inputs(x_t, x_f)
    if shape != ():
        raise ValueError("evaluate_reference takes scalar inputs")
    system = _reference_system(table, fuzzy_terms(terms))
    with _REFERENCE_LOCK:
        sim = ctrl.ControlSystemSimulation(system, cache=False)
        sim.input["d_ttr"] = float(xt[0])
        sim.input["d_force"] = float(xf[0])
        sim.compute()
        return float(sim.output["d_epsilon"])
