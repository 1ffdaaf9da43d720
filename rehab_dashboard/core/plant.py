"""The plant over one control step: q̈ of eq. 4 with the limb's F, integrated by RK4 or
semi-implicit Euler (design section 8), compiled and inlined into the kernel (:mod:`.kernel`).

    M(q) q̈ + C(q, q̇) q̇ + G(q) = u + F(t, q, q̇),   u = τ + τ_d held over the step      (4)

M, C and G are those of :mod:`.dynamics` (:func:`~rehab_dashboard.core.dynamics.mass_of_cos`,
:func:`~rehab_dashboard.core.dynamics.coriolis_of_sin`,
:func:`~rehab_dashboard.core.dynamics.gravity_of_cos`), the 2×2 solve by one reciprocal of det M.

Each RK4 stage needs sin and cos of q1 and q2 at q + δ, δ = h/2·v, h/2·w or h·y from the start of
the step, where they are known. For |δ| ≤ 1/32 rad they come from the angle-addition formulas
with sin δ and 1 − cos δ from their Taylor series, cut where the next term is below 10⁻¹⁹
(:func:`~rehab_dashboard.core.dynamics.shifted_sincos`); farther (a fast, diverging arm) from
the C library. The values agree with ``math.sin``/``math.cos`` of the summed angle to a few
units in the last place.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rehab_dashboard.core.dynamics import (
    Robot,
    coriolis_of_sin,
    gravity_of_cos,
    mass_of_cos,
    near_sincos,
    shifted_sincos,
)
from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.limb import Limb, interaction_torque

__all__ = [
    "RK4",
    "SEMI_IMPLICIT_EULER",
    "Row",
    "TimeTable",
    "acceleration",
    "limb_force_of",
    "limb_force_row",
    "step",
    "step_from",
    "table_row",
]

RK4, SEMI_IMPLICIT_EULER = 0, 1


class TimeTable(NamedTuple):
    """The time-dependent inputs at every half sub-step t_i = i h/2
    (:func:`~rehab_dashboard.core.kernel.time_table`)."""

    qd: np.ndarray
    """Desired joint angles q_d, ``(m, 2)`` [rad]."""
    qd_dot: np.ndarray
    """Desired joint speeds q̇_d, ``(m, 2)`` [rad/s]."""
    qd_ddot: np.ndarray
    """Desired joint accelerations q̈_d, ``(m, 2)`` [rad/s²]."""
    p: np.ndarray
    """Target profile p(t) (F_kd = A_k p), ``(m,)`` [1]."""
    p_dot: np.ndarray
    """Its rate ṗ(t), ``(m,)`` [1/s]."""
    spasm: np.ndarray
    """The spasm's raised-cosine weight w(t) (:func:`~rehab_dashboard.core.limb.spasm_weight`),
    ``(m,)`` [1]."""
    wave: np.ndarray
    """[sin t_n, cos t_n] at the control samples t_n = n Δt, the direction of τ_d, ``(n, 2)``."""


class Row(NamedTuple):
    """The time table's inputs at one instant (row i of :class:`TimeTable`) that the limb's F
    reads: q_d, q̇_d, p(t) and the spasm's weight w(t)."""

    qd1: float
    """q_d of joint 1 [rad]."""
    qd2: float
    """q_d of joint 2 [rad]."""
    qd_dot1: float
    """q̇_d of joint 1 [rad/s]."""
    qd_dot2: float
    """q̇_d of joint 2 [rad/s]."""
    p: float
    """The target profile p(t) [1]."""
    spasm: float
    """The spasm's raised-cosine weight w(t) [1]."""


@njit(inline="always")
def table_row(table: TimeTable, i: int) -> Row:
    """Row ``i`` of the time table ``table``, as the limb's F reads it (design sections 3 and
    4)."""
    return Row(table.qd[i, 0], table.qd[i, 1], table.qd_dot[i, 0], table.qd_dot[i, 1],
               table.p[i], table.spasm[i])  # fmt: skip


