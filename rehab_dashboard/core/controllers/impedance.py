"""Traditional model-based impedance control, the baseline (paper eq. 1, design section 7).

Realises the target impedance in full with a fixed target and no learning:

    Ẍ_cmd = (F_e − M_d X − C_d Ẋ) / K_d
    τ = M(q) (q̈_d − Ẍ_cmd) + C(q, q̇) q̇ + G(q) − F

with X = q_d − q and F_e = F_kd − F (printed order: M_d on X, K_d on Ẍ; the textbook order
swaps M_d and K_d). The command is then clipped to the actuator limit ±τ_max per joint
(``robot.torque_max``; not in the paper).
"""

from __future__ import annotations

from rehab_dashboard.core.controllers import Gains
from rehab_dashboard.core.controllers.limit import saturate
from rehab_dashboard.core.jit import njit

__all__ = ["impedance_torque"]


@njit()
def impedance_torque(
    x1: float,
    x2: float,
    xd1: float,
    xd2: float,
    fe1: float,
    fe2: float,
    qdd_d1: float,
    qdd_d2: float,
    m11: float,
    m12: float,
    m22: float,
    cq1: float,
    cq2: float,
    g1: float,
    g2: float,
    f1: float,
    f2: float,
    ctl: Gains,
    torque_max: float,
) -> tuple[float, float, bool, bool]:
    """(τ1, τ2, saturated1, saturated2) at one sample.

    Eq. 1, design section 7.

    Args:
        x1: X = q_d − q of joint 1 [rad].
        x2: X of joint 2 [rad].
        xd1: Ẋ of joint 1 [rad/s].
        xd2: Ẋ of joint 2 [rad/s].
        fe1: F_e = F_kd − F of joint 1 [N·m].
        fe2: F_e of joint 2 [N·m].
        qdd_d1: q̈_d of joint 1 [rad/s²].
        qdd_d2: q̈_d of joint 2 [rad/s²].
        m11: M(q)₁₁ (eq. 4) [kg·m²].
        m12: M(q)₁₂ = M(q)₂₁ [kg·m²].
        m22: M(q)₂₂ [kg·m²].
        cq1: (C(q, q̇) q̇)₁ [N·m].
        cq2: (C(q, q̇) q̇)₂ [N·m].
        g1: G(q)₁ [N·m].
        g2: G(q)₂ [N·m].
        f1: the measured interaction torque F of joint 1 [N·m].
        f2: F of joint 2 [N·m].
        ctl: the gains (:func:`~rehab_dashboard.core.controllers.controller_gains`).
        torque_max: the actuator limit per joint (``inf``: none) [N·m].
    """
    inv = 1.0 / ctl.b_xdd  # the kernel's constant: a product per sample, not a division
    a1 = qdd_d1 - (fe1 - ctl.a_x * x1 - ctl.cd * xd1) * inv
    a2 = qdd_d2 - (fe2 - ctl.a_x * x2 - ctl.cd * xd2) * inv
    tau1, sat1 = saturate(m11 * a1 + m12 * a2 + cq1 + g1 - f1, torque_max)
    tau2, sat2 = saturate(m12 * a1 + m22 * a2 + cq2 + g2 - f2, torque_max)
    return tau1, tau2, sat1, sat2
