"""The fuzzy recovery evaluator (paper section 2.1, design section 9) against skfuzzy.control."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rehab_dashboard.core import recovery
from rehab_dashboard.core.config import ConfigError, FuzzyParams
from rehab_dashboard.core.recovery import (
    DEFAULT_RULES,
    LABELS,
    control_surface,
    evaluate,
    evaluate_reference,
    firing_strengths,
    label_strengths,
    membership_curves,
    normalise_inputs,
    validate_rules,
)

AGREEMENT = 1e-12
"""How closely the evaluator must agree with skfuzzy.control (measured: 1.4e-14 on 600 points)."""
rule_tables = st.lists(st.sampled_from(LABELS), min_size=25, max_size=25).map(tuple)
inputs = st.floats(-1.5, 1.5, allow_nan=False)


def _random_rules(seed: int) -> tuple[str, ...]:
    rng = np.random.default_rng(seed)
    return tuple(str(s) for s in rng.choice(LABELS, 25))


def _edit(rules: tuple[str, ...], row: int, col: int, label: str) -> tuple[str, ...]:
    out = list(rules)
    out[5 * row + col] = label
    return tuple(out)


# -- the terms ------------------------------------------------------------------------------


def test_default_rules_match_config() -> None:
    assert DEFAULT_RULES == FuzzyParams().rules
    assert len(DEFAULT_RULES) == 25


def test_neighbouring_terms_cross_at_one_half() -> None:
    curves = membership_curves(201)
    for name, centres in (
        ("input", recovery.INPUT_CENTRES),
        ("output", recovery.OUTPUT_CENTRES),
    ):
        x = curves[name]["x"]
        for k, label in enumerate(LABELS):
            mu = curves[name][label]
            assert mu.shape == x.shape
            assert mu.max() == pytest.approx(1.0)
            assert x[np.argmax(mu)] == pytest.approx(centres[k])
        for k in range(4):
            mid = 0.5 * (centres[k] + centres[k + 1])
            i = int(np.argmin(np.abs(x - mid)))
            assert curves[name][LABELS[k]][i] == pytest.approx(0.5, abs=1e-9)
            assert curves[name][LABELS[k + 1]][i] == pytest.approx(0.5, abs=1e-9)


def test_universes() -> None:
    for u, half in ((recovery.INPUT_UNIVERSE, 1.0), (recovery.OUTPUT_UNIVERSE, 0.5)):
        assert u[0] == -half and u[-1] == half
        np.testing.assert_array_equal(u, -u[::-1])
        assert np.all(np.diff(u) > 0)
    assert recovery.INPUT_UNIVERSE.size == 2001
    assert recovery.OUTPUT_UNIVERSE.size == 1001


# -- evaluation -----------------------------------------------------------------------------


def test_zero_change_holds_the_target() -> None:
    assert abs(evaluate(0.0, 0.0)) < 1e-9
    assert abs(evaluate_reference(0.0, 0.0)) < 1e-9


@settings(max_examples=200, deadline=None)
@given(x_t=inputs, x_f=inputs, rules=rule_tables)
def test_output_within_half(x_t: float, x_f: float, rules: tuple[str, ...]) -> None:
    z = evaluate(x_t, x_f, rules)
    assert isinstance(z, float)
    assert -0.5 <= z <= 0.5


def test_inputs_are_clipped() -> None:
    assert evaluate(3.0, -7.0) == evaluate(1.0, -1.0)
    assert evaluate(math.inf, 0.2) == evaluate(1.0, 0.2)


def test_nan_is_refused() -> None:
    with pytest.raises(ValueError, match="NaN"):
        evaluate(math.nan, 0.0)


def test_broadcasting() -> None:
    x_t = np.linspace(-1, 1, 7)[:, None]
    x_f = np.linspace(-1, 1, 3)[None, :]
    z = evaluate(x_t, x_f)
    assert z.shape == (7, 3)
    for i in range(7):
        for j in range(3):
            assert z[i, j] == evaluate(float(x_t[i, 0]), float(x_f[0, j]))
    assert evaluate(np.array([0.3]), 0.1).shape == (1,)


@pytest.mark.parametrize("rules", [DEFAULT_RULES, _random_rules(7)], ids=["default", "random"])
def test_agrees_with_skfuzzy_on_a_grid(rules: tuple[str, ...]) -> None:
    g = np.linspace(-1, 1, 11)
    x_t, x_f = np.meshgrid(g, g, indexing="ij")
    fast = evaluate(x_t, x_f, rules)
    ref = np.vectorize(lambda a, b: evaluate_reference(a, b, rules))(x_t, x_f)
    np.testing.assert_allclose(fast, ref, rtol=0, atol=AGREEMENT)


@pytest.mark.parametrize("rules", [DEFAULT_RULES, _random_rules(11)], ids=["default", "random"])
def test_agrees_with_skfuzzy_at_random_points(rules: tuple[str, ...]) -> None:
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1.2, 1.2, size=(30, 2))
    fast = evaluate(pts[:, 0], pts[:, 1], rules)
    ref = np.array([evaluate_reference(a, b, rules) for a, b in pts])
    np.testing.assert_allclose(fast, ref, rtol=0, atol=AGREEMENT)


@settings(max_examples=15, deadline=None)
@given(x_t=inputs, x_f=inputs, rules=rule_tables)
def test_agrees_with_skfuzzy_for_any_table(x_t: float, x_f: float, rules: tuple[str, ...]) -> None:
    assert abs(evaluate(x_t, x_f, rules) - evaluate_reference(x_t, x_f, rules)) < AGREEMENT


def test_rule_cells_fire_at_their_centres() -> None:
    for i, ct in enumerate(recovery.INPUT_CENTRES):
        for j, cf in enumerate(recovery.INPUT_CENTRES):
            w = firing_strengths(ct, cf)
            assert w.shape == (5, 5)
            assert w[i, j] == pytest.approx(1.0)
            assert np.all(w <= w[i, j])
    cuts = label_strengths(0.5, 0.0)
    assert cuts.shape == (5,)
    assert cuts[LABELS.index("PS")] == pytest.approx(1.0)


def test_one_rule_edit_is_local() -> None:
    """(ΔTTR=PS, ΔF̄=ZE): PS → NB changes the surface most at that cell and not two cells away."""
    row, col = LABELS.index("PS"), LABELS.index("ZE")
    edited = _edit(DEFAULT_RULES, row, col, "NB")
    xs, ys, z0 = control_surface(101)
    _, _, z1 = control_surface(101, edited)
    change = np.abs(z1 - z0)
    i, j = 25 * row, 25 * col  # the cell's centre on the 101-point grid
    assert (ys[i], xs[j]) == (0.5, 0.0)
    assert np.unravel_index(np.argmax(change), change.shape) == (i, j)
    assert change[i, j] > 0.4
    t, f = np.meshgrid(ys, xs, indexing="ij")
    far = (np.abs(t - ys[i]) >= 1.0 - 1e-9) | (np.abs(f - xs[j]) >= 1.0 - 1e-9)
    # Measured: exactly 0 there (the edited cell fires below 0.5**16, under other terms).
    assert change[far].max() < 0.01 * change[i, j]


@settings(max_examples=25, deadline=None)
@given(
    row=st.integers(0, 4),
    col=st.integers(0, 4),
    label=st.sampled_from(LABELS),
)
def test_any_rule_edit_is_local(row: int, col: int, label: str) -> None:
    if DEFAULT_RULES[5 * row + col] == label:
        return
    xs, ys, z0 = control_surface(41)
    _, _, z1 = control_surface(41, _edit(DEFAULT_RULES, row, col, label))
    change = np.abs(z1 - z0)
    i, j = 10 * row, 10 * col
    t, f = np.meshgrid(ys, xs, indexing="ij")
    far = (np.abs(t - ys[i]) >= 1.0 - 1e-9) | (np.abs(f - xs[j]) >= 1.0 - 1e-9)
    assert change[i, j] > 0.05
    assert change[far].max() < 0.01 * change[i, j]


# -- the surface ----------------------------------------------------------------------------


def test_control_surface_shape_and_orientation() -> None:
    xs, ys, z = control_surface(21)
    assert xs.shape == ys.shape == (21,)
    assert z.shape == (21, 21)
    assert xs[0] == -1.0 and xs[-1] == 1.0
    i, j = 16, 3  # x_t = 0.6, x_f = -0.7
    assert z[i, j] == pytest.approx(evaluate(ys[i], xs[j]), abs=1e-12)
    assert abs(z[i, j] - evaluate(xs[j], ys[i])) > 0.05  # the other orientation differs
    # Row NB of the table (movement much worse) cuts intensity whatever the force does.
    assert np.all(z[0] < -0.3)


@settings(max_examples=15, deadline=None)
@given(rules=rule_tables, seed=st.integers(0, 2**32 - 1))
def test_the_surface_is_evaluate_on_its_grid_to_the_bit(rules: tuple[str, ...], seed: int) -> None:
    """The surface takes its rule strengths grid-wise (``terms.grid_cuts``) and its centroids 32
    points at a time: each of its values is that of ``evaluate`` at the point, to the bit, for
    any rule table and any terms."""
    from rehab_dashboard.core.recovery.terms import Terms

    rng = np.random.default_rng(seed)
    terms = Terms(
        tuple(np.sort(rng.uniform(-1.0, 1.0, 5))), tuple(rng.uniform(0.03, 0.6, 5)),
        tuple(np.sort(rng.uniform(-1.0, 1.0, 5))), tuple(rng.uniform(0.03, 0.6, 5)),
        tuple(np.sort(rng.uniform(-0.5, 0.5, 5))), tuple(rng.uniform(0.01, 0.4, 5)),
    )  # fmt: skip
    xs, ys, z = control_surface(37, rules, terms=terms)  # 1369 points: parts on both cores
    t, f = np.meshgrid(ys, xs, indexing="ij")
    assert np.array_equal(z, evaluate(t, f, rules, terms=terms))
    pick = rng.integers(0, 37, (6, 2))
    for i, j in pick:
        assert z[i, j] == evaluate(float(ys[i]), float(xs[j]), rules, terms=terms)


CENTROID_BITS = "147920c3ef9d036f"
"""The first 16 hex digits of the SHA-256 of the 531 centroids of
:func:`test_the_centroids_keep_their_bits`, as the evaluator computed them before its base sums
ran 32 points side by side over flat arrays (b32c047): that rewrite kept every bit."""


def test_the_centroids_keep_their_bits() -> None:
    """The compiled centroid's values are pinned to the bit on terms built with IEEE basic
    operations only (bumps (1 − ((u − c)/w)²)², no exp), so the pin holds on any machine: 529
    grid points of cuts, all at 0 and all at 1, terms peaking at the universe's edges."""
    import hashlib

    from rehab_dashboard.core.recovery import OUTPUT_UNIVERSE, centroid
    from rehab_dashboard.core.recovery.terms import W_AREA, W_MOMENT

    x = OUTPUT_UNIVERSE
    centres, widths = (-0.5, -0.2, 0.0, 0.3, 0.5), (0.3, 0.15, 0.25, 0.1, 0.4)
    bumps = [
        np.maximum(0.0, 1.0 - ((x - c) / w) ** 2) ** 2 for c, w in zip(centres, widths, strict=True)
    ]
    mf = np.array(bumps)
    peak = np.argmax(mf, axis=1).astype(np.int64)
    slope = (mf[:, 1:] - mf[:, :-1]) / np.diff(x)
    g = np.arange(23) / 22.0
    grid = [[a, b, a * b, 1.0 - a, (a + b) / 2] for a in g for b in g]
    cuts = np.ascontiguousarray(np.array([*grid, [0.0] * 5, [1.0] * 5]))
    by_sample = np.ascontiguousarray(mf.T)
    z = centroid._centroids(cuts, x, mf, by_sample, slope, peak, W_AREA, W_MOMENT)
    assert hashlib.sha256(z.tobytes()).hexdigest()[:16] == CENTROID_BITS
    assert np.array_equal(
        centroid._centroids_parallel(cuts, x, mf, by_sample, slope, peak, W_AREA, W_MOMENT), z
    )


