"""A recording in the player, in Debian's headless Chromium: the imported sample is loaded with a
click, the iteration slider stepped with the keyboard, and the page says "recording" in its
status line, its headings and its chart titles; screenshots at two window sizes go to
:data:`SHOTS`."""

from __future__ import annotations

import functools
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import expect

from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.tabs.sessions import SessionsTab, add_sessions_tab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.replay import RecordedResult
from rehab_dashboard.library.store import ENV_STORE

pytestmark = pytest.mark.browser

SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "clinic-sample.csv"
SHOTS = Path("/tmp/twin2-shots")
"""Where the screenshots go (looked at by a person; not compared)."""

TITLES = "() => [...document.querySelectorAll('.uplot .u-title')].map(e => e.textContent)"


@pytest.fixture(autouse=True)
def _private_default_library(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))


@pytest.fixture
def dashboard(warmed: Config, tmp_path: Path) -> Iterator[Dashboard]:
    """The dashboard of ``conftest.py`` with the Sessions tab, on a library of this test's."""
    settings = LibrarySettings(tmp_path / "library.sqlite3")
    add = functools.partial(add_sessions_tab, settings=settings)
    d = Dashboard(warmed, port=0, extensions=[add], plotly_after_s=0.0)
    yield d
    d.stop()


def _iteration_slider(page: Any) -> Any:
    root = page.locator("label").filter(has_text=re.compile("^Iteration$")).first
    return root.locator("xpath=following::*[@role='slider'][1]")


def test_the_sample_plays_in_the_browser(open_page: Any) -> None:
    page, session = open_page()
    tab = next(e for e in session.gui.extensions if isinstance(e, SessionsTab))
    tab.files.upload_csv_log("clinic-sample.csv", SAMPLE.read_bytes())  # the import (server side)
    page.get_by_role("tab", name="Sessions", exact=True).click()
    page.get_by_role("button", name="Load into dashboard", exact=True).click()
    status = page.locator("#rehab-status")
    expect(status).to_have_text(
        "● recording 'clinic-sample': 12 repetitions from clinic-sample.csv, played as recorded "
        "(no controller was simulated)",
        timeout=30000,
    )
    assert isinstance(session.gui.shown, RecordedResult)
    heading = page.locator("#rehab-trace-heading")
    expect(heading).to_have_text("recording 'clinic-sample': repetition k = 1 of 12")
    page.wait_for_function(
        "() => [...document.querySelectorAll('.uplot .u-title')]"
        ".some(e => e.textContent.startsWith('recording: interaction torque F'))",
        timeout=30000,
    )
    titles = page.evaluate(TITLES)
    trace_titles = [t for t in titles if " · joint " in t]
    assert trace_titles == [  # the robot torque τ chart is hidden: a log has none
        "recording: interaction torque F; target F_kd - - · joint 1 (shoulder)",
        "recording: position error q_d − q · joint 1 (shoulder)",
        "recording: joint speed q̇; desired q̇_d - - · joint 1 (shoulder)",
    ]
    assert not any("ILIC" in t or "traditional" in t for t in titles)
    expect(page.locator("#rehab-convergence-heading")).to_contain_text(
        "the recording's evaluation over its repetitions"
    )

    slider = _iteration_slider(page)
    expect(slider).to_have_attribute("aria-valuemax", "12")
    slider.focus()
    for _ in range(4):
        slider.press("ArrowRight")
    expect(slider).to_have_attribute("aria-valuenow", "5")
    expect(heading).to_have_text("recording 'clinic-sample': repetition k = 5 of 12")
    expect(page.locator("#rehab-summary")).to_contain_text("Repetition 5 of 12 · recording")
    assert session.gui.player.k == 5

    SHOTS.mkdir(parents=True, exist_ok=True)
    page.wait_for_timeout(500)  # the 3D view's next frames
    page.screenshot(path=str(SHOTS / "recording-1280x800.png"))
    page.set_viewport_size({"width": 1600, "height": 1000})
    page.wait_for_timeout(1500)
    page.screenshot(path=str(SHOTS / "recording-1600x1000.png"))
    for name in ("recording-1280x800.png", "recording-1600x1000.png"):
        assert (SHOTS / name).stat().st_size > 20_000
