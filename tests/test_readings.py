"""What a person reads off the library and the reports: a log's numbers in SI units whatever units
it was written in, a cohort's statistics as scipy computes them, a comparison's A, B and B − A
in that order, and the verdicts' "about".

Each test checks the number shown against one computed another way (a unit conversion by
``math``, Spearman's ρ by scipy, a difference by subtraction), on real sessions.
"""

from __future__ import annotations

import dataclasses
import html
import math
import re

import numpy as np
import pandas as pd
import pytest
from scipy.stats import spearmanr

from rehab_dashboard.core.config import param_table
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.library.cohort import parse_spec, run_patients
from rehab_dashboard.library.cohort_stats import fractions, run_summary, sensitivity
from rehab_dashboard.library.compare import compare, format_comparison
from rehab_dashboard.library.importer import ImportOptions, parse_recording
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.reporting.numbers import fmt
from rehab_dashboard.reporting.reproduce.verdicts import ABOUT, about
from rehab_dashboard.reporting.tables import config_diff_table, metric_diff_table
from rehab_dashboard.reporting.verdict import verdict


@pytest.fixture(scope="module")
def session() -> SessionResult:
    return run_session(scenario_config("recovering-patient").with_overrides(
        {"session.iterations": 2}))  # fmt: skip


# -- a log written in a clinic's units ---------------------------------------------------------
def _log(run, header: str, scale: dict[str, float]) -> bytes:  # type: ignore[no-untyped-def]
    """The run's traces as a CSV log, each column multiplied by its ``scale``."""
    rows = [header]
    for it in run.iterations:
        tr = it.trace
        cols = {"t": tr.t, "q1": tr.q[:, 0], "q2": tr.q[:, 1], "qdot1": tr.qdot[:, 0],
                "qdot2": tr.qdot[:, 1], "F1": tr.F[:, 0], "F2": tr.F[:, 1],
                "Fkd1": tr.Fkd[:, 0], "Fkd2": tr.Fkd[:, 1]}  # fmt: skip
        for i in range(tr.t.size):
            cells = [repr(float(cols[c][i] * scale[c])) for c in scale]
            rows.append(",".join([*cells, str(it.k)]))
    return ("\n".join(rows) + "\n").encode()


def _same_as_the_traces(rec, run) -> None:  # type: ignore[no-untyped-def]
    assert [r.k for r in rec.repetitions] == [it.k for it in run.iterations]
    for rep, it in zip(rec.repetitions, run.iterations, strict=True):
        tr = it.trace
        np.testing.assert_allclose(rep.t, tr.t - tr.t[0], rtol=1e-12, atol=1e-15)
        for got, want in ((rep.q, tr.q), (rep.qdot, tr.qdot), (rep.F, tr.F), (rep.Fkd, tr.Fkd)):
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


def test_a_log_in_degrees_and_newton_centimetres_reads_as_the_si_traces(session) -> None:
    """ms, deg, deg/s (and °, °/s), N·cm, N·mm in the header: divided by 1000, 180/π, 100."""
    deg = 180.0 / math.pi
    header = ("time [ms],q1 [deg],q2 [°],dq1 [deg/s],dq2 [°/s],F1 [N·cm],F2 [Ncm],"
              "Fkd1 [N·mm],Fkd2 [N·m],repetition")  # fmt: skip
    scale = {"t": 1000.0, "q1": deg, "q2": deg, "qdot1": deg, "qdot2": deg, "F1": 100.0,
             "F2": 100.0, "Fkd1": 1000.0, "Fkd2": 1.0}  # fmt: skip
    rec = parse_recording(_log(session.ilic, header, scale), source="clinic.csv")
    assert rec.units == {"t": "ms", "q1": "deg", "q2": "deg", "qdot1": "deg/s", "qdot2": "deg/s",
                         "F1": "N·cm", "F2": "N·cm", "Fkd1": "N·mm", "Fkd2": "N·m"}  # fmt: skip
    _same_as_the_traces(rec, session.ilic)


