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

  the speed-normalised form. A minimum-jerk reach scores −ln(204.8) = −5.322 exactly (−5.23 for 1 s
  at 1 kHz after the low-pass below, which rounds off the steps of its jerk at the start and the
  end); less smooth movements score lower (more negative). As movement-analysis papers do, the
  hand's motion is low-passed before it is differentiated: the hand velocity (the derivative of the
  hand path, J(q) q̇) is filtered by a second-order Butterworth low-pass at :data:`LDLJ_CUTOFF_HZ` =
  10 Hz (SPARC's cut-off too) run forward and backward (zero lag, −6 dB at 10 Hz; as
  ``scipy.signal.filtfilt`` runs it, :mod:`.smoothness_pass`); the jerk is its second derivative by
  central differences and the integral the trapezoidal rule. The peak speed and the integral are
  taken from t₁ = t₀ + :data:`LDLJ_EDGE` to t₂ = t_end − :data:`LDLJ_EDGE` (0.1 s), leaving out the
  ends where the filter has data on one side only. Without the low-pass the simulated hand's jerk is
  dominated by the disturbance, which is held over each 1 ms step, so its true jerk is a train of
  impulses and the estimate (double central differences, plain second differences, third differences
  of the path) decided the reading: ILIC's LDLJ over k = 1 → 8 of the variable target read "less
  smooth" with one and "smoother" with another. Low-passed, plain second differences of the velocity
  agree with the package's to 10⁻³ and the derivatives of the low-passed hand path to 0.06, and
  every one gives the same k = 1 → N trend for each named scenario and controller
  (``tests/test_smoothness_reference.py``). The authors' code differentiates the speed instead,
  another quantity (on the exercise's circle the speed is nearly constant while the velocity turns):
  lower by 0.8–2.1 and, on the recovering patient's ILIC, of the opposite trend. A trace sampled at
  or below 2 × 10 Hz holds nothing above the cut-off and is not filtered.
* **Path length ratio**: the length of the hand's path over the length of the desired path (the
  forward kinematics of q_d with the same links), both Σ‖x(t_{n+1}) − x(t_n)‖. 1 is the desired
  length; a patient who does not reach the whole circle scores below 1, a wavering one above.

A periodic exercise neither starts nor ends at rest, so on it the measures compare iterations
with one another (and patients on the same exercise) rather than with the reach values above.

Every measure is computed for a stack of traces at once (``*_rows``, one row per iteration: a
session measures all iterations of a controller in one call, :mod:`.simulation`); the functions
of one trace (:func:`sparc`, :func:`ldlj`, :func:`path_length`, :func:`hand_smoothness`) are
those with one row. Row by row the results are the same to the last bit: each row is computed
alone, by the same compiled code (:mod:`.smoothness_pass`).

SPARC needs the spectrum only up to its cut-off, and a speed is never negative, so its spectrum
peaks at 0 Hz (|V(f)| ≤ V(0)): the spectrum is computed at those bins only (164 of 8 193 for a
second at 1 kHz, :func:`~rehab_dashboard.core.spectrum.pruned_spectrum`), by the full FFT
when that is cheaper or the profile has a negative sample. The two agree to 10⁻¹², and with the
authors' reference code (``tests/test_smoothness.py``).

Only numpy and numba; no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from rehab_dashboard.core.dynamics import Robot, forward_kinematics
from rehab_dashboard.core.lowpass import lowpass_coefficients
from rehab_dashboard.core.smoothness_pass import hand_measures, hand_rows, ldlj_row, path_length_row
from rehab_dashboard.core.spectrum import sparc_pruned_rows, spectral_arc, spectrum_tables

