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
from rehab_dashboard.core.recovery.terms import (
    LABELS,
    OUTPUT_UNIVERSE,
    W_AREA,
    W_MOMENT,
    Sampled,
)
from rehab_dashboard.core.threads import CORES as _CORES

__all__ = ["BLOCK", "PARALLEL_POINTS", "TERMS", "defuzzify"]

PARALLEL_POINTS = 512
"""From this many points on (a control surface) the centroids are shared among the cores."""
_LOADED_IN = os.getpid()


TERMS = len(LABELS)
"""The output terms NB → PB (five, a constant of the compiled loops)."""


@njit(inline="always")
def _max_min(
    c0: float, c1: float, c2: float, c3: float, c4: float,
    m0: float, m1: float, m2: float, m3: float, m4: float,
) -> float:  # fmt: skip
    """max over the five terms of min(cut, term) at one sample."""
    f01 = max(min(c0, m0), min(c1, m1))
    f23 = max(min(c2, m2), min(c3, m3))
    return max(max(f01, f23), min(c4, m4))


@njit(inline="always")
def _aggregated(
    c0: float, c1: float, c2: float, c3: float, c4: float, mf: Any, k: int
) -> float:  # fmt: skip
    """The aggregated output at universe sample k: :func:`_max_min` of the cuts ``c0`` … ``c4``
    and the sampled terms ``mf`` there."""
    return _max_min(c0, c1, c2, c3, c4, mf[0, k], mf[1, k], mf[2, k], mf[3, k], mf[4, k])


@njit(inline="always")
def _aggregated_at(
    c0: float, c1: float, c2: float, c3: float, c4: float, x: Any, mf: Any, slope: Any, j: int,
    u: float,
) -> float:  # fmt: skip
    """The same at a point u of segment j, with each term linearly interpolated (np.interp);
    ``slope`` the terms' slope on each segment (``Sampled.slope``)."""
    d = u - x[j]
    return _max_min(
        c0, c1, c2, c3, c4, slope[0, j] * d + mf[0, j], slope[1, j] * d + mf[1, j],
        slope[2, j] * d + mf[2, j], slope[3, j] * d + mf[3, j], slope[4, j] * d + mf[4, j],
    )  # fmt: skip


@njit(inline="always")
def _segment(x1: float, y1: float, x2: float, y2: float) -> tuple[float, float]:
    """(area, moment) of the linear piece from (x1, y1) to (x2, y2)."""
    h = x2 - x1
    return 0.5 * h * (y1 + y2), h / 6.0 * ((2.0 * x1 + x2) * y1 + (x1 + 2.0 * x2) * y2)


@njit(inline="always")
def _segment_at(x: Any, u: float, j: int) -> int:
    """The segment k with x[k] <= u < x[k + 1], clamped to [0, len(x) − 2] (0 for a NaN ``u``),
    found from segment ``j``, the one ``u`` was interpolated on: the same or a neighbour (a
    crossing interpolated to the end of its segment rounds onto the next one's start)."""
    last = x.shape[0] - 2
    if u != u:
        return 0
    while j < last and x[j + 1] <= u:
        j += 1
    while j > 0 and x[j] > u:
        j -= 1
    return j


@njit(inline="always")
def _add_crossing(c: float, x: Any, m: Any, j: int, out: Any, seg: Any, n: int) -> int:
    """Append to ``out`` the point of segment ``j`` where the sampled term ``m`` takes the level
    ``c`` (linearly interpolated), and to ``seg`` its segment (:func:`_segment_at`); returns the
    new count ``n + 1``."""
    u = x[j] + (c - m[j]) * (x[j + 1] - x[j]) / (m[j + 1] - m[j])
    out[n] = u
    seg[n] = _segment_at(x, u, j)
    return n + 1