def test_units_given_as_options_convert_the_same(session) -> None:
    """--angle-unit deg (q̇ then in deg/s), --speed-unit, --torque-unit N·cm, --time-unit ms."""
    deg = 180.0 / math.pi
    header = "t,q1,q2,qdot1,qdot2,F1,F2,Fkd1,Fkd2,k"
    scale = {"t": 1000.0, "q1": deg, "q2": deg, "qdot1": deg, "qdot2": deg, "F1": 100.0,
             "F2": 100.0, "Fkd1": 100.0, "Fkd2": 100.0}  # fmt: skip
    data = _log(session.ilic, header, scale)
    opts = ImportOptions(time_unit="ms", angle_unit="deg", torque_unit="N·cm")
    rec = parse_recording(data, options=opts)
    assert rec.units["qdot1"] == "deg/s" and rec.units["F1"] == "N·cm"
    _same_as_the_traces(rec, session.ilic)
    # q in rad, q̇ in deg/s: the speed's own option
    scale |= {"q1": 1.0, "q2": 1.0}
    rec = parse_recording(_log(session.ilic, header, scale), options=dataclasses.replace(
        opts, angle_unit="rad", speed_unit="deg/s"))  # fmt: skip
    _same_as_the_traces(rec, session.ilic)


# -- a cohort's statistics ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def cohort() -> tuple[pd.DataFrame, object]:
    data = {
        "scenario": "paper-variable-force",
        "n": 8,
        "seed": 5,
        "set": {"session.iterations": 3},
        "vary": {
            "limb.stiffness": {"dist": "uniform", "low": 5, "high": 60},
            "disturbance.amplitude": {"dist": "uniform", "low": 0.0, "high": 4.0},
        },
    }
    spec = parse_spec(data)
    table = pd.DataFrame(run_patients(spec, range(spec.patients))).astype({"diverged": bool})
    return table, spec


def test_sensitivity_is_spearmans_rho_as_scipy_computes_it(cohort) -> None:
    table, spec = cohort
    summary = run_summary(table, spec)
    rho = sensitivity(summary, spec)
    checked = 0
    for name in spec.controllers:
        runs = summary[(summary["controller"] == name) & ~summary["diverged"]]
        for outcome in ("force_rms_last", "peak_torque_last"):
            for key in ("limb.stiffness", "disturbance.amplitude"):
                want = spearmanr(runs[key], runs[outcome]).statistic
                assert rho.loc[key, (name, outcome)] == pytest.approx(want, abs=1e-12)
                checked += 1
    assert checked == 8
    # a table of distinct values, not a column of ones: ρ of a key with itself would be 1
    assert (rho.abs() < 0.999).all().all()


def test_the_converged_fraction_counts_the_runs_whose_error_fell_to_the_ratio(cohort) -> None:
    table, spec = cohort
    # each run's last force error RMS over its first, from the table's rows
    ratio = {
        (p, c): rows.sort_values("k")["force_rms"].iloc[-1]
        / rows.sort_values("k")["force_rms"].iloc[0]
        for (p, c), rows in table.groupby(["patient", "controller"])
    }
    ilic = sorted(r for (_, c), r in ratio.items() if c == "ilic")
    cut = float(np.median(ilic))  # half of ILIC's runs fall to it, half do not
    spec = dataclasses.replace(spec, converged_ratio=cut)
    f = fractions(run_summary(table, spec))
    for name in spec.controllers:
        mine = [r for (_, c), r in ratio.items() if c == name]
        assert f.loc[name, "converged"] == pytest.approx(np.mean([r <= cut for r in mine]))
        assert f.loc[name, "runs"] == len(mine) and f.loc[name, "diverged"] == 0.0
    assert 0.0 < f.loc["ilic", "converged"] < 1.0


# -- a comparison: A, then B, then B − A --------------------------------------------------------
@pytest.fixture(scope="module")
def two(session) -> tuple[SessionResult, SessionResult]:
    other = run_session(session.config.with_overrides({"limb.stiffness": 40.0}))
    return session, other


