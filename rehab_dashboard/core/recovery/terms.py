"""The terms of the fuzzy evaluator (paper section 2.1, design section 9), sampled.

Five Gaussian terms NB NS ZE PS PB per variable (:data:`LABELS`), built with
:func:`skfuzzy.gaussmf` on the sampled universes (:data:`INPUT_UNIVERSE`,
:data:`OUTPUT_UNIVERSE`); the rule table as 25 label codes; an input's membership as the linear
interpolation of its sampled term (as ``skfuzzy.interp_membership`` does).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from skfuzzy import gaussmf

from rehab_dashboard.core.config import DEFAULT_RULES as _CONFIG_DEFAULT_RULES
from rehab_dashboard.core.config import FuzzyParams
from rehab_dashboard.core.config.fields import check_rules as _check_rules
from rehab_dashboard.core.jit import njit

__all__ = [
    "DEFAULT_RULES",
    "DEFAULT_TERMS",
    "INPUT_CENTRES",
    "INPUT_SIGMA",
    "INPUT_UNIVERSE",
    "LABELS",
    "OUTPUT_CENTRES",
    "OUTPUT_SIGMA",
    "OUTPUT_UNIVERSE",
    "W_AREA",
    "W_MOMENT",
    "Sampled",
    "Terms",
    "cuts",
    "fuzzy_terms",
    "grid_cuts",
    "input_memberships",
    "inputs",
    "rule_codes",
    "sampled_system",
    "validate_rules",
]

LABELS = ("NB", "NS", "ZE", "PS", "PB")
"""The linguistic terms of every variable, from negative big to positive big."""

INPUT_CENTRES = (-1.0, -0.5, 0.0, 0.5, 1.0)
"""Centres of the input terms (x_T and x_F), on [-1, 1]."""

OUTPUT_CENTRES = (-0.5, -0.25, 0.0, 0.25, 0.5)
"""Centres of the output terms (Δε), on [-0.5, 0.5]."""

_HALF_WIDTH = math.sqrt(2.0 * math.log(2.0))

INPUT_SIGMA = 0.25 / _HALF_WIDTH
"""Standard deviation of the input terms: half the spacing over sqrt(2 ln 2), μ = 0.5 midway."""

OUTPUT_SIGMA = 0.125 / _HALF_WIDTH
"""Standard deviation of the output terms: half the spacing over sqrt(2 ln 2), μ = 0.5 midway."""

DEFAULT_RULES: tuple[str, ...] = tuple(_CONFIG_DEFAULT_RULES)
"""The design's rule table, row-major: rows ΔTTR NB → PB, columns ΔF̄ NB → PB."""

_INPUT_POINTS = 2001
_OUTPUT_POINTS = 1001


def _universe(half: float, n: int) -> NDArray[np.float64]:
    """``n`` (odd) samples of [-half, half], exactly symmetric about 0 and hitting the centres."""
    m = (n - 1) // 2
    u = half * (np.arange(-m, m + 1, dtype=np.float64) / m)
    u.setflags(write=False)
    return u


INPUT_UNIVERSE = _universe(1.0, _INPUT_POINTS)
"""The sampled universe of x_T and x_F: 2001 points on [-1, 1] (step 0.001)."""

OUTPUT_UNIVERSE = _universe(0.5, _OUTPUT_POINTS)
"""The sampled universe of Δε: 1001 points on [-0.5, 0.5] (step 0.001)."""


class Terms(NamedTuple):
    """The Gaussian terms NB → PB of the three variables: centres c and widths σ (5 each).

    The config keys ``fuzzy.ttr_centres`` ... ``fuzzy.output_sigmas`` (:func:`fuzzy_terms`);
    the defaults are the design's (:data:`DEFAULT_TERMS`). An imported MATLAB .fis sets them.
    """

    ttr_centres: tuple[float, ...]
    """Centres of the x_T (ΔTTR) terms, on [-1, 1]."""
    ttr_sigmas: tuple[float, ...]
    """Their standard deviations."""
    force_centres: tuple[float, ...]
    """Centres of the x_F (ΔF̄) terms, on [-1, 1]."""
    force_sigmas: tuple[float, ...]
    """Their standard deviations."""
    output_centres: tuple[float, ...]
    """Centres of the Δε terms, on [-0.5, 0.5]."""
    output_sigmas: tuple[float, ...]
    """Their standard deviations."""


