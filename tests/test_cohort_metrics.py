"""A cohort's sessions without traces: the same measures as run_session's, to the bit."""

from __future__ import annotations

import math

import bits
import numpy as np
import pandas as pd
import pytest
from bits import same

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.config.groups import LimbParams
from rehab_dashboard.core.dynamics import robot_array
from rehab_dashboard.core.lowpass import zero_lag_lowpass_columns
from rehab_dashboard.core.simulation import run_session, session_metrics
from rehab_dashboard.core.smoothness import hand_smoothness_rows, sparc_rows
from rehab_dashboard.core.smoothness_pass import hand_rows
from rehab_dashboard.library.cohort import parse_spec, patient_config, run_patients
from rehab_dashboard.library.scenarios import scenario_config

CASES = [
    *bits.CASES,
    ("paper-variable-force", {"controller.law": "printed", "controller.kp": 5000,
                              "controller.rho": 5000}),  # ILIC diverges
    ("paper-constant-force", {"session.iterations": 70}),  # a stack too long to keep
]  # fmt: skip


@pytest.mark.parametrize(("name", "overrides"), CASES)
def test_session_metrics_are_run_sessions_to_the_bit(name, overrides):
    cfg = scenario_config(name).with_overrides({"session.iterations": 5, **overrides})
    got = session_metrics(cfg)
    want = run_session(cfg)
    assert list(got) == list(want.runs)
    for ctl, run in want.runs.items():
        rows = [vars(m) for m in run.metrics]
        assert len(got[ctl]) == len(rows), ctl
        for a, b in zip(got[ctl], rows, strict=True):
            assert a.keys() == b.keys()
            bad = [k for k in a if not same(a[k], b[k])]
            assert not bad, (ctl, a["k"], {k: (a[k], b[k]) for k in bad})
    if "controller.rho" in overrides:
        assert len(got["ilic"]) < 5 and len(got["impedance"]) == 5


def test_sessions_one_after_another_do_not_see_each_others_samples():
    """The stack of samples a thread keeps from session to session: a session that diverged,
    one of other settings or of other patients between two runs changes nothing."""
    cfg = scenario_config("paper-constant-force").with_overrides({"session.iterations": 3})
    first = session_metrics(cfg)
    session_metrics(cfg.with_overrides({"controller.law": "printed", "controller.kp": 5000,
                                        "controller.rho": 5000}))  # fmt: skip
    session_metrics(cfg.with_overrides({"session.iterations": 4, "session.seed": 9}))
    again = session_metrics(cfg)
    for ctl in first:
        for a, b in zip(first[ctl], again[ctl], strict=True):
            assert all(same(a[k], b[k]) for k in a)


def test_a_cohorts_rows_are_the_sessions_of_its_patients():
    spec = parse_spec({
        "scenario": "paper-constant-force", "n": 4, "seed": 3,
        "set": {"session.iterations": 4},
        "vary": {"controller.law": {"choice": ["sliding", "printed"]},
                 "controller.rho": {"grid": [15, 3000]},
                 "limb.stiffness": {"dist": "uniform", "low": 5, "high": 60}},
    })  # fmt: skip
    patients = [0, 3, 5, 6]
    table = pd.DataFrame(run_patients(spec, patients))
    for i in patients:
        result = run_session(patient_config(spec, i), spec.controllers, parallel=False)
        for ctl, run in result.runs.items():
            rows = table[(table["patient"] == i) & (table["controller"] == ctl)]
            done = run.metrics
            assert rows["diverged"].tolist() == [False] * len(done) + [True] * (4 - len(done))
            for field in ("force_rms", "peak_torque", "settling_time", "sparc", "ldlj",
                          "path_length_ratio", "learning_frozen", "energy"):  # fmt: skip
                want = [math.nan if getattr(m, field) is None else getattr(m, field)
                        for m in done]  # fmt: skip
                got = rows[field].tolist()[: len(done)]
                assert all(same(float(a), float(b)) for a, b in zip(got, want, strict=True))
    assert table["diverged"].any()  # ρ = 3000 with the printed law diverges


