"""Properties of the robot model (paper eq. 4, section 3; design section 2)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rehab_dashboard.core.config import RobotParams
from rehab_dashboard.core.dynamics import (
    Robot,
    coriolis_matrix,
    forward_kinematics,
    gravity_vector,
    hand_velocity,
    mass_matrix,
    robot_array,
)
from rehab_dashboard.core.limb import Limb
from rehab_dashboard.core.plant import RK4, SEMI_IMPLICIT_EULER, TimeTable
from rehab_dashboard.core.plant import step as _step

angles = st.floats(-math.pi, math.pi, allow_nan=False)
speeds = st.floats(-20.0, 20.0, allow_nan=False)


def mass_matrix_dot(q: np.ndarray, qd: np.ndarray, p: Robot) -> np.ndarray:
    """Ṁ(q, q̇) as a 2×2 array (only m11 and m12 depend on q2)."""
    h = p.m2 * p.l1 * p.lc2 * math.sin(float(q[1])) * float(qd[1])
    return np.array([[-2 * h, -h], [-h, 0.0]])


def mechanical_energy(q: np.ndarray, qd: np.ndarray, p: Robot) -> float:
    """½ q̇ᵀ M q̇ + V(q), with V = (m1 lc1 + m2 l1) g sin q1 + m2 lc2 g sin(q1 + q2), ∇V = G."""
    kinetic = 0.5 * float(qd @ mass_matrix(q, p) @ qd)
    q1, q2 = float(q[0]), float(q[1])
    v = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * math.sin(q1)
    v += p.m2 * p.lc2 * p.g * math.sin(q1 + q2)
    return kinetic + v


def jacobian(q: np.ndarray, p: Robot) -> np.ndarray:
    """The hand's Jacobian ∂x/∂q, 2×2."""
    q1, q12 = float(q[0]), float(q[0] + q[1])
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q12), math.cos(q12)
    return np.array(
        [
            [-p.l1 * s1 - p.l2 * s12, -p.l2 * s12],
            [p.l1 * c1 + p.l2 * c12, p.l2 * c12],
        ]
    )


robots = st.builds(
    RobotParams,
    m1=st.floats(0.1, 10.0),
    m2=st.floats(0.1, 10.0),
    l1=st.floats(0.1, 2.0),
    l2=st.floats(0.1, 2.0),
    lc1=st.floats(0.0, 1.0, allow_subnormal=False),  # the config refuses subnormals
    lc2=st.floats(0.01, 1.0),
    I1=st.floats(0.001, 1.0),
    I2=st.floats(0.001, 1.0),
)


@settings(deadline=None)
@given(robots, angles, angles)
def test_mass_matrix_is_symmetric_positive_definite(robot, q1, q2):
    m = mass_matrix(np.array([q1, q2]), robot_array(robot))
    assert np.allclose(m, m.T)
    assert np.all(np.linalg.eigvalsh(m) > 0), m


@settings(deadline=None)
@given(robots, angles, angles, speeds, speeds, st.floats(-5, 5), st.floats(-5, 5))
def test_mdot_minus_2c_is_skew_symmetric(robot, q1, q2, v1, v2, y1, y2):
    p = robot_array(robot)
    q, qd = np.array([q1, q2]), np.array([v1, v2])
    n = mass_matrix_dot(q, qd, p) - 2.0 * coriolis_matrix(q, qd, p)
    assert np.allclose(n, -n.T, atol=1e-9)
    y = np.array([y1, y2])
    assert abs(y @ n @ y) < 1e-8 * (1.0 + float(y @ y) * (1.0 + float(qd @ qd)))


@settings(deadline=None)
@given(angles, angles, speeds, speeds)
def test_mass_matrix_dot_matches_finite_difference(q1, q2, v1, v2):
    p = robot_array(RobotParams())
    q, qd = np.array([q1, q2]), np.array([v1, v2])
    h = 1e-6
    fd = (mass_matrix(q + h * qd, p) - mass_matrix(q - h * qd, p)) / (2 * h)
    assert np.allclose(mass_matrix_dot(q, qd, p), fd, atol=1e-6 * (1 + abs(v2)))


@settings(deadline=None)
@given(angles, angles, speeds, speeds)
def test_coriolis_term_matches_christoffel_symbols(q1, q2, v1, v2):
    """C(q, q̇) q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, the Lagrangian form, by finite differences."""
    p = robot_array(RobotParams())
    q, qd = np.array([q1, q2]), np.array([v1, v2])
    h = 1e-6
    grad = np.zeros(2)
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        grad[i] = (qd @ mass_matrix(q + e, p) @ qd - qd @ mass_matrix(q - e, p) @ qd) / (2 * h)
    expected = mass_matrix_dot(q, qd, p) @ qd - 0.5 * grad
    assert np.allclose(coriolis_matrix(q, qd, p) @ qd, expected, atol=1e-5 * (1 + qd @ qd))