@njit(inline="always")
def _crossings(c: float, x: Any, m: Any, peak: int, out: Any, seg: Any, n: int) -> int:
    """Append to ``out`` where the sampled unimodal term ``m`` crosses level ``c``, and to ``seg``
    the segment that holds each crossing (:func:`_segment_at`).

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
        n = _add_crossing(c, x, m, lo - 1, out, seg, n)
    lo = peak  # last index of the falling side with m >= c
    hi = last
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if m[mid] >= c:
            lo = mid
        else:
            hi = mid - 1
    if lo < last:
        n = _add_crossing(c, x, m, lo, out, seg, n)
    return n


BLOCK = 32
"""Points whose base sums go side by side (:func:`_base_block`)."""


@njit(inline="always")
def _base_block(
    cuts: Any, first: int, count: int, by_sample: Any, wa: Any, wm: Any, area: Any, moment: Any,
    scratch: Any,
) -> None:  # fmt: skip
    """(area, moment) of the clipped-and-aggregated five terms over the base universe samples,
    for the ``count`` (≤ :data:`BLOCK`) points ``first`` … ``first + count − 1`` of ``cuts``,
    written to the first ``count`` entries of ``area`` and ``moment``; ``by_sample`` the terms
    sample by sample (``Sampled.by_sample``), ``scratch``: :func:`_scratch`.

    For each point the sums run in four interleaved partial sums (samples k mod 4) added at the
    end, (a0 + a1) + (a2 + a3): a fixed order in strict IEEE arithmetic. The points of a block
    go side by side, :data:`BLOCK` of them in every pass (the missing ones of the last block cut
    at 0), each with its own sums, so a point's values do not depend on the others of its
    block. With the block's width known when the loop is compiled and every array flat, the
    compiler packs the points into vectors with no run-time checks. (With ``fastmath``
    reassociation the compiler chose the order, and the last bit differed between a freshly
    compiled copy and one loaded from numba's cache; a cohort's table must not depend on which
    worker compiled its code.)
    """
    c, sa, sm = scratch
    for lab in range(TERMS):
        for p in range(BLOCK):
            c[lab * BLOCK + p] = cuts[first + p, lab] if p < count else 0.0
    for i in range(4 * BLOCK):
        sa[i] = 0.0
        sm[i] = 0.0
    for k in range(wa.shape[0]):
        m0, m1, m2, m3, m4 = (by_sample[k, 0], by_sample[k, 1], by_sample[k, 2],
                              by_sample[k, 3], by_sample[k, 4])  # fmt: skip
        w1, w2 = wa[k], wm[k]
        r = (k & 3) * BLOCK
        for p in range(BLOCK):
            f = _max_min(c[p], c[BLOCK + p], c[2 * BLOCK + p], c[3 * BLOCK + p],
                         c[4 * BLOCK + p], m0, m1, m2, m3, m4)  # fmt: skip
            sa[r + p] += w1 * f
            sm[r + p] += w2 * f
    for p in range(count):
        area[p] = (sa[p] + sa[BLOCK + p]) + (sa[2 * BLOCK + p] + sa[3 * BLOCK + p])
        moment[p] = (sm[p] + sm[BLOCK + p]) + (sm[2 * BLOCK + p] + sm[3 * BLOCK + p])


@njit()
def _scratch() -> Any:
    """The scratch arrays of :func:`_base_block`, flat: the cuts of a block's points by term,
    and the four partial sums of area and moment."""
    return np.empty(TERMS * BLOCK), np.empty(4 * BLOCK), np.empty(4 * BLOCK)


@njit(inline="always")
def _centroid(
    cuts: Any, p: int, x: Any, mf: Any, slope: Any, peak: Any, area: float, moment: float,
    extra: Any, seg: Any,
) -> float:  # fmt: skip
    """Centroid of the aggregated output clipped at the five cuts of row ``p`` of ``cuts``, from
    its base sums ``area`` and ``moment`` (:func:`_base_block`) and the crossing points and
    their segments (``extra``, ``seg``: scratch); ``slope`` the terms' slope on each segment
    (``Sampled.slope``)."""
    c0, c1, c2, c3, c4 = cuts[p, 0], cuts[p, 1], cuts[p, 2], cuts[p, 3], cuts[p, 4]
    n = _crossings(c0, x, mf[0], peak[0], extra, seg, 0)
    n = _crossings(c1, x, mf[1], peak[1], extra, seg, n)
    n = _crossings(c2, x, mf[2], peak[2], extra, seg, n)
    n = _crossings(c3, x, mf[3], peak[3], extra, seg, n)
    n = _crossings(c4, x, mf[4], peak[4], extra, seg, n)
    for a in range(1, n):  # insertion sort of the (few) crossing points, with their segments
        v = extra[a]
        sv = seg[a]
        b = a - 1
        while b >= 0 and extra[b] > v:
            extra[b + 1] = extra[b]
            seg[b + 1] = seg[b]
            b -= 1
        extra[b + 1] = v
        seg[b + 1] = sv
    prev_j = -1
    prev_u = 0.0
    prev_f = 0.0
    for a in range(n):
        u = extra[a]
        j = seg[a]
        fu = _aggregated_at(c0, c1, c2, c3, c4, x, mf, slope, j, u)
        if j == prev_j:
            xl, fl = prev_u, prev_f
        else:
            xl, fl = x[j], _aggregated(c0, c1, c2, c3, c4, mf, j)
        xr, fr = x[j + 1], _aggregated(c0, c1, c2, c3, c4, mf, j + 1)
        a1, m1 = _segment(xl, fl, u, fu)
        a2, m2 = _segment(u, fu, xr, fr)
        a0, m0 = _segment(xl, fl, xr, fr)
        area += a1 + a2 - a0
        moment += m1 + m2 - m0
        prev_j, prev_u, prev_f = j, u, fu
    return moment / max(area, 2.220446049250313e-16)


@njit(nogil=True)
def _centroid_range(
    cuts: Any, start: int, stop: int, x: Any, mf: Any, by_sample: Any, slope: Any, peak: Any,
    wa: Any, wm: Any, out: Any,
) -> None:  # fmt: skip
    """``out[p]`` = the centroid of the aggregated output for each row p of ``cuts`` (points ×
    five terms) from ``start`` to ``stop``, :data:`BLOCK` points' base sums at a time."""
    scratch = _scratch()
    extra = np.empty(2 * TERMS)
    seg = np.empty(2 * TERMS, dtype=np.int64)
    area = np.empty(BLOCK)
    moment = np.empty(BLOCK)
    for first in range(start, stop, BLOCK):
        count = min(BLOCK, stop - first)
        _base_block(cuts, first, count, by_sample, wa, wm, area, moment, scratch)
        for p in range(count):
            out[first + p] = _centroid(
                cuts, first + p, x, mf, slope, peak, area[p], moment[p], extra, seg
            )


