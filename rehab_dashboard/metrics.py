"""Per-iteration measures of a controller's performance (design section 10).

All errors pool both joints. With e_F = F_kd − F, X = q_d − q over the samples of one period:

- force RMS √mean(e_F²), force max max|e_F|, force band max|e_F| for t ≥ 0.1 s;
- position RMS √mean(X²), speed RMS √mean(Ẋ²);
- TTR = Σ‖q̇(t_n)‖ / Σ‖q̇_d(t_n)‖ (joint-space path length ratio) and F̄ = mean|F| (section 9);
- peak |τ|, chatter = mean |τ_n − τ_{n−1}| per step;
- E_k = ∫ ½(wᵀK_P w + ẇᵀMẇ) dt, the observable part of the paper's V_k (eqs. 7–8), computed by
  the kernel;
- for a constant target: settling time (last entry into the ±5 % band around F_kd) and overshoot
  (the largest excursion beyond the target after first entering the band, in % of the target).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["BAND_START", "SETTLING_BAND", "TrialMeasures", "measure_trial", "settling"]

BAND_START = 0.1
"""The force band is taken from this time on [s], after the start-up transient."""
SETTLING_BAND = 0.05
"""Half-width of the settling band, relative to the target."""


@dataclass(frozen=True)
class TrialMeasures:
    """The measures of one iteration computed from its traces."""

    force_rms: float
    force_max: float
    force_band: float
    position_rms: float
    speed_rms: float
    ttr: float
    mean_force: float
    peak_torque: float
    chatter: float
    settling_time: float | None
    overshoot_pct: float | None


def _rms(a: np.ndarray) -> float:
    return math.sqrt(float(np.mean(a * a))) if a.size else math.nan


def _max_abs(a: np.ndarray) -> float:
    return float(np.max(np.abs(a))) if a.size else math.nan


def settling(t: np.ndarray, f: np.ndarray, fkd: np.ndarray) -> tuple[float | None, float | None]:
    """(settling time [s], overshoot [%]) of a constant target, the worst joint.

    Settling time: the time after which |F − F_kd| stays within 5 % of |F_kd|; None if the last
    sample is outside the band (never settles). Overshoot: after F first enters the band, the
    largest excursion beyond the target on the side away from where F started, in % of |F_kd|;
    None if F never enters the band.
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
        side = 1.0 if f[0, j] <= target[0] else -1.0
        beyond = side * (f[inside[0] :, j] - target[inside[0] :]) / scale[inside[0] :]
        if over is not None:
            over = max(over, 100.0 * max(0.0, float(np.max(beyond))))
    return settle, over


def measure_trial(
    t: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    qd: np.ndarray,
    qd_dot: np.ndarray,
    f: np.ndarray,
    fkd: np.ndarray,
    tau: np.ndarray,
    *,
    constant_target: bool,
) -> TrialMeasures:
    """The measures of one iteration from ``(n,)`` time and ``(n, 2)`` traces."""
    fe = fkd - f
    band = fe[t >= BAND_START]
    path = float(np.sum(np.hypot(qdot[:, 0], qdot[:, 1])))
    desired_path = float(np.sum(np.hypot(qd_dot[:, 0], qd_dot[:, 1])))
    dtau = np.abs(np.diff(tau, axis=0))
    settle, over = settling(t, f, fkd) if constant_target and t.size else (None, None)
    return TrialMeasures(
        force_rms=_rms(fe),
        force_max=_max_abs(fe),
        force_band=_max_abs(band),
        position_rms=_rms(qd - q),
        speed_rms=_rms(qd_dot - qdot),
        ttr=path / desired_path if desired_path > 0 else math.nan,
        mean_force=float(np.mean(np.abs(f))) if f.size else math.nan,
        peak_torque=_max_abs(tau),
        chatter=float(np.mean(dtau)) if dtau.size else 0.0,
        settling_time=settle,
        overshoot_pct=over,
    )
