"""Tests written for the mutants of ``tools/mutation.py`` that the rest of the suite let live.

Each test names the fault it catches; each checks a behaviour from the design or the paper, not
the mutated line's text.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.dynamics import robot_array
from rehab_dashboard.core.smoothness import hand_smoothness, path_length, sparc


def _wavering_reach() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(1000) * 1e-3
    w = 2 * math.pi * 30
    q = np.stack([0.5 * t + 0.02 * np.sin(w * t), np.ones_like(t)], axis=1)
    qdot = np.stack([0.5 + 0.02 * w * np.cos(w * t), np.zeros_like(t)], axis=1)
    return t, q, qdot


def test_hand_sparc_is_taken_at_the_control_rate() -> None:
    """smoothness.hand_smoothness: SPARC of the hand speed sampled at 1/Δt = 1 kHz (not Δt).

    The speed wavers at 30 Hz, above SPARC's 10 Hz cut-off, so the sampling rate matters.
    """
    r = Config().robot
    t, q, qdot = _wavering_reach()
    a, b = q[:, 0], q[:, 0] + q[:, 1]
    vx = -r.l1 * np.sin(a) * qdot[:, 0] - r.l2 * np.sin(b) * (qdot[:, 0] + qdot[:, 1])
    vy = r.l1 * np.cos(a) * qdot[:, 0] + r.l2 * np.cos(b) * (qdot[:, 0] + qdot[:, 1])
    speed = np.hypot(vx, vy)
    got = hand_smoothness(t, q, qdot, q, robot_array(r)).sparc
    assert got == pytest.approx(sparc(speed, 1000.0), rel=1e-9)
    assert not math.isclose(sparc(speed, 1000.0), sparc(speed, 1e-3), rel_tol=1e-3)


def test_hand_smoothness_does_not_depend_on_when_the_clock_started() -> None:
    """smoothness.hand_smoothness: the time step is t₁ − t₀, so a recording that starts at
    t = 5 s (not 0) scores the same."""
    t, q, qdot = _wavering_reach()
    robot = robot_array(Config().robot)
    at_zero = hand_smoothness(t, q, qdot, q, robot)
    later = hand_smoothness(t + 5.0, q, qdot, q, robot)
    assert later.sparc == pytest.approx(at_zero.sparc, rel=1e-9)
    assert later.ldlj == pytest.approx(at_zero.ldlj, rel=1e-9)


def test_every_config_group_is_frozen() -> None:
    """config: a Config and each of its groups are immutable; changes go through
    ``with_overrides``, which returns a new config (the dashboard and sessions share them)."""
    cfg = Config()
    for f in dataclasses.fields(cfg):
        group = getattr(cfg, f.name)
        if not dataclasses.is_dataclass(group):
            continue
        first = dataclasses.fields(group)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(group, first, getattr(group, first))
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.scenario = "other"  # type: ignore[misc]


def test_the_default_exercise_starts_where_the_design_says() -> None:
    """config: the default exercise is the sinusoidal one, S(0) = [0, 2π, 1, 0] (design
    section 3; the scenarios set their own, so only the defaults show it)."""
    ex = Config().exercise
    assert ex.target == "sinusoidal"
    assert ex.initial_state == pytest.approx((0.0, 2 * math.pi, 1.0, 0.0), abs=1e-15)


def test_path_length_sums_the_length_of_each_step() -> None:
    """smoothness.path_length: Σ‖x_{n+1} − x_n‖, each step's Euclidean length (not a norm taken
    over time per coordinate): the unit square's perimeter is 4."""
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    assert path_length(square) == pytest.approx(4.0, rel=1e-12)
    assert path_length(square[:1]) == 0.0


def test_a_spasm_gain_below_one_is_a_relaxation_and_allowed() -> None:
    """limb.spasm_gain is a stiffness multiplier from 0 up (design section 4): below 1 the limb
    goes slack during the window, which a therapist may want to simulate."""
    cfg = Config().with_overrides({"limb.spasm_gain": 0.5})
    assert cfg.limb.spasm_gain == 0.5


def test_a_force_that_follows_a_constant_target_exactly_settles_at_once_without_overshoot() -> None:
    """metrics.settling: F = F_kd from the first sample is inside the band throughout: settled at
    the first sample's time and 0 % overshoot (not the first sample after it, not 1 %)."""
    from rehab_dashboard.core.metrics import settling

    t = np.arange(1000) * 1e-3
    fkd = np.full((1000, 2), 3.0)
    assert settling(t, fkd.copy(), fkd) == (0.0, 0.0)
    assert settling(t + 2.0, fkd.copy(), fkd) == (2.0, 0.0)


def test_a_controller_without_fuzzy_adaptation_reports_no_adaptation() -> None:
    """simulation: traditional impedance control (and ILIC with the fuzzy adapter off) has no
    adapter, so ε, x_T, x_F and Δε are 0 at every iteration and the target stays nominal."""
    from rehab_dashboard.core.simulation import run_session

    cfg = Config().with_overrides({"session.iterations": 2, "session.dt": 0.01})
    for cfg_, name in (
        (cfg, "impedance"),
        (cfg.with_overrides({"fuzzy.enabled": False}), "ilic"),
    ):
        run = run_session(cfg_, [name]).runs[name]
        for m in run.metrics:
            assert (m.epsilon, m.x_t, m.x_f, m.delta_epsilon) == (0.0, 0.0, 0.0, 0.0), name
            assert m.target_amplitude == cfg_.exercise.amplitude


