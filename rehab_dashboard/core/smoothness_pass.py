"""The compiled passes behind :mod:`.smoothness`: the hand's motion, its path length and LDLJ.

* :func:`hand_rows`: each iteration's q and q̇ give the hand's speed (for SPARC), its path
  length and its LDLJ: the hand path and velocity from
  :func:`~rehab_dashboard.core.dynamics.link_trig`,
  :func:`~rehab_dashboard.core.dynamics.elbow_hand_of_trig` and
  :func:`~rehab_dashboard.core.dynamics.hand_velocity_of_trig` (the one definition of the
  kinematics), the velocity low-passed by :func:`~.lowpass.zero_lag_lowpass_columns`, then
  differentiated. The iterations run side by side, sample by sample (each row's column its own
  recurrence), the independent steps of a recurrence taken for all samples before it, so the
  compiled loops run over several rows or samples at once; every value is that of the row alone,
  in the same order.

SPARC's spectrum below its cut-off is :mod:`.spectrum`'s; :func:`hand_measures` is
:func:`hand_rows` and SPARC of its speeds by that spectrum in one compiled call.

Only numpy and numba; no I/O.
"""

from __future__ import annotations

import math

import numpy as np

from rehab_dashboard.core.dynamics import (
    SHIFT_MAX,
    Robot,
    elbow_hand_of_trig,
    hand_velocity_of_trig,
    link_trig,
    rotated_sincos,
    shifted_sincos,
    step_sincos,
)
from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.lowpass import zero_lag_lowpass_columns
from rehab_dashboard.core.spectrum import SpectrumTables, sparc_pruned_rows

__all__ = [
    "ANCHOR",
    "ROWS",
    "hand_measures",
    "hand_rows",
    "ldlj_row",
    "path_length_row",
]

ROWS = 8
""":func:`hand_measures` takes this many rows (iterations) at a time: its working arrays, some
twelve of n × 2·ROWS values (128 kB at 1000 samples), stay in the cache, and below the
server's mmap threshold (``dashboard/server/guards``) for up to 1 024 samples an iteration,
however many iterations a session has; SPARC's sweeps take as many
(:data:`~rehab_dashboard.core.spectrum.GROUP`)."""
ANCHOR = 32
""":func:`hand_rows` takes the links' sines and cosines from the C library at every ANCHOR-th
sample and from the previous sample's by :func:`~rehab_dashboard.core.dynamics.shifted_sincos`
between (a few ulps from the library's)."""


@njit(inline="always")
def _gradient(x: np.ndarray, dt: float, out: np.ndarray, lo: int, hi: int) -> None:
    """Rows ``lo`` … ``hi`` of ``numpy.gradient(x, dt, axis=0)`` of ``(n, d)`` x (n ≥ 2) in
    ``out``: central differences, one-sided at the ends; the columns side by side."""
    n, d = x.shape
    for i in range(lo, hi + 1):
        if i == 0:
            for j in range(d):
                out[0, j] = (x[1, j] - x[0, j]) / dt
        elif i == n - 1:
            for j in range(d):
                out[n - 1, j] = (x[n - 1, j] - x[n - 2, j]) / dt
        else:
            for j in range(d):
                out[i, j] = (x[i + 1, j] - x[i - 1, j]) / (2.0 * dt)


@njit(nogil=True)
def ldlj_row(v: np.ndarray, dt: float, c: np.ndarray, filtered: bool, edge: int) -> float:
    """LDLJ of one velocity ``v`` ``(n, d)`` [m/s] sampled every ``dt`` s (Balasubramanian et al.
    2015, eq. 5): each component low-passed (:func:`zero_lag_lowpass` by the coefficients ``c``
    of :func:`lowpass_coefficients`, when ``filtered``), the jerk its
    second derivative by central differences, −ln((t₂ − t₁)³ / v_peak² ∫ ‖jerk‖² dt) with the
    peak speed and the trapezoidal integral over samples ``edge`` … n − 1 − ``edge``. NaN when
    that leaves fewer than 3 samples, a sample is not finite, or there is no motion.

    The speed-normalised LDLJ of :mod:`.smoothness`; ``dt`` [s].
    """
    n = v.shape[0]
    if n - 1 - 2 * edge < 2 or not _finite(v):
        return math.nan
    return float(_ldlj_of_smooth(zero_lag_lowpass_columns(v, c) if filtered else v, dt, edge, 1)[0])


@njit(inline="always")
def _finite(v: np.ndarray) -> bool:
    """Whether every entry of ``(n, d)`` v is finite."""
    for i in range(v.shape[0]):
        for j in range(v.shape[1]):
            if not math.isfinite(v[i, j]):
                return False
    return True


