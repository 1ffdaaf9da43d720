"""The compiled centroid of the clipped-and-aggregated output (design section 9).

Each output term is clipped at its firing strength; skfuzzy adds to the output universe the points
where a sampled term crosses its clipping level (two per term at most), takes the max of the
clipped terms on that refined universe and computes the centroid of the piecewise-linear curve
through those samples exactly. Here the centroid over the base universe is a dot product
(:data:`~rehab_dashboard.core.recovery.terms.W_AREA`, ``W_MOMENT``) and the crossing points are
inserted as exact corrections on the segments that hold them.
"""

from __future__ import annotations

import os
import threading
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.recovery.terms import OUTPUT_UNIVERSE, W_AREA, W_MOMENT, Sampled

__all__ = ["BLOCK", "PARALLEL_POINTS", "defuzzify"]

PARALLEL_POINTS = 512
"""From this many points on (a control surface) the centroids are shared among the cores."""
_LOADED_IN = os.getpid()
_CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@njit()
def _aggregated(cuts: Any, mf: Any, k: int) -> float:
    """max over terms of min(cut, sampled term) at universe sample k."""
    f = 0.0
    for lab in range(cuts.shape[0]):
        v = min(cuts[lab], mf[lab, k])
        if v > f:
            f = v
    return f


@njit()
def _aggregated_at(cuts: Any, x: Any, mf: Any, slope: Any, j: int, u: float) -> float:
    """The same at a point u of segment j, with each term linearly interpolated (np.interp);
    ``slope`` the terms' slope on each segment (``Sampled.slope``)."""
    f = 0.0
    for lab in range(cuts.shape[0]):
        v = min(cuts[lab], slope[lab, j] * (u - x[j]) + mf[lab, j])
        if v > f:
            f = v
    return f


@njit()
def _segment(x1: float, y1: float, x2: float, y2: float) -> tuple[float, float]:
    """(area, moment) of the linear piece from (x1, y1) to (x2, y2)."""
    h = x2 - x1
    return 0.5 * h * (y1 + y2), h / 6.0 * ((2.0 * x1 + x2) * y1 + (x1 + 2.0 * x2) * y2)


@njit()
def _segment_of(x: Any, u: float) -> int:
    """The segment j with x[j] <= u < x[j + 1], clamped to [0, len(x) − 2]."""
    lo = 0
    hi = x.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if x[mid] <= u:
            lo = mid
        else:
            hi = mid
    return lo


@njit()
def _crossings(c: float, x: Any, m: Any, peak: int, out: Any, n: int) -> int:
    """Append to ``out`` where the sampled unimodal term ``m`` crosses level ``c``.

    Those are the points ``skfuzzy.fuzzymath.fuzzy_ops._interp_universe_fast`` finds: the
    segments where ``m >= c`` changes, interpolated linearly. Returns the new count.
    """
    last = m.shape[0] - 1
    if c > m[peak]:
        return n
    lo = 0  # first index of the rising side with m >= c
    hi = peak
    while lo < hi:
        mid = (lo + hi) // 2
        if m[mid] >= c:
            hi = mid
        else:
            lo = mid + 1
    if lo > 0:
        j = lo - 1
        out[n] = x[j] + (c - m[j]) * (x[j + 1] - x[j]) / (m[j + 1] - m[j])
        n += 1
    lo = peak  # last index of the falling side with m >= c
    hi = last
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if m[mid] >= c:
            lo = mid
        else:
            hi = mid - 1
    if lo < last:
        j = lo
        out[n] = x[j] + (c - m[j]) * (x[j + 1] - x[j]) / (m[j + 1] - m[j])
        n += 1
    return n


@njit()
def _base_block(
    cuts: Any, first: int, count: int, mf: Any, wa: Any, wm: Any, area: Any, moment: Any,
    scratch: Any,
) -> None:  # fmt: skip
    """(area, moment) of the clipped-and-aggregated five terms over the base universe samples,
    for the ``count`` points ``first`` … ``first + count − 1`` of ``cuts``, written to the first
    ``count`` entries of ``area`` and ``moment`` (``scratch``: :func:`_scratch`).

    For each point the sums run in four interleaved partial sums (samples k mod 4) added at the
    end, (a0 + a1) + (a2 + a3): a fixed order in strict IEEE arithmetic. The points of a block
    go side by side (the compiler packs them into vectors), each with its own sums, so a point's
    values do not depend on the others of its block. (With ``fastmath`` reassociation the
    compiler chose the order, and the last bit differed between a freshly compiled copy and one
    loaded from numba's cache; a cohort's table must not depend on which worker compiled its
    code.)
    """
    c, f, sa, sm = scratch
    for lab in range(5):
        for p in range(count):
            c[lab, p] = cuts[first + p, lab]
    sa[:, :count] = 0.0
    sm[:, :count] = 0.0
    for k in range(wa.shape[0]):
        m0, m1, m2, m3, m4 = mf[0, k], mf[1, k], mf[2, k], mf[3, k], mf[4, k]
        for p in range(count):
            f[p] = _max_min(c[0, p], c[1, p], c[2, p], c[3, p], c[4, p], m0, m1, m2, m3, m4)
        w1, w2 = wa[k], wm[k]
        lane_a, lane_m = sa[k & 3], sm[k & 3]
        for p in range(count):
            lane_a[p] += w1 * f[p]
            lane_m[p] += w2 * f[p]
    for p in range(count):
        area[p] = (sa[0, p] + sa[1, p]) + (sa[2, p] + sa[3, p])
        moment[p] = (sm[0, p] + sm[1, p]) + (sm[2, p] + sm[3, p])


BLOCK = 32
"""Points whose base sums go side by side (:func:`_base_block`)."""


