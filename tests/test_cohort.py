"""Cohort specs, each patient's parameters, the table's rows, the refusals and the report."""

from __future__ import annotations

import io
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import rehab_dashboard as rd
from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.simulation import METRIC_KEYS, run_session
from rehab_dashboard.library.cohort import (
    CohortSpec,
    load_spec,
    parse_spec,
    patient_config,
    patient_values,
    run_patients,
)
from rehab_dashboard.library.cohort_run import read_cohort, run_cohort
from rehab_dashboard.library.cohort_stats import (
    fractions,
    run_summary,
    sensitivity,
    ttr_by_recovery,
)

SPEC = """
scenario = "paper-variable-force"
n = {n}
seed = {seed}
[set]
"session.iterations" = 2
[vary]
"limb.recovery" = {{ dist = "uniform", low = 0.2, high = 1.0 }}
limb.stiffness = {{ dist = "normal", mean = 30, std = 8, low = 5, high = 60 }}
"controller.law" = {{ choice = ["sliding", "recommended"] }}
"""


def spec_of(n: int = 6, seed: int = 3, extra: str = "") -> CohortSpec:
    import tomllib

    return parse_spec(tomllib.loads(SPEC.format(n=n, seed=seed) + extra))


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


# -- patients ----------------------------------------------------------------------------------
def test_a_patient_depends_on_the_seed_and_its_index_only():
    small, large = spec_of(n=5), spec_of(n=500)
    for i in range(5):
        assert patient_values(small, i) == patient_values(large, i)
    assert patient_values(small, 1) != patient_values(small, 2)
    assert patient_values(small, 0) != patient_values(spec_of(n=5, seed=4), 0)
    # asked in any order, the same values
    forward = [patient_values(large, i) for i in range(20)]
    backward = [patient_values(large, i) for i in reversed(range(20))][::-1]
    assert forward == backward


def test_draws_stay_in_their_bounds_and_follow_their_distributions():
    spec = spec_of(n=4000)
    values = [patient_values(spec, i) for i in range(spec.patients)]
    r = np.array([v["limb.recovery"] for v in values])
    k = np.array([v["limb.stiffness"] for v in values])
    assert r.min() >= 0.2 and r.max() <= 1.0
    assert abs(r.mean() - 0.6) < 0.02, r.mean()
    assert k.min() >= 5 and k.max() <= 60
    # the bounds are 3σ away: the truncated normal keeps the mean and nearly the std
    assert abs(k.mean() - 30) < 0.6 and abs(k.std() - 8) < 0.5, (k.mean(), k.std())
    laws = {v["controller.law"] for v in values}
    assert laws == {"sliding", "recommended"}
    seeds = {v["session.seed"] for v in values}
    assert len(seeds) > 3990 and all(0 <= s < 2**32 for s in seeds)


def test_a_truncated_normal_far_from_its_mean_stays_inside():
    spec = parse_spec(
        {
            "n": 300,
            "vary": {"limb.damping": {"dist": "normal", "mean": 0, "std": 1, "low": 4, "high": 5}},
        }
    )
    d = np.array([patient_values(spec, i)["limb.damping"] for i in range(300)])
    assert d.min() >= 4 and d.max() <= 5 and np.median(d) < 4.3


def test_a_grid_is_a_full_factorial_n_times():
    spec = parse_spec(
        {
            "n": 3,
            "vary": {
                "controller.kp": {"grid": [8, 10, 12]},
                "limb.recovery": {"grid": [0.3, 0.9]},
                "session.iterations": {"dist": "uniform", "low": 1, "high": 3},
            },
        }
    )
    assert spec.cells == 6 and spec.patients == 18
    cells = [
        (v["controller.kp"], v["limb.recovery"])
        for v in (patient_values(spec, i) for i in range(18))
    ]
    assert sorted(set(cells)) == [(a, b) for a in (8, 10, 12) for b in (0.3, 0.9)]
    assert all(cells.count(c) == 3 for c in set(cells))
    iterations = {patient_values(spec, i)["session.iterations"] for i in range(18)}
    assert iterations <= {1, 2, 3} and all(isinstance(x, int) for x in iterations)


def test_the_patients_config_is_the_base_with_its_values():
    spec = spec_of()
    cfg = patient_config(spec, 4)
    values = patient_values(spec, 4)
    for key, value in values.items():
        assert cfg.get(key) == value
    assert cfg.session.iterations == 2 and cfg.exercise.target == "sinusoidal"