def test_every_result_record_is_frozen() -> None:
    """results: a session's records (result, run, iteration, trace, measures) cannot be changed
    after the fact; the dashboard, the library and the reports share them between threads."""
    import rehab_dashboard.core.results as results
    import rehab_dashboard.core.simulation as simulation

    classes = {
        obj
        for module in (results, simulation)
        for obj in vars(module).values()
        if isinstance(obj, type)
        and dataclasses.is_dataclass(obj)
        and obj.__module__ in (results.__name__, simulation.__name__)
    }
    assert {"Iteration", "Trace", "IterationMetrics"} <= {c.__name__ for c in classes}
    for cls in classes:
        assert cls.__dataclass_params__.frozen, cls.__name__  # type: ignore[attr-defined]


def test_the_rule_codes_handed_out_cannot_be_changed_by_the_caller() -> None:
    """recovery.rule_codes is cached per table: a caller writing into the array it got would
    change every later evaluation of that table, so the array is read-only."""
    from rehab_dashboard.core.config import DEFAULT_RULES
    from rehab_dashboard.core.recovery.terms import rule_codes

    codes = rule_codes(tuple(DEFAULT_RULES))
    with pytest.raises(ValueError, match="read-only"):
        codes[0] = 4
    assert rule_codes(tuple(DEFAULT_RULES)) is codes


def test_a_membership_width_at_the_floor_is_allowed() -> None:
    """config: a fuzzy term's σ may be as small as the floor, 1e-6 (the allowed range's lower end
    is included), and no smaller."""
    from rehab_dashboard.core.config import ConfigError

    sigmas = list(Config().fuzzy.ttr_sigmas)
    Config().with_overrides({"fuzzy.ttr_sigmas": [1e-6, *sigmas[1:]]})
    with pytest.raises(ConfigError, match=r"fuzzy\.ttr_sigmas\[0\]"):
        Config().with_overrides({"fuzzy.ttr_sigmas": [0.9e-6, *sigmas[1:]]})


def test_a_torque_exactly_at_the_limit_is_not_saturated() -> None:
    """controllers.saturate: τ = ±limit is within the actuator's range (clipped to itself, not
    flagged); only beyond it is τ clipped and the sample counted as saturated."""
    from rehab_dashboard.core.controllers import saturate

    assert saturate(60.0, 60.0) == (60.0, False)
    assert saturate(-60.0, 60.0) == (-60.0, False)
    assert saturate(-60.5, 60.0) == (-60.0, True)
    assert saturate(60.5, 60.0) == (60.0, True)


def test_a_spike_before_the_force_enters_the_band_is_not_overshoot() -> None:
    """metrics._overshoot: the starting side is the first sample's. F starts 100 % below the
    target, jumps 50 % above it and then settles 3 % below: the jump is part of the rise (it
    comes before F first enters the band) and the overshoot is the 3 % back on the starting side
    once F has reached the target."""
    from rehab_dashboard.core.metrics import settling

    t = np.arange(6) * 1e-3
    d = np.array([-1.0, 0.5, -0.03, -0.03, -0.03, -0.03])
    fkd = np.ones((6, 2))
    settle, over = settling(t, fkd + d[:, None], fkd)
    assert settle == pytest.approx(2e-3)
    assert over == pytest.approx(3.0)


def test_hand_smoothness_of_a_clock_that_does_not_move_is_undefined() -> None:
    """smoothness.hand_smoothness: with Δt = 0 there is no speed to measure: all NaN."""
    t, q, qdot = _wavering_reach()
    robot = robot_array(Config().robot)
    hs = hand_smoothness(np.zeros_like(t), q, qdot, q, robot)
    assert math.isnan(hs.sparc) and math.isnan(hs.ldlj) and math.isnan(hs.path_length_ratio)


def test_tracking_ratio_without_desired_motion_is_undefined() -> None:
    """metrics.measure_trial: TTR is the path travelled over the desired path; with no desired
    motion (q_d constant, q̇_d = 0) it is NaN, not a division by zero."""
    from rehab_dashboard.core.metrics import measure_trial

    t = np.arange(100) * 1e-3
    q = np.stack([np.sin(t), np.cos(t)], axis=1)
    still = np.zeros((100, 2))
    m = measure_trial(t, q, np.cos(t)[:, None] * np.ones(2), still, still, still, still, still,
                      constant_target=False)  # fmt: skip
    assert math.isnan(m.ttr)


