"""The two-link rehabilitation robot of paper section 3 (eq. 4), moving in a vertical plane.

    M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + τ_d + F

with angles in rad from the horizontal, q = [q1, q2] (q2 relative to link 1), and

    m11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 cos q2) + I1 + I2
    m12 = m21 = m2 (lc2² + l1 lc2 cos q2) + I2
    m22 = m2 lc2² + I2
    c11 = −h q̇2,  c12 = −h (q̇1 + q̇2),  c21 = h q̇1,  c22 = 0,   h = m2 l1 lc2 sin q2
    G   = [(m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2),  m2 lc2 g cos(q1 + q2)]

as printed, with c22 = 0 (missing in the paper's text). Ṁ − 2C is skew-symmetric (the paper's
property A2, garbled in print as an equality). The g of G is the gravity in the plane of motion,
g·cos β with β = ``robot.gravity_tilt`` the plane's tilt from vertical (design section 2a: 0 for
the paper's arm, where it is g itself, to the bit), set once in :func:`robot_array`.

A robot read from a file keeps these coordinates; its joint angles map onto them per joint,
q = s·q_file + φ (:func:`file_angles` the inverse, design section 2a).

The scalar functions are compiled with numba so the simulation kernel can call them; they are
also callable from Python. Robot parameters travel as one named record, :class:`Robot` (see
:func:`robot_array`); the compiled code reads its fields by name.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from rehab_dashboard.core.config import RobotParams
from rehab_dashboard.core.jit import njit

__all__ = [
    "SHIFT_MAX",
    "Robot",
    "coriolis",
    "coriolis_matrix",
    "coriolis_of_sin",
    "elbow_hand_of_trig",
    "file_angles",
    "forward_kinematics",
    "gravity",
    "gravity_of_cos",
    "gravity_vector",
    "hand_motion",
    "hand_velocity",
    "hand_velocity_of_trig",
    "link_trig",
    "mass",
    "mass_matrix",
    "mass_of_cos",
    "near_sincos",
    "plane_gravity",
    "robot_array",
    "rotated_sincos",
    "shifted_sincos",
    "step_sincos",
]

SHIFT_MAX = 1.0 / 32.0
"""The largest angle step [rad] whose sine and cosine :func:`shifted_sincos` takes from series."""


class Robot(NamedTuple):
    """The robot's parameters as the compiled code reads them (the keys ``robot.*``)."""

    m1: float
    """Mass of link 1 [kg]."""
    m2: float
    """Mass of link 2 [kg]."""
    l1: float
    """Length of link 1 [m]."""
    l2: float
    """Length of link 2 [m]."""
    lc1: float
    """Joint 1 to the centre of mass of link 1 [m]."""
    lc2: float
    """Joint 2 to the centre of mass of link 2 [m]."""
    I1: float
    """Inertia of link 1 about its centre of mass [kg·m²]."""
    I2: float
    """Inertia of link 2 about its centre of mass [kg·m²]."""
    g: float
    """Gravity in the plane of motion, g·cos β (:func:`plane_gravity`) [m/s²]."""


def plane_gravity(g: float, tilt: float) -> float:
    """g_eff = g·cos β: the part of gravity in a plane of motion tilted β from vertical.

    Design section 2a (G(q) of eq. 4 uses it where section 3 has g); β = 0 gives g exactly
    (cos 0 = 1), β = π/2 gives 0.

    Args:
        g: Gravity [m/s²].
        tilt: The plane's tilt β from vertical [rad], in [0, π/2].
    """
    return 0.0 if tilt == math.pi / 2 else float(g) * math.cos(float(tilt))


def robot_array(p: RobotParams) -> Robot:
    """The robot's parameters ``p`` (the config's ``robot`` group) as a :class:`Robot` record
    (float64 fields).

    Design sections 2 and 2a; lengths [m], masses [kg], inertias [kg·m²], g [m/s²] the gravity
    in the plane of motion (:func:`plane_gravity` of ``robot.g`` and ``robot.gravity_tilt``).
    """
    values = {f: float(getattr(p, f)) for f in Robot._fields}
    values["g"] = plane_gravity(p.g, p.gravity_tilt)
    return Robot(**values)


