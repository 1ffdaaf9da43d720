"""SPARC's spectrum at the bins below its cut-off only (:mod:`.smoothness`).

|V(f_k)| of a zero-padded DFT at its first ``bins`` frequencies, the bins SPARC reads (those up to
its 10 Hz cut-off: 164 of the 8 193 of a 16 384-point transform at 1 kHz), as a direct sum in
blocks of :data:`BLOCK` samples, each block folded about its centre c_b = bB + (B − 1)/2:

    V(f_k) = Σ_b W^(k·c_b) Σ_i [(x⁺ + x⁻) cos(θ_k t_i) − i (x⁺ − x⁻) sin(θ_k t_i)],

x^± = v[c_b ± t_i], t_i = i + ½ (i < B/2), θ_k = 2πk/N, W = e^(−2πi/N), v zero beyond its end.
A pair of samples shares one product per bin with each of cos and sin, so the sum takes half
the products of the plain one; every twiddle factor comes from the exact angle
π((k·m) mod 2N)/N of an integer m = 2t or 2c_b. A speed is never negative, so its spectrum
peaks at 0 Hz (|V(f)| ≤ V(0)) and needs no other bin to be normalised. The tests pin it to
numpy's FFT and to the authors' SPARC code to 10⁻¹².

Only numpy and numba; no I/O.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from rehab_dashboard.core.jit import njit

__all__ = [
    "BLOCK",
    "GROUP",
    "HALF",
    "SpectrumTables",
    "pruned_spectra",
    "pruned_spectrum",
    "sparc_pruned_rows",
    "spectral_arc",
    "spectrum_tables",
]

BLOCK = 32
"""Samples per block of the pruned DFT (:func:`pruned_spectrum`): a multiple of 8, so a block
folds into pairs that the sweeps take four at a time."""
HALF = BLOCK // 2
"""Pairs of samples per block."""
GROUP = 8
"""Rows of :func:`pruned_spectra` that share a sweep over the twiddle factors."""


class SpectrumTables(NamedTuple):
    """The twiddle factors of :func:`pruned_spectrum` for one length, padding and bin count."""

    inner_cos: np.ndarray
    """cos(θ_k t_i) of each pair's offset t_i = i + ½ from its block's centre, ``(HALF, bins)``."""
    inner_sin: np.ndarray
    """−sin of the same angles."""
    outer_cos: np.ndarray
    """cos(θ_k c_b) of each block's centre c_b, ``(blocks, bins)``."""
    outer_sin: np.ndarray
    """−sin of the same angles."""


@lru_cache(maxsize=16)
def spectrum_tables(n: int, nfft: int, bins: int) -> SpectrumTables:
    """The twiddle factors of an ``nfft``-point DFT of ``n`` samples at its first ``bins``
    frequencies (:func:`pruned_spectrum`); the angles π((k·m) mod 2N)/N from exact integer
    products, m twice a pair's offset or a block's centre.

    SPARC's spectrum (Balasubramanian et al. 2015, eq. 2).
    """
    k = np.arange(bins, dtype=np.int64)
    blocks = (n + BLOCK - 1) // BLOCK
    offsets = 2 * np.arange(HALF, dtype=np.int64) + 1  # 2 t_i
    centres = 2 * BLOCK * np.arange(blocks, dtype=np.int64) + (BLOCK - 1)  # 2 c_b
    inner = np.outer(offsets, k) % (2 * nfft)
    outer = np.outer(centres, k) % (2 * nfft)
    a, b = np.pi * inner / nfft, np.pi * outer / nfft
    return SpectrumTables(
        inner_cos=np.ascontiguousarray(np.cos(a)), inner_sin=np.ascontiguousarray(-np.sin(a)),
        outer_cos=np.ascontiguousarray(np.cos(b)), outer_sin=np.ascontiguousarray(-np.sin(b)),
    )  # fmt: skip


@njit(nogil=True)
def pruned_spectrum(v: np.ndarray, tables: SpectrumTables) -> np.ndarray:
    """|V(f_k)| of ``v`` ``(n,)`` zero-padded to the N points of ``tables``
    (:func:`spectrum_tables`), at their first bins.

    SPARC's spectrum (Balasubramanian et al. 2015, eq. 2), the bins below its cut-off only;
    :func:`pruned_spectra` of one row.
    """
    out: np.ndarray = pruned_spectra(v.reshape(1, -1), np.zeros(1, dtype=np.int64), tables)[0]
    return out


