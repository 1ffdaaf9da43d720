"""The verdict on the iteration on screen: safety first (red when breached), then how well the
patient is helped, then the comparison; each line read from the iteration's own numbers."""

from __future__ import annotations

import math

import pytest

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.reporting.reproduce.verdicts import PAPER_BAND, PAPER_SETTLING
from rehab_dashboard.reporting.verdict import CLOSE, NEAR_LIMIT, verdict

BOTH = ("ilic", "impedance")


def _run(scenario: str, **overrides: object) -> SessionResult:
    cfg = scenario_config(scenario).with_overrides({k.replace("__", "."): v
                                                    for k, v in overrides.items()})  # fmt: skip
    return run_session(cfg)


@pytest.fixture(scope="module")
def stiff(warmed: Config) -> SessionResult:
    """The case a therapist tried: a stiff limb, a high gain, a recovering patient."""
    return _run("recovering-patient", limb__stiffness=100.0, controller__kp=100.0)


@pytest.fixture(scope="module")
def variable(warmed: Config) -> SessionResult:
    return run_session(warmed)


def test_a_peak_above_the_safety_flag_is_said_first_and_red(stiff: SessionResult) -> None:
    m = stiff.ilic.metrics[0]
    flag = stiff.config.session.torque_limit
    assert m.peak_torque > flag  # the case: 805 N·m against 200
    v = verdict(stiff, 1, BOTH)
    assert [x.topic for x in v.lines] == ["safety", "help", "comparison"]
    assert v.alarm and v.lines[0].level == "alarm"
    text = v.lines[0].text
    assert text.startswith("Unsafe: ILIC's peak motor torque is ")
    assert f"{m.peak_torque:.1f} N·m, {m.peak_torque / flag:.1f}× the {flag:g} N·m safety flag" in (
        text
    )
    assert "no actuator limit is set to stop it (robot.torque_max)" in text
    assert "traditional" not in text  # its peak is under the flag
    # the comparison that the old headline led with comes last, and says the torque too
    im = stiff.impedance.metrics[0]
    cmp = v.line("comparison").text
    assert f"{im.force_rms / m.force_rms:.1f}× smaller" in cmp
    assert f"{m.peak_torque / im.peak_torque:.1f}× larger ({m.peak_torque:.1f} vs " in cmp


def test_a_safe_session_says_so_and_reads_the_help_against_the_paper(variable) -> None:
    k = 8
    m = variable.ilic.metrics[k - 1]
    v = verdict(variable, k, BOTH)
    assert v.lines[0].level == "ok" and not v.alarm
    assert v.lines[0].text.startswith(f"Safe: peak motor torque ILIC {m.peak_torque:.1f} N·m and ")
    assert "no actuator limit is set (robot.torque_max)" in v.lines[0].text
    help_ = v.line("help")
    share = m.force_band / m.target_amplitude
    assert (share <= CLOSE) == (help_.level == "ok") == (" closely " in help_.text)
    assert f"within ±{m.force_band:.3f} N·m ({100 * share:.0f} % of its" in help_.text
    assert f"{math.degrees(m.position_rms):.2f}° ({m.position_rms:.4f} rad) RMS" in help_.text
    assert f"(paper, same measure: ±{PAPER_BAND['ilic']:g} N·m at iteration 8)" in help_.text


def test_one_controller_shown_is_judged_alone(stiff: SessionResult) -> None:
    v = verdict(stiff, 1, ("impedance",))
    im = stiff.impedance.metrics[0]
    assert v.lines[0].level == "ok" and "ILIC" not in v.lines[0].text
    assert f"traditional {im.peak_torque:.1f} N·m" in v.lines[0].text
    assert v.line("help").text.startswith("Help: traditional holds")
    assert v.line("comparison").text == (
        "Comparison: ILIC is hidden (Controller ▸ Show: both, to compare)."
    )
    only = verdict(stiff, 1, ("ilic",))
    assert only.alarm and "traditional control is hidden" in only.line("comparison").text


def test_near_the_flag_or_at_the_actuator_limit_is_a_caution(variable) -> None:
    m = variable.ilic.metrics[0]
    flag = m.peak_torque / (NEAR_LIMIT + 0.05)  # the peak is 85 % of this flag
    near = run_session(variable.config.with_overrides({"session.torque_limit": flag}))
    v = verdict(near, 1, ("ilic",))
    assert v.lines[0].level == "caution" and v.lines[0].text.startswith("Check: ")
    assert f"{100 * near.ilic.metrics[0].peak_torque / flag:.0f} % of the" in v.lines[0].text
    limited = _run("paper-constant-force", robot__torque_max=60.0)
    s = limited.ilic.metrics[-1].saturation
    assert s > 0
    v = verdict(limited, 8, BOTH)
    assert v.lines[0].level == "caution"
    assert f"held at its 60 N·m actuator limit (robot.torque_max) for {100 * s:.1f} %" in (
        v.lines[0].text
    )
    settle = limited.ilic.metrics[-1].settling_time
    assert f"settles within ±5 % after {settle:.2f} s (paper: {PAPER_SETTLING['ilic']:g} s)" in (
        v.line("help").text
    )


def test_a_diverged_run_is_red_from_its_iteration(warmed: Config) -> None:
    res = _run("paper-variable-force", controller__law="printed", controller__kp=1000.0)
    k = res.ilic.diverged_at
    assert k is not None and k > 1
    v = verdict(res, k, BOTH)
    assert v.alarm and f"ILIC diverged at iteration {k}" in v.lines[0].text
    assert v.line("comparison").text == f"Iteration {k} did not complete for both controllers."
    before = verdict(res, k - 1, BOTH)
    assert "diverged" not in before.lines[0].text