# -- rows ---------------------------------------------------------------------------------------
def test_rows_are_the_sessions_metrics_of_each_patient():
    spec = spec_of(n=3)
    table = pd.DataFrame(run_patients(spec, [2, 0]))
    assert len(table) == 2 * 2 * 2  # patients × controllers × iterations
    for key in (*METRIC_KEYS, "patient", "controller", "diverged", *spec.keys):
        assert key in table.columns, key
    direct = run_session(patient_config(spec, 2))
    rows = table[(table["patient"] == 2) & (table["controller"] == "ilic")]
    np.testing.assert_array_equal(rows["force_rms"].to_numpy(), direct.ilic.metric("force_rms"))
    np.testing.assert_array_equal(rows["peak_torque"].to_numpy(), direct.ilic.metric("peak_torque"))
    assert list(table["patient"]) == [2] * 4 + [0] * 4


def test_a_diverged_run_has_rows_with_nan_measures():
    spec = parse_spec(
        {
            "scenario": "paper-variable-force",
            "n": 2,
            "set": {"controller": {"kp": 10000, "law": "printed"}, "session.iterations": 2},
            "vary": {"limb.damping": {"dist": "uniform", "low": 0.4, "high": 0.6}},
        }
    )
    table = pd.DataFrame(run_patients(spec, [0, 1]))
    ilic = table[table["controller"] == "ilic"]
    imp = table[table["controller"] == "impedance"]
    assert ilic["diverged"].all() and len(ilic) == 4
    assert ilic["force_rms"].isna().all()
    assert not imp["diverged"].any() and imp["force_rms"].notna().all()
    summary = run_summary(table.astype({"diverged": bool}), spec)
    f = fractions(summary)
    assert f.loc["ilic", "diverged"] == 1.0 and f.loc["impedance", "diverged"] == 0.0


# -- refusals -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"n": 0}, r"^n: 0 is out of range"),
        ({"n": 3, "nn": 2}, r"^nn: unknown key"),
        ({"vary": {"limb.stifness": {"choice": [1]}}}, r"^limb\.stifness: unknown key"),
        ({"vary": {"limb": {"recovery": {"dist": "uniform", "low": 0.5, "high": 1.5}}}},
         r"^limb\.recovery: 1\.5 is out of range; allowed: \[0, 1\]"),
        ({"vary": {"controller.kp": {"grid": [10, -1]}}},
         r"^controller\.kp: -1(\.0)? is out of range; allowed: \[0, 10000\]"),
        ({"vary": {"limb.damping": {"dist": "uniform", "low": 0, "hi": 1}}},
         r"^vary\.limb\.damping: unknown field 'hi'"),
        ({"vary": {"limb.damping": {"dist": "gamma"}}}, r"^vary\.limb\.damping\.dist: 'gamma'"),
        ({"vary": {"limb.damping": {"dist": []}}},
         r"^vary\.limb\.damping\.dist: \[\] is not known; allowed: uniform \| normal"),
        ({"vary": {"controller.law": {"dist": "uniform", "low": 0, "high": 1}}},
         r"^vary\.controller\.law: controller\.law is not numeric"),
        ({"vary": {"limb.recovery_end": {"choice": [0.5]}}}, r"^limb\.recovery_end: .*needs"),
        ({"controllers": ["ilic", "pid"]}, r"^controllers: 'pid' is not known"),
        ({"set": {"session.iterations": 0}}, r"^session\.iterations: 0 is out of range"),
    ],
)  # fmt: skip
def test_bad_specs_are_refused_naming_the_key(data, message):
    with pytest.raises(ConfigError, match=message):
        parse_spec(data)