__all__ = [
    "LDLJ_CUTOFF_HZ",
    "LDLJ_EDGE",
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
LDLJ_CUTOFF_HZ = 10.0
"""The cut-off of the zero-lag low-pass of the hand's motion before LDLJ differentiates it [Hz]."""
LDLJ_EDGE = 0.1
"""LDLJ leaves out this much at each end of a trace, where the low-pass sees one side only [s]."""
_PRUNED_COST = 2.5
"""The pruned spectrum is used while its n × bins products are at most this many times
N log₂ N (the full FFT's order of work): where the two took the same time on this project's
machine (one profile of 2 048 to 8 192 samples at 100 Hz to 1 kHz: the pruned one 2.4 × faster
at 2.56, 12 % slower at 2.94)."""


def sparc(
    speed: np.ndarray,
    fs: float,
    *,
    cutoff: float = SPARC_CUTOFF_HZ,
    threshold: float = SPARC_AMPLITUDE_THRESHOLD,
    pad_level: int = SPARC_PAD_LEVEL,
) -> float:
    """The spectral arc length of the speed profile ``speed`` ``(n,)`` [m/s] sampled at ``fs`` Hz
    (≤ 0; NaN if undefined).

    NaN when there are fewer than 2 samples, a non-finite sample, no motion (all zero), or no
    spectral amplitude up to ``cutoff`` reaching ``threshold`` (relative to the peak). The FFT
    is zero-padded to 2**``pad_level`` times the next power of two of n. :func:`sparc_rows` of
    one row.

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
    pruned: bool | None = None,
) -> np.ndarray:
    """:func:`sparc` of each row of ``speed``, ``(rows, n)`` speed profiles [m/s] sampled at
    ``fs`` Hz, ``(rows,)``; ``threshold`` and ``pad_level`` as for :func:`sparc`.

    The frequency axis and its cut-off are shared; each row has its own spectrum and adaptive
    cut-off. ``pruned`` chooses the spectrum at the bins up to ``cutoff`` only
    (:func:`~rehab_dashboard.core.spectrum.pruned_spectrum`) or the full FFT; None (the
    default) takes the pruned one where it is cheaper, for rows without a negative sample
    (whose spectrum peaks at 0 Hz).

    Balasubramanian et al. 2015, eqs. 2–3; ``fs``, ``cutoff`` [Hz].
    """
    v = np.ascontiguousarray(speed, dtype=np.float64)
    out = np.full(v.shape[0], math.nan)
    n = v.shape[1]
    if n < 2:
        return out
    finite = np.isfinite(v).all(axis=1)
    moving = (v != 0.0).any(axis=1)
    nfft, f = _frequencies(n, float(fs), float(cutoff), int(pad_level))
    bins = f.size
    if pruned is None:
        pruned = _prunes(n, nfft, bins)
    fast = finite & moving & (v.min(axis=1) >= 0.0) if pruned and bins else np.zeros(len(v), bool)
    if fast.any():  # |V(f)| <= V(0) for these
        rows = np.flatnonzero(fast)
        out[rows] = sparc_pruned_rows(v, rows, spectrum_tables(n, nfft, bins), f, threshold)
    for r in np.flatnonzero(finite & moving & ~fast).tolist():
        full = np.abs(np.fft.rfft(v[r], nfft))
        out[r] = spectral_arc(full[:bins], full.max(), f, threshold)
    return out


@lru_cache(maxsize=16)
def _frequencies(n: int, fs: float, cutoff: float, pad_level: int) -> tuple[int, np.ndarray]:
    """SPARC's transform length for ``n`` samples and its frequencies [Hz] up to ``cutoff``."""
    nfft = 2 ** (math.ceil(math.log2(n)) + pad_level)
    f = np.arange(nfft // 2 + 1) * (fs / nfft)
    f = f[: int(np.count_nonzero(f <= cutoff))]  # f rises, so these are the first bins
    f.flags.writeable = False
    return nfft, f


def _prunes(n: int, nfft: int, bins: int) -> bool:
    """Whether SPARC of ``n`` samples takes the pruned spectrum of its ``bins`` bins of an
    ``nfft``-point transform: while that is cheaper than the full FFT (:data:`_PRUNED_COST`)."""
    return bins > 0 and n * bins <= _PRUNED_COST * nfft * math.log2(nfft)


@lru_cache(maxsize=16)
def _lowpass(dt: float, cutoff: float) -> tuple[np.ndarray, bool]:
    """The low-pass's coefficients at 1/``dt`` and whether it applies (a cut-off below the
    Nyquist frequency)."""
    fs = 1.0 / dt
    if cutoff < 0.5 * fs:
        return lowpass_coefficients(cutoff, fs), True
    return np.zeros(5), False


def ldlj(
    velocity: np.ndarray, dt: float, *, cutoff: float = LDLJ_CUTOFF_HZ, edge: float = LDLJ_EDGE
) -> float:
    """The log dimensionless jerk of ``velocity`` ``(n,)`` or ``(n, d)`` [m/s] sampled every
    ``dt`` s.

    The velocity low-passed at ``cutoff`` (zero lag), the peak speed and the jerk integral from
    ``edge`` after the first sample to ``edge`` before the last (see the module's notes). NaN
    when that leaves fewer than 3 samples, a sample is not finite or there is no motion.
    :func:`ldlj_rows` of one row.

    Balasubramanian et al. 2015, eq. 5; ``dt``, ``edge`` [s], ``cutoff`` [Hz].
    """
    v = np.asarray(velocity, dtype=np.float64)
    return float(ldlj_rows(v[None], dt, cutoff=cutoff, edge=edge)[0])


def ldlj_rows(
    velocity: np.ndarray, dt: float, *, cutoff: float = LDLJ_CUTOFF_HZ, edge: float = LDLJ_EDGE
) -> np.ndarray:
    """:func:`ldlj` of each row of ``velocity``, ``(rows, n)`` or ``(rows, n, d)`` velocities
    [m/s], ``(rows,)``.

    Balasubramanian et al. 2015, eq. 5; ``dt``, ``edge`` [s], ``cutoff`` [Hz].
    """
    v = np.asarray(velocity, dtype=np.float64)
    if v.ndim == 2:
        v = v[:, :, None]
    c, filtered = _lowpass(dt, cutoff)
    skip = round(edge / dt)
    return np.array([ldlj_row(np.ascontiguousarray(row), dt, c, filtered, skip) for row in v])


def path_length(x: np.ndarray) -> float:
    """Σ‖x_{n+1} − x_n‖ of the path ``x`` ``(n, d)``; :func:`path_length_rows` of one row.

    Reported beside the measures of design section 10.
    """
    return float(path_length_rows(np.asarray(x, dtype=np.float64)[None])[0])


def path_length_rows(x: np.ndarray) -> np.ndarray:
    """:func:`path_length` of each row of ``x``, ``(rows, n, d)`` paths, ``(rows,)``.

    Reported beside the measures of design section 10.
    """
    x = np.asarray(x, dtype=np.float64)
    return np.array([path_length_row(np.ascontiguousarray(row)) for row in x])


@dataclass(frozen=True)
class HandSmoothness:
    """The clinical measures of one iteration."""

    sparc: float
    """Spectral arc length of the hand speed (≤ 0; NaN if undefined) [1]."""
    ldlj: float
    """Log dimensionless jerk of the hand (NaN if undefined) [1]."""
    path_length_ratio: float
    """The hand's path length over the desired path's [1]."""


def desired_length(qd: np.ndarray, robot: Robot) -> float:
    """The length of the desired hand path [m]: :func:`path_length` of the forward kinematics of
    the desired joint path ``qd`` [rad] ``(n, 2)`` (design section 3) of the robot ``robot``, the
    denominator of the path length ratio."""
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
    ``(n,)`` and against the one desired path ``qd`` ``(n, 2)``; ``robot`` and ``wanted`` as for
    :func:`hand_smoothness`.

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
    c, filtered = _lowpass(dt, LDLJ_CUTOFF_HZ)
    q = np.ascontiguousarray(q, dtype=np.float64)
    qdot = np.ascontiguousarray(qdot, dtype=np.float64)
    edge = round(LDLJ_EDGE / dt)
    n, fs = q.shape[1], 1.0 / dt
    nfft, f = _frequencies(n, fs, SPARC_CUTOFF_HZ, SPARC_PAD_LEVEL)
    if _prunes(n, nfft, f.size):  # SPARC in the same compiled call
        tables = spectrum_tables(n, nfft, f.size)
        found = hand_measures(
            q, qdot, robot, dt, c, filtered, edge, tables, f, SPARC_AMPLITUDE_THRESHOLD
        )
        sparcs, length, ldljs = found[0].tolist(), found[1], found[2]
    else:
        speed, length, ldljs = hand_rows(q, qdot, robot, dt, c, filtered, edge)
        sparcs = sparc_rows(speed, fs).tolist()
    if wanted is None:
        wanted = desired_length(qd, robot)
    ratios = length / wanted if wanted > 0 else np.full(rows, math.nan)
    return [
        HandSmoothness(sparc=s, ldlj=j, path_length_ratio=r)
        for s, j, r in zip(sparcs, ldljs.tolist(), ratios.tolist(), strict=True)
    ]
