"""The compiled evaluator of any two-input, one-output Mamdani or Sugeno system (design section 9).

It computes what MATLAB's ``evalfis`` computes for a :class:`FuzzySystem`:

1. each input is clipped to its variable's range;
2. each rule's strength: its antecedents' memberships (exact, :mod:`.membership`; 1 − μ for a
   negated term, a "don't care" left out) joined by the AND method (min | prod) or the OR method
   (max | probor: a + b − ab), times the rule's weight;
3. *Sugeno*: z_r is the rule's output term, a constant c or p·x1 + q·x2 + r; the output is
   Σ w_r z_r / Σ w_r (``wtaver``) or Σ w_r z_r (``wtsum``). Exact, no sampling;
4. *Mamdani*: each rule's output term (1 − μ if negated) is cut by its strength (implication min)
   or scaled by it (prod); the rules' sets are aggregated (max | sum | probor) on the output
   range sampled at ``samples`` points, and defuzzified: ``centroid`` (∫xμ / ∫μ), ``bisector``
   (where the area is halved), ``mom``/``som``/``lom`` (mean, smallest, largest point of the
   maximum). The integrals are those of the piecewise-linear curve through the samples, as
   scikit-fuzzy computes them; the error against a fine-grid reference is measured in
   ``tests/test_fis_general.py``: at the default 1001 samples, centroid and bisector within
   1e-5 of the range's width (measured at most 3e-6 against 200001 points), mom, som and lom
   within one sample step (1e-3 of the width);
5. when no rule fires the output is the middle of its range, as ``evalfis`` gives.

The design's 5×5 Gaussian system (:func:`design_form`) keeps its own exact compiled centroid
(:func:`rehab_dashboard.core.recovery.evaluate`), so its results are unchanged to the bit.
"""

from __future__ import annotations

import functools
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rehab_dashboard.core.config.fuzzy_system import (
    AGG_METHODS,
    AND_METHODS,
    DEFUZZ_MAMDANI,
    DEFUZZ_SUGENO,
    IMP_METHODS,
    MF_PARAMS,
    OR_METHODS,
    FuzzySystem,
)
from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.recovery.membership import KINDS, mf

__all__ = [
    "DEFAULT_SAMPLES",
    "Packed",
    "clip_inputs",
    "evaluate_general",
    "packed",
    "rule_strengths",
]

DEFAULT_SAMPLES = 1001
"""Points of a Mamdani output range (MATLAB's ``evalfis`` takes 101)."""


class Packed(NamedTuple):
    """A system as the compiled evaluator reads it (arrays; see :func:`packed`)."""

    kinds: NDArray[np.int64]
    """(3, T) membership codes of Input1, Input2, Output1 (Sugeno output: 0 constant, 1 linear)."""
    params: NDArray[np.float64]
    """(3, T, 4) their parameters, MATLAB's order, zero-padded."""
    nterms: NDArray[np.int64]
    """(3,) how many terms each variable has."""
    ranges: NDArray[np.float64]
    """(3, 2) each variable's range."""
    rules: NDArray[np.int64]
    """(R, 4) antecedent 1, antecedent 2, consequent, connection (1 AND, 2 OR)."""
    weights: NDArray[np.float64]
    """(R,) each rule's weight."""
    methods: NDArray[np.int64]
    """sugeno?, AND, OR, implication, aggregation, defuzzification (codes: indices in the
    method tuples of :mod:`~rehab_dashboard.core.config.fuzzy_system`)."""
    xs: NDArray[np.float64]
    """The sampled output range (Mamdani; one point for Sugeno)."""
    omf: NDArray[np.float64]
    """(T, samples) every output term on ``xs``."""
    wa: NDArray[np.float64]
    """Area weights: ∫μ = wa·μ on ``xs``."""
    wm: NDArray[np.float64]
    """Weights with ∫μ = wa·μ and ∫xμ = wm·μ for the piecewise-linear curve through the samples."""


