"""Edits of a fuzzy system's terms (``core.config.fuzzy_edit``) on the real MATLAB-written files:
every shape on every variable is a valid system, a parameter's range agrees with the order the
system itself checks, a removed term takes exactly the rules naming it and renumbers the others,
a variable's range edited keeps every term and rule (exported and read back the same, evaluated
as the plain reference evaluates it), and the rules' firing strengths are the plain reference's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fis_reference import evaluate as reference_evaluate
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
from rehab_dashboard.core.config.fuzzy_range import (
    MIN_WIDTH,
    beyond_range,
    end_range,
    with_range,
)
from rehab_dashboard.core.config.fuzzy_system import MF_PARAMS, Term, parse_system, system_json
from rehab_dashboard.core.recovery.general import DEFAULT_SAMPLES, evaluate_general, rule_strengths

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


def _ranged(system):
    """``system`` with each variable's range narrowed from below by a quarter of its width and
    widened above by half of it (lo edited, then hi)."""
    for v in range(3):
        lo, hi = variable_of(system, v).range
        w = hi - lo
        system = with_range(system, v, 0, lo + 0.25 * w)
        system = with_range(system, v, 1, hi + 0.5 * w)
    return system


@pytest.mark.parametrize("system", SYSTEMS, ids=[s.name + s.type for s in SYSTEMS])
def test_a_range_edited_keeps_the_terms_and_exports_and_reads_back_the_same(system) -> None:
    """After both ends of every variable's range are edited the terms and rules are the file's
    (MATLAB keeps the parameters), the ranges are the typed ones, the config's JSON reads back the
    same system, and .fis export → import → export is the same bytes."""
    from rehab_dashboard.library.fis import fis_system, fis_text

    new = _ranged(system)
    for v in range(3):
        old, var = variable_of(system, v), variable_of(new, v)
        lo, hi = old.range
        assert var.range == (lo + 0.25 * (hi - lo), hi + 0.5 * (hi - lo))
        assert var.terms == old.terms and var.name == old.name
    assert new.rules == system.rules and new.type == system.type
    assert parse_system(system_json(new)) == new
    text = fis_text(new)
    back = fis_system(text)
    assert back == new and fis_text(back) == text
    assert text != fis_text(system)


@pytest.mark.parametrize("system", SYSTEMS, ids=[s.name + s.type for s in SYSTEMS])
def test_a_system_of_edited_ranges_evaluates_as_the_plain_loop(system) -> None:
    """The compiled evaluator of a system whose ranges were edited agrees with the plain loop
    (which clips to the new input ranges and samples the new output range), at points inside the
    new ranges and beyond them; a point below the new lo (inside the file's range) gives what
    the new lo gives."""
    new = _ranged(system)
    (a, b), (c, d) = new.inputs[0].range, new.inputs[1].range
    rng = np.random.default_rng(11)
    pts = [(a + p * (b - a), c + q * (d - c)) for p, q in rng.uniform(-0.3, 1.3, (8, 2))]
    ours = evaluate_general(new, [p[0] for p in pts], [p[1] for p in pts])
    width = new.output.range[1] - new.output.range[0]
    for (x, y), z in zip(pts, ours, strict=True):
        plain = reference_evaluate(new, x, y, grid=DEFAULT_SAMPLES)
        if new.type == "sugeno":
            assert z == pytest.approx(plain, rel=1e-9, abs=1e-9 * max(1.0, abs(plain)))
        elif new.defuzz_method == "centroid":
            assert abs(z - plain) <= 1e-9 * width, (x, y)
        else:
            assert abs(z - plain) <= width / (DEFAULT_SAMPLES - 1) * (1 + 1e-9), (x, y)
    x = (system.inputs[0].range[0] + a) / 2  # inside the file's range, below the new one
    assert np.array_equal(rule_strengths(new, x, c), rule_strengths(new, a, c))
    assert evaluate_general(new, x, c)[0] == evaluate_general(new, a, c)[0]


def test_a_range_is_refused_in_one_line_naming_the_end_the_value_and_the_range() -> None:
    """lo at or above hi, hi at or below lo, a value that is not finite or beyond ±1e12: each
    refused naming the variable's end, the value and what it may take; the bounds themselves
    are taken."""
    system = SYSTEMS[0]
    var = variable_of(system, 0)
    lo, hi = var.range
    name = var.name
    assert end_range(var.range, 0) == f"[-1e+12, {hi:.6g}), at least 1e-09 below hi"
    assert end_range(var.range, 1) == f"({lo:.6g}, 1e+12], at least 1e-09 above lo"
    for end, value in ((0, hi), (0, hi + 1.0), (1, lo), (1, lo - 1.0), (0, float("nan")),
                       (1, float("inf")), (0, -2e12), (1, 2e12), (1, lo + MIN_WIDTH / 2),
                       (0, hi - MIN_WIDTH / 2)):  # fmt: skip
        with pytest.raises(ConfigError) as info:
            with_range(system, 0, end, value)
        line = str(info.value)
        assert "\n" not in line
        assert line == (
            f"{name} range {('lo', 'hi')[end]}: {value:.6g} is out of range; allowed: "
            f"{end_range(var.range, end)}"
        )
    assert with_range(system, 0, 0, -1e12).inputs[0].range == (-1e12, hi)
    assert with_range(system, 0, 1, 1e12).inputs[0].range == (lo, 1e12)
    assert with_range(system, 0, 0, hi - 2 * MIN_WIDTH).inputs[0].range[0] < hi


def test_after_a_range_edit_the_fields_ranges_follow_and_terms_outside_are_named() -> None:
    """A narrower range narrows what a width may be and where a position may go (a value
    already beyond is kept: a system stays valid); the terms whose place left the range are
    named, in order."""
    from rehab_dashboard.library.fis import fis_system

    system = fis_system((FIS / "water_tank_mamdani_prod_probor_sum_3x5.fis").read_text())
    var = variable_of(system, 1)  # Water level prev, [5, 20]: Too Low … Too High
    assert var.range == (5.0, 20.0) and beyond_range(var) == []
    new = with_range(system, 1, 1, 11.0)  # hi 20 → 11
    var = variable_of(new, 1)
    assert var.terms == variable_of(system, 1).terms
    assert beyond_range(var) == ["Medium", "High", "Too High"]  # peaks 11.25, 15, 20
    assert param_range("trimf", var.terms[1].params, 2, var.range) == (7.5, 11.0, False)
    assert param_range("gaussmf", (9.0, 8.0), 0, var.range) == (0.0, 6.0, True)
    gauss = with_term(new, 1, 1, Term("Low", "gaussmf", (9.0, 8.0)))  # a width beyond is kept
    assert variable_of(gauss, 1).terms[1].params == (9.0, 8.0)
    assert variable_of(with_range(new, 1, 0, -40.0), 1).range == (-40.0, 11.0)


def test_the_narrowest_range_still_gives_valid_ranges_and_terms() -> None:
    """At the narrowest range an edit makes (:data:`MIN_WIDTH`) every field's range is finite
    and within the bound, and a term added then given each shape is a valid system."""
    system = SYSTEMS[0]
    for hi in (MIN_WIDTH, 1e-6):
        new = with_range(with_range(system, 0, 0, 0.0), 0, 1, hi)
        span = variable_of(new, 0).range
        assert span == (0.0, hi)
        grown = added_term(new, 0)
        t = len(variable_of(grown, 0).terms) - 1
        term = variable_of(grown, 0).terms[t]
        for kind in MF_PARAMS:
            shaped = reshaped(term, kind, span)
            with_term(grown, 0, t, shaped)  # raises if it is not a valid system
            for i in range(len(shaped.params)):
                lo, up, _ = param_range(kind, shaped.params, i, span)
                assert -1e12 <= lo <= up <= 1e12, (kind, i)