@njit(nogil=True)
def pruned_spectra(v: np.ndarray, rows: np.ndarray, tables: SpectrumTables) -> np.ndarray:
    """:func:`pruned_spectrum` with ``tables`` of the ``rows`` of ``v`` ``(m, n)``,
    ``(len(rows), bins)``.

    Up to :data:`GROUP` rows share each sweep over a block's twiddle factors, which then come
    from the cache once for all of them; each row's sums are those it has alone.

    SPARC's spectrum (Balasubramanian et al. 2015, eq. 2), the bins below its cut-off only.
    """
    n = v.shape[1]
    bins = tables.inner_cos.shape[1]
    ic, ins, oc, osn = tables.inner_cos, tables.inner_sin, tables.outer_cos, tables.outer_sin
    out = np.empty((rows.shape[0], bins))
    sums = np.empty((GROUP, HALF))  # x⁺ + x⁻ of each pair of a block
    diffs = np.empty((GROUP, HALF))  # x⁺ − x⁻
    for first in range(0, rows.shape[0], GROUP):
        group = rows[first : first + GROUP]
        g = group.shape[0]
        re = np.zeros((g, bins))
        im = np.zeros((g, bins))
        part_re = np.empty((g, bins))
        part_im = np.empty((g, bins))
        for b in range((n + BLOCK - 1) // BLOCK):
            start = b * BLOCK
            for r in range(g):
                x = v[group[r]]
                for i in range(HALF):
                    up, down = start + HALF + i, start + HALF - 1 - i
                    xu = x[up] if up < n else 0.0
                    xd = x[down] if down < n else 0.0
                    sums[r, i] = xu + xd
                    diffs[r, i] = xu - xd
            part_re[:] = 0.0
            part_im[:] = 0.0
            for j in range(0, HALF, 4):  # four pairs per sweep over the bins
                c0, c1, c2, c3 = ic[j], ic[j + 1], ic[j + 2], ic[j + 3]
                s0, s1, s2, s3 = ins[j], ins[j + 1], ins[j + 2], ins[j + 3]
                for r in range(g):
                    a0, a1, a2, a3 = sums[r, j], sums[r, j + 1], sums[r, j + 2], sums[r, j + 3]
                    d0, d1, d2, d3 = diffs[r, j], diffs[r, j + 1], diffs[r, j + 2], diffs[r, j + 3]
                    pr, pi = part_re[r], part_im[r]
                    for k in range(bins):
                        pr[k] += a0 * c0[k] + a1 * c1[k] + a2 * c2[k] + a3 * c3[k]
                        pi[k] += d0 * s0[k] + d1 * s1[k] + d2 * s2[k] + d3 * s3[k]
            for r in range(g):
                for k in range(bins):
                    wr, wi = oc[b, k], osn[b, k]
                    re[r, k] += part_re[r, k] * wr - part_im[r, k] * wi
                    im[r, k] += part_re[r, k] * wi + part_im[r, k] * wr
        for r in range(g):
            for k in range(bins):
                out[first + r, k] = math.sqrt(re[r, k] * re[r, k] + im[r, k] * im[r, k])
    return out


@njit(nogil=True)
def spectral_arc(mag: np.ndarray, peak: float, freqs: np.ndarray, threshold: float) -> float:
    """SPARC from the magnitudes ``mag`` at the frequencies ``freqs`` [Hz] up to the cut-off and the
    spectrum's ``peak``: the arc length of V̂ = mag/peak from the first to the last bin with
    V̂ ≥ ``threshold``, the frequency axis scaled by that span (0 for one bin; NaN for none or
    no peak).

    Balasubramanian et al. 2015, eqs. 2–3.
    """
    if not peak > 0.0:
        return math.nan
    a = b = -1
    for k in range(mag.shape[0]):
        if mag[k] / peak >= threshold:
            if a < 0:
                a = k
            b = k
    if a < 0:
        return math.nan
    if b == a:
        return 0.0
    f = freqs
    span = f[b] - f[a]
    arc = 0.0
    for k in range(a, b):
        df = (f[k + 1] - f[k]) / span
        dm = mag[k + 1] / peak - mag[k] / peak
        arc += math.sqrt(df * df + dm * dm)
    return -arc


@njit(nogil=True)
def sparc_pruned_rows(
    v: np.ndarray, rows: np.ndarray, tables: SpectrumTables, freqs: np.ndarray, threshold: float
) -> np.ndarray:
    """:func:`spectral_arc` (with its ``threshold``) of :func:`pruned_spectrum` (with its
    ``tables``) of the ``rows`` of ``v``, ``(m, n)`` speeds (never negative, so the peak is
    V(0)) at the frequencies ``freqs`` [Hz], ``(len(rows),)``.

    Balasubramanian et al. 2015, eqs. 2–3.
    """
    mags = pruned_spectra(v, rows, tables)
    out = np.empty(rows.shape[0])
    for i in range(rows.shape[0]):
        out[i] = spectral_arc(mags[i], mags[i, 0], freqs, threshold)
    return out