def test_a_peak_torque_exactly_at_the_safety_limit_does_not_exceed_it() -> None:
    """simulation: ``torque_limit_exceeded`` is |τ| > limit; a run whose peak |τ| equals the
    limit to the last bit has not exceeded it (the limit does not change the motion)."""
    from rehab_dashboard.core.simulation import run_session

    cfg = Config().with_overrides({"session.iterations": 1, "session.dt": 0.01})
    peak = run_session(cfg, ["impedance"]).runs["impedance"].metrics[0].peak_torque
    at = run_session(cfg.with_overrides({"session.torque_limit": peak}), ["impedance"])
    m = at.runs["impedance"].metrics[0]
    assert m.peak_torque == peak and not m.torque_limit_exceeded
    below = cfg.with_overrides({"session.torque_limit": math.nextafter(peak, 0.0)})
    assert run_session(below, ["impedance"]).runs["impedance"].metrics[0].torque_limit_exceeded


def test_smoothness_of_rows_too_short_to_measure_is_one_nan_per_row() -> None:
    """smoothness.hand_smoothness_rows: one result per row of q, also when the rows are too
    short to measure (fewer than 3 samples) or the desired path has no length."""
    from rehab_dashboard.core.smoothness import hand_smoothness_rows

    robot = robot_array(Config().robot)
    q = np.zeros((4, 2, 2))
    out = hand_smoothness_rows(np.array([0.0, 1e-3]), q, q, q[0], robot)
    assert len(out) == 4 and all(math.isnan(h.sparc) for h in out)
    t = np.arange(5) * 1e-3
    q5 = np.random.default_rng(1).normal(size=(3, 5, 2))
    still = hand_smoothness_rows(t, q5, q5, np.zeros((5, 2)), robot)  # q_d does not move
    assert len(still) == 3 and all(math.isnan(h.path_length_ratio) for h in still)


def test_a_long_refused_value_is_echoed_cut_to_about_80_characters() -> None:
    """config: a refusal echoes at most about 80 characters of what was typed (design section
    12), ending in "…" where it was cut, and still names the key and the range."""
    from rehab_dashboard.core.config import ConfigError

    with pytest.raises(ConfigError) as err:
        Config().with_overrides({"limb.stiffness": "x" * 500})
    message = str(err.value)
    assert message.startswith("limb.stiffness: 'xxx") and "…" in message
    assert message.endswith("allowed: [0, 10000]") and len(message) < 160


def test_a_steady_speed_has_a_spectral_arc_length() -> None:
    """smoothness.sparc: a hand moving at a steady 1 m/s is motion (a finite SPARC, below 0);
    only a hand that does not move at all has none (NaN)."""
    assert -10.0 < sparc(np.ones(100), 100.0) < 0.0
    assert -10.0 < sparc(np.full(100, 0.3), 100.0) < 0.0
    assert math.isnan(sparc(np.zeros(100), 100.0))


def test_a_force_on_the_edge_of_the_settling_band_is_inside_it() -> None:
    """metrics.settling: the band is |F − F_kd| ≤ 5 % of |F_kd|, its edge included. With a
    target of 20 N·m the edge is 1 N·m to the last bit, so F = 21 N·m at the end has settled."""
    from rehab_dashboard.core.metrics import SETTLING_BAND, settling

    assert SETTLING_BAND * 20.0 == 1.0
    t = np.arange(4) * 1e-3
    fkd = np.full((4, 2), 20.0)
    f = np.array([[0.0, 20.0], [25.0, 20.0], [21.0, 20.0], [21.0, 20.0]])
    settle, _ = settling(t, f, fkd)
    assert settle == pytest.approx(2e-3)


def test_a_one_sample_iteration_has_no_torque_chatter() -> None:
    """metrics.measure_trial: chatter is the mean |Δτ| between samples; one sample has no step,
    so none (an iteration that diverged at its first step is measured this way)."""
    from rehab_dashboard.core.metrics import measure_trial

    one = np.ones((1, 2))
    m = measure_trial(np.zeros(1), one, one, one, one, one, one, 5.0 * one, constant_target=False)
    assert m.chatter == 0.0


def test_a_long_unknown_key_is_named_cut_to_about_80_characters() -> None:
    """config.cut: a key named in a refusal is cut to about 80 characters, ending in "…"."""
    from rehab_dashboard.core.config import ConfigError

    with pytest.raises(ConfigError) as err:
        Config().with_overrides({"limb." + "k" * 300: 1.0})
    message = str(err.value)
    assert "limb.kkk" in message and "…" in message and len(message) < 300


def test_the_force_band_starts_with_the_sample_at_its_start_time() -> None:
    """metrics.measure_trial: the force band is max |F_kd − F| over t ≥ BAND_START, the sample
    at exactly BAND_START included."""
    from rehab_dashboard.core.metrics import BAND_START, measure_trial

    t = np.array([0.0, 0.05, BAND_START, 0.15, 0.2])
    f = np.zeros((5, 2))
    fkd = np.zeros((5, 2))
    fkd[1, 0], fkd[2, 0], fkd[3, 0] = 9.0, 0.7, 0.2  # 9 before the band, 0.7 at its start
    one = np.ones((5, 2))
    m = measure_trial(t, one, one, one, one, f, fkd, one, constant_target=False)
    assert m.force_band == pytest.approx(0.7)
