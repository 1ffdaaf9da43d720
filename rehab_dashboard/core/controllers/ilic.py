"""Iterative learning impedance control: paper eqs. 5–6 with the design's repairs (section 7).

    τ = M(q) [K_P w + C(q, q̇) ẇ + σ̂_k(t) φ(s) + ς̂_{k−1}(t)]                         (5)
    σ̂_k(t) = min(σ̂_{k−1}(t) + ρ s_k(t)ᵀ φ(s_k(t)), σ_max)                              (6)
    ς̂_k(t) = clip(ς̂_{k−1}(t) + ρ_ff s_k(t), ±ς_max)

C is the Coriolis matrix. σ̂_k is computed and used within iteration k, as printed; ς̂_k is
computed during iteration k and first used in iteration k + 1. The learning memory is indexed by
the sample n of the period.

Deviations from the printed law, each switchable (see :func:`controller_gains`): φ = sat(s/δ)
instead of sgn(s) (R1), the projection σ̂ ≤ σ_max (R2), s = ẇ + λw instead of s = ẇ (R3), and the
feedforward ς̂ that eq. 5 drops (R4). The law as printed (none of them) does not converge.

Actuator limit (``robot.torque_max``, not in the paper): τ_j is clipped to ±τ_max, and while joint j
saturates at a sample its learning terms at that sample do not grow (conditional integration):
its contribution ρ s_j φ(s_j) to σ̂_k is left out and ς̂_k,j = ς̂_{k−1},j there.
"""

from __future__ import annotations

import math

from rehab_dashboard.core.controllers import Gains
from rehab_dashboard.core.controllers.limit import saturate
from rehab_dashboard.core.jit import njit

__all__ = ["ilic_torque", "impedance_error", "switching"]


@njit()
def impedance_error(
    x: float, x_dot: float, fe: float, fkd_dot: float, f_dot: float, ctl: Gains
) -> tuple[float, float]:
    """(w, ẇ) of one joint, eqs. 14–15.

    w = M_d X + C_d Ẋ − F_e (eq. 3 without its K_d Ẍ term, as eq. 14 drops it) and
    ẇ = M_d Ẋ − (Ḟ_kd − Ḟ) (eq. 15); X = q_d − q, F_e = F_kd − F. M_d is the coefficient on X
    in the printed order (K_d in the textbook order).

    ``x`` [rad], ``x_dot`` [rad/s], ``fe`` [N·m], ``fkd_dot`` and ``f_dot`` [N·m/s]; ``ctl`` the
    gains (:func:`~rehab_dashboard.core.controllers.controller_gains`).
    """
    return ctl.a_x * x + ctl.cd * x_dot - fe, ctl.a_x * x_dot - (fkd_dot - f_dot)


@njit()
def switching(s: float, ctl: Gains) -> float:
    """φ(s) of the sliding variable ``s``: sgn(s) as printed, or the boundary layer sat(s/δ)
    (R1) when the gains ``ctl`` say so.

    φ of eqs. 5–6, design section 7.
    """
    if ctl.boundary_layer:
        return min(1.0, max(-1.0, s * (1.0 / ctl.delta)))  # 1/δ is the kernel's constant
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0


@njit()
def _command(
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
    sigma: float,
    p1: float,
    p2: float,
    use1: float,
    use2: float,
    kp: float,
) -> tuple[float, float]:
    """τ = M [K_P w + C ẇ + σ̂ φ(s) + ς̂] of eq. 5, with c22 = 0."""
    v1 = kp * w1 + (c11 * wd1 + c12 * wd2) + sigma * p1 + use1
    v2 = kp * w2 + c21 * wd1 + sigma * p2 + use2
    if not (math.isfinite(v1) and math.isfinite(v2)):
        return math.nan, math.nan
    return m11 * v1 + m12 * v2, m12 * v1 + m22 * v2


@njit(inline="always")  # into the kernel's loop: no call per sample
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
    ctl: Gains,
    learn: bool,
    torque_max: float,
) -> tuple[float, float, float, float, float, bool, bool]:
    """τ of eq. 5 at one sample, and the memory (σ̂_k, ς̂_k) to keep for the next iteration.

    With ``learn`` false the memory is frozen (the learning stop): σ̂_k = σ̂_{k−1},
    ς̂_k = ς̂_{k−1}. A joint whose command, with the memory grown as eq. 6 says, is beyond
    ``torque_max`` saturates; its learning terms do not grow at this sample, τ is recomputed
    with the memory so held and clipped to ±τ_max.
    Returns (τ1, τ2, σ̂_k, ς̂_k1, ς̂_k2, saturated1, saturated2).

    Args:
        w1: w of joint 1 (:func:`impedance_error`) [mixed (eq. 3)].
        w2: w of joint 2.
        wd1: ẇ of joint 1 (eq. 15).
        wd2: ẇ of joint 2.
        m11: M(q)₁₁ (eq. 4) [kg·m²].
        m12: M(q)₁₂ = M(q)₂₁ [kg·m²].
        m22: M(q)₂₂ [kg·m²].
        c11: C(q, q̇)₁₁ (eq. 4; c22 = 0) [kg·m²/s].
        c12: C(q, q̇)₁₂ [kg·m²/s].
        c21: C(q, q̇)₂₁ [kg·m²/s].
        sigma_prev: σ̂_{k−1}(t_n), the last iteration's σ̂ at this sample.
        ff1: ς̂_{k−1}(t_n) of joint 1, the feedforward learnt at this sample (R4) [1/s²].
        ff2: ς̂_{k−1}(t_n) of joint 2 [1/s²].
        ctl: the gains (:func:`~rehab_dashboard.core.controllers.controller_gains`).
        learn: whether the memory grows at this sample (false after the learning stop).
        torque_max: the actuator limit per joint (``inf``: none) [N·m].
    """
    lam = ctl.lam
    s1 = wd1 + lam * w1
    s2 = wd2 + lam * w2
    p1 = switching(s1, ctl)
    p2 = switching(s2, ctl)
    grow1 = s1 * p1
    grow2 = s2 * p2
    sigma = min(sigma_prev + ctl.rho * (grow1 + grow2), ctl.sigma_max) if learn else sigma_prev
    use_ff = ctl.feedforward
    use1 = ff1 if use_ff else 0.0
    use2 = ff2 if use_ff else 0.0
    kp = ctl.kp
    tau1, tau2 = _command(
        w1, w2, wd1, wd2, m11, m12, m22, c11, c12, c21, sigma, p1, p2, use1, use2, kp
    )
    sat1 = abs(tau1) > torque_max
    sat2 = abs(tau2) > torque_max
    if learn and (sat1 or sat2):
        held = (0.0 if sat1 else grow1) + (0.0 if sat2 else grow2)
        sigma = min(sigma_prev + ctl.rho * held, ctl.sigma_max)
        tau1, tau2 = _command(
            w1, w2, wd1, wd2, m11, m12, m22, c11, c12, c21, sigma, p1, p2, use1, use2, kp
        )
    new1, new2 = ff1, ff2
    if use_ff and learn:
        lim = ctl.ff_max
        if not sat1:
            new1 = min(lim, max(-lim, ff1 + ctl.rho_ff * s1))
        if not sat2:
            new2 = min(lim, max(-lim, ff2 + ctl.rho_ff * s2))
    tau1, _ = saturate(tau1, torque_max)
    tau2, _ = saturate(tau2, torque_max)
    return tau1, tau2, sigma, new1, new2, sat1, sat2
