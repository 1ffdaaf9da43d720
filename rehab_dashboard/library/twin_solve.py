"""A twin's least squares and the statistics of its estimate.

:func:`solve` minimises Σ_joints Σ_samples ((F_model − F)/σ_j)², σ_j each joint's residual RMS
from an unweighted first pass, with ``scipy.optimize.least_squares`` inside the config's own
ranges from a start the model's linear parts give (:mod:`~rehab_dashboard.library.twin_start`).
It returns the estimate, its covariance s²(JᵀJ)⁻¹ from the weighted residuals and the Jacobian
(:func:`~rehab_dashboard.library.twin_model.columns`; widened by √((1+ρ)/(1−ρ)) when the
residuals correlate from sample to sample with lag-1 coefficient ρ > 0), 95 % intervals from
Student's t, the correlation matrix, the RMS residual and R² of each joint, and the first-order
pull of the sensors' noise in q and q̇ on every estimate.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import t as student_t

from rehab_dashboard.library.twin_model import RepData, bounds, columns, model_torque
from rehab_dashboard.library.twin_start import initial_guess

__all__ = ["Estimate", "FitStats", "solve"]


@dataclass(frozen=True)
class Estimate:
    """One parameter's estimate."""

    key: str
    """``limb.stiffness`` etc."""
    value: float
    """The estimate, in ``unit``."""
    se: float
    """Standard error (inf when the recording cannot tell it)."""
    low: float
    """The low end of the 95 % interval."""
    high: float
    """The 95 % interval's high end."""
    unit: str
    """The key's unit (``"1"``: none)."""
    at_bound: bool
    """Whether the estimate sits on an end of the config's allowed range."""


@dataclass(frozen=True)
class FitStats:
    """A least-squares fit and its statistics."""

    keys: tuple[str, ...]
    """The keys estimated, without ``limb.``."""
    x: np.ndarray
    """The estimates, ``(p,)``, in the keys' units."""
    cov: np.ndarray
    """Their covariance, ``(p, p)`` (inf on the diagonal for a key the fit cannot tell)."""
    estimates: tuple[Estimate, ...]
    """Each key's estimate with its standard error and interval."""
    correlation: np.ndarray
    """The estimates' correlation matrix, ``(p, p)``."""
    rms: tuple[float, float]
    """RMS residual per joint [N·m]."""
    r2: tuple[float, float]
    """R² per joint."""
    samples: int
    """The (block-mean) samples fitted, per joint."""
    rho: float
    """Lag-1 autocorrelation of the weighted residuals."""
    widen: float
    """The factor the standard errors were widened by for it (1: none)."""
    null: tuple[str, ...]
    """Parameters the recording cannot tell apart at all (the Jacobian has no rank for them)."""
    noise_bias: np.ndarray
    """The pull of the sensors' noise in q and q̇ on each estimate (first order), same units."""


