"""One control sample's formulas: what the kernel (:mod:`.kernel`, one run) and the lanes
(:mod:`.lanes`, many runs side by side) both compute at each sample, defined once and inlined
into both loops (design sections 5, 7 and 8).
"""

from __future__ import annotations

from typing import NamedTuple

from rehab_dashboard.core.controllers import ILIC, Gains
from rehab_dashboard.core.controllers.ilic import ilic_torque, impedance_error
from rehab_dashboard.core.controllers.impedance import impedance_torque
from rehab_dashboard.core.dynamics import Robot, coriolis_of_sin, gravity_of_cos, mass_of_cos
from rehab_dashboard.core.jit import njit

__all__ = [
    "QDOT_LIMIT",
    "Q_LIMIT",
    "Command",
    "bounded",
    "command",
    "filter_start",
    "force_rates",
    "held_input",
]

Q_LIMIT = 1e3
"""|q| beyond which an iteration is declared diverged [rad]."""
QDOT_LIMIT = 1e5
"""|q̇| beyond which an iteration is declared diverged [rad/s]."""


class Command(NamedTuple):
    """What :func:`command` returns: the controller's output at one sample and what it read."""

    tau1: float
    """τ of joint 1 [N·m]."""
    tau2: float
    """τ of joint 2 [N·m]."""
    sigma: float
    """σ̂_k at this sample (eq. 6; 0 for the impedance controller)."""
    ff1: float
    """ς̂_k of joint 1 to keep (R4; 0 for the impedance controller) [1/s²]."""
    ff2: float
    """ς̂_k of joint 2 [1/s²]."""
    sat1: bool
    """Whether joint 1's command was clipped at the actuator limit."""
    sat2: bool
    """Whether joint 2's command was clipped."""
    w1: float
    """w of joint 1 (eq. 14) [mixed (eq. 3)]."""
    w2: float
    """w of joint 2."""
    wd1: float
    """ẇ of joint 1 (eq. 15)."""
    wd2: float
    """ẇ of joint 2."""
    energy: float
    """The sample's share of E_k, ½(wᵀK_P w + ẇᵀMẇ) Δt [mixed (eq. 3)]."""


@njit(inline="always")
def filter_start(
    f1: float, f2: float, fkd_dot: float, filter_tau: float, slope: bool
) -> tuple[float, float]:
    """F_f(0) of each joint: F(0) − τ_f Ḟ_kd(0) when the filter starts on the target's slope
    (``slope``), else F(0); ``f1``, ``f2`` = F(0) [N·m], ``fkd_dot`` = Ḟ_kd(0) [N·m/s],
    ``filter_tau`` = τ_f [s].

    Design section 5.
    """
    lead = filter_tau * fkd_dot if slope else 0.0
    return f1 - lead, f2 - lead


@njit(inline="always")
def force_rates(
    f1: float, f2: float, filt1: float, filt2: float, alpha: float, inv_tau: float
) -> tuple[float, float, float, float]:
    """(Ḟ1, Ḟ2, the filter's next F_f1, F_f2): the dirty derivative Ḟ ≈ (F − F_f)/τ_f and
    F_f ← F_f + α(F − F_f) of ``f1``, ``f2`` = F [N·m] and ``filt1``, ``filt2`` = F_f [N·m],
    with ``alpha`` = 1 − e^(−Δt/τ_f) and ``inv_tau`` = 1/τ_f [1/s].

    Design section 5.
    """
    fdot1 = (f1 - filt1) * inv_tau
    fdot2 = (f2 - filt2) * inv_tau
    return fdot1, fdot2, filt1 + alpha * (f1 - filt1), filt2 + alpha * (f2 - filt2)


