"""Edits of a fuzzy system's terms (``core.config.fuzzy_edit``) on the real MATLAB-written files:
every shape on every variable is a valid system, a parameter's range agrees with the order the
system itself checks, a removed term takes exactly the rules naming it and renumbers the others,
and the rules' firing strengths are the plain reference's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fis_reference import strengths as reference_strengths

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fuzzy_edit import (
    EDIT_TERMS,
    PARAM_NAMES,
    added_term,
    check_param,
    kinds_of,
    param_range,
    removed_term,
    reshaped,
    rules_naming,
    variable_of,
    with_term,
)
from rehab_dashboard.core.config.fuzzy_system import MF_PARAMS, Term
from rehab_dashboard.core.recovery.general import rule_strengths

FIS = Path(__file__).parent / "data" / "fis"


def _systems():
    from rehab_dashboard.library.fis import fis_system

    out = []
    for path in sorted(FIS.glob("*.fis")):
        try:
            out.append(fis_system(path.read_text()))
        except ConfigError:  # the files of other shapes (3 inputs, 3 outputs)
            continue
    assert len(out) >= 12
    return out


SYSTEMS = _systems()


@pytest.mark.parametrize("system", SYSTEMS, ids=[s.name + s.type for s in SYSTEMS])
def test_every_shape_on_every_variable_is_a_valid_system(system) -> None:
    """Each term reshaped to each kind its variable may take is a system the config accepts,
    with its positions within the variable's range and each parameter within its own range."""
    for v in range(3):
        var = variable_of(system, v)
        for t, term in enumerate(var.terms):
            for kind in kinds_of(system, v):
                new = reshaped(term, kind, var.range)
                assert new.name == term.name and len(new.params) == len(PARAM_NAMES[kind])
                with_term(system, v, t, new)  # checked as any system is: raises if not valid
                for i, value in enumerate(new.params):
                    lo, hi, open_ = param_range(kind, new.params, i, var.range)
                    assert (lo < value if open_ else lo <= value) and value <= hi, (kind, i)


def test_a_range_is_the_order_the_system_checks() -> None:
    """A trimf's peak may go from its left foot to its right one: the bounds are taken, a value
    just beyond is refused by the range, and the system's own check refuses it too."""
    system = SYSTEMS[0]
    v, t = 0, 0
    var = variable_of(system, v)
    lo, hi = var.range
    w = hi - lo
    term = Term("x", "trimf", (lo + 0.2 * w, lo + 0.5 * w, lo + 0.7 * w))
    bounds = param_range("trimf", term.params, 1, var.range)
    assert bounds == (term.params[0], term.params[2], False)
    for value in bounds[:2]:
        check_param("b", bounds, value)
        with_term(system, v, t, Term("x", "trimf", (term.params[0], value, term.params[2])))
    beyond = term.params[2] + 0.01 * w
    with pytest.raises(ConfigError, match=r"^b: .* is out of range; allowed: \[.*\]$"):
        check_param("b", bounds, beyond)
    with pytest.raises(ConfigError, match="a ≤ b ≤ c"):
        with_term(system, v, t, Term("x", "trimf", (term.params[0], beyond, term.params[2])))
    assert param_range("trimf", term.params, 0, var.range) == (lo, term.params[1], False)
    width = param_range("gaussmf", (0.1, 0.0), 0, var.range)
    assert width == (0.0, w, True)
    with pytest.raises(ConfigError, match=r"allowed: \(0, "):
        check_param("σ", width, 0.0)


@pytest.mark.parametrize("system", SYSTEMS, ids=[s.name + s.type for s in SYSTEMS])
def test_a_removed_term_takes_its_rules_and_renumbers_the_others(system) -> None:
    """Every other rule names the same terms (by name, NOT kept) after a term is removed."""

    def named(s, r):
        out = []
        for v, k in enumerate((*r.antecedent, r.consequent)):
            var = variable_of(s, v)
            out.append((k < 0, var.terms[abs(k) - 1].name) if k else None)
        return [*out, r.weight, r.connection]

    for v in range(3):
        var = variable_of(system, v)
        if not EDIT_TERMS[0] < len(var.terms) <= EDIT_TERMS[1] + 1:
            continue
        for t in range(len(var.terms)):
            gone = rules_naming(system, v, t)
            if len(gone) == len(system.rules):
                with pytest.raises(ConfigError, match="would remove every rule"):
                    removed_term(system, v, t)
                continue
            new = removed_term(system, v, t)
            kept = [r for n, r in enumerate(system.rules) if n not in gone]
            assert [named(new, r) for r in new.rules] == [named(system, r) for r in kept]
            assert len(variable_of(new, v).terms) == len(var.terms) - 1


def test_terms_are_kept_between_two_and_nine() -> None:
    system = SYSTEMS[0]
    grown = system
    while len(grown.inputs[0].terms) < EDIT_TERMS[1]:
        grown = added_term(grown, 0)
    assert grown.rules == system.rules
    assert [t.name for t in grown.inputs[0].terms[len(system.inputs[0].terms) :]] == [
        f"T{k}" for k in range(len(system.inputs[0].terms) + 1, EDIT_TERMS[1] + 1)
    ]
    with pytest.raises(ConfigError, match="adding a term leaves 10 terms; allowed: 2 to 9"):
        added_term(grown, 0)


@pytest.mark.parametrize("system", SYSTEMS, ids=[s.name + s.type for s in SYSTEMS])
def test_rule_strengths_are_the_plain_reference(system) -> None:
    rng = np.random.default_rng(7)
    (a0, a1), (b0, b1) = system.inputs[0].range, system.inputs[1].range
    for x1, x2 in zip(rng.uniform(a0, a1, 20), rng.uniform(b0, b1, 20), strict=True):
        got = rule_strengths(system, float(x1), float(x2))
        assert np.allclose(got, reference_strengths(system, float(x1), float(x2)), atol=1e-12)
    lo = rule_strengths(system, a0 - 5 * (a1 - a0), b0)  # clipped to the range
    assert np.array_equal(lo, rule_strengths(system, a0, b0))
    assert set(MF_PARAMS) <= set(PARAM_NAMES)