def _lstsq(
    reps: Sequence[RepData], keys: Sequence[str], x0: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    lo = np.array([bounds(k)[0] for k in keys])
    hi = np.array([bounds(k)[1] for k in keys])
    inner = 1e-9 * (hi - lo)
    start = np.clip(x0, lo + inner, hi - inner)

    def fun(x: np.ndarray) -> np.ndarray:
        return np.concatenate([((model_torque(r, keys, x) - r.F) * weights).ravel() for r in reps])

    def jac(x: np.ndarray) -> np.ndarray:
        return np.concatenate(
            [(columns(r, keys, x) * weights[:, None]).reshape(-1, len(keys)) for r in reps]
        )

    res = least_squares(fun, start, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac",
                        ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=200)  # fmt: skip
    return np.asarray(res.x, dtype=np.float64)


def _lag1(reps: Sequence[RepData], residuals: Sequence[np.ndarray]) -> float:
    num = den = 0.0
    for r in residuals:
        num += float(np.sum(r[1:] * r[:-1]))
        den += float(np.sum(r * r))
    return num / den if den > 0 else 0.0


def solve(
    reps: Sequence[RepData],
    keys: Sequence[str],
    x0: np.ndarray,
    *,
    sigma: np.ndarray | None = None,
) -> FitStats:
    """The least-squares estimate of ``keys`` from ``reps`` and its statistics, from the start
    ``x0`` (the config's values; :func:`~rehab_dashboard.library.twin_start.initial_guess`
    refines it).

    ``sigma``: the noise level per joint [N·m] to weight by; None: from a first, unweighted pass.
    """
    keys = tuple(keys)
    p = len(keys)
    if sigma is None:
        first = _lstsq(reps, keys, initial_guess(reps, keys, x0, np.ones(2)), np.ones(2))
        res = np.concatenate([model_torque(r, keys, first) - r.F for r in reps])
        n_all = res.shape[0]
        sigma = np.sqrt(np.sum(res**2, axis=0) / max(n_all - p / 2, 1))
        x0 = first
    else:
        x0 = initial_guess(reps, keys, x0, 1.0 / np.where(sigma > 1e-12, sigma, 1e-12))
    sigma = np.where(sigma > 1e-12, sigma, 1e-12)
    weights = 1.0 / sigma
    x = _lstsq(reps, keys, x0, weights)
    raw = [model_torque(r, keys, x) - r.F for r in reps]
    res_w = [r * weights for r in raw]
    jw = np.concatenate([(columns(r, keys, x) * weights[:, None]).reshape(-1, p) for r in reps])
    n = jw.shape[0]
    s2 = float(sum(np.sum(r**2) for r in res_w)) / max(n - p, 1)
    _, sv, vt = np.linalg.svd(jw, full_matrices=False)
    keep = sv > sv[0] * 1e-9 if sv.size and sv[0] > 0 else np.zeros(p, dtype=bool)
    inv = (vt[keep].T / sv[keep] ** 2) @ vt[keep]
    null_dirs = vt[~keep]
    null = tuple(
        k for j, k in enumerate(keys) if null_dirs.size and np.any(np.abs(null_dirs[:, j]) > 0.1)
    )
    rho = float(np.mean([_lag1(reps, [r[:, j] for r in res_w]) for j in range(2)]))
    widen = math.sqrt((1 + rho) / (1 - rho)) if 0 < rho < 1 else 1.0
    cov = s2 * widen**2 * inv
    bias = -inv @ _noise_gradient(reps, keys, x, weights)
    for j, k in enumerate(keys):
        if k in null:
            cov[j, :] = cov[:, j] = math.nan
            cov[j, j] = math.inf
    quant = float(student_t.ppf(0.975, max(n - p, 1)))
    estimates = []
    for j, k in enumerate(keys):
        lo, hi, unit = bounds(k)
        se = math.sqrt(cov[j, j]) if cov[j, j] >= 0 else math.inf
        span = 1e-6 * (hi - lo)
        estimates.append(
            Estimate(
                key=f"limb.{k}",
                value=float(x[j]),
                se=se,
                low=float(x[j]) - quant * se,
                high=float(x[j]) + quant * se,
                unit=unit,
                at_bound=bool(x[j] <= lo + span or x[j] >= hi - span),
            )
        )
    d = np.sqrt(np.abs(np.diag(cov)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(d, d)
    allres = np.concatenate(raw)
    allF = np.concatenate([r.F for r in reps])
    rms = np.sqrt(np.mean(allres**2, axis=0))
    tot = np.sum((allF - allF.mean(axis=0)) ** 2, axis=0)
    r2 = np.where(tot > 0, 1.0 - np.sum(allres**2, axis=0) / np.where(tot > 0, tot, 1.0), math.nan)
    return FitStats(
        keys=keys, x=x, cov=cov, estimates=tuple(estimates), correlation=corr,
        rms=(float(rms[0]), float(rms[1])), r2=(float(r2[0]), float(r2[1])), samples=n // 2,
        rho=rho, widen=widen, null=null, noise_bias=bias,
    )  # fmt: skip


def _noise_gradient(
    reps: Sequence[RepData], keys: Sequence[str], x: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    """½ ∂/∂θ of the sum of squares that noise n_q, n_q̇ in the recorded signals adds.

    F_model(q + n) = F_model(q) − K n_q − B n_q̇, so the weighted sum of squares grows in
    expectation by Σ w_j² (K² σ_q,j² + B² σ_q̇,j²) per sample: a pull towards K = B = 0 whose
    effect on the estimate is −(JᵀJ)⁻¹ times this gradient.
    """
    g = np.zeros(len(keys))
    for r in reps:
        n = r.q.shape[0]
        for j, k in enumerate(keys):
            if k == "stiffness":
                g[j] += x[j] * n * float(np.sum(weights**2 * r.noise_q**2))
            elif k == "damping":
                g[j] += x[j] * n * float(np.sum(weights**2 * r.noise_qdot**2))
    return g
