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
from typing import Any

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from rehab_dashboard.core.recovery.terms import OUTPUT_UNIVERSE, W_AREA, W_MOMENT, Sampled

__all__ = ["CHUNKS", "PARALLEL_POINTS", "defuzzify"]

PARALLEL_POINTS = 512
"""From this many points on (a control surface) the centroids are shared among the cores."""
CHUNKS = 64
"""The chunks of points the cores share (a fixed split: each point is computed alone)."""
_LOADED_IN = os.getpid()


@njit(cache=True)
def _aggregated(cuts: Any, mf: Any, k: int) -> float:
    """max over terms of min(cut, sampled term) at universe sample k."""
    f = 0.0
    for lab in range(cuts.shape[0]):
        v = min(cuts[lab], mf[lab, k])
        if v > f:
            f = v
    return f


@njit(cache=True)
def _aggregated_at(cuts: Any, x: Any, mf: Any, j: int, u: float) -> float:
    """The same at a point u of segment j, with each term linearly interpolated (np.interp)."""
    f = 0.0
    dx = x[j + 1] - x[j]
    for lab in range(cuts.shape[0]):
        slope = (mf[lab, j + 1] - mf[lab, j]) / dx
        v = min(cuts[lab], slope * (u - x[j]) + mf[lab, j])
        if v > f:
            f = v
    return f


@njit(cache=True)
def _segment(x1: float, y1: float, x2: float, y2: float) -> tuple[float, float]:
    """(area, moment) of the linear piece from (x1, y1) to (x2, y2)."""
    h = x2 - x1
    return 0.5 * h * (y1 + y2), h / 6.0 * ((2.0 * x1 + x2) * y1 + (x1 + 2.0 * x2) * y2)


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def _base_sums(c: Any, mf: Any, wa: Any, wm: Any, f: Any) -> tuple[float, float]:
    """(area, moment) of the clipped-and-aggregated five terms over the base universe samples
    (``f``: scratch for the aggregated curve).

    The curve first, sample by sample (the compiler packs the samples into vectors), then the
    sums in four interleaved partial sums (samples k mod 4) added at the end: a fixed order in
    strict IEEE arithmetic that still pipelines. (With ``fastmath`` reassociation the compiler
    chose the order, and the last bit differed between a freshly compiled copy and one loaded
    from numba's cache; a cohort's table must not depend on which worker compiled its code.)
    """
    c0, c1, c2, c3, c4 = c[0], c[1], c[2], c[3], c[4]
    m0, m1, m2, m3, m4 = mf[0], mf[1], mf[2], mf[3], mf[4]
    n = wa.shape[0]
    for k in range(n):
        f[k] = _max_min(c0, c1, c2, c3, c4, m0[k], m1[k], m2[k], m3[k], m4[k])
    a0 = a1 = a2 = a3 = 0.0
    s0 = s1 = s2 = s3 = 0.0
    k = 0
    while k + 4 <= n:
        a0 += wa[k] * f[k]
        a1 += wa[k + 1] * f[k + 1]
        a2 += wa[k + 2] * f[k + 2]
        a3 += wa[k + 3] * f[k + 3]
        s0 += wm[k] * f[k]
        s1 += wm[k + 1] * f[k + 1]
        s2 += wm[k + 2] * f[k + 2]
        s3 += wm[k + 3] * f[k + 3]
        k += 4
    rest = n - k  # the last samples, each to its lane k mod 4 (k is a multiple of 4 here)
    if rest > 0:
        a0 += wa[k] * f[k]
        s0 += wm[k] * f[k]
    if rest > 1:
        a1 += wa[k + 1] * f[k + 1]
        s1 += wm[k + 1] * f[k + 1]
    if rest > 2:
        a2 += wa[k + 2] * f[k + 2]
        s2 += wm[k + 2] * f[k + 2]
    return (a0 + a1) + (a2 + a3), (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _max_min(
    c0: float, c1: float, c2: float, c3: float, c4: float,
    m0: float, m1: float, m2: float, m3: float, m4: float,
) -> float:  # fmt: skip
    """max over the five terms of min(cut, term) at one sample."""
    f01 = max(min(c0, m0), min(c1, m1))
    f23 = max(min(c2, m2), min(c3, m3))
    return max(max(f01, f23), min(c4, m4))


@njit(cache=True)
def _centroid(
    c: Any, x: Any, mf: Any, peak: Any, wa: Any, wm: Any, extra: Any, curve: Any
) -> float:
    """Centroid of the aggregated output clipped at the five ``c`` (``extra``, ``curve``:
    scratch)."""
    nterms = c.shape[0]
    area, moment = _base_sums(c, mf, wa, wm, curve)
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
        fu = _aggregated_at(c, x, mf, j, u)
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


@njit(cache=True, nogil=True)
def _centroids(cuts: Any, x: Any, mf: Any, peak: Any, wa: Any, wm: Any) -> Any:
    """Centroid of the aggregated output for each row of ``cuts`` (points × five terms)."""
    npts, nterms = cuts.shape
    out = np.empty(npts)
    extra = np.empty(2 * nterms)
    curve = np.empty(wa.shape[0])
    for p in range(npts):
        out[p] = _centroid(cuts[p], x, mf, peak, wa, wm, extra, curve)
    return out


@njit(cache=True, parallel=True)
def _centroids_parallel(cuts: Any, x: Any, mf: Any, peak: Any, wa: Any, wm: Any) -> Any:
    """:func:`_centroids` with the points in :data:`CHUNKS` chunks shared among the cores; each
    point's arithmetic is the same, so the values are the same to the bit on every run."""
    npts, nterms = cuts.shape
    out = np.empty(npts)
    size = (npts + CHUNKS - 1) // CHUNKS
    for chunk in prange(CHUNKS):
        extra = np.empty(2 * nterms)
        curve = np.empty(wa.shape[0])
        for p in range(chunk * size, min(npts, (chunk + 1) * size)):
            out[p] = _centroid(cuts[p], x, mf, peak, wa, wm, extra, curve)
    return out


def defuzzify(cuts: NDArray[np.float64], system: Sampled) -> NDArray[np.float64]:
    """Centroid Δε of the aggregated output for each row of ``cuts`` (points × five terms), the
    output terms sampled in ``system`` (:func:`.terms.sampled_system`).

    Design section 9.
    """
    # OpenMP's runtime does not survive a fork: a forked child (a cohort's worker) stays serial
    parallel = len(cuts) >= PARALLEL_POINTS and os.getpid() == _LOADED_IN
    run = _centroids_parallel if parallel else _centroids
    z: NDArray[np.float64] = run(
        np.ascontiguousarray(cuts), OUTPUT_UNIVERSE, system.output, system.peak, W_AREA,
        W_MOMENT,
    )  # fmt: skip
    return z