@njit(inline="always")
def limb_force_of(
    row: Row, q1: float, qd1: float, q2: float, qd2: float, limb: Limb, nominal: float
) -> tuple[float, float]:
    """The limb's F at the inputs ``row`` of one instant (:func:`table_row`), for the kernel's
    record of the limb ``limb`` and the nominal amplitude ``nominal``.

    Design section 4; ``q1``, ``q2`` [rad], ``qd1``, ``qd2`` [rad/s], ``nominal`` [N·m].
    """
    return interaction_torque(
        q1, qd1, q2, qd2, row.qd1, row.qd2, row.qd_dot1, row.qd_dot2, nominal * row.p, row.spasm,
        limb,
    )  # fmt: skip


@njit(inline="always")
def limb_force_row(
    table: TimeTable, i: int, q1: float, qd1: float, q2: float, qd2: float, limb: Limb,
    nominal: float,
) -> tuple[float, float]:  # fmt: skip
    """:func:`limb_force_of` at row ``i`` of the time table ``table``, for the kernel's record
    of the limb ``limb`` and the nominal amplitude ``nominal``.

    Design section 4; ``q1``, ``q2`` [rad], ``qd1``, ``qd2`` [rad/s], ``nominal`` [N·m].
    """
    return limb_force_of(table_row(table, i), q1, qd1, q2, qd2, limb, nominal)


@njit(inline="always")
def acceleration(
    qd1: float, qd2: float, s1: float, c1: float, s2: float, c2: float, uf1: float, uf2: float,
    robot: Robot,
) -> tuple[float, float]:  # fmt: skip
    """q̈ = M⁻¹ (u + F − C q̇ − G) of the robot ``robot``, from q̇, ``s1``, ``c1`` = sin, cos q1,
    ``s2``, ``c2`` = sin, cos q2, and ``uf1``, ``uf2`` = u + F per joint [N·m].

    Eq. 4; ``qd1``, ``qd2`` = q̇ [rad/s].
    """
    m11, m12, m22 = mass_of_cos(c2, robot)
    c11, c12, c21 = coriolis_of_sin(s2, qd1, qd2, robot)
    g1, g2 = gravity_of_cos(c1, c1 * c2 - s1 * s2, robot)
    r1 = uf1 - (c11 * qd1 + c12 * qd2) - g1
    r2 = uf2 - c21 * qd1 - g2
    inv = 1.0 / (m11 * m22 - m12 * m12)
    return (m22 * r1 - m12 * r2) * inv, (m11 * r2 - m12 * r1) * inv


@njit(inline="always")
def _stage(
    row: Row, q1: float, d1: float, v1: float, q2: float, d2: float, v2: float, s1: float,
    c1: float, s2: float, c2: float, u1: float, u2: float, robot: Robot, limb: Limb,
    nominal: float, exact: bool,
) -> tuple[float, float]:  # fmt: skip
    """q̈ at [q1 + d1, v1, q2 + d2, v2] with the inputs ``row``, from sin and cos at q1 and q2
    (``exact``: as :func:`shifted_sincos` takes them, else :func:`near_sincos`)."""
    a1, a2 = q1 + d1, q2 + d2
    f1, f2 = limb_force_of(row, a1, v1, a2, v2, limb, nominal)
    if exact:
        t1, k1 = shifted_sincos(s1, c1, q1, d1)
        t2, k2 = shifted_sincos(s2, c2, q2, d2)
    else:
        t1, k1 = near_sincos(s1, c1, d1)
        t2, k2 = near_sincos(s2, c2, d2)
    return acceleration(v1, v2, t1, k1, t2, k2, u1 + f1, u2 + f2, robot)


