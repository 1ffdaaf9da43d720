"""Clinical measures of movement quality: SPARC, LDLJ and the path length ratio.

These are the smoothness measures of the rehabilitation literature, computed per iteration from
the hand's path (forward kinematics of q with the link lengths, :func:`hand_smoothness`). The
paper does not use them; they are reported beside the design's measures (section 10), not fed to
the controllers or the fuzzy adapter.

* **SPARC**, the spectral arc length of the speed profile v(t) (Balasubramanian, Melendez-Calderon,
  Roby-Brami & Burdet, *On the analysis of movement smoothness*, J. NeuroEng. Rehabil. 12:112,
  2015, eq. 2–3): the length of the curve of the normalised magnitude spectrum
  V̂(ω) = |V(ω)| / |V(0)| from 0 up to the adaptive cut-off
  ω_c = min(10 Hz, highest frequency with V̂ ≥ 0.05), with the frequency axis scaled by ω_c:

      SPARC = −∫₀^ω_c √((1/ω_c)² + (dV̂/dω)²) dω.

  The spectrum is the FFT of v zero-padded to 2⁴ times the next power of two of its length. As in
  the authors' reference code, the arc starts at the first frequency bin with V̂ ≥ 0.05 (for a
  speed profile that is 0 Hz) and ends at the last one below 10 Hz. Smoother movements score
  closer to 0; a minimum-jerk reach scores −1.40 (−1.402 for 1 s at 1 kHz, −1.406 for 0.5 s at
  100 Hz: amplitude and duration change it in the third digit only).
* **LDLJ**, the log dimensionless jerk (the same paper, eq. 5, after Hogan & Sternad 2009):

      LDLJ = −ln( (t₂ − t₁)³ / v_peak² · ∫ ‖d³x/dt³‖² dt ),

  the speed-normalised form. A minimum-jerk reach scores −ln(204.8) = −5.322 exactly; less smooth
  movements score lower (more negative). The jerk is the second derivative of the hand velocity,
  by central differences (``numpy.gradient``), and the integral is the trapezoidal rule.
* **Path length ratio**: the length of the hand's path over the length of the desired path (the
  forward kinematics of q_d with the same links), both Σ‖x(t_{n+1}) − x(t_n)‖. 1 is the desired
  length; a patient who does not reach the whole circle scores below 1, a wavering one above.

A periodic exercise neither starts nor ends at rest, so on it the measures compare iterations
with one another (and patients on the same exercise) rather than with the reach values above.

Every measure is computed for a stack of traces at once (``*_rows``, one row per iteration: a
session measures all iterations of a controller in one call, :mod:`.simulation`); the functions
of one trace (:func:`sparc`, :func:`ldlj`, :func:`path_length`, :func:`hand_smoothness`) are
those with one row. Row by row the results are the same to the last bit: the operations are
elementwise, or reductions along the samples of each row, in the same order.

Only numpy; no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rehab_dashboard.core.dynamics import Robot, forward_kinematics, hand_motion

__all__ = [
    "SPARC_AMPLITUDE_THRESHOLD",
    "SPARC_CUTOFF_HZ",
    "SPARC_PAD_LEVEL",
    "HandSmoothness",
    "desired_length",
    "hand_smoothness",
    "hand_smoothness_rows",
    "ldlj",
    "ldlj_rows",
    "path_length",
    "path_length_rows",
    "sparc",
    "sparc_rows",
]

SPARC_CUTOFF_HZ = 10.0
"""The highest cut-off frequency of SPARC [Hz]."""
SPARC_AMPLITUDE_THRESHOLD = 0.05
"""The normalised spectral amplitude below which SPARC's adaptive cut-off stops the arc."""
SPARC_PAD_LEVEL = 4
"""Zero-padding: the FFT length is 2**SPARC_PAD_LEVEL times the next power of two."""


def sparc(
    speed: np.ndarray,
    fs: float,
    *,
    cutoff: float = SPARC_CUTOFF_HZ,
    threshold: float = SPARC_AMPLITUDE_THRESHOLD,
    pad_level: int = SPARC_PAD_LEVEL,
) -> float:
    """The spectral arc length of a speed profile sampled at ``fs`` Hz (≤ 0; NaN if undefined).

    NaN when there are fewer than 2 samples, a non-finite sample, no motion (all zero), or no
    spectral amplitude up to ``cutoff`` reaching ``threshold``. :func:`sparc_rows` of one row.

    Balasubramanian et al. 2015, eqs. 2–3; ``fs``, ``cutoff`` [Hz].
    """
    v = np.asarray(speed, dtype=np.float64).ravel()
    row = sparc_rows(v[None, :], fs, cutoff=cutoff, threshold=threshold, pad_level=pad_level)
    return float(row[0])