def file_angles(q: ArrayLike, signs: Sequence[float], offsets: Sequence[float]) -> np.ndarray:
    """The robot file's joint angles q_file = s·(q − φ) of the model's ``(..., 2)`` angles q.

    Design section 2a: q = s·q_file + φ per joint, s = ``robot.joint_signs`` (±1, so it is its
    own inverse) and φ = ``robot.joint_offsets``; the paper's arm has s = 1, φ = 0.

    Args:
        q: The model's joint angles (from the horizontal; joint 2 from link 1), ``(..., 2)``
            [rad].
        signs: s per joint (±1).
        offsets: φ per joint [rad].
    """
    s = np.asarray(signs, dtype=float)
    out: np.ndarray = s * (np.asarray(q, dtype=float) - np.asarray(offsets, dtype=float))
    return out


@njit()
def mass(q2: float, p: Robot) -> tuple[float, float, float]:
    """(m11, m12, m22) of M(q) (paper section 3) for the robot ``p``.

    Eq. 4, design section 2; ``q2`` [rad].
    """
    return mass_of_cos(math.cos(q2), p)


@njit()
def mass_of_cos(c2: float, p: Robot) -> tuple[float, float, float]:
    """:func:`mass` from ``c2`` = cos q2 (when the caller has it already), for the robot ``p``.

    Eq. 4, design section 2.
    """
    m11 = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2 + 2 * p.l1 * p.lc2 * c2)
    m11 += p.I1 + p.I2
    m12 = p.m2 * (p.lc2**2 + p.l1 * p.lc2 * c2) + p.I2
    m22 = p.m2 * p.lc2**2 + p.I2
    return m11, m12, m22


@njit()
def coriolis(q2: float, qd1: float, qd2: float, p: Robot) -> tuple[float, float, float]:
    """(c11, c12, c21) of C(q, q̇) for the robot ``p``; c22 = 0 (paper section 3).

    Eq. 4, design section 2; ``q2`` [rad], ``qd1``, ``qd2`` = q̇ [rad/s].
    """
    return coriolis_of_sin(math.sin(q2), qd1, qd2, p)


@njit()
def coriolis_of_sin(s2: float, qd1: float, qd2: float, p: Robot) -> tuple[float, float, float]:
    """:func:`coriolis` from ``s2`` = sin q2 (when the caller has it already), for the robot ``p``.

    Eq. 4, design section 2; ``qd1``, ``qd2`` = q̇ [rad/s].
    """
    h = p.m2 * p.l1 * p.lc2 * s2
    return -h * qd2, -h * (qd1 + qd2), h * qd1


@njit()
def gravity(q1: float, q2: float, p: Robot) -> tuple[float, float]:
    """G(q) (paper section 3) of the robot ``p``, gravity acting in the plane of motion.

    Eq. 4, design section 2; ``q1``, ``q2`` [rad]; G in N·m.
    """
    return gravity_of_cos(math.cos(q1), math.cos(q1 + q2), p)


