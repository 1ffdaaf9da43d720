"""Iterative learning impedance control: paper eqs. 5–6 with the design's repairs (section 7).

    τ = M(q) [K_P w + C(q, q̇) ẇ + σ̂_k(t) φ(s) + ς̂_{k−1}(t)]                         (5)
    σ̂_k(t) = min(σ̂_{k−1}(t) + ρ s_k(t)ᵀ φ(s_k(t)), σ_max)                              (6)
    ς̂_k(t) = clip(ς̂_{k−1}(t) + ρ_ff s_k(t), ±ς_max)

C is the Coriolis matrix. σ̂_k is computed and used within iteration k, as printed; ς̂_k is
computed during iteration k and first used in iteration k + 1. The learning memory is indexed by
the sample n of the period.

Deviations from the printed law, each switchable (see :func:`controller_array`): φ = sat(s/δ)
instead of sgn(s) (R1), the projection σ̂ ≤ σ_max (R2), s = ẇ + λw instead of s = ẇ (R3), and the
feedforward ς̂ that eq. 5 drops (R4). The law as printed (none of them) does not converge.
"""

from __future__ import annotations

import math

from numba import njit

from . import A_X, CD, DELTA, FF_MAX, KP, LAM, RHO, RHO_FF, SAT, SIGMA_MAX, USE_FF

__all__ = ["ilic_torque", "impedance_error", "switching"]


@njit(cache=True)
def impedance_error(
    x: float, x_dot: float, fe: float, fkd_dot: float, f_dot: float, ctl
) -> tuple[float, float]:
    """(w, ẇ) of one joint, eqs. 14–15.

    w = M_d X + C_d Ẋ − F_e (eq. 3 without its K_d Ẍ term, as eq. 14 drops it) and
    ẇ = M_d Ẋ − (Ḟ_kd − Ḟ) (eq. 15); X = q_d − q, F_e = F_kd − F. M_d is the coefficient on X
    in the printed order (K_d in the textbook order).
    """
    return ctl[A_X] * x + ctl[CD] * x_dot - fe, ctl[A_X] * x_dot - (fkd_dot - f_dot)


@njit(cache=True)
def switching(s: float, ctl) -> float:
    """φ(s): sgn(s) as printed, or the boundary layer sat(s/δ) (R1)."""
    if ctl[SAT] > 0.0:
        return min(1.0, max(-1.0, s / ctl[DELTA]))
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0


@njit(cache=True)
def ilic_torque(
    w1: float,
    w2: float,
    wd1: float,
    wd2: float,
    m11: float,
    m12: float,
    m22: float,
    c11: float,
    c12: float,
    c21: float,
    sigma_prev: float,
    ff1: float,
    ff2: float,
    ctl,
    learn: bool,
) -> tuple[float, float, float, float, float]:
    """τ of eq. 5 at one sample, and the memory (σ̂_k, ς̂_k) to keep for the next iteration.

    ``sigma_prev`` is σ̂_{k−1}(t_n), ``ff1, ff2`` are ς̂_{k−1}(t_n). With ``learn`` false the
    memory is frozen (the learning stop): σ̂_k = σ̂_{k−1}, ς̂_k = ς̂_{k−1}.
    Returns (τ1, τ2, σ̂_k, ς̂_k1, ς̂_k2).
    """
    lam = ctl[LAM]
    s1 = wd1 + lam * w1
    s2 = wd2 + lam * w2
    p1 = switching(s1, ctl)
    p2 = switching(s2, ctl)
    if learn:
        sigma = min(sigma_prev + ctl[RHO] * (s1 * p1 + s2 * p2), ctl[SIGMA_MAX])
    else:
        sigma = sigma_prev
    new1, new2 = ff1, ff2
    if ctl[USE_FF] > 0.0 and learn:
        lim = ctl[FF_MAX]
        new1 = min(lim, max(-lim, ff1 + ctl[RHO_FF] * s1))
        new2 = min(lim, max(-lim, ff2 + ctl[RHO_FF] * s2))
    use1 = ff1 if ctl[USE_FF] > 0.0 else 0.0
    use2 = ff2 if ctl[USE_FF] > 0.0 else 0.0
    kp = ctl[KP]
    # C(q, q̇) ẇ with c22 = 0
    v1 = kp * w1 + (c11 * wd1 + c12 * wd2) + sigma * p1 + use1
    v2 = kp * w2 + c21 * wd1 + sigma * p2 + use2
    if not (math.isfinite(v1) and math.isfinite(v2)):
        return math.nan, math.nan, sigma, new1, new2
    return m11 * v1 + m12 * v2, m12 * v1 + m22 * v2, sigma, new1, new2
