"""The paper reproduced: every claim of section 4 gets a measured value and a verdict."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.library.io import load_session
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.reporting.reproduce import (
    CHECK_VERDICTS,
    MET,
    NOT_MET,
    NOT_REPRODUCED,
    ORDERING_ONLY,
    PAPER,
    REPRODUCED,
    VERDICTS,
    Reproduction,
    energy_share,
    run_reproduction,
    summary,
)


@pytest.fixture(scope="module")
def rep() -> Reproduction:
    return run_reproduction()


def _claim(rep: Reproduction, key: str):  # type: ignore[no-untyped-def]
    return next(c for c in rep.claims if c.key == key)


def test_every_claim_has_a_verdict_and_a_reason_when_not_reproduced(rep: Reproduction) -> None:
    keys = [c.key for c in rep.claims]
    for key in ("settling_time", "overshoot", "steady_state_error", "force_band",
                "force_band_undisturbed", "energy_constant", "energy_variable"):  # fmt: skip
        assert key in keys
    for c in rep.claims:
        assert c.verdict in VERDICTS
        assert c.paper and c.measured and c.tolerance
        if c.verdict != REPRODUCED:
            assert c.reason.endswith("."), c.key
        # the reason is stated, not a pointer to a document the package does not ship
        assert "design" not in c.reason.lower() and "DESIGN.md" not in c.reason, c.key
    for c in rep.checks:
        assert c.verdict in CHECK_VERDICTS


def test_verdicts_follow_the_measurements(rep: Reproduction) -> None:
    assert _claim(rep, "settling_time").verdict == ORDERING_ONLY
    assert _claim(rep, "overshoot").verdict == ORDERING_ONLY
    assert _claim(rep, "force_band").verdict == ORDERING_ONLY
    assert _claim(rep, "force_band_undisturbed").verdict == REPRODUCED
    assert _claim(rep, "steady_state_error").verdict == REPRODUCED
    assert _claim(rep, "force_convergence").verdict == REPRODUCED
    assert _claim(rep, "position_convergence").verdict == REPRODUCED
    assert _claim(rep, "printed_law").verdict == NOT_REPRODUCED
    assert _claim(rep, "energy_variable").verdict == REPRODUCED
    # the claim's one stated test, E_(k+1) <= E_k at every k, fails: not reproduced, even though
    # E_8 < E_1 (an ordering the claim does not state)
    assert _claim(rep, "energy_constant").verdict == NOT_REPRODUCED


def test_measured_values_near_the_design_figures(rep: Reproduction) -> None:
    settle = _claim(rep, "settling_time").values
    assert settle["ilic"] == pytest.approx(0.26, abs=0.05)
    assert settle["traditional"] is None  # never settles
    # both sides of the target once in the band: joint 2 starts on it and undershoots 1.64 %
    assert _claim(rep, "overshoot").values["ilic"] == pytest.approx(1.64, abs=0.05)
    band = _claim(rep, "force_band").values
    assert band["ilic"] == pytest.approx(0.049, abs=0.01)
    assert 0.3 < band["traditional"] < 1.5
    quiet = _claim(rep, "force_band_undisturbed").values
    assert quiet["ilic"] == pytest.approx(0.025, abs=0.005)
    assert quiet["traditional"] == pytest.approx(0.12, abs=0.02)
    conv = _claim(rep, "force_convergence").values
    assert conv["k1"] == pytest.approx(0.141, abs=0.005)
    assert conv["last"] == pytest.approx(0.0172, abs=0.001)
    sigma = _claim(rep, "printed_law").values["sigma_max"]
    assert sigma[-1] > 5 * sigma[0]


def test_energy_claims_carry_the_measured_series(rep: Reproduction) -> None:
    for case, res in (("constant", rep.constant), ("variable", rep.variable)):
        c = _claim(rep, f"energy_{case}")
        assert c.values["energy"] == [float(x) for x in res.ilic.metric("energy")]
    const = _claim(rep, "energy_constant")
    e = const.values["energy"]
    assert const.values["monotone"] is False and 4 in const.values["grows_at"]
    assert e[3] > e[2]  # 30.4 -> 34.3 at k = 4
    assert f"{e[2]:.1f} to {e[3]:.1f} at k = 4" in const.reason
    grows = [k for k in range(2, len(e) + 1) if e[k - 1] > e[k - 2] * (1 + 1e-6)]
    assert grows == const.values["grows_at"] and grows[:3] == [4, 6, 8]
    assert f"(and at k = {', '.join(map(str, grows[1:]))})" in const.reason
    assert f"although E_8 = {e[-1]:.1f} is below E_1 = {e[0]:.1f}" in const.reason
    assert "q̇1(0) = 0.000 rad/s" in const.reason  # the measured start, off q̇_d1(0) = 2π
    share = energy_share(rep.constant, rep.constant.ilic, 4, 0.1)
    assert 0.5 < share <= 1.0 and f"{share:.0%}" in const.reason
    assert _claim(rep, "energy_variable").values["monotone"] is True
    assert _claim(rep, "energy_variable").reason == ""


def test_printed_law_check_covers_every_k_from_two() -> None:
    from rehab_dashboard.reporting.reproduce.theorem import printed_law

    base = scenario_config("paper-variable-force").with_overrides({"session.iterations": 3})
    good = run_session(base)
    p = run_session(base.with_overrides({"controller.law": "printed"}), ("ilic",))
    c = printed_law(p, good)
    rms = c.values["force_rms"]
    # the printed law's error rises from k = 2 to k = 3 here; only a check of 2 -> 3 sees it
    assert rms[2] > rms[1]
    assert c.values["error_grows_at"] == [3]
    assert "k = 3" in c.reason


def test_sentences_use_the_runs_own_last_k_and_settling() -> None:
    from rehab_dashboard.reporting.reproduce.constant import settling

    short = run_session(
        scenario_config("paper-constant-force").with_overrides({"session.iterations": 3})
    )
    c = settling(short)
    assert "(k = 3)" in c.measured and "(k = 8)" not in c.measured
    assert ("never settles" in c.measured) == (c.values["traditional"] is None)
    # a traditional controller that settles is not said to "never settle"
    easy = run_session(
        scenario_config("paper-constant-force").with_overrides(
            {"session.iterations": 2, "exercise.initial_state": [0.0, 6.283185307179586, 1.0, 0.0],
             "disturbance.amplitude": 0.0}
        )
    )  # fmt: skip
    c = settling(easy)
    assert ("never settles" in c.measured) == (c.values["traditional"] is None)
    assert ("settled in" in c.reason) == (c.values["traditional"] is None)


def test_summary_is_derived_from_the_verdicts(rep: Reproduction) -> None:
    text = summary(rep.claims)
    n = len(rep.claims)
    ok = sum(c.verdict == REPRODUCED for c in rep.claims)
    assert text.startswith(f"{ok} of {n} claims reproduce")
    flipped = tuple(dataclasses.replace(c, verdict=REPRODUCED) for c in rep.claims)
    assert summary(flipped) == f"{n} of {n} claims reproduce."
    one_each = (
        dataclasses.replace(rep.claims[0], verdict=REPRODUCED, key="a"),
        dataclasses.replace(rep.claims[0], verdict=ORDERING_ONLY, key="b"),
        dataclasses.replace(rep.claims[0], verdict=NOT_REPRODUCED, key="c"),
    )
    assert summary(one_each) == (
        "1 of 3 claims reproduces; 1 reproduces in ordering but not in value; 1 does not (c)."
    )
    assert summary(one_each[:1]) == "1 of 1 claim reproduces."


def test_checks_of_the_filter_start_and_the_actuator_limit(rep: Reproduction) -> None:
    bump = next(c for c in rep.checks if c.key == "bumpless_start")
    peak = bump.values["peak_torque"]
    assert bump.verdict == MET and peak[-1] <= 1.1 * peak[0]
    old = bump.values["peak_torque_measured_start"]
    assert old[-1] > 2 * old[0]
    lim = next(c for c in rep.checks if c.key == "actuator_limit")
    assert lim.values["bounded"] and lim.values["converges"]
    assert max(lim.values["peak_torque"]) <= 60.0
    ratio = lim.values["rms_ratio"]
    assert lim.verdict == (MET if abs(ratio - 1) <= 0.25 else NOT_MET)
    assert (lim.reason == "") == (lim.verdict == MET)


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
    assert PAPER["title"] in html and PAPER["title"] in printed
    doc = json.loads((out / "claims.json").read_text(encoding="utf-8"))
    claims = doc["claims"]
    assert {c["verdict"] for c in claims} == set(VERDICTS)
    assert doc["paper"]["title"] == PAPER["title"]
    assert doc["summary"] == summary(run_reproduction_claims(claims))
    by_key = {c["key"]: c for c in claims}
    for case in ("constant", "variable"):
        assert len(by_key[f"energy_{case}"]["values"]["energy"]) == 8
    assert by_key["force_band_undisturbed"]["values"]["ilic"] < 0.03
    assert {c["key"] for c in doc["checks"]} == {"bumpless_start", "actuator_limit"}
    assert 'id="checks"' in html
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


def run_reproduction_claims(claims: list[dict]) -> tuple:  # type: ignore[type-arg]
    """Claims rebuilt from their JSON form (for the summary)."""
    from rehab_dashboard.reporting.reproduce import Claim

    return tuple(Claim(**c) for c in claims)


def test_the_readme_says_of_the_quiet_bands_what_the_claim_measured(rep: Reproduction) -> None:
    quiet = _claim(rep, "force_band_undisturbed").values
    text = " ".join((Path(__file__).resolve().parents[1] / "README.md").read_text().split())
    il, im = quiet["ilic"], quiet["traditional"]
    assert f"ILIC's band is inside the paper's figure (±{il:.3f} against ±0.03)" in text
    assert (il <= 0.03) and not quiet["inside_paper_figures"] and im > 0.1
    assert f"the traditional one is just outside it (±{im:.3f} against ±0.1)" in text
    assert "both bands are inside the paper's figures" not in text