@njit(nogil=True)
def _ldlj_of_smooth(smooth: np.ndarray, dt: float, edge: int, rows: int) -> np.ndarray:
    """:func:`ldlj_row` of each of ``rows`` velocities side by side in ``smooth`` ``(n, d·rows)``
    (component j of row r in column j·rows + r), already low-passed (or left as they are), with
    at least 3 samples ``edge`` samples or more from each end; ``(rows,)``. A row that is not
    finite gives a meaningless value."""
    n, w = smooth.shape
    d = w // max(rows, 1)
    lo, hi = edge, n - 1 - edge
    acc = np.empty((n, w))
    _gradient(smooth, dt, acc, max(lo - 1, 0), min(hi + 1, n - 1))
    jerk = np.empty((n, w))
    _gradient(acc, dt, jerk, lo, hi)
    top = np.zeros(rows)  # the peak speed's square (the square root is monotone, correctly rounded)
    integral = np.zeros(rows)
    j2 = np.empty(rows)
    last = np.empty(rows)
    s = np.empty(rows)
    for i in range(lo, hi + 1):
        for r in range(rows):
            j2[r] = 0.0
            s[r] = 0.0
        for j in range(d):
            for r in range(rows):
                k = j * rows + r
                j2[r] += jerk[i, k] * jerk[i, k]
                s[r] += smooth[i, k] * smooth[i, k]
        for r in range(rows):
            top[r] = max(top[r], s[r])
        for r in range(rows):
            if i > lo:
                integral[r] += 0.5 * (j2[r] + last[r])
            last[r] = j2[r]
    out = np.empty(rows)
    duration = (hi - lo) * dt
    for r in range(rows):
        peak = math.sqrt(top[r])
        total = integral[r] * dt
        if not (peak > 0.0 and total > 0.0):
            out[r] = math.nan
        else:
            out[r] = -math.log(duration**3 / peak**2 * total)
    return out


@njit(nogil=True)
def path_length_row(x: np.ndarray) -> float:
    """Σ‖x_{n+1} − x_n‖ of one path ``x`` ``(n, d)``, the sum taken in order.

    The path length of :mod:`.smoothness`, beside the measures of design section 10.
    """
    return float(_path_lengths(x, 1)[0])


@njit(nogil=True)
def _path_lengths(x: np.ndarray, rows: int) -> np.ndarray:
    """:func:`path_length_row` of each of ``rows`` paths side by side in ``x`` ``(n, d·rows)``
    (coordinate j of row r in column j·rows + r), ``(rows,)``."""
    n, w = x.shape
    d = w // max(rows, 1)
    total = np.zeros(rows)
    s = np.empty(rows)
    for i in range(1, n):
        for r in range(rows):
            s[r] = 0.0
        for j in range(d):
            for r in range(rows):
                dx = x[i, j * rows + r] - x[i - 1, j * rows + r]
                s[r] += dx * dx
        for r in range(rows):
            total[r] += math.sqrt(s[r])
    return total


@njit(nogil=True)
def _link_trig_rows(q: np.ndarray, sn: np.ndarray, cs: np.ndarray) -> None:
    """The sines ``sn`` and cosines ``cs`` ``(n, 2·rows)`` of each row's links (q1 in column r,
    q1 + q2 in column rows + r) for ``q`` ``(rows, n, 2)``: :func:`link_trig` at every
    :data:`ANCHOR`-th sample, :func:`shifted_sincos` of the previous sample's between, its
    steps' terms (:func:`step_sincos`) taken for all samples first, then the rows' recurrences
    side by side."""
    rows, n = q.shape[0], q.shape[1]
    w = 2 * rows
    angle = np.empty((n, w))
    for r in range(rows):
        for i in range(n):
            angle[i, r] = q[r, i, 0]
            angle[i, rows + r] = q[r, i, 0] + q[r, i, 1]
    sd = np.empty((n, w))
    omc = np.empty((n, w))
    far = np.zeros(n, dtype=np.int64)  # steps past SHIFT_MAX at each sample
    for i in range(1, n):
        for j in range(w):
            sd[i, j], omc[i, j] = step_sincos(angle[i, j] - angle[i - 1, j])
        for j in range(w):
            far[i] += abs(angle[i, j] - angle[i - 1, j]) > SHIFT_MAX
    for i in range(n):
        if i % ANCHOR == 0:
            for r in range(rows):
                cs[i, r], sn[i, r], cs[i, rows + r], sn[i, rows + r] = link_trig(
                    q[r, i, 0], q[r, i, 1]
                )
            continue
        for j in range(w):
            sn[i, j], cs[i, j] = rotated_sincos(sn[i - 1, j], cs[i - 1, j], sd[i, j], omc[i, j])
        if far[i]:  # those steps by the C library, as shifted_sincos takes them
            for j in range(w):
                a = angle[i - 1, j]
                if abs(angle[i, j] - a) > SHIFT_MAX:
                    sn[i, j], cs[i, j] = shifted_sincos(sn[i - 1, j], cs[i - 1, j], a,
                                                        angle[i, j] - a)  # fmt: skip


