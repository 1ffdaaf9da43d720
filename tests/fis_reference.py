"""The tests' plain evaluation of a two-input, one-output fuzzy system, one rule at a time.

Written from MATLAB's documentation of ``evalfis`` and of each membership function, without any
of the package's evaluator: its own membership functions (plain ``math``), its own rule strengths,
implication, aggregation and defuzzification. A Sugeno system is evaluated exactly; a Mamdani one
on ``grid`` points of the output range (the integrals of the piecewise-linear curve through
them), so a fine grid is the reference the compiled evaluator's sampling is measured against.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np


def _sig(a: float, c: float, x: float) -> float:
    z = -a * (x - c)
    return 0.0 if z > 700 else 1.0 / (1.0 + math.exp(z))


def _s(a: float, b: float, x: float) -> float:
    if a >= b:
        return float(x >= (a + b) / 2)
    if x <= a:
        return 0.0
    if x >= b:
        return 1.0
    if x <= (a + b) / 2:
        return 2 * ((x - a) / (b - a)) ** 2
    return 1 - 2 * ((x - b) / (b - a)) ** 2


def membership(kind: str, p: tuple[float, ...], x: float) -> float:
    """MATLAB's membership function ``kind`` at ``x``."""
    if kind == "trimf":
        a, b, c = p[:3]
        left = 1.0 if x == b else ((x - a) / (b - a) if a < x < b else 0.0)
        right = 1.0 if x == b else ((c - x) / (c - b) if b < x < c else 0.0)
        return left if x <= b else right
    if kind == "trapmf":
        a, b, c, d = p[:4]
        rise = 1.0 if x >= b else (0.0 if x < a else (x - a) / (b - a))
        fall = 1.0 if x <= c else (0.0 if x > d else (d - x) / (d - c))
        return min(rise, fall)
    if kind == "gaussmf":
        return math.exp(-0.5 * ((x - p[1]) / p[0]) ** 2)
    if kind == "gauss2mf":
        left = math.exp(-0.5 * ((x - p[1]) / p[0]) ** 2) if x <= p[1] else 1.0
        right = math.exp(-0.5 * ((x - p[3]) / p[2]) ** 2) if x >= p[3] else 1.0
        return left * right
    if kind == "gbellmf":
        r = abs((x - p[2]) / p[0])
        return 1.0 if r == 0 else 1.0 / (1.0 + r ** (2 * p[1]))
    if kind == "sigmf":
        return _sig(p[0], p[1], x)
    if kind == "dsigmf":
        return abs(_sig(p[0], p[1], x) - _sig(p[2], p[3], x))
    if kind == "psigmf":
        return _sig(p[0], p[1], x) * _sig(p[2], p[3], x)
    if kind == "smf":
        return _s(p[0], p[1], x)
    if kind == "zmf":
        return 1.0 - _s(p[0], p[1], x) if p[0] < p[1] else float(x <= (p[0] + p[1]) / 2)
    if kind == "pimf":
        z = 1.0 - _s(p[2], p[3], x) if p[2] < p[3] else float(x <= (p[2] + p[3]) / 2)
        return _s(p[0], p[1], x) * z
    raise ValueError(kind)


def strengths(s: Any, x1: float, x2: float) -> list[float]:
    """Each rule's strength at the clipped inputs."""
    xs = (x1, x2)
    out = []
    for r in s.rules:
        parts = []
        for v, a in enumerate(r.antecedent):
            if a == 0:
                continue
            t = s.inputs[v].terms[abs(a) - 1]
            m = membership(t.kind, t.params, xs[v])
            parts.append(1.0 - m if a < 0 else m)
        val = parts[0]
        for m in parts[1:]:
            if r.connection == 1:
                val = min(val, m) if s.and_method == "min" else val * m
            else:
                val = max(val, m) if s.or_method == "max" else val + m - val * m
        out.append(val * r.weight)
    return out


@functools.lru_cache(maxsize=64)
def _sampled(kind: str, params: tuple[float, ...], lo: float, hi: float, grid: int) -> Any:
    u = np.linspace(lo, hi, grid)
    return u, np.array([membership(kind, params, x) for x in u])


def evaluate(s: Any, x1: float, x2: float, *, grid: int = 20001) -> float:
    """MATLAB's ``evalfis([x1 x2], s)``, one rule at a time (Mamdani on ``grid`` points)."""
    (a, b), (c, d) = s.inputs[0].range, s.inputs[1].range
    x1, x2 = min(max(x1, a), b), min(max(x2, c), d)
    w = strengths(s, x1, x2)
    lo, hi = s.output.range
    mid = (lo + hi) / 2
    if s.type == "sugeno":
        num = den = 0.0
        for r, f in zip(s.rules, w, strict=True):
            if r.consequent == 0:
                continue
            t = s.output.terms[r.consequent - 1]
            z = (
                t.params[0]
                if t.kind == "constant"
                else t.params[0] * x1 + t.params[1] * x2 + t.params[2]
            )
            num += f * z
            den += f
        if den <= 0:
            return mid
        return num / den if s.defuzz_method == "wtaver" else num
    u = np.linspace(lo, hi, grid)
    agg = np.zeros(grid)
    if not any(f > 0 and r.consequent != 0 for r, f in zip(s.rules, w, strict=True)):
        return mid
    for r, f in zip(s.rules, w, strict=True):
        if r.consequent == 0:
            continue
        t = s.output.terms[abs(r.consequent) - 1]
        m = _sampled(t.kind, t.params, lo, hi, grid)[1]
        m = 1.0 - m if r.consequent < 0 else m
        imp = np.minimum(f, m) if s.imp_method == "min" else f * m
        if s.agg_method == "max":
            agg = np.maximum(agg, imp)
        elif s.agg_method == "sum":
            agg = agg + imp
        else:
            agg = agg + imp - agg * imp
    area = float(np.trapezoid(agg, u))
    if s.defuzz_method in ("centroid", "bisector"):
        if area <= 0:
            return mid
        if s.defuzz_method == "centroid":  # the moment of each linear piece, integrated exactly
            x1, x2, y1, y2 = u[:-1], u[1:], agg[:-1], agg[1:]
            moment = sum((x2 - x1) * (x1 * (2 * y1 + y2) + x2 * (y1 + 2 * y2)) / 6)
            return float(moment) / area
        run = np.concatenate([[0.0], np.cumsum(np.diff(u) * (agg[1:] + agg[:-1]) / 2)])
        return float(np.interp(area / 2, run, u))
    top = agg.max()
    if top <= 0:
        return mid
    at = u[agg >= top * (1 - 1e-12)]
    return float({"mom": at.mean(), "som": at.min(), "lom": at.max()}[s.defuzz_method])
