"""The dashboard's Cohort tab: in process on a real viser server, and driven in Chromium."""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path

import pytest
import viser
from playwright.sync_api import Browser, expect

from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.app import Dashboard, extension_tabs
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.dashboard.tabs.cohort import CohortTab, add_cohort_tab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.cohort import parse_spec, patient_config
from rehab_dashboard.library.cohort_run import run_cohort
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.store import ENV_STORE


def make_cohort(directory: Path) -> Path:
    spec = parse_spec(
        {
            "name": "ward 3",
            "scenario": "paper-variable-force",
            "n": 6,
            "seed": 9,
            "set": {"session.iterations": 2},
            "vary": {
                "limb.recovery": {"dist": "uniform", "low": 0.2, "high": 1.0},
                "controller.kp": {"grid": [8, 12]},
            },
        }
    )
    run_cohort(spec, out=directory, workers=1, quiet=True, stream=io.StringIO())
    return directory


@pytest.fixture
def tab(tmp_path: Path, warmed: object) -> Iterator[CohortTab]:
    """A Cohort tab on a real server; ``warmed``: the kernels are compiled first, without a
    time limit (a cold numba cache takes minutes), so ``wait_idle`` times only the session."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state = SessionState(scenario_config("paper-variable-force"))
    try:
        assert state.wait_idle(30)
        yield add_cohort_tab(server, state, server.gui.add_tab_group())  # type: ignore[arg-type]
    finally:
        state.close()
        server.stop()


def test_the_cohort_tab_is_installed():
    assert add_cohort_tab in extension_tabs()


def test_open_a_cohort_and_a_patient(tab: CohortTab, tmp_path: Path) -> None:
    directory = make_cohort(tmp_path / "ward")
    tab.path.value = str(directory)
    tab.open_button.value = True  # what a click does
    assert tab.notifications[-1][0] == "Cohort opened", tab.notifications
    assert "ward 3" in tab.info.content and "12 patients" in tab.info.content
    tab.add_plots()  # what the dashboard does once the page has drawn its first result
    assert len(tab.outcome_plot.figure.data) == 4  # 2 controllers × 2 outcomes
    assert len(tab.ttr_plot.figure.data) >= 2
    assert tab.patients.content.count("<tr data-patient=") == 12
    # sorted worst ILIC error first, and that patient is preselected
    worst = tab.summary[tab.summary["controller"] == "ilic"].sort_values(
        "force_rms_last", ascending=False
    )
    assert tab.patient.value == int(worst["patient"].iloc[0])
    first_row = tab.patients.content.split("<tr data-patient='")[1].split("'")[0]
    assert int(first_row) == tab.patient.value
    tab.patient.value = 7
    tab.open_patient_button.value = True
    assert tab.state.wait_idle(30)
    cfg = tab.state.config
    assert cfg == patient_config(tab.spec, 7)  # type: ignore[arg-type]
    assert cfg.controller.kp in (8.0, 12.0) and cfg.session.iterations == 2
    result = tab.state.result
    assert result is not None and result.config == cfg
    # the player shows what the cohort's table holds for that patient
    rows = tab.table[(tab.table["patient"] == 7) & (tab.table["controller"] == "ilic")]
    assert list(rows["force_rms"]) == list(result.ilic.metric("force_rms"))


def test_refusals_leave_the_tab_as_it_was(tab: CohortTab, tmp_path: Path) -> None:
    tab.open_patient_button.value = True
    assert "open a cohort first" in tab.notifications[-1][1]
    tab.path.value = str(tmp_path / "nowhere")
    tab.open_button.value = True
    assert tab.notifications[-1][0] == "Not done" and "holds no cohort" in tab.notifications[-1][1]
    tab.path.value = str(make_cohort(tmp_path / "ward"))
    tab.open_button.value = True
    before = tab.state.config
    tab.open_patient(3)
    tab.guard.run(lambda: tab.open_patient(12))
    assert "12 is out of range; allowed: [0, 11]" in tab.notifications[-1][1]
    assert tab.state.config == patient_config(tab.spec, 3) != before  # type: ignore[arg-type]


@pytest.fixture
def full_dashboard(tmp_path: Path, warmed: Config, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))
    d = Dashboard(warmed, port=0, library=LibrarySettings(tmp_path / "lib.sqlite3"))
    try:
        yield d
    finally:
        d.stop()


@pytest.mark.browser
def test_open_a_cohort_in_the_browser(
    full_dashboard: Dashboard, browser: Browser, tmp_path: Path
) -> None:
    directory = make_cohort(tmp_path / "ward")
    dashboard = full_dashboard
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    try:
        page = context.new_page()
        page.goto(dashboard.url)
        page.get_by_role("tab", name="Cohort").click(timeout=60_000)
        session = dashboard.wait_for_session(max(dashboard.server.get_clients()))
        assert session.state.wait_idle(30)
        field = (
            page.locator("label", has_text="Cohort directory")
            .locator("xpath=following::input[1]")
            .first
        )
        field.fill(str(directory))
        field.press("Enter")
        page.get_by_role("button", name="Open cohort").click()
        expect(page.locator("#rehab-cohort-info")).to_contain_text("12 patients", timeout=20_000)
        page.get_by_role("tab", name="Population", exact=True).click()  # in the plots panel
        expect(page.locator("#rehab-cohort-id")).to_contain_text("12 patients", timeout=20_000)
        table = page.locator("#rehab-cohort-patients")
        expect(table).to_contain_text("limb.recovery")
        expect(table).to_contain_text("traditional")  # named as everywhere else
        expect(table).not_to_contain_text("impedance")
        page.get_by_role("button", name="Open patient in player").click()
        expect(page.get_by_text("is on screen")).to_be_visible(timeout=20_000)
        assert session.state.wait_idle(30)
        assert session.state.config.scenario.startswith("ward 3 patient ")
    finally:
        context.close()