def sparc_rows(
    speed: np.ndarray,
    fs: float,
    *,
    cutoff: float = SPARC_CUTOFF_HZ,
    threshold: float = SPARC_AMPLITUDE_THRESHOLD,
    pad_level: int = SPARC_PAD_LEVEL,
) -> np.ndarray:
    """:func:`sparc` of each row of ``(rows, n)`` speed profiles sampled at ``fs`` Hz, ``(rows,)``.

    The frequency axis and its cut-off are shared; each row has its FFT (one row's spectrum at a
    time stays in the cache) and its own adaptive cut-off.

    Balasubramanian et al. 2015, eqs. 2–3; ``fs``, ``cutoff`` [Hz].
    """
    v = np.asarray(speed, dtype=np.float64)
    out = np.full(v.shape[0], math.nan)
    if v.shape[1] < 2:
        return out
    good = np.flatnonzero(np.all(np.isfinite(v), axis=1) & np.any(v != 0.0, axis=1))
    if not good.size:
        return out
    nfft = 2 ** (math.ceil(math.log2(v.shape[1])) + pad_level)
    f = np.arange(nfft // 2 + 1) * (fs / nfft)
    keep = f <= cutoff
    f = f[keep]
    step = np.diff(f)
    for r in good.tolist():
        mag = np.abs(np.fft.rfft(v[r], nfft))
        peak = mag.max()
        if not peak > 0.0:
            continue
        spectrum = mag[keep] / peak
        above = np.flatnonzero(spectrum >= threshold)
        if not above.size:
            continue
        a, b = int(above[0]), int(above[-1])
        if b == a:
            out[r] = 0.0
            continue
        df = step[a:b] / (f[b] - f[a])
        out[r] = -np.sum(np.sqrt(df * df + np.diff(spectrum[a : b + 1]) ** 2))
    return out


def _squares(a: np.ndarray) -> np.ndarray:
    """Σ_j a[..., j]², the squared norm along the last axis.

    For fewer than 8 components added in order, as ``np.sum(a * a, axis=-1)`` adds them (numpy
    sums fewer than 8 terms one after the other), so the values are the same to the bit;
    without a reduction over a short axis, which numpy runs as one tiny loop per row.
    """
    d = a.shape[-1]
    if d >= 8:
        summed: np.ndarray = np.sum(a * a, axis=-1)
        return summed
    total: np.ndarray = a[..., 0] * a[..., 0]
    for j in range(1, d):
        total += a[..., j] * a[..., j]
    return total


def ldlj(velocity: np.ndarray, dt: float) -> float:
    """The log dimensionless jerk of a velocity ``(n,)`` or ``(n, d)`` sampled every ``dt`` s.

    NaN when there are fewer than 3 samples, a non-finite sample or no motion.
    :func:`ldlj_rows` of one row.

    Balasubramanian et al. 2015, eq. 5; ``dt`` [s].
    """
    v = np.asarray(velocity, dtype=np.float64)
    return float(ldlj_rows(v[None], dt)[0])


def ldlj_rows(velocity: np.ndarray, dt: float) -> np.ndarray:
    """:func:`ldlj` of each row of ``(rows, n)`` or ``(rows, n, d)`` velocities, ``(rows,)``.

    Balasubramanian et al. 2015, eq. 5; ``dt`` [s].
    """
    v = np.asarray(velocity, dtype=np.float64)
    if v.ndim == 2:
        v = v[:, :, None]
    return _ldlj_rows(v, np.sqrt(_squares(v)), dt)


def _ldlj_rows(v: np.ndarray, speed: np.ndarray, dt: float) -> np.ndarray:
    """LDLJ of ``(rows, n, d)`` velocities whose ``(rows, n)`` speeds are given."""
    rows, n = v.shape[:2]
    out = np.full(rows, math.nan)
    if n < 3:
        return out
    good = np.flatnonzero(np.all(np.isfinite(v), axis=(1, 2)))
    if not good.size:
        return out
    v, speed = v[good], speed[good]
    jerk = np.gradient(np.gradient(v, dt, axis=1), dt, axis=1)
    j2 = _squares(jerk)
    integrals = np.sum(0.5 * (j2[:, 1:] + j2[:, :-1]), axis=1) * dt
    duration = (n - 1) * dt
    peaks = speed.max(axis=1).tolist()
    for r, v_peak, integral in zip(good, peaks, integrals.tolist(), strict=True):
        if v_peak > 0.0 and integral > 0.0:
            out[r] = -math.log(duration**3 / v_peak**2 * integral)
    return out


def path_length(x: np.ndarray) -> float:
    """Σ‖x_{n+1} − x_n‖ of a path ``(n, d)``; :func:`path_length_rows` of one row.

    Reported beside the measures of design section 10.
    """
    return float(path_length_rows(np.asarray(x, dtype=np.float64)[None])[0])


def path_length_rows(x: np.ndarray) -> np.ndarray:
    """:func:`path_length` of each row of ``(rows, n, d)`` paths, ``(rows,)``.

    Reported beside the measures of design section 10.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.shape[1] < 2:
        return np.zeros(x.shape[0])
    lengths: np.ndarray = np.sum(np.sqrt(_squares(np.diff(x, axis=1))), axis=1)
    return lengths


@dataclass(frozen=True)
class HandSmoothness:
    """The clinical measures of one iteration."""

    sparc: float
    ldlj: float
    path_length_ratio: float


def desired_length(qd: np.ndarray, robot: Robot) -> float:
    """The length of the desired hand path [m]: :func:`path_length` of the forward kinematics of
    the desired joint path ``qd`` [rad] ``(n, 2)`` (design section 3), the denominator of the path
    length ratio."""
    _, desired = forward_kinematics(qd, robot)
    return path_length(desired)


def hand_smoothness(
    t: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    qd: np.ndarray,
    robot: Robot,
    *,
    wanted: float | None = None,
) -> HandSmoothness:
    """SPARC and LDLJ of the hand and its path length ratio, from ``(n,)`` t and ``(n, 2)`` q.

    ``robot`` is a :class:`~rehab_dashboard.core.dynamics.Robot`; the hand's velocity is J(q) q̇
    (exact, from the measured q̇), its path the forward kinematics of q, the desired path that of
    ``qd``. All NaN when the iteration has fewer than 3 samples or its time step is not positive.
    ``wanted`` is :func:`desired_length` of ``qd`` when the caller has it already (a session's
    iterations share one desired path). :func:`hand_smoothness_rows` of one row.

    Reported beside the measures of design section 10; ``t`` [s], ``q``, ``qd`` = q_d [rad],
    ``qdot`` [rad/s].
    """
    q, qdot = np.asarray(q, dtype=np.float64), np.asarray(qdot, dtype=np.float64)
    return hand_smoothness_rows(t, q[None], qdot[None], qd, robot, wanted=wanted)[0]


def hand_smoothness_rows(
    t: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    qd: np.ndarray,
    robot: Robot,
    *,
    wanted: float | None = None,
) -> list[HandSmoothness]:
    """:func:`hand_smoothness` of each row of ``(rows, n, 2)`` q and q̇, all at the times ``t``
    ``(n,)`` and against the one desired path ``qd`` ``(n, 2)``.

    Reported beside the measures of design section 10; ``t`` [s], ``q``, ``qd`` = q_d [rad],
    ``qdot`` [rad/s].
    """
    rows = q.shape[0]
    nan = HandSmoothness(math.nan, math.nan, math.nan)
    if t.size < 3:
        return [nan] * rows
    dt = float(t[1] - t[0])
    if not dt > 0.0:
        return [nan] * rows
    hand, v = hand_motion(q, qdot, robot)
    speed = np.sqrt(_squares(v))
    if wanted is None:
        wanted = desired_length(qd, robot)
    ratios = path_length_rows(hand) / wanted if wanted > 0 else np.full(rows, math.nan)
    sparcs, ldljs = sparc_rows(speed, 1.0 / dt).tolist(), _ldlj_rows(v, speed, dt).tolist()
    return [
        HandSmoothness(sparc=s, ldlj=j, path_length_ratio=r)
        for s, j, r in zip(sparcs, ldljs, ratios.tolist(), strict=True)
    ]