def test_the_command_refuses_in_one_line(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text('n = 4\n[vary]\n"limb.recovery" = { dist = "uniform", low = 0, high = 2 }\n')
    done = cli("cohort", str(spec), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert lines == [
        "rehab-dashboard: error: limb.recovery: 2.0 is out of range; allowed: [0, 1] or none"
    ], done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "out").exists()


# -- a run into a directory -----------------------------------------------------------------------
def test_the_command_writes_the_table_the_spec_and_the_report(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.format(n=6, seed=5), encoding="utf-8")
    out = tmp_path / "run"
    done = cli("cohort", str(spec), "--out", str(out), "--workers", "2")
    assert done.returncode == 0, done.stderr
    assert "6 patients, 24 rows" in done.stdout
    # stderr is not a terminal: no bar, a line every 10 %
    lines = [ln for ln in done.stderr.splitlines() if ln.startswith("cohort: ")]
    assert lines and lines[-1].startswith("cohort: 100 % (6/6 patients)"), done.stderr
    assert "\r" not in done.stderr
    table = pd.read_parquet(out / "cohort.parquet")
    csv = pd.read_csv(out / "cohort.csv")
    assert len(table) == len(csv) == 24 and list(csv.columns) == list(table.columns)
    np.testing.assert_allclose(csv["force_rms"], table["force_rms"], rtol=1e-14)
    assert (out / "spec.toml").read_text(encoding="utf-8") == spec.read_text(encoding="utf-8")
    again, _ = load_spec(out / "spec.toml")
    assert again.to_dict() == load_spec(spec)[0].to_dict()
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "<script src=" not in page and "Plotly" in page
    for text in ("torque error RMS at k = 2", "peak |τ|", "Converged", "TTR over the iterations",
                 "id='sensitivity'", "limb.recovery", "limb.stiffness"):  # fmt: skip
        assert text in page, text
    spec2, table2 = read_cohort(out)
    assert spec2.to_dict() == again.to_dict()
    pd.testing.assert_frame_equal(table, table2)
    assert json.loads((out / "manifest.json").read_text())["patients"] == 6


def test_an_occupied_directory_is_refused_without_resume(tmp_path):
    spec = spec_of(n=2)
    out = tmp_path / "run"
    run_cohort(spec, out=out, workers=1, quiet=True, stream=io.StringIO())
    with pytest.raises(ConfigError, match="already holds a cohort; add --resume"):
        run_cohort(spec, out=out, workers=1, quiet=True)
    with pytest.raises(ConfigError, match="--resume: the spec differs"):
        run_cohort(spec_of(n=3), out=out, workers=1, quiet=True, resume=True)
    again = run_cohort(spec, out=out, workers=1, quiet=True, resume=True)
    assert again["patient"].nunique() == 2


def test_the_api_returns_the_table_from_the_package_root():
    log = io.StringIO()
    table = rd.run_cohort(spec_of(n=2), workers=1, stream=log)
    assert log.getvalue().splitlines()[-1].startswith("cohort: 100 % (2/2 patients)")
    assert isinstance(table, pd.DataFrame) and len(table) == 8
    assert table["patient"].is_monotonic_increasing


# -- population measures ------------------------------------------------------------------------
def test_sensitivity_finds_what_drives_the_error():
    spec = parse_spec(
        {
            "scenario": "paper-variable-force",
            "n": 16,
            "seed": 2,
            "controllers": ["impedance"],
            "set": {"session.iterations": 1},
            "vary": {
                "disturbance.amplitude": {"dist": "uniform", "low": 0.0, "high": 4.0},
                "controller.law": {"choice": ["sliding", "recommended"]},
            },
        }
    )
    table = run_cohort(spec, workers=1, quiet=True, stream=io.StringIO())
    summary = run_summary(table, spec)
    rho = sensitivity(summary, spec)
    # the impedance controller does not learn: its error grows with the disturbance
    assert rho.loc["disturbance.amplitude", ("impedance", "force_rms_last")] > 0.8
    # the ILIC law is a name: no rank correlation
    assert math.isnan(rho.loc["controller.law", ("impedance", "force_rms_last")])
    ttr = ttr_by_recovery(table)
    assert set(ttr["group"]) == {"r not set"} and list(ttr["k"]) == [1]
    assert ttr["patients"].iloc[0] == 16


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def test_on_a_terminal_a_progress_bar_unless_quiet():
    bar = Terminal()
    run_cohort(spec_of(n=4), workers=1, stream=bar)
    text = bar.getvalue()
    assert "\r" in text and "100%" in text and "4/4" in text and "patient/s" in text, text
    assert "cohort: 100 %" not in text
    quiet = Terminal()
    run_cohort(spec_of(n=4), workers=1, stream=quiet, quiet=True)
    assert "\r" not in quiet.getvalue()
    assert quiet.getvalue().splitlines()[-1].startswith("cohort: 100 % (4/4 patients)")


def test_the_example_spec_parses():
    spec, _ = load_spec(Path(__file__).parent.parent / "examples" / "cohort.toml")
    assert spec.patients == 1000 and spec.cells == 2 and spec.iterations == 8
    assert [v.kind for v in spec.vary] == ["uniform", "normal", "uniform", "choice", "grid"]


def test_recovery_groups_come_in_the_order_of_their_levels():
    from rehab_dashboard.library.cohort_stats import recovery_group, recovery_groups
    from rehab_dashboard.reporting.figures.cohort import ttr_figure

    assert recovery_groups() == ("r 0–0.25", "r 0.25–0.5", "r 0.5–0.75", "r 0.75–1", "r not set")
    spec = parse_spec(
        {
            "name": "levels",
            "scenario": "paper-variable-force",
            "n": 12,
            "seed": 5,
            "set": {"session.iterations": 1},
            "vary": {"limb.recovery": {"grid": [0.9, 0.1, 0.6, 0.3]}},
        }
    )
    table = run_cohort(spec, workers=1, quiet=True, stream=io.StringIO())
    groups = list(dict.fromkeys(ttr_by_recovery(table)["group"]))
    assert (
        groups == [recovery_group(r) for r in (0.1, 0.3, 0.6, 0.9)] == list(recovery_groups()[:4])
    )
    legend = [t.name for t in ttr_figure(table, spec).data if t.showlegend]
    assert legend == groups  # the report's legend reads low to high