@njit(nogil=True)
def hand_rows(
    q: np.ndarray,
    qdot: np.ndarray,
    p: Robot,
    dt: float,
    c: np.ndarray,
    filtered: bool,
    edge: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(speed ``(rows, n)``, path length ``(rows,)``, LDLJ ``(rows,)``) of the hand for each row
    of ``q`` [rad] and ``qdot`` [rad/s], ``(rows, n, 2)`` each, of the robot ``p``: the hand path
    and velocity J(q) q̇ (design section 2), :func:`path_length_row` of the path and
    :func:`ldlj_row` of the velocity, with its ``c``, ``filtered`` and ``edge`` (samples left out
    at each end); the rows side by side, each as alone.

    The measures of :mod:`.smoothness`, beside those of design section 10; ``dt`` [s].
    """
    rows, n = q.shape[0], q.shape[1]
    speed = np.empty((rows, n))
    ldlj = np.full(rows, math.nan)
    sn = np.empty((n, 2 * rows))
    cs = np.empty((n, 2 * rows))
    _link_trig_rows(q, sn, cs)
    v = np.empty((n, 2 * rows))  # row r's velocity in columns r, rows + r
    hand = np.empty((n, 2 * rows))  # and its path
    for i in range(n):
        for r in range(rows):
            c1, s1, c12, s12 = cs[i, r], sn[i, r], cs[i, rows + r], sn[i, rows + r]
            _, _, hand[i, r], hand[i, rows + r] = elbow_hand_of_trig(c1, s1, c12, s12, p)
            vx, vy = hand_velocity_of_trig(c1, s1, c12, s12, qdot[r, i, 0], qdot[r, i, 1], p)
            v[i, r], v[i, rows + r] = vx, vy
            speed[r, i] = math.sqrt(vx * vx + vy * vy)
    length = _path_lengths(hand, rows)
    if n - 1 - 2 * edge < 2:
        return speed, length, ldlj
    # every row's components low-passed side by side: each column's recurrence is its own
    found = _ldlj_of_smooth(zero_lag_lowpass_columns(v, c) if filtered else v, dt, edge, rows)
    for r in range(rows):
        if _finite(v[:, r::rows]):  # row r's components, columns r and rows + r
            ldlj[r] = found[r]
    return speed, length, ldlj


@njit(nogil=True)
def hand_measures(
    q: np.ndarray,
    qdot: np.ndarray,
    p: Robot,
    dt: float,
    c: np.ndarray,
    filtered: bool,
    edge: int,
    tables: SpectrumTables,
    freqs: np.ndarray,
    threshold: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(SPARC, path length, LDLJ), ``(rows,)`` each, of the hand for each row of ``q`` [rad] and
    ``qdot`` [rad/s]: :func:`hand_rows` (with ``p``, ``dt``, ``c``, ``filtered`` and ``edge``),
    then :func:`~rehab_dashboard.core.spectrum.sparc_pruned_rows` (with ``tables``, ``freqs``
    [Hz] and ``threshold``) of the speeds that are finite and not all zero; NaN for the others.
    A speed is never negative, so its spectrum peaks at 0 Hz, as the pruned spectrum needs.

    :data:`ROWS` rows at a time, so that the working arrays are the same size for any number
    of iterations (each row's values are its own, however many run beside it).

    The measures of :mod:`.smoothness` (Balasubramanian et al. 2015, eqs. 2–3 and 5), beside
    those of design section 10; ``dt`` [s].
    """
    rows = q.shape[0]
    sparc = np.empty(rows)
    length = np.empty(rows)
    ldlj = np.empty(rows)
    for a in range(0, rows, ROWS):
        b = min(a + ROWS, rows)
        found = _hand_measures_of(q[a:b], qdot[a:b], p, dt, c, filtered, edge, tables, freqs,
                                  threshold)  # fmt: skip
        sparc[a:b], length[a:b], ldlj[a:b] = found[0], found[1], found[2]
    return sparc, length, ldlj


@njit(nogil=True)
def _hand_measures_of(
    q: np.ndarray,
    qdot: np.ndarray,
    p: Robot,
    dt: float,
    c: np.ndarray,
    filtered: bool,
    edge: int,
    tables: SpectrumTables,
    freqs: np.ndarray,
    threshold: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`hand_measures` of the rows of ``q`` and ``qdot`` all at once."""
    speed, length, ldlj = hand_rows(q, qdot, p, dt, c, filtered, edge)
    rows = speed.shape[0]
    measured = np.empty(rows, dtype=np.int64)
    count = 0
    for r in range(rows):
        finite, moving = True, False
        for i in range(speed.shape[1]):
            finite = finite and math.isfinite(speed[r, i])
            moving = moving or speed[r, i] != 0.0
        if finite and moving:
            measured[count] = r
            count += 1
    sparc = np.full(rows, math.nan)
    values = sparc_pruned_rows(speed, measured[:count], tables, freqs, threshold)
    for i in range(count):
        sparc[measured[i]] = values[i]
    return sparc, length, ldlj
