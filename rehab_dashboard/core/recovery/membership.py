"""MATLAB's membership functions, compiled (paper section 2.1; design section 9).

Each function is the one MATLAB's Fuzzy Logic Toolbox documents, with its parameters in MATLAB's
order (:data:`~rehab_dashboard.core.config.fuzzy_system.MF_PARAMS`), including its edge cases:

* ``trimf`` [a b c]: 0 outside (a, c), (x − a)/(b − a) rising, (c − x)/(c − b) falling, 1 at b
  (a = b or b = c is a shoulder);
* ``trapmf`` [a b c d]: min(rise, 1, fall), a rise (x − a)/(b − a) on [a, b) (1 from b, 0 before
  a) and a fall (d − x)/(d − c) on (c, d];
* ``gaussmf`` [σ c]: exp(−(x − c)²/(2σ²)); ``gauss2mf`` [σ1 c1 σ2 c2]: the left Gaussian for
  x ≤ c1 (else 1) times the right one for x ≥ c2 (else 1);
* ``gbellmf`` [a b c]: 1/(1 + ((x − c)/a)^(2b));
* ``sigmf`` [a c]: 1/(1 + exp(−a(x − c))); ``dsigmf``: |sig1 − sig2|; ``psigmf``: sig1·sig2;
* ``smf`` [a b]: 0 to a, 2((x − a)/(b − a))² to the midpoint, 1 − 2((b − x)/(b − a))² to b, then
  1 (a ≥ b: a step at (a + b)/2); ``zmf`` its mirror 1 → 0; ``pimf`` [a b c d]: smf(a, b)·zmf(c, d).

:func:`mf` evaluates one term at one point; the evaluator calls it from compiled code and the
dashboard draws the curves with it (:func:`curve`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rehab_dashboard.core.config.fuzzy_system import MF_PARAMS
from rehab_dashboard.core.jit import njit

__all__ = ["KINDS", "curve", "mf"]

KINDS = tuple(MF_PARAMS)
"""The membership functions in the order of their codes (trimf = 0 … zmf = 10)."""


@njit(inline="always")
def _sig(a: float, c: float, x: float) -> float:
    return 1.0 / (1.0 + math.exp(-a * (x - c)))


@njit(inline="always")
def _smf(a: float, b: float, x: float) -> float:
    if a >= b:
        return 1.0 if x >= 0.5 * (a + b) else 0.0
    if x <= a:
        return 0.0
    if x >= b:
        return 1.0
    if x <= 0.5 * (a + b):
        t = (x - a) / (b - a)
        return 2.0 * t * t
    t = (b - x) / (b - a)
    return 1.0 - 2.0 * t * t


@njit(inline="always")
def _zmf(a: float, b: float, x: float) -> float:
    if a >= b:
        return 1.0 if x <= 0.5 * (a + b) else 0.0
    if x <= a:
        return 1.0
    if x >= b:
        return 0.0
    if x <= 0.5 * (a + b):
        t = (x - a) / (b - a)
        return 1.0 - 2.0 * t * t
    t = (b - x) / (b - a)
    return 2.0 * t * t


@njit()
def mf(kind: int, p: Any, x: float) -> float:
    """μ(``x``) of the membership function ``kind`` (its code in :data:`KINDS`) with parameters
    ``p`` (MATLAB's order; see the module's docstring). Design section 9."""
    if kind == 0:  # trimf
        a, b, c = p[0], p[1], p[2]
        if x == b:
            return 1.0
        if x <= a or x >= c:
            return 0.0
        if x < b:
            return float((x - a) / (b - a))
        return float((c - x) / (c - b))
    if kind == 1:  # trapmf
        a, b, c, d = p[0], p[1], p[2], p[3]
        y1 = 1.0 if x >= b else (0.0 if x < a else (x - a) / (b - a))
        y2 = 1.0 if x <= c else (0.0 if x > d else (d - x) / (d - c))
        return min(y1, y2)
    if kind == 2:  # gaussmf
        s, c = p[0], p[1]
        return math.exp(-((x - c) ** 2) / (2.0 * s * s))
    if kind == 3:  # gauss2mf
        s1, c1, s2, c2 = p[0], p[1], p[2], p[3]
        y1 = math.exp(-((x - c1) ** 2) / (2.0 * s1 * s1)) if x <= c1 else 1.0
        y2 = math.exp(-((x - c2) ** 2) / (2.0 * s2 * s2)) if x >= c2 else 1.0
        return y1 * y2
    if kind == 4:  # gbellmf
        a, b, c = p[0], p[1], p[2]
        t = ((x - c) / a) ** 2
        if t == 0.0:
            return 1.0 if b > 0.0 else (0.5 if b == 0.0 else 0.0)
        return float(1.0 / (1.0 + t**b))
    if kind == 5:  # sigmf
        return _sig(p[0], p[1], x)
    if kind == 6:  # dsigmf
        return abs(_sig(p[0], p[1], x) - _sig(p[2], p[3], x))
    if kind == 7:  # psigmf
        return _sig(p[0], p[1], x) * _sig(p[2], p[3], x)
    if kind == 8:  # pimf
        return _smf(p[0], p[1], x) * _zmf(p[2], p[3], x)
    if kind == 9:  # smf
        return _smf(p[0], p[1], x)
    return _zmf(p[0], p[1], x)  # zmf


@njit()
def _curve(kind: int, p: Any, x: Any) -> Any:
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = mf(kind, p, x[i])
    return out


def curve(kind: str, params: tuple[float, ...], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """μ of the term ``kind`` with ``params`` at every point of ``x`` (design section 9).

    Args:
        kind: a membership function of :data:`KINDS`.
        params: its parameters in MATLAB's order.
        x: the points, in the variable's unit.
    """
    n = MF_PARAMS[kind]
    p = np.zeros(4)
    p[:n] = params[:n]
    y: NDArray[np.float64] = _curve(KINDS.index(kind), p, np.ascontiguousarray(x, dtype=np.float64))
    return y