@settings(deadline=None)
@given(angles, angles)
def test_gravity_is_the_gradient_of_the_potential(q1, q2):
    p = robot_array(RobotParams())
    q = np.array([q1, q2])
    h = 1e-6
    grad = [
        (mechanical_energy(q + e, np.zeros(2), p) - mechanical_energy(q - e, np.zeros(2), p))
        / (2 * h)
        for e in (np.array([h, 0.0]), np.array([0.0, h]))
    ]
    assert np.allclose(gravity_vector(q, p), grad, atol=1e-6)


@settings(deadline=None)
@given(angles, angles)
def test_jacobian_matches_forward_kinematics(q1, q2):
    p = robot_array(RobotParams())
    q = np.array([q1, q2])
    h = 1e-6
    cols = []
    for e in (np.array([h, 0.0]), np.array([0.0, h])):
        cols.append((forward_kinematics(q + e, p)[1] - forward_kinematics(q - e, p)[1]) / (2 * h))
    jac = np.stack(cols, axis=1)
    assert np.allclose(jacobian(q, p), jac, atol=1e-6)
    # the hand velocity the smoothness measures use is J(q) q̇
    qdot = np.array([0.7, -1.3])
    assert np.allclose(hand_velocity(q, qdot, p), jac @ qdot, atol=1e-6)


def _free_motion(x0: np.ndarray, seconds: float, dt: float, integrator: int) -> list[float]:
    """Integrate the plant with τ = τ_d = F = 0 and return the energy at every step."""
    p = robot_array(RobotParams())
    limb = Limb(*(False if f == "spasm" else 0.0 for f in Limb._fields))  # the limb applies nothing
    z2, z1 = np.zeros((3, 2)), np.zeros(3)
    table = TimeTable(qd=z2, qd_dot=z2, qd_ddot=z2, p=z1, p_dot=z1, spasm=z1, wave=z2)
    s = tuple(float(v) for v in x0)
    energies = []
    for _ in range(round(seconds / dt)):
        s = _step(table, 0, *s, 0.0, 0.0, dt, p, limb, 0.0, integrator)
        energies.append(mechanical_energy(np.array([s[0], s[2]]), np.array([s[1], s[3]]), p))
    return energies


@settings(max_examples=10, deadline=None)
@given(angles, angles, st.floats(-3, 3), st.floats(-3, 3))
def test_energy_is_conserved_without_input_or_damping(q1, q2, v1, v2):
    """RK4 at 1 kHz over 2 s of free swinging keeps the energy within 1e-6 J (design §2)."""
    x0 = np.array([q1, v1, q2, v2])
    p = robot_array(RobotParams())
    e0 = mechanical_energy(np.array([q1, q2]), np.array([v1, v2]), p)
    drift = max(abs(e - e0) for e in _free_motion(x0, 2.0, 1e-3, RK4))
    assert drift < 1e-6, drift


def test_semi_implicit_euler_converges_to_rk4():
    """The first-order option approaches RK4's trajectory as the step shrinks."""
    x0 = np.array([0.3, 0.0, 1.0, 0.0])
    reference = _free_motion(x0, 1.0, 1e-4, RK4)[-1]
    coarse = abs(_free_motion(x0, 1.0, 1e-3, SEMI_IMPLICIT_EULER)[-1] - reference)
    fine = abs(_free_motion(x0, 1.0, 1e-4, SEMI_IMPLICIT_EULER)[-1] - reference)
    assert fine < coarse / 5, (coarse, fine)


def test_the_rk4_stages_sines_and_cosines_are_the_c_librarys_to_a_few_ulps() -> None:
    """dynamics.shifted_sincos: sin and cos at q + δ from those at q, for steps up to SHIFT_MAX
    from series, beyond it from the C library; within 4e-16 of math.sin/math.cos(q + δ)."""
    from rehab_dashboard.core.dynamics import SHIFT_MAX, shifted_sincos

    rng = np.random.default_rng(4)
    worst = 0.0
    for q in rng.uniform(-7.0, 7.0, 300):
        for d in (*rng.uniform(-SHIFT_MAX, SHIFT_MAX, 20), SHIFT_MAX, -SHIFT_MAX, 0.0, 0.5, -3.0):
            s, c = shifted_sincos(math.sin(q), math.cos(q), q, d)
            worst = max(worst, abs(s - math.sin(q + d)), abs(c - math.cos(q + d)))
    assert worst < 1e-15
