"""The kernel's inlined arm model is the one of :mod:`rehab_dashboard.core.dynamics`.

For speed the kernel computes q̈ from the sines and cosines of the joint angles, inlined
(``plant.acceleration``, from the ``*_of_cos``/``*_of_sin`` terms of ``dynamics``); this pins
it, on random states and random arms, to q̈ = M⁻¹ (u − C q̇ − G) computed from the matrices of
``dynamics`` (eq. 4). A one-token change in either fails here.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rehab_dashboard.core import plant
from rehab_dashboard.core.config import RobotParams
from rehab_dashboard.core.dynamics import (
    coriolis_matrix,
    gravity_vector,
    mass_matrix,
    robot_array,
)

angle = st.floats(-2 * math.pi, 2 * math.pi)
speed = st.floats(-20.0, 20.0)
torque = st.floats(-200.0, 200.0)
positive = st.floats(0.1, 3.0)


@settings(max_examples=300, deadline=None)
@given(
    q=st.tuples(angle, angle),
    qd=st.tuples(speed, speed),
    u=st.tuples(torque, torque),
    scale=st.tuples(positive, positive, positive, positive),
)
def test_the_kernels_acceleration_is_eq_4_from_dynamics(q, qd, u, scale) -> None:  # type: ignore[no-untyped-def]
    m1, m2, l1, l2 = scale
    params = RobotParams(m1=m1, m2=m2, l1=l1, l2=l2, lc1=0.4 * l1, lc2=0.4 * l2)
    robot = robot_array(params)
    q_, qd_, u_ = np.array(q), np.array(qd), np.array(u)
    expected = np.linalg.solve(
        mass_matrix(q_, robot),
        u_ - coriolis_matrix(q_, qd_, robot) @ qd_ - gravity_vector(q_, robot),
    )
    s1, c1, s2, c2 = math.sin(q[0]), math.cos(q[0]), math.sin(q[1]), math.cos(q[1])
    got = plant.acceleration(qd[0], qd[1], s1, c1, s2, c2, u[0], u[1], robot)
    scale_ = 1.0 + np.abs(expected).max()
    assert np.allclose(got, expected, rtol=1e-10, atol=1e-10 * scale_), (got, expected)