def _weights(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact area and moment weights of a piecewise-linear curve on ``x`` (as
    ``skfuzzy.defuzzify.centroid`` integrates it): on [x1, x2] the area is h(y1 + y2)/2 and the
    moment h/6·((2x1 + x2)y1 + (x1 + 2x2)y2)."""
    h = np.diff(x)
    wa, wm = np.zeros_like(x), np.zeros_like(x)
    wa[:-1] += 0.5 * h
    wa[1:] += 0.5 * h
    wm[:-1] += h / 6.0 * (2.0 * x[:-1] + x[1:])
    wm[1:] += h / 6.0 * (x[:-1] + 2.0 * x[1:])
    return wa, wm


@functools.lru_cache(maxsize=32)
def packed(system: FuzzySystem, samples: int = DEFAULT_SAMPLES) -> Packed:
    """The arrays of ``system`` for the compiled evaluator (design section 9).

    Args:
        system: the fuzzy system.
        samples: points of the Mamdani output range, at least 3.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or not 3 <= samples <= 10**6:
        raise ValueError(f"samples: {samples!r} is out of range; allowed: [3, 1000000]")
    variables = (*system.inputs, system.output)
    width = max(len(v.terms) for v in variables)
    kinds = np.zeros((3, width), dtype=np.int64)
    params = np.zeros((3, width, 4))
    sugeno = system.type == "sugeno"
    for i, v in enumerate(variables):
        for j, t in enumerate(v.terms):
            if i == 2 and sugeno:
                kinds[i, j] = 0 if t.kind == "constant" else 1
                # constant [c] is the linear [0 0 c]
                params[i, j, :3] = (0.0, 0.0, t.params[0]) if t.kind == "constant" else t.params[:3]
            else:
                kinds[i, j] = KINDS.index(t.kind)
                n = MF_PARAMS[t.kind]  # MATLAB uses the first n of a longer list
                params[i, j, :n] = t.params[:n]
    lo, hi = system.output.range
    xs = np.linspace(lo, hi, 1 if sugeno else samples)
    omf = np.zeros((width, xs.size))
    if not sugeno:
        for j in range(len(system.output.terms)):
            omf[j] = [mf(kinds[2, j], params[2, j], x) for x in xs]
    wa, wm = _weights(xs) if not sugeno else (np.zeros(1), np.zeros(1))
    defuzz = DEFUZZ_SUGENO if sugeno else DEFUZZ_MAMDANI
    out = Packed(
        kinds=kinds,
        params=params,
        nterms=np.array([len(v.terms) for v in variables], dtype=np.int64),
        ranges=np.array([v.range for v in variables], dtype=np.float64),
        rules=np.array(
            [[*r.antecedent, r.consequent, r.connection] for r in system.rules], dtype=np.int64
        ),
        weights=np.array([r.weight for r in system.rules], dtype=np.float64),
        methods=np.array(
            [
                int(sugeno),
                AND_METHODS.index(system.and_method),
                OR_METHODS.index(system.or_method),
                IMP_METHODS.index(system.imp_method),
                AGG_METHODS.index(system.agg_method),
                defuzz.index(system.defuzz_method),
            ],
            dtype=np.int64,
        ),
        xs=xs,
        omf=omf,
        wa=wa,
        wm=wm,
    )
    for a in out:
        a.setflags(write=False)
    return out


@njit()
def _strengths(x1: float, x2: float, k: Any, p: Any, n: Any, rules: Any, w: Any, m: Any) -> Any:
    """Each rule's strength at the (clipped) inputs (step 2 of the module's docstring)."""
    mu = np.zeros((2, k.shape[1]))
    for j in range(n[0]):
        mu[0, j] = mf(k[0, j], p[0, j], x1)
    for j in range(n[1]):
        mu[1, j] = mf(k[1, j], p[1, j], x2)
    f = np.zeros(rules.shape[0])
    for r in range(rules.shape[0]):
        conj = rules[r, 3] == 1
        val = 1.0 if conj else 0.0
        for v in range(2):
            a = rules[r, v]
            if a == 0:
                continue  # don't care
            u = mu[v, abs(a) - 1]
            if a < 0:
                u = 1.0 - u
            if conj:
                val = min(val, u) if m[1] == 0 else val * u
            else:
                val = max(val, u) if m[2] == 0 else val + u - val * u
        f[r] = val * w[r]
    return f


@njit()
def _implied(imp: int, s: float, u: float) -> float:
    return min(s, u) if imp == 0 else s * u


@njit()
def _mamdani(f: Any, k: Any, rules: Any, m: Any, xs: Any, omf: Any, wa: Any, wm: Any) -> float:
    """Aggregate, then defuzzify (step 4); the middle of the range when nothing fired."""
    nt = omf.shape[0]
    ns = xs.shape[0]
    imp, agg, how = m[3], m[4], m[5]
    curve = np.zeros(ns)
    if agg == 0:  # max: the rules naming a term reduce to their strongest (min and prod grow)
        cut = np.zeros(2 * nt)
        for r in range(rules.shape[0]):
            c = rules[r, 2]
            if c != 0:
                slot = abs(c) - 1 + (nt if c < 0 else 0)
                cut[slot] = max(cut[slot], f[r])
        for slot in range(2 * nt):
            if cut[slot] > 0.0:
                t = slot % nt
                neg = slot >= nt
                for i in range(ns):
                    u = 1.0 - omf[t, i] if neg else omf[t, i]
                    curve[i] = max(curve[i], _implied(imp, cut[slot], u))
    else:
        for r in range(rules.shape[0]):
            c = rules[r, 2]
            if c == 0 or f[r] <= 0.0:
                continue
            t = abs(c) - 1
            for i in range(ns):
                u = 1.0 - omf[t, i] if c < 0 else omf[t, i]
                v = _implied(imp, f[r], u)
                curve[i] = curve[i] + v if agg == 1 else curve[i] + v - curve[i] * v
    mid = float(0.5 * (xs[0] + xs[ns - 1]))
    if how <= 1:
        area = 0.0
        moment = 0.0
        for i in range(ns):
            area += wa[i] * curve[i]
            moment += wm[i] * curve[i]
        if not area > 0.0:
            return mid
        if how == 0:
            return moment / area
        half = 0.5 * area  # bisector: where the running area of the linear pieces reaches half
        run = 0.0
        for i in range(ns - 1):
            h = xs[i + 1] - xs[i]
            y1, y2 = curve[i], curve[i + 1]
            piece = 0.5 * h * (y1 + y2)
            if run + piece >= half and piece > 0.0:
                need = half - run
                disc = max(y1 * y1 + 2.0 * (y2 - y1) * need / h, 0.0)
                return float(xs[i] + 2.0 * need / (y1 + np.sqrt(disc)))
            run += piece
        return float(xs[ns - 1])
    top = 0.0
    for i in range(ns):
        top = max(top, curve[i])
    if not top > 0.0:
        return mid
    level = top * (1.0 - 1e-12)
    lo = hi = 0.0
    total = 0.0
    count = 0
    for i in range(ns):
        if curve[i] >= level:
            if count == 0:
                lo = xs[i]
            hi = xs[i]
            total += xs[i]
            count += 1
    if how == 2:
        return total / count
    return lo if how == 3 else hi


@njit()
def _sugeno(x1: float, x2: float, f: Any, rules: Any, p: Any, m: Any, mid: float) -> float:
    """Σ w z / Σ w (wtaver) or Σ w z (wtsum) (step 3); the middle when nothing fired."""
    num = 0.0
    den = 0.0
    for r in range(rules.shape[0]):
        c = rules[r, 2]
        if c == 0:
            continue
        q = p[2, c - 1]
        num += f[r] * (q[0] * x1 + q[1] * x2 + q[2])
        den += f[r]
    if not den > 0.0:
        return mid
    return num / den if m[5] == 0 else num


@njit(nogil=True)
def _evaluate(x1s: Any, x2s: Any, k: Any, p: Any, n: Any, rg: Any, rules: Any, w: Any, m: Any,
              xs: Any, omf: Any, wa: Any, wm: Any) -> Any:  # fmt: skip
    out = np.empty(x1s.shape[0])
    mid = 0.5 * (rg[2, 0] + rg[2, 1])
    for i in range(x1s.shape[0]):
        x1 = min(max(x1s[i], rg[0, 0]), rg[0, 1])
        x2 = min(max(x2s[i], rg[1, 0]), rg[1, 1])
        f = _strengths(x1, x2, k, p, n, rules, w, m)
        if m[0] == 1:
            out[i] = _sugeno(x1, x2, f, rules, p, m, mid)
        else:
            out[i] = _mamdani(f, k, rules, m, xs, omf, wa, wm)
    return out


def clip_inputs(
    system: FuzzySystem, x1: ArrayLike, x2: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[int, ...]]:
    """(x1, x2) broadcast, flattened and clipped to the inputs' ranges, and their shape (step 1;
    design section 9). NaN raises ``ValueError``.

    Args:
        system: the fuzzy system whose input ranges clip.
        x1: values of Input1, in its unit.
        x2: values of Input2, in its unit.
    """
    a, b = np.broadcast_arrays(np.asarray(x1, dtype=np.float64), np.asarray(x2, dtype=np.float64))
    if np.isnan(a).any() or np.isnan(b).any():
        raise ValueError("fuzzy inputs must not be NaN")
    (lo1, hi1), (lo2, hi2) = system.inputs[0].range, system.inputs[1].range
    return np.clip(a.ravel(), lo1, hi1), np.clip(b.ravel(), lo2, hi2), a.shape


def evaluate_general(
    system: FuzzySystem, x1: ArrayLike, x2: ArrayLike, *, samples: int = DEFAULT_SAMPLES
) -> NDArray[np.float64]:
    """The output of ``system`` at every (x1, x2), flattened (steps 1–5; design section 9).

    Args:
        system: the fuzzy system.
        x1: values of Input1, clipped to its range.
        x2: values of Input2, clipped to its range.
        samples: points of a Mamdani output range (see :data:`DEFAULT_SAMPLES`).
    """
    a, b, _ = clip_inputs(system, x1, x2)
    pk = packed(system, samples)
    z: NDArray[np.float64] = _evaluate(a, b, *pk)
    return z


def rule_strengths(system: FuzzySystem, in1: float, in2: float) -> NDArray[np.float64]:
    """(R,) each rule's firing strength at (``in1``, ``in2``), clipped to the input ranges: its
    antecedents joined by the AND or OR method, times its weight (steps 1 and 2; the same
    compiled code the evaluator runs; design section 9).

    Args:
        system: the fuzzy system.
        in1: the value of Input1, in its unit.
        in2: the value of Input2, in its unit.
    """
    a, b, _ = clip_inputs(system, in1, in2)
    pk = packed(system)
    f: NDArray[np.float64] = _strengths(
        float(a[0]), float(b[0]), pk.kinds, pk.params, pk.nterms, pk.rules, pk.weights, pk.methods
    )
    return f
