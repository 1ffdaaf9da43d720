"""The compiled kernel against the independent oracle of ``tests/oracle.py``, sample by sample.

The oracle shares no model code with the package (its own M, C, G, limb, spasm, controllers,
integrators and a ``skfuzzy.control`` adapter); every recorded signal, the energy, the target
amplitude and ε must agree to 1e-9 over whole sessions, across the options of the model.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from oracle import oracle_session

from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.library.scenarios import scenario_config

TOL = 1e-9
SIGNALS = ("q", "qdot", "F", "Fkd", "tau", "w", "wdot", "sigma", "saturated")

CASES: dict[str, tuple[str, dict[str, Any]]] = {
    "variable": ("paper-variable-force", {"session.iterations": 3}),
    "constant": ("paper-constant-force", {"session.iterations": 3}),
    "printed": ("paper-variable-force", {"session.iterations": 2, "controller.law": "printed"}),
    "boundary-layer": (
        "paper-constant-force",
        {"session.iterations": 2, "controller.law": "boundary-layer"},
    ),
    "sliding": ("paper-variable-force", {"session.iterations": 2, "controller.law": "sliding"}),
    "substeps-euler": (
        "paper-variable-force",
        {
            "session.iterations": 2,
            "session.substeps": 3,
            "session.integrator": "semi-implicit-euler",
        },
    ),
    "substeps-rk4": ("paper-constant-force", {"session.iterations": 2, "session.substeps": 2}),
    "spasm-fuzzy": (
        "recovering-patient",
        {"session.iterations": 4, "limb.spasm_iteration": 2},
    ),
    "fuzzy-raw-force": (
        "recovering-patient",
        {"session.iterations": 3, "fuzzy.force_normalised": False, "limb.spasm_iteration": 0},
    ),
    "noise": ("paper-variable-force", {"session.iterations": 2, "sensing.encoder_noise": 1e-3}),
    "limit-measured-textbook": (
        "paper-variable-force",
        {
            "session.iterations": 3,
            "robot.torque_max": 30.0,
            "sensing.filter_start": "measured",
            "controller.order": "textbook",
        },
    ),
    "learning-stop": ("paper-variable-force", {"session.iterations": 3, "controller.stop_tol": 5}),
    "rest-posture": (
        "paper-constant-force",
        {"session.iterations": 2, "limb.rom": 0.6, "limb.rest1": 0.3, "limb.rest2": -0.5},
    ),
}


def _compare(result: SessionResult, cfg: Any) -> None:
    for name, run in result.runs.items():
        oracle = oracle_session(cfg, name)
        done = [it for it in oracle if not it.diverged]
        assert len(run.iterations) == len(done), name
        for it, ref in zip(run.iterations, done, strict=True):
            assert it.k == ref.k
            for sig in SIGNALS:
                got = getattr(it.trace, sig)
                np.testing.assert_allclose(got, ref.traces[sig], rtol=TOL, atol=TOL,
                                           err_msg=f"{name} k={it.k} {sig}")  # fmt: skip
            m = it.metrics
            assert m.energy == pytest.approx(ref.energy, rel=TOL, abs=TOL), (name, it.k)
            assert m.target_amplitude == pytest.approx(ref.amplitude, rel=TOL, abs=TOL)
            assert m.epsilon == pytest.approx(ref.epsilon, rel=TOL, abs=TOL), (name, it.k)
        assert run.diverged == any(it.diverged for it in oracle)


@pytest.mark.parametrize("case", sorted(CASES))
def test_kernel_matches_the_oracle(case: str) -> None:
    scenario, overrides = CASES[case]
    cfg = scenario_config(scenario).with_overrides(overrides)
    _compare(run_session(cfg), cfg)


def test_the_cases_exercise_what_they_name() -> None:
    """Each option changes the session, so agreeing on it is not agreeing on nothing."""
    cfg = scenario_config("recovering-patient").with_overrides(
        {"session.iterations": 4, "limb.spasm_iteration": 2}
    )
    run = run_session(cfg).ilic
    assert run.iterations[1].metrics.spasm
    assert np.ptp(run.metric("target_amplitude")) > 0  # the fuzzy adapter moved the target
    stop = scenario_config("paper-variable-force").with_overrides(
        {"session.iterations": 3, "controller.stop_tol": 5}
    )
    assert run_session(stop, ("ilic",)).ilic.metrics[-1].learning_frozen
    limited = scenario_config("paper-variable-force").with_overrides(
        {"session.iterations": 2, "robot.torque_max": 30.0}
    )
    assert run_session(limited, ("ilic",)).ilic.metric("saturation").max() > 0


def test_a_diverging_session_diverges_in_both_at_the_same_sample() -> None:
    cfg = scenario_config("paper-variable-force").with_overrides(
        {
            "session.iterations": 2,
            "session.dt": 0.01,
            "session.integrator": "semi-implicit-euler",
            "limb.stiffness": 1e4,
            "limb.damping": 1e3,
        }
    )
    result = run_session(cfg)
    assert result.diverged
    _compare(result, cfg)
    for name, run in result.runs.items():
        ref = oracle_session(cfg, name)[-1]
        assert ref.diverged and run.diverged_at == ref.k and run.diverged_trace is not None
        np.testing.assert_allclose(run.diverged_trace.q, ref.traces["q"], rtol=TOL, atol=TOL)