@njit(inline="always")
def step(
    table: TimeTable, i: int, q1: float, v1: float, q2: float, v2: float, u1: float, u2: float,
    h: float, robot: Robot, limb: Limb, nominal: float, integrator: int,
) -> tuple[float, float, float, float]:  # fmt: skip
    """The state after ``h`` with the input ``u1``, ``u2`` = u = τ + τ_d [N·m] held; rows ``i``,
    i+1, i+2 of the time table ``table`` are t, t+h/2, t+h. ``robot`` and ``limb`` are the
    kernel's records, ``integrator`` :data:`RK4` or :data:`SEMI_IMPLICIT_EULER`.

    Eq. 4, design section 8; ``q1``, ``q2`` [rad], ``v1``, ``v2`` [rad/s], ``h`` [s],
    ``nominal`` [N·m].
    """
    s1, c1, s2, c2 = math.sin(q1), math.cos(q1), math.sin(q2), math.cos(q2)
    f1, f2 = limb_force_row(table, i, q1, v1, q2, v2, limb, nominal)
    a1, a2 = acceleration(v1, v2, s1, c1, s2, c2, u1 + f1, u2 + f2, robot)
    return step_from(table_row(table, i + 1), table_row(table, i + 2), q1, v1, q2, v2, a1, a2,
                     s1, c1, s2, c2, u1, u2, h, robot, limb, nominal, integrator, True)  # fmt: skip


@njit(inline="always")
def step_from(
    half: Row, end: Row, q1: float, v1: float, q2: float, v2: float, a1: float, a2: float,
    s1: float, c1: float, s2: float, c2: float, u1: float, u2: float, h: float, robot: Robot,
    limb: Limb, nominal: float, integrator: int, exact: bool,
) -> tuple[float, float, float, float]:  # fmt: skip
    """:func:`step` given the acceleration ``a1``, ``a2`` [rad/s²] and ``s1``, ``c1`` = sin, cos q1
    and ``s2``, ``c2`` = sin, cos q2 at its start, and the inputs ``half`` at t + h/2 and ``end``
    at t + h (:func:`table_row`); ``u1``, ``u2`` [N·m], ``robot``, ``limb`` and ``integrator``
    as for :func:`step`. With ``exact`` false a stage's sines and cosines are
    :func:`~rehab_dashboard.core.dynamics.near_sincos`' (NaN for a step past
    :data:`~rehab_dashboard.core.dynamics.SHIFT_MAX`: no call to the C library, so that a loop
    over many runs side by side compiles to vector instructions, :mod:`.lanes`); the same
    values otherwise.

    Eq. 4, design section 8; ``q1``, ``q2`` [rad], ``v1``, ``v2`` [rad/s], ``h`` [s],
    ``nominal`` [N·m].
    """
    if integrator == SEMI_IMPLICIT_EULER:
        v1n, v2n = v1 + h * a1, v2 + h * a2
        return q1 + h * v1n, v1n, q2 + h * v2n, v2n
    hh = 0.5 * h
    b1, b2 = _stage(half, q1, hh * v1, v1 + hh * a1, q2, hh * v2, v2 + hh * a2,
                    s1, c1, s2, c2, u1, u2, robot, limb, nominal, exact)  # fmt: skip
    w1, w2 = v1 + hh * a1, v2 + hh * a2
    k1, k2 = _stage(half, q1, hh * w1, v1 + hh * b1, q2, hh * w2, v2 + hh * b2,
                    s1, c1, s2, c2, u1, u2, robot, limb, nominal, exact)  # fmt: skip
    y1, y2 = v1 + hh * b1, v2 + hh * b2
    d1, d2 = _stage(end, q1, h * y1, v1 + h * k1, q2, h * y2, v2 + h * k2,
                    s1, c1, s2, c2, u1, u2, robot, limb, nominal, exact)  # fmt: skip
    z1, z2 = v1 + h * k1, v2 + h * k2
    h6 = h / 6.0
    return (
        q1 + h6 * (v1 + 2.0 * w1 + 2.0 * y1 + z1),
        v1 + h6 * (a1 + 2.0 * b1 + 2.0 * k1 + d1),
        q2 + h6 * (v2 + 2.0 * w2 + 2.0 * y2 + z2),
        v2 + h6 * (a2 + 2.0 * b2 + 2.0 * k2 + d2),
    )
