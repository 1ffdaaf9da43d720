"""The zero-lag low-pass of the hand's velocity before LDLJ (:mod:`.smoothness`).

A second-order Butterworth low-pass (bilinear transform with pre-warping) run forward and
backward, as ``scipy.signal.filtfilt`` runs it by default: odd extension by 3 × 3 = 9 samples at
each end (fewer when the trace is shorter), each pass started in the filter's steady state for
its first sample. The tests pin both to ``scipy.signal.butter`` and ``scipy.signal.filtfilt``.

Only numpy and numba; no I/O.
"""

from __future__ import annotations

import math

import numpy as np

from rehab_dashboard.core.jit import njit

__all__ = ["PAD", "lowpass_coefficients", "zero_lag_lowpass", "zero_lag_lowpass_columns"]

PAD = 9
"""Samples of odd extension at each end of the zero-lag low-pass (``scipy.signal.filtfilt``'s
default for a second-order filter, 3 × max(len(a), len(b)))."""


@njit()
def lowpass_coefficients(cutoff: float, fs: float) -> np.ndarray:
    """[b0, b1, b2, a1, a2] (a0 = 1) of the second-order Butterworth low-pass at ``cutoff`` for
    samples at ``fs``: the bilinear transform of 1/(s² + √2 s + 1) with the cut-off pre-warped,
    K = tan(π f_c / f_s). ``cutoff`` must be below the Nyquist frequency ``fs``/2.

    The low-pass of the hand path before LDLJ (Balasubramanian et al. 2015, eq. 5,
    :mod:`.smoothness`); ``cutoff``, ``fs`` [Hz].
    """
    k = math.tan(math.pi * cutoff / fs)
    kk = k * k
    norm = 1.0 / (1.0 + math.sqrt(2.0) * k + kk)
    b0 = kk * norm
    return np.array(
        [b0, 2.0 * b0, b0, 2.0 * (kk - 1.0) * norm, (1.0 - math.sqrt(2.0) * k + kk) * norm]
    )


@njit(inline="always")
def _lfilter_pass(x: np.ndarray, y: np.ndarray, c: np.ndarray, forward: bool) -> None:
    """y = the filter ``c`` over each column of ``(m, d)`` x (transposed direct form II),
    forward or from the end, started in the steady state of the first sample it reads; the
    columns' recurrences side by side."""
    b0, b1, b2, a1, a2 = c[0], c[1], c[2], c[3], c[4]
    # lfilter_zi: the state that a constant input holds
    d0, d1 = b1 - a1 * b0, b2 - a2 * b0
    zi0 = (d0 + d1) / (1.0 + a1 + a2)
    zi1 = d1 - a2 * zi0
    m, d = x.shape
    first = 0 if forward else m - 1
    z0 = np.empty(d)
    z1 = np.empty(d)
    for j in range(d):
        z0[j], z1[j] = zi0 * x[first, j], zi1 * x[first, j]
    for i in range(m):
        n = i if forward else m - 1 - i
        for j in range(d):
            xn = x[n, j]
            yn = b0 * xn + z0[j]
            z0[j] = b1 * xn - a1 * yn + z1[j]
            z1[j] = b2 * xn - a2 * yn
            y[n, j] = yn


@njit(nogil=True)
def zero_lag_lowpass(x: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``x`` ``(n,)`` filtered forward and backward by :func:`lowpass_coefficients`' ``c``, as
    ``scipy.signal.filtfilt(b, a, x)`` does by default (odd extension by :data:`PAD` samples, or
    n − 1 when shorter; each pass started in the filter's steady state). No phase lag; the
    magnitude response is the filter's squared (−6 dB at the cut-off).
    :func:`zero_lag_lowpass_columns` of one column.

    The low-pass of the hand path before LDLJ (Balasubramanian et al. 2015, eq. 5,
    :mod:`.smoothness`).
    """
    return zero_lag_lowpass_columns(x.reshape(-1, 1), c)[:, 0].copy()


@njit(nogil=True)
def zero_lag_lowpass_columns(x: np.ndarray, c: np.ndarray) -> np.ndarray:
    """:func:`zero_lag_lowpass` by the coefficients ``c`` of each column of ``x`` ``(n, d)``, the
    columns side by side.

    The low-pass of the hand path before LDLJ (Balasubramanian et al. 2015, eq. 5,
    :mod:`.smoothness`).
    """
    n, d = x.shape
    pad = min(PAD, n - 1)
    m = n + 2 * pad
    ext = np.empty((m, d))
    for j in range(d):
        for i in range(pad):
            ext[i, j] = 2.0 * x[0, j] - x[pad - i, j]
            ext[pad + n + i, j] = 2.0 * x[n - 1, j] - x[n - 2 - i, j]
        for i in range(n):
            ext[pad + i, j] = x[i, j]
    fwd = np.empty((m, d))
    _lfilter_pass(ext, fwd, c, True)
    back = np.empty((m, d))
    _lfilter_pass(fwd, back, c, False)
    return back[pad : pad + n].copy()