@njit()
def gravity_of_cos(c1: float, c12: float, p: Robot) -> tuple[float, float]:
    """:func:`gravity` from ``c1`` = cos q1 and ``c12`` = cos(q1 + q2) (when the caller has them
    already), for the robot ``p``.

    Eq. 4, design section 2; G in N·m.
    """
    g12 = p.m2 * p.lc2 * p.g * c12
    return (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * c1 + g12, g12


def mass_matrix(q: np.ndarray, p: Robot) -> np.ndarray:
    """M(q) of the robot ``p`` as a 2×2 array.

    Eq. 4, design section 2; ``q`` [rad].
    """
    m11, m12, m22 = mass(float(q[1]), p)
    return np.array([[m11, m12], [m12, m22]])


def coriolis_matrix(q: np.ndarray, qd: np.ndarray, p: Robot) -> np.ndarray:
    """C(q, q̇) of the robot ``p`` as a 2×2 array.

    Eq. 4, design section 2; ``q`` [rad], ``qd`` = q̇ [rad/s].
    """
    c11, c12, c21 = coriolis(float(q[1]), float(qd[0]), float(qd[1]), p)
    return np.array([[c11, c12], [c21, 0.0]])


def gravity_vector(q: np.ndarray, p: Robot) -> np.ndarray:
    """G(q) of the robot ``p`` as a 2-vector.

    Eq. 4, design section 2; ``q`` [rad]; G in N·m.
    """
    return np.array(gravity(float(q[0]), float(q[1]), p))


def forward_kinematics(q: np.ndarray, p: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and hand positions in the plane of motion, ``(..., 2)`` arrays [horizontal, up].

    ``q`` may be ``(2,)`` or ``(n, 2)`` (or any ``(..., 2)``); ``p`` is the robot. Each sample
    is :func:`elbow_hand_of_trig`.

    The links of design section 2; ``q`` [rad]; positions in m.
    """
    q = np.asarray(q, dtype=float)
    rows = _kinematics_rows(_flat(q), np.zeros((0, 2)), p)
    return rows[0].reshape(q.shape), rows[1].reshape(q.shape)


def hand_velocity(q: np.ndarray, qdot: np.ndarray, p: Robot) -> np.ndarray:
    """The hand's velocity J(q) q̇ in the plane, ``(..., 2)`` for ``(..., 2)`` q and q̇.

    Each sample is :func:`hand_velocity_of_trig`; ``p`` is the robot.

    The links of design section 2; ``q`` [rad], ``qdot`` [rad/s]; in m/s.
    """
    return hand_motion(q, qdot, p)[1]


def hand_motion(q: np.ndarray, qdot: np.ndarray, p: Robot) -> tuple[np.ndarray, np.ndarray]:
    """(hand position, hand velocity) of ``(..., 2)`` q and q̇: :func:`forward_kinematics`'s
    hand and :func:`hand_velocity`, the same values, from one evaluation of the links' sines
    and cosines; ``p`` is the robot.

    The links of design section 2; ``q`` [rad], ``qdot`` [rad/s]; in m and m/s.
    """
    q = np.asarray(q, dtype=float)
    qdot = np.broadcast_to(np.asarray(qdot, dtype=float), q.shape)
    rows = _kinematics_rows(_flat(q), _flat(qdot), p)
    return rows[1].reshape(q.shape), rows[2].reshape(q.shape)


def _flat(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a.reshape(-1, 2), dtype=np.float64)


@njit(inline="always")
def link_trig(q1: float, q2: float) -> tuple[float, float, float, float]:
    """cos q1, sin q1, cos(q1 + q2), sin(q1 + q2): the directions of the two links.

    The C library's sine and cosine (the compiled code pairs them into one sincos call); on this
    project's platforms the values are those of ``np.cos``/``np.sin`` to the bit.

    The links of design section 2; ``q1``, ``q2`` [rad].
    """
    q12 = q1 + q2
    return math.cos(q1), math.sin(q1), math.cos(q12), math.sin(q12)


@njit(inline="always")
def shifted_sincos(s: float, c: float, q: float, delta: float) -> tuple[float, float]:
    """(sin(q + δ), cos(q + δ)) for ``delta`` = δ, given ``s`` = sin q and ``c`` = cos q.

    For |δ| ≤ :data:`SHIFT_MAX`: :func:`rotated_sincos` by :func:`step_sincos` of δ; otherwise the
    C library's sin and cos of q + δ.

    The links of design section 2 at a nearby angle (the RK4 stages of eq. 4, the hand's path);
    ``q``, ``delta`` [rad].
    """
    d = delta
    if abs(d) > SHIFT_MAX:
        x = q + d
        return math.sin(x), math.cos(x)
    sd, omc = step_sincos(d)
    return rotated_sincos(s, c, sd, omc)


@njit(inline="always")
def near_sincos(s: float, c: float, delta: float) -> tuple[float, float]:
    """:func:`shifted_sincos` without the C library: the same values for |δ| ≤
    :data:`SHIFT_MAX`, NaN beyond (a caller that takes NaN for a diverged run repeats that run
    with :func:`shifted_sincos`). Free of calls, so a loop over many runs side by side
    compiles to vector instructions (:mod:`~rehab_dashboard.core.lanes`).

    The links of design section 2 at a nearby angle (the RK4 stages of eq. 4); ``delta`` [rad];
    ``s``, ``c`` = sin q, cos q.
    """
    sd, omc = step_sincos(delta)
    a, b = rotated_sincos(s, c, sd, omc)
    if abs(delta) > SHIFT_MAX:
        return math.nan, math.nan
    return a, b


@njit(inline="always")
def step_sincos(delta: float) -> tuple[float, float]:
    """(sin δ, 1 − cos δ) of a small step ``delta`` = δ (|δ| ≤ :data:`SHIFT_MAX`, where these
    truncations are within an ulp or so): sin δ to δ⁷/7! and 1 − cos δ to δ⁸/8!, nested.

    The step of :func:`shifted_sincos` (the links of design section 2 at a nearby angle), apart
    so that a loop over many steps can take them all before its recurrence; ``delta`` [rad].
    """
    d = delta
    d2 = d * d
    sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))))
    omc = d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)
                                                * (1.0 - d2 * (1.0 / 56.0))))  # fmt: skip
    return sd, omc


@njit(inline="always")
def rotated_sincos(s: float, c: float, sd: float, omc: float) -> tuple[float, float]:
    """(sin(q + δ), cos(q + δ)) = (s + (c sin δ − s (1 − cos δ)), c − (s sin δ + c (1 − cos δ)))
    from ``s`` = sin q, ``c`` = cos q and :func:`step_sincos`' ``sd`` = sin δ and ``omc`` =
    1 − cos δ: the angle-sum identities, the small corrections added last.

    The links of design section 2 at a nearby angle, as :func:`shifted_sincos` takes them.
    """
    return s + (c * sd - s * omc), c - (s * sd + c * omc)


@njit(inline="always")
def elbow_hand_of_trig(
    c1: float, s1: float, c12: float, s12: float, p: Robot
) -> tuple[float, float, float, float]:
    """(elbow x, elbow y, hand x, hand y): the elbow l1 [cos q1, sin q1] and the hand, the elbow
    plus l2 [cos(q1+q2), sin(q1+q2)], from :func:`link_trig`'s ``c1``, ``s1`` (cos, sin q1) and
    ``c12``, ``s12`` (cos, sin (q1 + q2)), for the robot ``p``.

    The forward kinematics of design section 2; positions in m.
    """
    ex, ey = p.l1 * c1, p.l1 * s1
    return ex, ey, ex + p.l2 * c12, ey + p.l2 * s12


@njit(inline="always")
def hand_velocity_of_trig(
    c1: float, s1: float, c12: float, s12: float, qd1: float, qd2: float, p: Robot
) -> tuple[float, float]:
    """The hand's velocity J(q) q̇ of the robot ``p``, from :func:`link_trig`'s ``c1``, ``s1``
    (cos, sin q1), ``c12``, ``s12`` (cos, sin (q1 + q2)) and q̇.

    The links of design section 2; ``qd1``, ``qd2`` = q̇ [rad/s]; in m/s.
    """
    w12 = qd1 + qd2
    return -p.l1 * s1 * qd1 - p.l2 * s12 * w12, p.l1 * c1 * qd1 + p.l2 * c12 * w12


@njit(nogil=True)
def _kinematics_rows(q: np.ndarray, qdot: np.ndarray, p: Robot) -> np.ndarray:
    """Elbow, hand and (when ``qdot`` has the rows of ``q``) hand velocity of ``(m, 2)`` q, as
    a ``(3, m, 2)`` array, in one compiled pass."""
    m = q.shape[0]
    out = np.zeros((3, m, 2))
    speed = qdot.shape[0] == m
    for i in range(m):
        c1, s1, c12, s12 = link_trig(q[i, 0], q[i, 1])
        out[0, i, 0], out[0, i, 1], out[1, i, 0], out[1, i, 1] = elbow_hand_of_trig(
            c1, s1, c12, s12, p
        )
        if speed:
            out[2, i, 0], out[2, i, 1] = hand_velocity_of_trig(
                c1, s1, c12, s12, qdot[i, 0], qdot[i, 1], p
            )
    return out