def _cells(table_html: str) -> list[list[str]]:
    rows = re.findall(r"<tr>(.*?)</tr>", table_html)
    return [[html.unescape(c) for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", r)] for r in rows]


def test_the_metric_table_reads_a_then_b_then_b_minus_a(two) -> None:
    a, b = two
    cmp = compare("Monday", a, "Tuesday", b)
    head, *rows = _cells(metric_diff_table(cmp))
    assert head == ["at the last iteration", "A", "B", "B − A"]
    by_name = {r[0]: r[1:] for r in rows}
    nonzero = 0
    for run, label in (("ilic", "ILIC"), ("impedance", "traditional")):
        for key, words in (("force_rms", "force error RMS"), ("ttr", "tracking ratio TTR")):
            va = float(a.runs[run].metric(key)[-1])
            vb = float(b.runs[run].metric(key)[-1])
            name = next(n for n in by_name if n.startswith(f"{label}: {words}"))
            shown_a, shown_b, diff = by_name[name]
            assert (shown_a, shown_b) == (fmt(va), fmt(vb)), name
            assert float(diff) == pytest.approx(vb - va, rel=5e-3), name
            assert diff[0] == ("+" if vb > va else "-"), name
            nonzero += 1
    assert nonzero == 4


def test_the_settings_table_and_the_text_report_put_a_first(two) -> None:
    a, b = two
    cmp = compare("Monday", a, "Tuesday", b)
    head, *rows = _cells(config_diff_table(cmp))
    assert head[1:3] == ["A: Monday", "B: Tuesday"]
    unit = next(p.unit for p in param_table(a.config) if p.key == "limb.stiffness")
    assert rows == [["limb.stiffness", fmt(a.config.limb.stiffness), "40", unit]]
    text = format_comparison(cmp)
    assert text.startswith("A: Monday\nB: Tuesday\n")
    row = next(line.split() for line in text.splitlines() if "limb.stiffness" in line)
    assert row[1:3] == [f"{a.config.limb.stiffness:.4g}", "40"]
    first = a.ilic.metrics[0].force_rms, b.ilic.metrics[0].force_rms
    row = next(line.split() for line in text.splitlines() if line.split()[:1] == ["1"])
    assert row[1:3] == [f"{first[0]:.4g}", f"{first[1]:.4g}"]


# -- "about" ------------------------------------------------------------------------------------
def test_about_is_within_a_factor_of_one_and_a_half_both_ways() -> None:
    paper = 0.09
    assert ABOUT == 1.5
    for inside in (paper, paper * 1.5, paper / 1.5, paper * 1.49, paper / 1.49):
        assert about(inside, paper), inside
    for outside in (paper * 1.51, paper / 1.51, 0.0, -paper, None):
        assert not about(outside, paper), outside


def test_the_comparison_says_about_the_same_of_equal_controllers(session) -> None:
    """Two controllers with the same numbers: about the same, in each of the three measures;
    5 % apart still about the same, 6 % not."""
    twin = dataclasses.replace(session, runs={"ilic": session.ilic, "impedance": session.ilic})
    text = verdict(twin, 1, ("ilic", "impedance")).line("comparison").text
    assert text.count("about the same") == 3, text
    m = session.ilic.metrics[0]
    for factor, same in ((1.04, True), (1 / 1.04, True), (1.06, False), (1 / 1.06, False)):
        scaled = dataclasses.replace(m, force_rms=m.force_rms * factor)
        it = dataclasses.replace(session.ilic.iterations[0], metrics=scaled)
        run = dataclasses.replace(session.ilic, iterations=(it, *session.ilic.iterations[1:]))
        result = dataclasses.replace(session, runs={"ilic": session.ilic, "impedance": run})
        text = verdict(result, 1, ("ilic", "impedance")).line("comparison").text
        force = text.split("torque error is ")[1].split(" (")[0]
        assert (force == "about the same") is same, (factor, text)