@njit(nogil=True)
def _centroids(
    cuts: Any, x: Any, mf: Any, by_sample: Any, slope: Any, peak: Any, wa: Any, wm: Any
) -> Any:
    """Centroid of the aggregated output for each row of ``cuts`` (points × five terms)."""
    out = np.empty(cuts.shape[0])
    _centroid_range(cuts, 0, cuts.shape[0], x, mf, by_sample, slope, peak, wa, wm, out)
    return out


def _centroids_parallel(
    cuts: Any, x: Any, mf: Any, by_sample: Any, slope: Any, peak: Any, wa: Any, wm: Any
) -> Any:
    """:func:`_centroids` with the points in one contiguous part per core, each part on its own
    thread (the compiled loop releases the GIL, so they run at once); each point's arithmetic
    is the same, so the values are the same to the bit on every run. Plain threads rather than
    OpenMP's: on a busy machine OpenMP's threads spin waiting for one another's cores."""
    npts = cuts.shape[0]
    out = np.empty(npts)
    parts = max(1, min(_CORES, npts // BLOCK))
    size = -(-npts // parts)
    bounds = [(min(npts, i * size), min(npts, (i + 1) * size)) for i in range(parts)]
    args = (x, mf, by_sample, slope, peak, wa, wm, out)
    threads = [
        threading.Thread(target=_centroid_range, args=(cuts, a, b, *args), daemon=True)
        for a, b in bounds[1:]
    ]
    for t in threads:
        t.start()
    try:
        _centroid_range(cuts, *bounds[0], *args)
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
        np.ascontiguousarray(cuts), OUTPUT_UNIVERSE, system.output, system.by_sample,
        system.slope, system.peak, W_AREA, W_MOMENT,
    )  # fmt: skip
    return z
