"""Per-iteration measures of a controller's performance (design section 10).

All errors pool both joints. With e_F = F_kd − F, X = q_d − q over the samples of one period:

- force RMS √mean(e_F²), force max max|e_F|, force band max|e_F| for t ≥ 0.1 s;
- position RMS √mean(X²), speed RMS √mean(Ẋ²);
- TTR = Σ‖q̇(t_n)‖ / Σ‖q̇_d(t_n)‖ (joint-space path length ratio) and F̄ = mean|F| (section 9);
- peak |τ|, RMS τ √mean(τ²), chatter = mean |τ_n − τ_{n−1}| per step, and the fraction of
  samples at which a joint saturated at the actuator limit (``robot.torque_max``);
- E_k = ∫ ½(wᵀK_P w + ẇᵀMẇ) dt, the observable part of the paper's V_k (eqs. 7–8), computed by
  the kernel;
- for a constant target: settling time (last entry into the ±5 % band around F_kd) and overshoot
  (the largest excursion on either side of the target once F has entered the band, in % of the
  target; on the side F came from only once it has reached the target, so the approach itself is
  not an overshoot, and a start exactly on the target does not hide an undershoot).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rehab_dashboard.core.jit import njit

__all__ = [
    "BAND_START",
    "SETTLING_BAND",
    "TrialMeasures",
    "measure_trial",
    "pooled_sums",
    "saturated_fraction",
    "saturated_rows",
    "settling",
    "trial_measures",
]

BAND_START = 0.1
"""The force band is taken from this time on [s], after the start-up transient."""
SETTLING_BAND = 0.05
"""Half-width of the settling band, relative to the target."""


@dataclass(frozen=True)
class TrialMeasures:
    """The measures of one iteration computed from its traces."""

    force_rms: float
    """√mean(e_F²), e_F = F_kd − F, both joints pooled [N·m]."""
    force_max: float
    """max |e_F| [N·m]."""
    force_band: float
    """max |e_F| for t ≥ :data:`BAND_START` [N·m]."""
    position_rms: float
    """√mean(X²), X = q_d − q [rad]."""
    speed_rms: float
    """√mean(Ẋ²) [rad/s]."""
    ttr: float
    """TTR = Σ‖q̇(t_n)‖ / Σ‖q̇_d(t_n)‖ [1]."""
    mean_force: float
    """F̄ = mean |F| [N·m]."""
    peak_torque: float
    """max |τ| [N·m]."""
    torque_rms: float
    """√mean(τ²) [N·m]."""
    chatter: float
    """mean |τ_n − τ_{n−1}| per step [N·m]."""
    saturation: float
    """Fraction of the samples at which a joint saturated (NaN when unknown)."""
    settling_time: float | None
    """Settling time of a constant target [s] (:func:`settling`; None: never, or not constant)."""
    overshoot_pct: float | None
    """Overshoot of a constant target [%] (:func:`settling`; None: never in the band, or not
    constant)."""


def settling(t: np.ndarray, f: np.ndarray, fkd: np.ndarray) -> tuple[float | None, float | None]:
    """(settling time [s], overshoot [%]) of a constant target, the worst joint.

    Settling time: the time after which |F − F_kd| stays within 5 % of |F_kd|; None if the last
    sample is outside the band (never settles). Overshoot: after F first enters the band, the
    largest excursion on either side of the target (see :func:`_overshoot`), in % of |F_kd|;
    None if F never enters the band.

    Design section 10; ``t`` [s], ``f``, ``fkd`` [N·m].
    """
    settle: float | None = 0.0
    over: float | None = 0.0
    for j in range(f.shape[1]):
        target = fkd[:, j]
        scale = np.maximum(np.abs(target), 1e-12)
        outside = np.abs(f[:, j] - target) > SETTLING_BAND * scale
        if outside[-1]:
            settle = None
        elif settle is not None:
            last_out = np.flatnonzero(outside)
            settle = max(settle, float(t[last_out[-1] + 1]) if last_out.size else float(t[0]))
        inside = np.flatnonzero(~outside)
        if not inside.size:
            over = None
            continue
        if over is not None:
            over = max(over, _overshoot(f[:, j], target, scale, int(inside[0])))
    return settle, over


def _overshoot(f: np.ndarray, target: np.ndarray, scale: np.ndarray, first: int) -> float:
    """Largest excursion of one joint from the target [% of |F_kd|] once F entered the band.

    Excursions beyond the target (away from where F started) count from the first entry into the
    band; excursions back on the starting side count once F has reached the target. A start
    exactly on the target has no starting side, so both sides count from the start: an
    undershoot is not hidden.
    """
    d = (f - target) / scale
    start = float(np.sign(d[0]))
    if start == 0.0:
        return 100.0 * float(np.max(np.abs(d[first:])))
    worst = max(0.0, float(np.max(-start * d[first:])))
    reached = np.flatnonzero(start * d <= 0.0)
    if reached.size:
        worst = max(worst, float(np.max(start * d[reached[0] :])))
    return 100.0 * worst


@njit(nogil=True)
def pooled_sums(
    t: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    qd: np.ndarray,
    qd_dot: np.ndarray,
    f: np.ndarray,
    fkd: np.ndarray,
    tau: np.ndarray,
    band_start: float,
) -> tuple[float, float, float, float, float, float, float, float, float, float]:
    """The pooled measures of :func:`measure_trial` in one compiled pass over the samples:
    force RMS, force max, force band (t ≥ ``band_start`` [s]), position RMS, speed RMS, TTR,
    F̄, peak |τ|, RMS τ and chatter.

    Design section 10; ``t`` [s], ``q``, ``qd`` = q_d [rad], ``qdot``, ``qd_dot`` [rad/s],
    ``f``, ``fkd``, ``tau`` [N·m].
    """
    n = t.shape[0]
    se_f = se_q = se_v = 0.0
    max_f = band = 0.0
    path = desired_path = abs_f = 0.0
    peak = dtau = se_tau = 0.0
    for i in range(n):
        # ‖·‖ as √(x² + y²): the C library's hypot guards against an overflow that no speed
        # below 10¹⁵⁰ rad/s reaches, at several times the cost
        path += math.sqrt(qdot[i, 0] * qdot[i, 0] + qdot[i, 1] * qdot[i, 1])
        desired_path += math.sqrt(qd_dot[i, 0] * qd_dot[i, 0] + qd_dot[i, 1] * qd_dot[i, 1])
        for j in range(2):
            e = fkd[i, j] - f[i, j]
            se_f += e * e
            ae = abs(e)
            max_f = max(max_f, ae)
            if t[i] >= band_start:
                band = max(band, ae)
            x = qd[i, j] - q[i, j]
            se_q += x * x
            v = qd_dot[i, j] - qdot[i, j]
            se_v += v * v
            abs_f += abs(f[i, j])
            peak = max(peak, abs(tau[i, j]))
            se_tau += tau[i, j] * tau[i, j]
            if i > 0:
                dtau += abs(tau[i, j] - tau[i - 1, j])
    m = 2.0 * n
    ttr = path / desired_path if desired_path > 0 else math.nan
    chatter = dtau / (2.0 * (n - 1)) if n > 1 else 0.0
    return (
        math.sqrt(se_f / m), max_f, band, math.sqrt(se_q / m), math.sqrt(se_v / m), ttr,
        abs_f / m, peak, math.sqrt(se_tau / m), chatter,
    )  # fmt: skip


def measure_trial(
    t: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    qd: np.ndarray,
    qd_dot: np.ndarray,
    f: np.ndarray,
    fkd: np.ndarray,
    tau: np.ndarray,
    saturated: np.ndarray | None = None,
    *,
    constant_target: bool,
) -> TrialMeasures:
    """The measures of one iteration from ``(n,)`` time and ``(n, 2)`` traces.

    ``saturated`` is 1 where a joint's command was clipped at the actuator limit and 0 elsewhere
    ``(n, 2)``; None (or NaN in it) when that is not known, as in a recording. With
    ``constant_target`` the settling time and the overshoot are measured (else None).

    Design section 10; ``t`` [s], ``q``, ``qd`` = q_d [rad], ``qdot``, ``qd_dot`` [rad/s], ``f``,
    ``fkd``, ``tau`` [N·m].
    """
    if t.size == 0:
        nan = math.nan
        return TrialMeasures(nan, nan, nan, nan, nan, nan, nan, nan, nan, 0.0, nan, None, None)

    def c(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a, dtype=np.float64)

    pooled = pooled_sums(c(t), c(q), c(qdot), c(qd), c(qd_dot), c(f), c(fkd), c(tau), BAND_START)
    settle, over = settling(t, f, fkd) if constant_target else (None, None)
    return trial_measures(pooled, saturated_fraction(saturated), settle, over)


def trial_measures(
    pooled: Sequence[float], saturation: float, settle: float | None, over: float | None
) -> TrialMeasures:
    """The :class:`TrialMeasures` of :func:`pooled_sums`' ``pooled`` values, the saturated
    fraction ``saturation`` and :func:`settling`'s settling time ``settle`` [s] and overshoot
    ``over`` [%].

    Design section 10.
    """
    p = [float(x) for x in pooled]
    return TrialMeasures(
        force_rms=p[0], force_max=p[1], force_band=p[2], position_rms=p[3], speed_rms=p[4],
        ttr=p[5], mean_force=p[6], peak_torque=p[7], torque_rms=p[8], chatter=p[9],
        saturation=saturation, settling_time=settle, overshoot_pct=over,
    )  # fmt: skip


def saturated_fraction(saturated: np.ndarray | None) -> float:
    """Fraction of the samples (rows) of ``saturated`` (1 where a joint's command was clipped,
    ``(n, 2)``) at which any joint saturated; NaN when unknown (None, or NaN in it).

    A measure beside those of design section 10.
    """
    if saturated is None or saturated.size == 0:
        return math.nan
    rows = np.ascontiguousarray(saturated, dtype=np.float64).reshape(len(saturated), -1)
    return float(saturated_rows(rows))


@njit(nogil=True)
def saturated_rows(saturated: np.ndarray) -> float:
    """The rows of ``saturated`` ``(n, j)`` with any entry above ½, over n; NaN if any entry is
    not finite.

    The saturated fraction, beside the measures of design section 10.

    The count is a whole number, so count / n is the mean of the rows' flags to the bit.
    """
    n: int = saturated.shape[0]
    count = 0
    for i in range(n):
        hit = False
        for j in range(saturated.shape[1]):
            x = saturated[i, j]
            if not math.isfinite(x):
                return math.nan
            hit = hit or x > 0.5
        if hit:
            count += 1
    return count / n
