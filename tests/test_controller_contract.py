"""The contract every registered controller keeps, checked over :data:`CONTROLLER_SPECS` (after
dm_control's ``suite_test.py``): a controller added to the registry is held to it with no test
naming it.

- the same config gives the same run, bit for bit (the draws are seeded);
- the torque is finite and of the right shape at every sample, within the actuator limit;
- every iteration starts from the exercise's initial state (the reset condition), whatever the
  controller learned;
- a session written to a file and read back computes the same numbers, bit for bit;
- a controller that does not learn keeps no memory: its iterations repeat on the same draws.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import CONTROLLER_SPECS
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.session import session_from_result
from rehab_dashboard.library.session_read import session_from_bytes

NAMES = sorted(CONTROLLER_SPECS)
SCENARIOS = ("paper-variable-force", "paper-constant-force")


def _config(scenario: str, **overrides: object) -> Config:
    return scenario_config(scenario).with_overrides({"session.iterations": 3, **overrides})


def _arrays(result, name):  # type: ignore[no-untyped-def]
    run = result.runs[name]
    return [
        (it.k, field, getattr(it.trace, field))
        for it in run.iterations
        for field in (f.name for f in dataclasses.fields(it.trace))
    ]


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("name", NAMES)
def test_the_same_config_gives_the_same_run_bit_for_bit(name: str, scenario: str) -> None:
    a = run_session(_config(scenario), controllers=(name,))
    b = run_session(_config(scenario), controllers=(name,))
    assert list(a.runs) == [name]
    for (k, field, x), (_, _, y) in zip(_arrays(a, name), _arrays(b, name), strict=True):
        assert np.array_equal(x, y, equal_nan=True), (name, k, field)
    other = run_session(_config(scenario, **{"session.seed": 7}), controllers=(name,))
    assert not np.array_equal(
        other.runs[name].iterations[0].trace.tau, a.runs[name].iterations[0].trace.tau
    ), "the seed changes nothing"


@pytest.mark.parametrize("torque_max", [None, 25.0])
@pytest.mark.parametrize("name", NAMES)
def test_the_torque_is_finite_shaped_and_within_the_limit(
    name: str, torque_max: float | None
) -> None:
    cfg = _config("paper-constant-force", **{"robot.torque_max": torque_max})
    run = run_session(cfg, controllers=(name,)).runs[name]
    assert not run.diverged and len(run.iterations) == 3
    for it in run.iterations:
        tau = it.trace.tau
        assert tau.shape == (len(it.trace.t), 2) and np.isfinite(tau).all()
        if torque_max is not None:
            assert np.abs(tau).max() <= torque_max
            assert it.trace.saturated.any(), "the limit of 25 N·m is reached in this case"


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("name", NAMES)
def test_every_iteration_starts_from_the_initial_state(name: str, scenario: str) -> None:
    cfg = _config(scenario)
    start = np.array(cfg.exercise.initial_state)
    for it in run_session(cfg, controllers=(name,)).runs[name].iterations:
        state = np.array(
            [it.trace.q[0, 0], it.trace.qdot[0, 0], it.trace.q[0, 1], it.trace.qdot[0, 1]]
        )
        assert np.array_equal(state, start), (name, it.k, state)


@pytest.mark.parametrize("name", NAMES)
def test_a_session_read_back_from_its_file_computes_the_same_numbers(name: str) -> None:
    cfg = _config("paper-variable-force", **{"controller.kp": 12.5, "limb.recovery": 0.4})
    result = run_session(cfg)
    saved = session_from_result(result, "contract")
    again = session_from_bytes(saved.to_json()).result()
    assert again.config == cfg
    for (k, field, x), (_, _, y) in zip(_arrays(result, name), _arrays(again, name), strict=True):
        assert np.array_equal(x, y, equal_nan=True), (name, k, field)


@pytest.mark.parametrize("name", [n for n in NAMES if not CONTROLLER_SPECS[n].learns])
def test_a_controller_that_does_not_learn_repeats_itself(name: str) -> None:
    cfg = _config("paper-variable-force", **{"disturbance.amplitude": 0.0})
    iterations = run_session(cfg, controllers=(name,)).runs[name].iterations
    first = iterations[0].trace
    for it in iterations[1:]:
        assert np.array_equal(it.trace.tau, first.tau), it.k
