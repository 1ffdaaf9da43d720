"""Sessions: reproducibility, convergence of ILIC, the printed law's failure, divergence."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from oracle import plain_session

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.library.scenarios import scenario_config


@pytest.fixture(scope="module")
def variable() -> Config:
    return scenario_config("paper-variable-force")


@pytest.fixture(scope="module")
def variable_result(variable):
    return run_session(variable)


def test_same_seed_gives_identical_results(variable):
    a, b = run_session(variable), run_session(variable)
    for name in ("ilic", "impedance"):
        for ia, ib in zip(a.runs[name].iterations, b.runs[name].iterations, strict=True):
            assert np.array_equal(ia.trace.F, ib.trace.F)
            assert np.array_equal(ia.trace.tau, ib.trace.tau)
    assert a.to_dict() == b.to_dict()


def test_different_seed_gives_a_different_disturbance(variable):
    a = run_session(variable)
    b = run_session(variable.with_overrides({"session.seed": 1}))
    diff = np.abs(a.ilic.iterations[0].trace.q - b.ilic.iterations[0].trace.q).max()
    assert diff > 1e-6


def test_disturbance_off_makes_the_seed_irrelevant(variable):
    quiet = variable.with_overrides({"disturbance.amplitude": 0})
    a = run_session(quiet)
    b = run_session(quiet.with_overrides({"session.seed": 7}))
    assert np.array_equal(a.ilic.iterations[-1].trace.F, b.ilic.iterations[-1].trace.F)


def test_both_controllers_see_the_same_draws(variable):
    """Running one controller alone gives the same numbers as in the pair."""
    both = run_session(variable)
    alone = run_session(variable, ["impedance"])
    assert np.array_equal(
        both.impedance.iterations[3].trace.F, alone.impedance.iterations[3].trace.F
    )


def test_ilic_converges_on_the_variable_force_exercise(variable_result):
    il, im = variable_result.ilic, variable_result.impedance
    f = il.metric("force_rms")
    assert len(f) == 8 and not il.diverged
    assert f[-1] <= f[0] / 5, f
    assert np.all(f[1:] <= 1.05 * f[:-1]), f
    assert f[-1] < 0.03
    p = il.metric("position_rms")
    assert p[-1] < p[0] / 3, p
    assert il.metric("force_band")[-1] < im.metric("force_band")[-1]
    assert il.metric("position_rms")[-1] < im.metric("position_rms")[-1]
    # the observable part of V_k (eqs. 7-8) does not grow
    e = il.metric("energy")
    assert np.all(e[1:] <= 1.01 * e[:-1]), e


def test_traces_have_named_arrays_of_the_period(variable_result):
    tr = variable_result.ilic.iterations[0].trace
    assert tr.t.shape == (1000,) and tr.t[0] == 0.0
    assert math.isclose(tr.t[-1], 0.999)
    for name in ("q", "qdot", "qd", "qd_dot", "F", "Fkd", "tau", "w", "wdot"):
        arr = getattr(tr, name)
        assert arr.shape == (1000, 2), name
        assert np.all(np.isfinite(arr)), name
    assert tr.sigma.shape == (1000,)
    # initial state of the sinusoidal case, S(0) = [0, 2π, 1, 0]
    assert np.allclose(tr.q[0], [0.0, 1.0]) and np.allclose(tr.qdot[0], [2 * math.pi, 0.0])
    assert np.allclose(tr.Fkd[:, 0], np.sin(2 * math.pi * tr.t))
    assert "F1 [N·m]" in tr.columns()


def test_kernel_matches_the_plain_numpy_loop(variable):
    cfg = variable.with_overrides({"session.iterations": 2})
    fast = run_session(cfg)
    for name in ("ilic", "impedance"):
        slow = plain_session(cfg, name)
        for it, rec in zip(fast.runs[name].iterations, slow, strict=True):
            assert np.allclose(it.trace.F, rec["F"], atol=1e-9)
            assert np.allclose(it.trace.tau, rec["tau"], atol=1e-8)
            assert np.allclose(it.trace.q, rec["q"], atol=1e-10)


def test_rk4_agrees_with_substeps_and_euler_is_close(variable):
    base = run_session(variable).ilic.metric("force_rms")
    fine = run_session(variable.with_overrides({"session.substeps": 10})).ilic.metric("force_rms")
    assert np.allclose(base, fine, rtol=1e-3), (base, fine)
    euler = run_session(variable.with_overrides({"session.integrator": "semi-implicit-euler"}))
    assert np.allclose(euler.ilic.metric("force_rms"), base, rtol=0.15)


def test_printed_law_fails_as_documented(variable, variable_result):
    printed = run_session(variable.with_overrides({"controller.law": "printed"})).ilic
    sigma = [it.trace.sigma.max() for it in printed.iterations]
    assert all(b > a for a, b in itertools.pairwise(sigma)), sigma
    assert sigma[-1] > 5 * sigma[0], sigma
    peak = printed.metric("peak_torque")
    assert all(b > a for a, b in itertools.pairwise(peak)), peak
    assert printed.metric("chatter")[-1] > 10 * variable_result.ilic.metric("chatter")[-1]
    assert printed.metric("force_rms")[-1] > 5 * variable_result.ilic.metric("force_rms")[-1]


def test_ladder_each_repair_matters(variable):
    rms = {
        law: run_session(variable.with_overrides({"controller.law": law})).ilic.metric("force_rms")
        for law in ("boundary-layer", "sliding", "recommended")
    }
    # only the feedforward learns the repeating dynamics
    assert rms["recommended"][-1] < rms["sliding"][-1] / 4
    assert rms["sliding"][-1] < rms["boundary-layer"][-1]
    # sigma is bounded by the projection once R2 is on
    bl = run_session(variable.with_overrides({"controller.law": "boundary-layer"})).ilic
    assert max(it.trace.sigma.max() for it in bl.iterations) <= 50.0 + 1e-12


def test_textbook_order_gives_the_same_ilic_result(variable):
    """With M_d = C_d = 1 and K_d = 0.5 only the coefficient on X changes; ILIC still converges."""
    tb = run_session(variable.with_overrides({"controller.order": "textbook"})).ilic
    f = tb.metric("force_rms")
    assert f[-1] < f[0] / 5


def test_constant_force_settles_and_traditional_does_not():
    r = run_session(scenario_config("paper-constant-force"))
    last = r.ilic.metrics[-1]
    assert last.settling_time is not None and last.settling_time < 0.5
    assert last.overshoot_pct is not None and last.overshoot_pct < 5.0
    assert all(m.settling_time is None for m in r.impedance.metrics)
    assert r.ilic.metric("force_band")[-1] < r.impedance.metric("force_band")[-1]


def test_sinusoidal_target_has_no_settling_time(variable_result):
    assert all(m.settling_time is None and m.overshoot_pct is None
               for m in variable_result.ilic.metrics)  # fmt: skip


def test_divergence_is_reported_not_raised(variable):
    cfg = variable.with_overrides(
        {"controller.law": "printed", "controller.kp": 5000, "controller.rho": 5000}
    )
    r = run_session(cfg)
    assert r.ilic.diverged and r.ilic.diverged_at is not None
    assert len(r.ilic.iterations) == r.ilic.diverged_at - 1
    for m in r.ilic.metrics:
        assert all(math.isfinite(v) for v in (m.force_rms, m.energy, m.peak_torque))
    assert r.to_dict()["runs"]["ilic"]["diverged"] is True
    assert not r.impedance.diverged  # the baseline does not use the ILIC gains


def test_divergence_after_some_iterations_keeps_the_earlier_ones(variable):
    """σ̂ of the printed law only grows: with ρ = 20 it blows up after some ten iterations."""
    cfg = variable.with_overrides(
        {"controller.law": "printed", "controller.rho": 20, "session.iterations": 30}
    )
    r = run_session(cfg)
    assert r.ilic.diverged, r.ilic.metric("peak_torque")
    assert r.ilic.diverged_at > 1
    assert len(r.ilic.iterations) == r.ilic.diverged_at - 1
    assert np.all(np.isfinite(r.ilic.metric("force_rms")))


def test_learning_stop_freezes_memory(variable):
    cfg = variable.with_overrides({"controller.stop_tol": 0.05})
    r = run_session(cfg).ilic
    frozen = [m.learning_frozen for m in r.metrics]
    first = frozen.index(True)
    assert all(frozen[first:])
    assert r.metrics[first - 1].force_rms < 0.05
    sig = [it.trace.sigma for it in r.iterations[first:]]
    assert all(np.array_equal(sig[0], s) for s in sig[1:])


def test_encoder_noise_runs_and_degrades_tracking(variable):
    noisy = run_session(variable.with_overrides({"sensing.encoder_noise": 1e-4})).ilic
    assert not noisy.diverged
    clean = run_session(variable).ilic
    assert noisy.metric("force_rms")[-1] > clean.metric("force_rms")[-1]


def test_spring_stiffness_changes_the_band():
    """The band mostly reflects the limb (design section 11): a stiffer limb, a tighter band."""
    base = scenario_config("paper-variable-force").with_overrides(
        {"limb.effort": 0.0, "session.iterations": 8}
    )
    soft = run_session(base.with_overrides({"limb.stiffness": 10}), ["ilic"]).ilic
    stiff = run_session(base.with_overrides({"limb.stiffness": 300}), ["ilic"]).ilic
    assert stiff.metric("force_band")[-1] < soft.metric("force_band")[-1]


def test_learning_stops_when_the_error_grows_twice_in_a_row(variable):
    """The printed law's error grows from k = 2 on; with a tolerance it never reaches, the
    second growth in a row freezes the memory (paper section 4)."""
    cfg = variable.with_overrides({"controller.law": "printed", "controller.stop_tol": 1e-6})
    run = run_session(cfg, ["ilic"]).ilic
    f = run.metric("force_rms")
    frozen = [m.learning_frozen for m in run.metrics]
    first = frozen.index(True)
    assert f[first - 1] > f[first - 2] > f[first - 3]  # grown twice in a row before freezing
    assert not any(f[i] > f[i - 1] > f[i - 2] for i in range(2, first - 1))
    assert all(frozen[first:])
    sig = [it.trace.sigma for it in run.iterations[first:]]
    assert all(np.array_equal(sig[0], s) for s in sig[1:])


def test_limb_force_matches_the_plain_formula_in_a_spasm():
    """The kernel's F, read from its time table, against the oracle's formula."""
    from oracle import limb_now, limb_torque

    from rehab_dashboard.core.kernel import time_table
    from rehab_dashboard.core.limb import limb_model, limb_state
    from rehab_dashboard.core.plant import limb_force_row as _limb_force_row
    from rehab_dashboard.core.reference import target_code

    cfg = scenario_config("recovering-patient")
    k, dt, lp = cfg.limb.spasm_iteration, cfg.session.dt, cfg.limb
    limb = limb_model(lp, limb_state(lp, k, cfg.session.iterations))
    assert limb.spasm
    kind = target_code(cfg.exercise.target)
    table = time_table(1000, dt, 1, kind, lp.spasm_start, lp.spasm_duration)
    for t in (0.1, 0.45, 0.5, 0.9):
        q, qd = np.array([0.2, 0.7]), np.array([1.0, -2.0])
        i = round(t / (dt / 2))  # the table's rows are half steps
        fast = _limb_force_row(table, i, q[0], qd[0], q[1], qd[1], limb, cfg.exercise.amplitude)
        assert np.allclose(fast, limb_torque(cfg, limb_now(cfg, k), t, q, qd), atol=1e-12)


def test_every_result_field_declares_its_unit():
    from dataclasses import fields

    from rehab_dashboard.core.simulation import (
        METRIC_KEYS,
        METRIC_UNITS,
        MIXED,
        IterationMetrics,
        Trace,
        metric_unit,
        trace_unit,
    )

    for cls in (IterationMetrics, Trace):
        for f in fields(cls):
            assert isinstance(f.metadata.get("unit"), str) and f.metadata["unit"], (cls, f.name)
    assert metric_unit("force_rms") == "N·m" and metric_unit("energy") == MIXED
    assert metric_unit("settling_time") == "s" and metric_unit("overshoot_pct") == "%"
    assert trace_unit("qdot") == "rad/s" and trace_unit("sigma") == MIXED
    # the view lists the fields in the JSON order: METRIC_KEYS first
    assert list(METRIC_UNITS)[: len(METRIC_KEYS)] == list(METRIC_KEYS)
    assert set(METRIC_UNITS) == {f.name for f in fields(IterationMetrics)}
    cfg = scenario_config("paper-variable-force").with_overrides({"session.iterations": 1})
    cols = run_session(cfg, ["impedance"]).impedance.iterations[0].trace.columns()
    assert {"t [s]", "q1 [rad]", "qdot2 [rad/s]", "F1 [N·m]", f"w1 [{MIXED}]"} <= set(cols)


def test_the_controllers_on_two_threads_give_the_serial_results_to_the_bit():
    """run_session runs the second controller on a helper thread: the same traces and measures
    as one after the other, whatever the other thread does."""
    cfg = scenario_config("recovering-patient").with_overrides({"session.iterations": 3})
    serial = run_session(cfg, parallel=False)
    for _ in range(3):
        both = run_session(cfg, parallel=True)
        assert list(both.runs) == list(serial.runs)
        for name, run in serial.runs.items():
            other = both.runs[name]
            assert other.metrics == run.metrics
            for a, b in zip(run.iterations, other.iterations, strict=True):
                assert np.array_equal(a.trace.q, b.trace.q)
                assert np.array_equal(a.trace.tau, b.trace.tau)


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("paper-constant-force", {}),
        ("paper-variable-force", {"sensing.encoder_noise": 1e-4, "controller.stop_tol": 0.05}),
        ("recovering-patient", {"fuzzy.enabled": False, "robot.torque_max": 40.0}),
        ("paper-variable-force", {"session.integrator": "semi-implicit-euler",
                                  "session.substeps": 3, "controller.law": "sliding"}),
        ("paper-variable-force", {"controller.law": "printed", "controller.kp": 5000,
                                  "controller.rho": 5000}),  # diverges
    ],
)  # fmt: skip
def test_the_compiled_iteration_loop_gives_the_interpreters_results_to_the_bit(
    name, overrides, monkeypatch
):
    """Without a fuzzy adapter a controller's iterations run in one compiled call: the same
    measures, traces and divergence as the interpreter's loop."""
    from rehab_dashboard.core import simulation

    cfg = scenario_config(name).with_overrides({"session.iterations": 5, **overrides})
    compiled = run_session(cfg)
    monkeypatch.setattr(simulation, "_COMPILED_LOOP", False)
    plain = run_session(cfg)
    for ctl, run in plain.runs.items():
        other = compiled.runs[ctl]
        assert (other.diverged_at, len(other.iterations)) == (run.diverged_at, len(run.iterations))
        for a, b in zip(run.iterations, other.iterations, strict=True):
            assert repr(a.metrics) == repr(b.metrics)
            for field in ("q", "qdot", "F", "tau", "w", "sigma", "saturated"):
                assert np.array_equal(getattr(a.trace, field), getattr(b.trace, field))
        if run.diverged:
            assert np.array_equal(run.diverged_trace.q, other.diverged_trace.q, equal_nan=True)