def test_the_hands_pass_and_sparc_in_one_call_are_those_of_the_separate_functions():
    """:func:`hand_smoothness_rows` takes SPARC from the same compiled call as the hand's pass:
    the values of the pass's speeds through :func:`sparc_rows`, a still row and a non-finite one
    NaN."""
    p = robot_array(Config().robot)
    rng = np.random.default_rng(2)
    t = np.arange(1000) * 0.001
    base = np.stack([np.sin(2 * np.pi * t), 1.0 + 0.3 * np.cos(2 * np.pi * t)], axis=1)
    q = base + 0.02 * rng.normal(size=(4, 1000, 2)).cumsum(axis=1) / 30
    qdot = np.gradient(q, t, axis=1)
    qdot[2] = 0.0
    qdot[3, 500, 1] = math.inf
    rows = hand_smoothness_rows(t, q, qdot, base, p)
    speed, _, ldljs = hand_rows(q, qdot, p, 0.001, *_lowpass_of(0.001), 100)
    sparcs = sparc_rows(speed, 1000.0)
    for i, got in enumerate(rows):
        assert same(got.sparc, float(sparcs[i])) and same(got.ldlj, float(ldljs[i])), i
    assert math.isnan(rows[2].sparc) and math.isnan(rows[3].sparc) and rows[0].sparc < 0


def test_many_iterations_measured_block_by_block_are_each_as_alone():
    """A session of more iterations than :data:`~rehab_dashboard.core.smoothness_pass.ROWS`:
    the rows are measured a block at a time, and each row's SPARC, path length ratio and LDLJ
    are those of the row measured alone (a still and a non-finite row in the second block)."""
    from rehab_dashboard.core.smoothness_pass import ROWS

    p = robot_array(Config().robot)
    rng = np.random.default_rng(5)
    t = np.arange(1000) * 0.001
    base = np.stack([np.sin(2 * np.pi * t), 1.0 + 0.3 * np.cos(2 * np.pi * t)], axis=1)
    rows = 2 * ROWS + 3
    q = base + 0.02 * rng.normal(size=(rows, 1000, 2)).cumsum(axis=1) / 30
    qdot = np.gradient(q, t, axis=1)
    qdot[ROWS + 1] = 0.0
    qdot[ROWS + 2, 300, 0] = math.nan
    together = hand_smoothness_rows(t, q, qdot, base, p)
    assert len(together) == rows
    for r in range(rows):
        (alone,) = hand_smoothness_rows(t, q[r : r + 1], qdot[r : r + 1], base, p)
        for key in ("sparc", "ldlj", "path_length_ratio"):
            assert same(getattr(together[r], key), getattr(alone, key)), (r, key)
    assert math.isnan(together[ROWS + 1].sparc) and math.isnan(together[ROWS + 2].ldlj)
    assert together[0].sparc < 0 and together[-1].sparc < 0


def _lowpass_of(dt: float) -> tuple[np.ndarray, bool]:
    from rehab_dashboard.core.smoothness import LDLJ_CUTOFF_HZ, _lowpass

    return _lowpass(dt, LDLJ_CUTOFF_HZ)


def test_columns_low_passed_side_by_side_are_each_as_alone():
    c, _ = _lowpass_of(0.001)
    x = np.random.default_rng(4).normal(size=(700, 12)).cumsum(axis=0)
    together = zero_lag_lowpass_columns(x, c)
    for j in range(0, 12, 2):
        alone = zero_lag_lowpass_columns(np.ascontiguousarray(x[:, j : j + 2]), c)
        assert np.array_equal(together[:, j : j + 2], alone)


def test_an_override_checks_its_values_as_the_group_does():
    """Overrides check only the values they set, in the fields' order, with the group's own
    refusals: the same first refusal as making the group with those values."""
    bad = {"stiffness": -1.0, "damping": math.nan}
    with pytest.raises(ConfigError) as direct:
        LimbParams(**bad)
    with pytest.raises(ConfigError) as override:
        Config().with_overrides({f"limb.{k}": v for k, v in reversed(bad.items())})
    assert str(override.value) == str(direct.value)
    assert str(direct.value).startswith("limb.stiffness: -1")
    cfg = Config().with_overrides({"limb.stiffness": 40, "session.iterations": 3.0})
    assert cfg.limb.stiffness == 40.0 and type(cfg.limb.stiffness) is float
    assert cfg.session.iterations == 3 and type(cfg.session.iterations) is int
    assert cfg.limb.damping == Config().limb.damping
    assert cfg.limb == LimbParams(**{**vars(Config().limb), "stiffness": 40})