@njit()
def _scratch(nterms: int) -> Any:
    """The scratch arrays of :func:`_base_block`: the cuts of a block's points by term, their
    aggregated curve at one sample, and the four partial sums of area and moment."""
    return (
        np.empty((nterms, BLOCK)), np.empty(BLOCK), np.empty((4, BLOCK)), np.empty((4, BLOCK))
    )  # fmt: skip


@njit(inline="always")
def _max_min(
    c0: float, c1: float, c2: float, c3: float, c4: float,
    m0: float, m1: float, m2: float, m3: float, m4: float,
) -> float:  # fmt: skip
    """max over the five terms of min(cut, term) at one sample."""
    f01 = max(min(c0, m0), min(c1, m1))
    f23 = max(min(c2, m2), min(c3, m3))
    return max(max(f01, f23), min(c4, m4))


@njit()
def _centroid(
    c: Any, x: Any, mf: Any, slope: Any, peak: Any, area: float, moment: float, extra: Any
) -> float:
    """Centroid of the aggregated output clipped at the five ``c``, from its base sums ``area``
    and ``moment`` (:func:`_base_block`) and the crossing points (``extra``: scratch);
    ``slope`` the terms' slope on each segment (``Sampled.slope``)."""
    nterms = c.shape[0]
    n = 0
    for lab in range(nterms):
        n = _crossings(c[lab], x, mf[lab], peak[lab], extra, n)
    for a in range(1, n):  # insertion sort of the (few) crossing points
        v = extra[a]
        b = a - 1
        while b >= 0 and extra[b] > v:
            extra[b + 1] = extra[b]
            b -= 1
        extra[b + 1] = v
    prev_j = -1
    prev_u = 0.0
    prev_f = 0.0
    for a in range(n):
        u = extra[a]
        j = _segment_of(x, u)
        fu = _aggregated_at(c, x, mf, slope, j, u)
        if j == prev_j:
            xl, fl = prev_u, prev_f
        else:
            xl, fl = x[j], _aggregated(c, mf, j)
        xr, fr = x[j + 1], _aggregated(c, mf, j + 1)
        a1, m1 = _segment(xl, fl, u, fu)
        a2, m2 = _segment(u, fu, xr, fr)
        a0, m0 = _segment(xl, fl, xr, fr)
        area += a1 + a2 - a0
        moment += m1 + m2 - m0
        prev_j, prev_u, prev_f = j, u, fu
    return moment / max(area, 2.220446049250313e-16)


@njit(nogil=True)
def _centroid_range(
    cuts: Any, start: int, stop: int, x: Any, mf: Any, slope: Any, peak: Any, wa: Any, wm: Any,
    out: Any,
) -> None:  # fmt: skip
    """``out[p]`` = the centroid of the aggregated output for each row p of ``cuts`` (points ×
    five terms) from ``start`` to ``stop``, :data:`BLOCK` points' base sums at a time."""
    nterms = cuts.shape[1]
    scratch = _scratch(nterms)
    extra = np.empty(2 * nterms)
    area = np.empty(BLOCK)
    moment = np.empty(BLOCK)
    for first in range(start, stop, BLOCK):
        count = min(BLOCK, stop - first)
        _base_block(cuts, first, count, mf, wa, wm, area, moment, scratch)
        for p in range(count):
            c = cuts[first + p]
            out[first + p] = _centroid(c, x, mf, slope, peak, area[p], moment[p], extra)


@njit(nogil=True)
def _centroids(cuts: Any, x: Any, mf: Any, slope: Any, peak: Any, wa: Any, wm: Any) -> Any:
    """Centroid of the aggregated output for each row of ``cuts`` (points × five terms)."""
    out = np.empty(cuts.shape[0])
    _centroid_range(cuts, 0, cuts.shape[0], x, mf, slope, peak, wa, wm, out)
    return out


def _centroids_parallel(cuts: Any, x: Any, mf: Any, slope: Any, peak: Any, wa: Any, wm: Any) -> Any:
    """:func:`_centroids` with the points in one contiguous part per core, each part on its own
    thread (the compiled loop releases the GIL, so they run at once); each point's arithmetic
    is the same, so the values are the same to the bit on every run. Plain threads rather than
    OpenMP's: on a busy machine OpenMP's threads spin waiting for one another's cores."""
    npts = cuts.shape[0]
    out = np.empty(npts)
    parts = max(1, min(_CORES, npts // BLOCK))
    size = -(-npts // parts)
    bounds = [(min(npts, i * size), min(npts, (i + 1) * size)) for i in range(parts)]
    threads = [
        threading.Thread(target=_centroid_range,
                         args=(cuts, a, b, x, mf, slope, peak, wa, wm, out), daemon=True)
        for a, b in bounds[1:]
    ]  # fmt: skip
    for t in threads:
        t.start()
    try:
        _centroid_range(cuts, *bounds[0], x, mf, slope, peak, wa, wm, out)
    finally:
        for t in threads:
            t.join()
    return out


def defuzzify(cuts: NDArray[np.float64], system: Sampled) -> NDArray[np.float64]:
    """Centroid Δε of the aggregated output for each row of ``cuts`` (points × five terms), the
    output terms sampled in ``system`` (:func:`.terms.sampled_system`).

    Design section 9.
    """
    # a forked child (a cohort's worker) stays serial: its siblings hold the other cores
    parallel = len(cuts) >= PARALLEL_POINTS and os.getpid() == _LOADED_IN and _CORES > 1
    run = _centroids_parallel if parallel else _centroids
    z: NDArray[np.float64] = run(
        np.ascontiguousarray(cuts), OUTPUT_UNIVERSE, system.output, system.slope, system.peak,
        W_AREA, W_MOMENT,
    )  # fmt: skip
    return z