@njit(inline="always")
def command(
    controller: int, x1: float, x2: float, xd1: float, xd2: float, fkd: float, fkd_dot: float,
    f1: float, f2: float, fdot1: float, fdot2: float, qdd_d1: float, qdd_d2: float, s2: float,
    c2: float, v1: float, v2: float, c1: float, c12: float, sigma_prev: float, ff1: float,
    ff2: float, learn: bool, gains: Gains, robot: Robot, torque_max: float, dt: float,
) -> Command:  # fmt: skip
    """The controller's command at one sample (eqs. 1, 5, 14, 15; design section 7) from the
    measured state and torque, and the sample's share of E_k.

    Args:
        controller: the controller's kernel code (``ControllerSpec.code``).
        x1: X = q_d − q of joint 1 [rad].
        x2: X of joint 2 [rad].
        xd1: Ẋ of joint 1 [rad/s].
        xd2: Ẋ of joint 2 [rad/s].
        fkd: the target F_kd [N·m].
        fkd_dot: its rate Ḟ_kd [N·m/s].
        f1: the measured F of joint 1 [N·m].
        f2: F of joint 2 [N·m].
        fdot1: Ḟ of joint 1 (:func:`force_rates`) [N·m/s].
        fdot2: Ḟ of joint 2 [N·m/s].
        qdd_d1: q̈_d of joint 1 [rad/s²].
        qdd_d2: q̈_d of joint 2 [rad/s²].
        s2: sin q2 as measured.
        c2: cos q2 as measured.
        v1: q̇ of joint 1 as measured [rad/s].
        v2: q̇ of joint 2 as measured [rad/s].
        c1: cos q1 as measured (the impedance controller's gravity term).
        c12: cos(q1 + q2) as measured (the same).
        sigma_prev: σ̂_{k−1} at this sample.
        ff1: ς̂_{k−1} of joint 1 at this sample [1/s²].
        ff2: ς̂_{k−1} of joint 2 [1/s²].
        learn: whether ILIC's memory grows at this sample.
        gains: the controller's gains.
        robot: the robot.
        torque_max: the actuator limit per joint (``inf``: none) [N·m].
        dt: the control period Δt [s].
    """
    fe1, fe2 = fkd - f1, fkd - f2
    w1, wd1 = impedance_error(x1, xd1, fe1, fkd_dot, fdot1, gains)
    w2, wd2 = impedance_error(x2, xd2, fe2, fkd_dot, fdot2, gains)
    m11, m12, m22 = mass_of_cos(c2, robot)
    c11, c12_, c21 = coriolis_of_sin(s2, v1, v2, robot)
    sigma = 0.0
    n1 = n2 = 0.0
    if controller == ILIC:
        tau1, tau2, sigma, n1, n2, sat1, sat2 = ilic_torque(
            w1, w2, wd1, wd2, m11, m12, m22, c11, c12_, c21, sigma_prev, ff1, ff2, gains, learn,
            torque_max,
        )  # fmt: skip
    else:
        g1, g2 = gravity_of_cos(c1, c12, robot)
        tau1, tau2, sat1, sat2 = impedance_torque(
            x1, x2, xd1, xd2, fe1, fe2, qdd_d1, qdd_d2, m11, m12, m22, c11 * v1 + c12_ * v2,
            c21 * v1, g1, g2, f1, f2, gains, torque_max,
        )  # fmt: skip
    energy = (
        0.5
        * dt
        * (gains.kp * (w1 * w1 + w2 * w2) + m11 * wd1 * wd1 + 2.0 * m12 * wd1 * wd2
           + m22 * wd2 * wd2)
    )  # fmt: skip
    return Command(tau1, tau2, sigma, n1, n2, sat1, sat2, w1, w2, wd1, wd2, energy)


@njit(inline="always")
def held_input(
    tau1: float, tau2: float, disturbance: float, draw: float, wave1: float, wave2: float
) -> tuple[float, float]:
    """u = τ + τ_d held over the step, τ_d = a d_m,n [sin t_n, cos t_n]: ``tau1``, ``tau2`` = τ
    [N·m], ``disturbance`` = a [N·m], ``draw`` = d_m,n, ``wave1``, ``wave2`` = sin t_n, cos t_n.

    Design section 5.
    """
    dm = disturbance * draw
    return tau1 + dm * wave1, tau2 + dm * wave2


@njit(inline="always")
def bounded(q1: float, v1: float, q2: float, v2: float) -> bool:
    """Whether the state [q1, q̇1, q2, q̇2] is within |q| ≤ :data:`Q_LIMIT` and |q̇| ≤
    :data:`QDOT_LIMIT` (False for a non-finite one): else the iteration has diverged.

    Design section 8; ``q1``, ``q2`` [rad], ``v1``, ``v2`` [rad/s].
    """
    return (
        abs(q1) <= Q_LIMIT
        and abs(q2) <= Q_LIMIT
        and abs(v1) <= QDOT_LIMIT
        and abs(v2) <= QDOT_LIMIT
    )