def test_the_grid_cuts_are_those_of_the_broadcast_strengths_nan_included() -> None:
    """``terms.grid_cuts`` (the surface's) gives :func:`terms.cuts` of the broadcast
    min(μ_T, μ_F) to the bit, a NaN membership's NaN included."""
    from rehab_dashboard.core.recovery.terms import cuts, grid_cuts

    rng = np.random.default_rng(3)
    for _ in range(100):
        nt, nf = rng.integers(1, 12, 2)
        mu_t, mu_f = rng.random((nt, 5)), rng.random((nf, 5))
        mu_t[rng.random((nt, 5)) < 0.1] = np.nan
        mu_f[rng.random((nf, 5)) < 0.1] = np.nan
        mu_t[rng.random((nt, 5)) < 0.1] = 0.0
        codes = rng.integers(0, 5, 25)
        firing = np.minimum(mu_t[:, None, :, None], mu_f[None, :, None, :]).reshape(-1, 25)
        assert np.array_equal(grid_cuts(mu_t, mu_f, codes), cuts(firing, codes), equal_nan=True)


def test_control_surface_refuses_a_bad_size() -> None:
    with pytest.raises(ValueError, match="n must be"):
        control_surface(1)


# -- rules and inputs -----------------------------------------------------------------------


def test_validate_rules_forms() -> None:
    nested = [list(DEFAULT_RULES[5 * i : 5 * i + 5]) for i in range(5)]
    text = " ".join(r.lower() for r in DEFAULT_RULES)
    assert validate_rules(DEFAULT_RULES) == DEFAULT_RULES
    assert validate_rules(nested) == DEFAULT_RULES
    assert validate_rules(text) == DEFAULT_RULES
    assert evaluate(0.3, -0.2, nested) == evaluate(0.3, -0.2)


