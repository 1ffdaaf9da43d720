"""The paper reproduced: every claim of section 4 gets a measured value and a verdict."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rehab_dashboard.cli import main
from rehab_dashboard.io import load_session
from rehab_dashboard.reproduce import (
    NOT_REPRODUCED,
    ORDERING_ONLY,
    REPRODUCED,
    VERDICTS,
    Reproduction,
    run_reproduction,
)


@pytest.fixture(scope="module")
def rep() -> Reproduction:
    return run_reproduction()


def _claim(rep: Reproduction, key: str):  # type: ignore[no-untyped-def]
    return next(c for c in rep.claims if c.key == key)


def test_every_claim_has_a_verdict_and_a_reason_when_not_reproduced(rep: Reproduction) -> None:
    keys = [c.key for c in rep.claims]
    for key in ("settling_time", "overshoot", "steady_state_error", "force_band"):
        assert key in keys
    for c in rep.claims:
        assert c.verdict in VERDICTS
        assert c.paper and c.measured and c.tolerance
        if c.verdict != REPRODUCED:
            assert c.reason.endswith("."), c.key
            assert "design section" in c.reason, c.key


def test_verdicts_follow_the_design(rep: Reproduction) -> None:
    # design section 11: the ordering reproduces, the paper's numbers do not
    assert _claim(rep, "settling_time").verdict == ORDERING_ONLY
    assert _claim(rep, "overshoot").verdict == ORDERING_ONLY
    assert _claim(rep, "force_band").verdict == ORDERING_ONLY
    assert _claim(rep, "steady_state_error").verdict == REPRODUCED
    assert _claim(rep, "force_convergence").verdict == REPRODUCED
    assert _claim(rep, "position_convergence").verdict == REPRODUCED
    assert _claim(rep, "printed_law").verdict == NOT_REPRODUCED


def test_measured_values_near_the_design_figures(rep: Reproduction) -> None:
    settle = _claim(rep, "settling_time").values
    assert settle["ilic"] == pytest.approx(0.26, abs=0.05)
    assert settle["traditional"] is None  # never settles
    assert _claim(rep, "overshoot").values["ilic"] == pytest.approx(1.2, abs=1.0)
    band = _claim(rep, "force_band").values
    assert band["ilic"] == pytest.approx(0.046, abs=0.01)
    assert 0.3 < band["traditional"] < 1.5
    conv = _claim(rep, "force_convergence").values
    assert conv["k1"] == pytest.approx(0.140, abs=0.02)
    assert conv["k8"] == pytest.approx(0.018, abs=0.005)
    sigma = _claim(rep, "printed_law").values["sigma_max"]
    assert sigma[-1] > 5 * sigma[0]


def test_reproduce_command_writes_the_report_and_table(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "paper"
    assert main(["reproduce", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "ordering reproduced, value not" in printed
    html = (out / "reproduce.html").read_text(encoding="utf-8")
    for n in range(2, 14):
        assert f"Figure {n}:" in html, n
    assert 'id="claims"' in html
    assert "ordering reproduced, value not" in html
    assert "not reproduced" in html
    claims = json.loads((out / "claims.json").read_text(encoding="utf-8"))["claims"]
    assert {c["verdict"] for c in claims} == set(VERDICTS)
    assert load_session(out / "paper-variable-force.json").reproduces() is True


def test_reproduce_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reproduce", "--out", str(tmp_path), "--json"]) == 0
    claims = json.loads(capsys.readouterr().out)["claims"]
    assert len(claims) >= 7


def test_reproduce_refuses_an_unwritable_place(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    assert main(["reproduce", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "Traceback" not in err