DEFAULT_TERMS = Terms(
    INPUT_CENTRES, (INPUT_SIGMA,) * 5, INPUT_CENTRES, (INPUT_SIGMA,) * 5,
    OUTPUT_CENTRES, (OUTPUT_SIGMA,) * 5,
)  # fmt: skip
"""The design's terms (section 9)."""


def fuzzy_terms(p: FuzzyParams | Terms | None) -> Terms:
    """The terms of ``p``, a config's ``fuzzy`` group or :class:`Terms` (``None``: the defaults).

    Design section 9.
    """
    if p is None:
        return DEFAULT_TERMS
    if isinstance(p, Terms):
        return p
    return Terms(*(tuple(getattr(p, f)) for f in Terms._fields))


def _sampled_terms(
    universe: NDArray[np.float64], centres: Sequence[float], sigmas: Sequence[float]
) -> NDArray[np.float64]:
    mf = np.array(
        [gaussmf(universe, c, sd) for c, sd in zip(centres, sigmas, strict=True)], dtype=np.float64
    )
    mf.setflags(write=False)
    return mf


def _read_only(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a.setflags(write=False)
    return a


class Sampled(NamedTuple):
    """Every term sampled on its universe, and the index of each output term's peak."""

    ttr: NDArray[np.float64]
    """The x_T terms on :data:`INPUT_UNIVERSE`, ``(5, 2001)``."""
    force: NDArray[np.float64]
    """The x_F terms on :data:`INPUT_UNIVERSE`, ``(5, 2001)``."""
    output: NDArray[np.float64]
    """The Δε terms on :data:`OUTPUT_UNIVERSE`, ``(5, 1001)``."""
    peak: NDArray[np.int64]
    """The sample of each output term's peak, ``(5,)``."""
    slope: NDArray[np.float64]
    """The Δε terms' slope on each segment of :data:`OUTPUT_UNIVERSE`, ``(5, 1000)``:
    (μ[j + 1] − μ[j]) / (u[j + 1] − u[j]), the slope ``np.interp`` takes between two samples."""
    by_sample: NDArray[np.float64]
    """The Δε terms sample by sample, ``(1001, 5)``: :attr:`output` transposed, so that the five
    terms at one sample are adjacent (the centroid's base sums read them so)."""


@functools.lru_cache(maxsize=16)
def sampled_system(terms: Terms) -> Sampled:
    """Every term sampled on its universe with ``skfuzzy.gaussmf`` (the reference uses these)."""
    out = _sampled_terms(OUTPUT_UNIVERSE, terms.output_centres, terms.output_sigmas)
    return Sampled(
        ttr=_sampled_terms(INPUT_UNIVERSE, terms.ttr_centres, terms.ttr_sigmas),
        force=_sampled_terms(INPUT_UNIVERSE, terms.force_centres, terms.force_sigmas),
        output=out,
        peak=np.argmax(out, axis=1).astype(np.int64),
        slope=_read_only((out[:, 1:] - out[:, :-1]) / np.diff(OUTPUT_UNIVERSE)),
        by_sample=_read_only(np.ascontiguousarray(out.T)),
    )


def _centroid_weights(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Weights w_a, w_m with area = w_a·y and moment = w_m·y for the piecewise-linear curve y(x).

    On a segment [x1, x2]: area = (x2 − x1)(y1 + y2)/2 and
    moment = (x2 − x1)/6 · ((2 x1 + x2) y1 + (x1 + 2 x2) y2), as in ``skfuzzy.defuzzify.centroid``.
    """
    dx = np.diff(x)
    wa = np.zeros_like(x)
    wm = np.zeros_like(x)
    wa[:-1] += 0.5 * dx
    wa[1:] += 0.5 * dx
    wm[:-1] += dx / 6.0 * (2.0 * x[:-1] + x[1:])
    wm[1:] += dx / 6.0 * (x[:-1] + 2.0 * x[1:])
    return wa, wm


W_AREA, W_MOMENT = _centroid_weights(OUTPUT_UNIVERSE)


def validate_rules(rules: Any) -> tuple[str, ...]:
    """The 25 labels of the rule table ``rules``, row-major (rows ΔTTR, columns ΔF̄, both NB → PB).

    Accepts 25 labels (flat), a 5×5 nested table or one whitespace/comma-separated string,
    case-insensitive. Raises :class:`ConfigError` naming ``fuzzy.rules`` otherwise.

    Design section 9.
    """
    return _check_rules("fuzzy.rules", rules)


@functools.lru_cache(maxsize=64)
def _codes(rules: tuple[str, ...]) -> NDArray[np.int64]:
    codes = np.array([LABELS.index(r) for r in rules], dtype=np.int64)
    codes.setflags(write=False)
    return codes


def rule_codes(rules: Any) -> NDArray[np.int64]:
    """The term codes 0–4 (NB → PB) of the rule table ``rules``, validated (design section 9)."""
    if isinstance(rules, tuple) and len(rules) == 25 and all(r in LABELS for r in rules):
        return _codes(rules)
    return _codes(validate_rules(rules))


def inputs(
    x_t: ArrayLike, x_f: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[int, ...]]:
    """(x_T, x_F) of ``x_t``, ``x_f`` broadcast, flattened and clipped to [-1, 1], and their shape
    (design section 9).

    NaN raises ``ValueError``.
    """
    xt, xf = np.broadcast_arrays(
        np.asarray(x_t, dtype=np.float64), np.asarray(x_f, dtype=np.float64)
    )
    if np.isnan(xt).any() or np.isnan(xf).any():
        raise ValueError("fuzzy inputs x_t and x_f must not be NaN")
    shape = xt.shape
    return np.clip(xt.ravel(), -1.0, 1.0), np.clip(xf.ravel(), -1.0, 1.0), shape


def input_memberships(x: NDArray[np.float64], mf: NDArray[np.float64]) -> NDArray[np.float64]:
    """(points, 5) memberships of the inputs ``x`` ``(points,)`` in the input terms ``mf``
    (sampled), interpolated as skfuzzy does.

    Design section 9.
    """
    mu = np.empty((x.shape[0], len(LABELS)))
    for i in range(len(LABELS)):
        mu[:, i] = np.interp(x, INPUT_UNIVERSE, mf[i], left=0.0, right=0.0)
    return mu


def cuts(firing: NDArray[np.float64], codes: NDArray[np.int64]) -> NDArray[np.float64]:
    """(points, 5) firing strength of each output term: the max over the cells that name it, of
    the rule cells' strengths ``firing`` ``(points, 25)`` and the rule table's ``codes``
    (:func:`rule_codes`).

    Design section 9.
    """
    out = np.zeros((firing.shape[0], len(LABELS)))
    for lab in range(len(LABELS)):
        cells = np.flatnonzero(codes == lab)
        if cells.size:
            out[:, lab] = firing[:, cells].max(axis=1)
    return out


@njit()
def grid_cuts(
    mu_t: NDArray[np.float64], mu_f: NDArray[np.float64], codes: NDArray[np.int64]
) -> NDArray[np.float64]:
    """:func:`cuts` on the grid of every x_T with every x_F, from the memberships ``mu_t``
    ``(n_T, 5)`` of the x_T and ``mu_f`` ``(n_F, 5)`` of the x_F (:func:`input_memberships`) and
    the rule table's ``codes`` (:func:`rule_codes`): row ``i · n_F + j`` is that of ``mu_t[i]``
    and ``mu_f[j]``. The rule cells' strengths min(μ_T, μ_F) (AND = min) are taken as they are
    met, without the grid's ``(points, 25)`` strengths; the same values, a max and a min being
    exact (a NaN strength too: it stays, as in :func:`cuts`).

    Design section 9.
    """
    nt, nf, terms = mu_t.shape[0], mu_f.shape[0], len(LABELS)
    out = np.zeros((nt * nf, terms))
    for i in range(nt):
        for j in range(nf):
            row = out[i * nf + j]
            for r in range(terms):
                a = mu_t[i, r]
                for col in range(terms):
                    v = np.minimum(a, mu_f[j, col])  # NaN if either is, as np.minimum's
                    lab = codes[r * terms + col]
                    if v > row[lab] or v != v:  # a NaN strength stays, as in np.max
                        row[lab] = v
    return out
