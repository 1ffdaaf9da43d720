"""Runs side by side (core/lanes.py, core/session_batch.py): the same results as one session at a
time, to the bit, over every scenario and its variants, batches of every size, mixed settings
and diverging runs; and the lanes, not the single-session path, take the runs they can."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from bits import same

from rehab_dashboard import make_config
from rehab_dashboard.core import session_batch
from rehab_dashboard.core.controllers import controller_spec
from rehab_dashboard.core.lanes import WIDTH
from rehab_dashboard.core.session_batch import _run_batch, batch_metrics, lane_key
from rehab_dashboard.core.session_parts import run_compiled, session_inputs
from rehab_dashboard.core.simulation import _stack, session_metrics

SCENARIOS = ["paper-constant-force", "paper-variable-force", "recovering-patient"]
VARIANTS: dict[str, dict[str, Any]] = {
    "as set": {},
    "printed law": {"controller.law": "printed"},
    "actuator limit": {"robot.torque_max": 3.0},
    "semi-implicit Euler": {"session.integrator": "semi-implicit-euler"},
    "10 ms step": {"session.dt": 0.01},
    "fuzzy adapter": {"fuzzy.enabled": True},
    "encoder noise": {"sensing.encoder_noise": 0.002},
    "two sub-steps": {"session.substeps": 2},
}
PATIENTS = [
    {"limb.recovery": 0.3, "limb.stiffness": 22.0, "session.seed": 3},
    {"limb.recovery": 0.9, "limb.stiffness": 41.0, "session.seed": 11},
    {"limb.recovery": 0.6, "limb.damping": 0.5, "controller.kp": 14.0, "session.seed": 5},
]


def configs(scenario: str, variant: dict[str, Any], count: int) -> list[Any]:
    return [
        make_config(
            scenario, overrides={**variant, **PATIENTS[i % len(PATIENTS)], "session.seed": 100 + i}
        )
        for i in range(count)
    ]


@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_runs_side_by_side_are_single_sessions_to_the_bit(scenario, variant):
    cfgs = configs(scenario, VARIANTS[variant], 3)
    got = batch_metrics(cfgs)
    for cfg, rows in zip(cfgs, got, strict=True):
        want = session_metrics(cfg)
        assert list(rows) == list(want)  # the controllers in the order asked
        assert same(rows, want), (scenario, variant)


@pytest.mark.parametrize("count", [1, 5, WIDTH, WIDTH + 1, 2 * WIDTH + 3])
def test_every_batch_size_pads_and_splits_to_the_same_rows(count, monkeypatch):
    cfgs = [
        make_config(
            "paper-variable-force",
            overrides={
                "limb.stiffness": 10.0 + 1.5 * i,
                "limb.recovery": 0.02 * i,
                "session.seed": i,
            },
        )
        for i in range(count)
    ]
    single = []
    real = session_batch.session_metrics

    def counted(cfg: Any, controllers: Any) -> Any:
        single.append(cfg)
        return real(cfg, controllers)

    monkeypatch.setattr(session_batch, "session_metrics", counted)
    got = batch_metrics(cfgs, ["impedance", "ilic"])
    assert single == []  # every run went side by side
    for cfg, rows in zip(cfgs, got, strict=True):
        assert list(rows) == ["impedance", "ilic"]
        assert same(rows, session_metrics(cfg, ["impedance", "ilic"]))


def test_mixed_settings_run_in_their_own_groups(monkeypatch):
    overrides = [
        {"robot.torque_max": 2.0}, {}, {"session.dt": 0.002}, {"robot.m2": 1.4},
        {"robot.torque_max": 2.0, "session.seed": 9}, {"exercise.amplitude": 3.0}, {},
    ]  # fmt: skip
    cfgs = [make_config("paper-variable-force", overrides=o) for o in overrides]
    keys = {lane_key(c, controller_spec("ilic"), session_inputs(c)) for c in cfgs}
    assert len(keys) == 4  # the limit, the step and the robot part runs; the amplitude does not
    got = batch_metrics(cfgs)
    for cfg, rows in zip(cfgs, got, strict=True):
        assert same(rows, session_metrics(cfg))


def test_long_runs_and_runs_with_noise_or_sub_steps_go_alone(monkeypatch):
    from rehab_dashboard.core.session_batch import LANE_SAMPLES

    base = make_config("paper-variable-force")
    samples = session_inputs(base).t.size
    long = make_config(
        "paper-variable-force", overrides={"session.iterations": LANE_SAMPLES // samples + 1}
    )
    fits = make_config(
        "paper-variable-force", overrides={"session.iterations": LANE_SAMPLES // samples}
    )
    noisy = make_config("paper-variable-force", overrides={"sensing.encoder_noise": 0.001})
    steps = make_config("paper-variable-force", overrides={"session.substeps": 2})
    ilic = controller_spec("ilic")
    assert lane_key(fits, ilic, session_inputs(fits)) is not None
    for cfg in (long, noisy, steps):
        assert lane_key(cfg, ilic, session_inputs(cfg)) is None
    single = []
    real = session_batch.session_metrics
    monkeypatch.setattr(session_batch, "session_metrics",
                        lambda c, names: single.append(c) or real(c, names))  # fmt: skip
    got = batch_metrics([long, base, noisy], ["ilic"])
    assert single == [long, noisy]
    assert same(got[0], real(long, ["ilic"])) and same(got[1], real(base, ["ilic"]))


def test_a_run_that_diverges_is_repeated_as_a_single_session(monkeypatch):
    wild = make_config("paper-variable-force",
                       overrides={"controller.law": "printed", "session.dt": 0.003})  # fmt: skip
    tame = make_config("paper-variable-force", overrides={"session.dt": 0.003})
    spec = controller_spec("ilic")
    runs = _run_batch([tame, wild, tame], [session_inputs(c) for c in (tame, wild, tame)], spec)
    assert runs[1] is None and runs[0] is not None and runs[2] is not None
    single = []
    real = session_batch.session_metrics
    monkeypatch.setattr(session_batch, "session_metrics",
                        lambda c, names: single.append(c) or real(c, names))  # fmt: skip
    got = batch_metrics([tame, wild, tame], ["ilic"])
    assert single == [wild]
    want = session_metrics(wild, ["ilic"])
    assert len(want["ilic"]) < wild.session.iterations  # it did diverge
    assert same(got[1], want) and same(got[0], session_metrics(tame, ["ilic"]))


@pytest.mark.parametrize("name", ["ilic", "impedance"])
def test_the_lanes_samples_are_the_kernels(name):
    cfgs = configs("paper-constant-force", {"robot.torque_max": 4.0}, 3)
    spec = controller_spec(name)
    shared = [session_inputs(c) for c in cfgs]
    runs = _run_batch(cfgs, shared, spec)
    for cfg, sh, got in zip(cfgs, shared, runs, strict=True):
        assert got is not None
        run, stack = got
        own = _stack(cfg, sh)
        want = run_compiled(cfg, spec, sh, own)
        assert run.done == want.done == cfg.session.iterations
        assert np.array_equal(run.measures, want.measures)
        assert np.array_equal(run.frozen, want.frozen)
        for field, a, b in zip(own._fields, stack, own, strict=True):
            assert np.array_equal(a, b), field