def test_validate_rules_refuses_a_bad_label() -> None:
    bad = list(DEFAULT_RULES)
    bad[7] = "XX"
    with pytest.raises(ConfigError, match=r"fuzzy\.rules"):
        validate_rules(bad)
    with pytest.raises(ConfigError, match=r"fuzzy\.rules"):
        evaluate(0.0, 0.0, bad)


def test_validate_rules_refuses_a_4x5_table() -> None:
    table = [list(DEFAULT_RULES[5 * i : 5 * i + 5]) for i in range(4)]
    with pytest.raises(ConfigError, match=r"fuzzy\.rules"):
        validate_rules(table)


def test_normalise_inputs() -> None:
    assert normalise_inputs(0.025, -0.1) == (0.5, -0.5)
    assert normalise_inputs(1.0, -1.0) == (1.0, -1.0)
    assert normalise_inputs(0.01, 0.04, ttr_scale=0.02, force_scale=0.08) == (0.5, 0.5)
    x_t, x_f = normalise_inputs(np.array([0.1, -0.01]), np.array([0.0, 0.3]))
    np.testing.assert_allclose(x_t, [1.0, -0.2])
    np.testing.assert_allclose(x_f, [0.0, 1.0])
    with pytest.raises(ConfigError, match="ttr_scale"):
        normalise_inputs(0.0, 0.0, ttr_scale=0.0)


