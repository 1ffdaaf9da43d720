"""SPARC, LDLJ and the path length ratio against signals whose values are known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rehab_dashboard import Config, run_session
from rehab_dashboard.core.dynamics import forward_kinematics, hand_velocity, robot_array
from rehab_dashboard.core.smoothness import (
    LDLJ_EDGE,
    hand_smoothness,
    hand_smoothness_rows,
    ldlj,
    ldlj_rows,
    path_length,
    path_length_rows,
    sparc,
    sparc_rows,
)
from rehab_dashboard.library.scenarios import scenario_config

# Minimum-jerk reach: Balasubramanian et al. 2015 (J. NeuroEng. Rehabil. 12:112) give
# LDLJ = −ln(720 · 64/225) = −5.32 and a SPARC of about −1.4 for a single submovement.
LDLJ_MINIMUM_JERK = -math.log(720 * 64 / 225)
SPARC_MINIMUM_JERK = -1.41


def _reach(t: np.ndarray, start: float, duration: float, amplitude: float) -> np.ndarray:
    """Speed of a minimum-jerk reach of ``amplitude`` m over ``duration`` s from ``start``."""
    tau = np.clip((t - start) / duration, 0.0, 1.0)
    return amplitude / duration * 30 * tau**2 * (1 - tau) ** 2


@pytest.mark.parametrize(("fs", "duration", "amplitude"), [(1000, 1.0, 0.3), (200, 2.0, 1.5)])
def test_minimum_jerk_reach_scores_the_published_values(
    fs: float, duration: float, amplitude: float
) -> None:
    t = np.arange(0, duration + 0.5 / fs, 1 / fs)
    v = _reach(t, 0.0, duration, amplitude)
    assert sparc(v, fs) == pytest.approx(SPARC_MINIMUM_JERK, abs=0.01)
    # LDLJ leaves out LDLJ_EDGE at each end: the reach with that much rest before and after it
    rest = np.arange(0, duration + 2 * LDLJ_EDGE + 0.5 / fs, 1 / fs)
    padded = _reach(rest, LDLJ_EDGE, duration, amplitude)
    assert ldlj(padded, 1 / fs, cutoff=math.inf) == pytest.approx(LDLJ_MINIMUM_JERK, abs=0.03)
    # the 10 Hz low-pass smooths the jerk's steps at the reach's start and end: a little higher
    assert LDLJ_MINIMUM_JERK < ldlj(padded, 1 / fs) < LDLJ_MINIMUM_JERK + 0.1


def test_two_overlapping_reaches_are_less_smooth() -> None:
    fs = 1000
    t1 = np.arange(0, 1.0 + 0.5 / fs, 1 / fs)
    one = _reach(t1, 0.0, 1.0, 0.3)
    t = np.arange(0, 1.8 + 0.5 / fs, 1 / fs)
    two = _reach(t, 0.0, 1.0, 0.3) + _reach(t, 0.8, 1.0, 0.3)
    assert sparc(two, fs) < sparc(one, fs) - 0.3
    assert ldlj(two, 1 / fs) < ldlj(one, 1 / fs) - 1.0


def test_undefined_inputs_give_nan() -> None:
    assert math.isnan(sparc(np.zeros(100), 100))
    assert math.isnan(sparc(np.array([1.0, math.nan, 2.0]), 100))
    assert math.isnan(ldlj(np.zeros((50, 2)), 0.01))
    assert path_length(np.zeros((1, 2))) == 0.0


def test_hand_velocity_is_the_derivative_of_the_hand_position() -> None:
    p = robot_array(Config().robot)
    t = np.linspace(0, 1, 2001)
    q = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)], axis=1)
    qdot = 2 * np.pi * np.stack([np.cos(2 * np.pi * t), -np.sin(2 * np.pi * t)], axis=1)
    _, hand = forward_kinematics(q, p)
    numeric = np.gradient(hand, t, axis=0)
    assert np.max(np.abs(hand_velocity(q, qdot, p) - numeric)[5:-5]) < 1e-3


def test_path_length_ratio_sees_a_shortened_range_of_motion() -> None:
    p = robot_array(Config().robot)
    t = np.arange(1000) * 0.001
    qd = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)], axis=1)
    qd_dot = np.gradient(qd, t, axis=0)
    full = hand_smoothness(t, qd, qd_dot, qd, p)
    assert full.path_length_ratio == pytest.approx(1.0)
    centre = qd.mean(axis=0)
    half = centre + 0.5 * (qd - centre)
    short = hand_smoothness(t, half, 0.5 * qd_dot, qd, p)
    assert 0.3 < short.path_length_ratio < 0.7


def test_sessions_report_the_measures_per_iteration() -> None:
    cfg = scenario_config("paper-variable-force").with_overrides({"session.iterations": 3})
    result = run_session(cfg, ("ilic",))
    d = result.to_dict()["runs"]["ilic"]["iterations"]
    for row in d:
        assert -10 < row["sparc"] < 0
        assert row["ldlj"] < 0
        assert row["path_length_ratio"] == pytest.approx(1.0, abs=0.02)
    # a patient reaching 60 % of the range makes a shorter hand path
    weak = run_session(cfg.with_overrides({"limb.rom": 0.4, "controller.kp": 0.0}), ("ilic",))
    assert weak.ilic.metric("path_length_ratio")[-1] < result.ilic.metric("path_length_ratio")[-1]


def test_a_stack_of_iterations_scores_each_row_as_alone_to_the_bit() -> None:
    """The session measures all iterations of a run at once: each row's values are those of the
    one-trace functions, whatever the other rows hold (a still or non-finite row scores NaN)."""
    p = robot_array(Config().robot)
    rng = np.random.default_rng(5)
    t = np.arange(700) * 0.002
    base = np.stack([np.sin(2 * np.pi * t), np.cos(3 * t)], axis=1)
    q = base + 0.05 * rng.normal(size=(5, 700, 2)).cumsum(axis=1) / 30
    qdot = np.gradient(q, t, axis=1)
    qdot[3] = 0.0  # a row without motion
    q[4, 10, 0] = math.nan  # a row with a non-finite sample
    rows = hand_smoothness_rows(t, q, qdot, base, p)
    for i, got in enumerate(rows):
        alone = hand_smoothness(t, q[i], qdot[i], base, p)
        for name in ("sparc", "ldlj", "path_length_ratio"):
            a, b = getattr(got, name), getattr(alone, name)
            assert a == b or (math.isnan(a) and math.isnan(b)), (i, name, a, b)
    assert math.isnan(rows[3].sparc) and math.isnan(rows[3].ldlj)
    assert math.isnan(rows[4].sparc) and not math.isnan(rows[0].sparc)
    speeds = np.sqrt((qdot[:3] ** 2).sum(axis=2))
    assert sparc_rows(speeds, 500.0).tolist() == [sparc(s, 500.0) for s in speeds]
    assert ldlj_rows(qdot[:3], 0.002).tolist() == [ldlj(v, 0.002) for v in qdot[:3]]
    assert path_length_rows(q[:3]).tolist() == [path_length(x) for x in q[:3]]


def test_sparc_is_nan_when_no_spectral_amplitude_reaches_the_threshold() -> None:
    """A spectrum whose peak lies above the cut-off and stays below 5 % under it is undefined."""
    t = np.arange(1000) * 0.001
    assert math.isnan(sparc(np.sin(2 * np.pi * 200 * t), 1000.0))