def test_the_control_surface_is_the_same_to_the_bit_on_every_run_and_serially() -> None:
    """The surface's points are shared among the cores in fixed parts, each computed alone:
    every run gives the same values, and they are those of the serial loop."""
    from rehab_dashboard.core.recovery import OUTPUT_UNIVERSE, centroid, fuzzy_terms
    from rehab_dashboard.core.recovery.terms import (
        W_AREA,
        W_MOMENT,
        cuts,
        input_memberships,
        rule_codes,
    )
    from rehab_dashboard.core.recovery.terms import sampled_system as sampled

    first = control_surface(101)[2]
    for _ in range(3):
        assert np.array_equal(control_surface(101)[2], first)
    system = sampled(fuzzy_terms(None))
    xs = np.linspace(-1.0, 1.0, 101)
    mu_t, mu_f = input_memberships(xs, system.ttr), input_memberships(xs, system.force)
    firing = np.minimum(mu_t[:, None, :, None], mu_f[None, :, None, :]).reshape(-1, 25)
    c = np.ascontiguousarray(cuts(firing, rule_codes(DEFAULT_RULES)))
    args = (
        c,
        OUTPUT_UNIVERSE,
        system.output,
        system.by_sample,
        system.slope,
        system.peak,
        W_AREA,
        W_MOMENT,
    )
    serial = centroid._centroids(*args)
    assert np.array_equal(centroid._centroids_parallel(*args), serial)
    assert np.array_equal(serial.reshape(101, 101), first)
