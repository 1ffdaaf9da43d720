"""The dashboard's Sessions tab: in process on a real viser server, and driven in Chromium."""

from __future__ import annotations

import json
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
import viser
from playwright.sync_api import Browser, Page, expect

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.dashboard.tabs.sessions import NONE, SessionsTab, add_sessions_tab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.importer import write_recording_csv
from rehab_dashboard.library.io import load_session, session_from_result
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.store import ENV_STORE, SessionStore, StoreError


@pytest.fixture(autouse=True)
def _private_default_library(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """No test may touch the user's own library."""
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))


# -- in process: a real server stands in for the client (same gui API, no notifications) ---------
@pytest.fixture
def tab(tmp_path: Path, warmed: object) -> Iterator[SessionsTab]:
    """A Sessions tab on a real server (``warmed``: compiled first, without a time limit)."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state = SessionState(scenario_config("paper-variable-force"))
    settings = LibrarySettings(store_path=tmp_path / "lib.sqlite3")
    try:
        assert state.wait_idle(30)
        group = server.gui.add_tab_group()
        made = add_sessions_tab(server, state, group, settings=settings)  # type: ignore[arg-type]
        yield made
    finally:
        state.close()
        server.stop()


def test_save_list_load(tab: SessionsTab) -> None:
    assert tab.pick.options == (NONE,)
    tab.name.value = "Monday"
    tab.note.value = "first"
    tab.save_button.value = True  # what a click does
    assert [e.name for e in tab.entries] == ["Monday"]
    assert tab.entries[0].note == "first"
    assert "Monday" in tab.table.content
    tab.save_current()
    assert [e.name for e in tab.entries] == ["Monday (2)", "Monday"]
    tab.state.edit({"controller.kp": 14.0})
    assert tab.state.wait_idle(30)
    monday = next(e for e in tab.entries if e.name == "Monday")
    tab.actions.load(monday.id)
    assert tab.state.config.controller.kp == 10.0
    assert tab.name.value == "Monday"
    assert tab.notifications[-1][0] == "Loaded"


def test_rename_delete_and_refusals(tab: SessionsTab) -> None:
    row = tab.save_current()
    tab.new_name.value = "Tuesday"
    tab.rename_button.value = True
    assert [e.name for e in tab.entries] == ["Tuesday"]
    tab.rename_button.value = True  # same name again: fine
    tab.new_name.value = ""
    tab.rename_button.value = True
    assert tab.notifications[-1][0] == "Not done"
    assert "non-empty" in tab.notifications[-1][1]
    tab.actions.delete(row.id)
    assert tab.entries == [] and tab.pick.value == NONE
    tab.load_button.value = True
    assert "pick a saved session" in tab.notifications[-1][1]


def test_compare_current_with_saved(tab: SessionsTab) -> None:
    row = tab.save_current()
    tab.state.edit({"controller.kp": 14.0, "session.iterations": 6})
    assert tab.state.wait_idle(30)
    cmp = tab.comparing.compare(row.id, 3)
    keys = {c.key for c in cmp.config_changes}
    assert keys == {"controller.kp", "session.iterations"}
    assert cmp.iteration == 3
    assert "controller.kp" in tab.comparing.diff.content
    assert tab.comparing.convergence_plot is None  # the dashboard adds the figures later ...
    tab.add_plots()  # ... and they show the comparison made before
    fig = tab.comparing.convergence_plot.figure
    assert len(fig.data) == 8  # 2 runs × 2 sides × 2 metrics
    assert len(tab.comparing.trace_plot.figure.data) == 8
    tab.get_comparison.value = True  # a download: no refusal
    assert tab.notifications[-1][0] == "Download"
    assert tab.notifications[-1][1].startswith("current_vs_")
    other = tab.save_current()
    two = tab.comparing.compare(other.id, 2, a=row.id)  # two saved sessions
    assert two.a_label == row.name and two.b_label == other.name
    assert {c.key for c in two.config_changes} == {"controller.kp", "session.iterations"}
    tab.download_csv.value = True
    title, body = tab.notifications[-1]
    assert title == "Download" and ".zip" in body


def test_uploads(tab: SessionsTab, tmp_path: Path) -> None:
    cfg = scenario_config("paper-constant-force")
    doc = session_from_result(run_session(cfg), "from a colleague", note="see k = 8")
    tab.files.upload_session("colleague.json", doc.to_json().encode())
    assert tab.state.config == cfg
    assert tab.name.value == "from a colleague"
    before = tab.state.config
    tab.files.upload_session("bad.json", b'{"schema_version": 7, "software_version": "7"')
    assert tab.notifications[-1][0] == "Not done"
    assert "bad.json" in tab.notifications[-1][1]
    assert tab.state.config == before  # nothing lost
    result = run_session(scenario_config("recovering-patient"))
    log = write_recording_csv(result.ilic, tmp_path / "clinic.csv")
    row = tab.files.import_csv("clinic.csv", log.read_bytes())
    assert row.kind == "recording"
    assert "next target" in tab.notifications[-1][1]
    tab.files.upload_csv_log("broken.csv", b"t,q1\n0,1\n")
    assert "missing columns q2, F1, F2" in tab.notifications[-1][1]
    tab.actions.load(row.id)  # a recording is played back, not recomputed
    assert tab.state.result is not None and set(tab.state.result.runs) == {"recorded"}
    assert tab.notifications[-1][1] == "'clinic' is in the player: a recording of 12 repetitions."


def test_two_tabs_saving_at_once_both_land(tmp_path: Path, warmed: object) -> None:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    store = SessionStore(tmp_path / "shared.sqlite3")
    states = [SessionState(scenario_config("paper-variable-force")) for _ in range(2)]
    try:
        tabs = [
            SessionsTab(server, s, store=SessionStore(store.path))  # type: ignore[arg-type]
            for s in states
        ]
        barrier = threading.Barrier(2)

        def save(t: SessionsTab, prefix: str) -> None:
            barrier.wait()
            for i in range(10):
                t.name.value = f"{prefix} {i}"
                t.save_current()

        threads = [
            threading.Thread(target=save, args=(t, p)) for t, p in zip(tabs, "ab", strict=True)
        ]
        for th in threads:
            th.start()
        for th in threads:
            th.join(60)
        assert {e.name for e in store.list()} == {f"{p} {i}" for p in "ab" for i in range(10)}
    finally:
        for s in states:
            s.close()
        server.stop()


# -- in the browser: the real dashboard with its Sessions tab -------------------------------------
@pytest.fixture
def sessions_dashboard(tmp_path: Path, warmed: Config) -> Iterator[Dashboard]:
    """The dashboard with its installed extension tabs (the Sessions tab among them)."""
    d = Dashboard(warmed, port=0, library=LibrarySettings(store_path=tmp_path / "lib.sqlite3"))
    try:
        yield d
    finally:
        d.stop()


def _text_input(page: Page, label: str):  # type: ignore[no-untyped-def]
    return page.locator("label", has_text=label).locator("xpath=following::input[1]").first


@pytest.mark.browser
def test_save_load_compare_in_the_browser(
    sessions_dashboard: Dashboard, browser: Browser, tmp_path: Path
) -> None:
    dashboard = sessions_dashboard
    context = browser.new_context(viewport={"width": 1400, "height": 1000}, accept_downloads=True)
    try:
        page = context.new_page()
        page.goto(dashboard.url)
        page.get_by_role("tab", name="Sessions").click(timeout=60_000)
        client_id = max(dashboard.server.get_clients())
        session = dashboard.wait_for_session(client_id)
        assert session.state.wait_idle(30)

        name = _text_input(page, "Session name")
        name.fill("last week")
        name.press("Enter")
        page.get_by_role("button", name="Save to library").click()
        expect(page.locator("#rehab-library")).to_contain_text("last week", timeout=20_000)

        session.state.edit({"controller.kp": 14.0})  # the therapist changes a gain
        assert session.state.wait_idle(30)
        name.fill("today")
        name.press("Enter")
        page.get_by_role("button", name="Save to library").click()
        expect(page.locator("#rehab-library")).to_contain_text("today", timeout=20_000)

        combo = page.get_by_role("combobox", name="Compare B", exact=True)
        combo.click()
        page.get_by_role("option", name="#1 last week", exact=True).click()
        page.get_by_role("button", name="Compare", exact=True).click()
        # the sidebar says where the comparison is; it is drawn in the plots panel's tab
        expect(page.locator("#rehab-compare-note")).to_contain_text(
            "against B: last week at iteration", timeout=20_000
        )
        page.get_by_role("tab", name="Comparison", exact=True).click()
        diff = page.locator("#rehab-diff")
        expect(diff).to_contain_text("controller.kp", timeout=20_000)
        expect(diff).to_contain_text("14")
        page.wait_for_function(
            "() => [...document.querySelectorAll('.js-plotly-plot')]"
            ".filter(e => e.data && e.data.length === 8).length >= 2",
            timeout=30_000,
        )

        with page.expect_download(timeout=30_000) as info:
            page.get_by_role("button", name="Download session file").click()
        target = tmp_path / "downloaded.json"
        info.value.save_as(target)
        downloaded = load_session(target)
        assert downloaded.name == "today"
        assert downloaded.config.controller.kp == 14.0

        picker = page.get_by_role("combobox", name="Saved session", exact=True)
        picker.click()
        page.get_by_role("option", name="#1 last week", exact=True).click()
        page.get_by_role("button", name="Load into dashboard").click()
        expect(page.get_by_text("is on screen")).to_be_visible(timeout=20_000)
        assert session.state.wait_idle(30)
        assert session.state.config.controller.kp == 10.0
        saved = json.loads(SessionStore(tmp_path / "lib.sqlite3").load(1).to_json())
        assert saved["name"] == "last week"

        other = session_from_result(
            run_session(scenario_config("paper-constant-force")), "from a colleague"
        )
        with page.expect_file_chooser(timeout=30_000) as chooser:
            page.get_by_role("button", name="Open session file").click()
        chooser.value.set_files(
            {
                "name": "colleague.json",
                "mimeType": "application/json",
                "buffer": other.to_json().encode(),
            }
        )
        expect(
            page.get_by_text("'from a colleague' (paper-constant-force) is on screen")
        ).to_be_visible(timeout=30_000)
        assert session.state.config == other.config
    finally:
        context.close()


def test_library_file_is_made_by_the_first_save_and_a_broken_one_is_reported(
    tmp_path: Path, warmed: object
) -> None:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state = SessionState(scenario_config("paper-variable-force"))
    path = tmp_path / "later.sqlite3"
    broken = tmp_path / "broken.sqlite3"
    broken.write_bytes(b"not a database, not at all" * 40)
    try:
        tab = SessionsTab(server, state, settings=LibrarySettings(path))  # type: ignore[arg-type]
        assert not path.exists()
        assert "No saved sessions yet" in tab.table.content
        tab.save_button.value = True
        assert path.exists() and [e.name for e in tab.entries] == [tab.name.value]
        bad = SessionsTab(server, state, settings=LibrarySettings(broken))  # type: ignore[arg-type]
        # the damage is reported, the server's path never shown to the client
        assert "the shared library" in bad.table.content
        assert str(tmp_path) not in bad.table.content
        bad.save_button.value = True
        assert bad.notifications[-1][0] == "Not done"
        assert "the shared library" in bad.notifications[-1][1]
        assert str(tmp_path) not in bad.notifications[-1][1]
    finally:
        state.close()
        server.stop()


@pytest.mark.parametrize(
    ("summary", "names"),
    [
        ({"recorded": {"force_rms": "x"}}, "summary.recorded.force_rms"),
        ({"recorded": {"ttr": True}}, "summary.recorded.ttr"),
        ({"recorded": {"k": 2.5}}, "summary.recorded.k"),
        ({"recorded": []}, "summary.recorded"),
        ({"martian": {}}, "unknown run"),
        ({"recorded": {"force_rms_typo": 1.0}}, "unknown key"),
    ],
)
def test_a_poisoned_summary_is_refused_and_nothing_is_saved(
    tab: SessionsTab, tmp_path: Path, summary: dict, names: str
) -> None:
    """A recording whose summary would break every later listing is refused whole."""
    result = run_session(
        scenario_config("recovering-patient").with_overrides({"session.iterations": 2})
    )
    log = write_recording_csv(result.ilic, tmp_path / "clinic.csv")
    row = tab.files.import_csv("clinic.csv", log.read_bytes())
    doc = json.loads(tab.library.need().load(row.id).to_json())
    tab.library.need().delete(row.id)
    tab.refresh()
    before = tab.library.path.read_bytes()
    doc["summary"] = summary
    tab.files.upload_session("poisoned.json", json.dumps(doc).encode())
    title, body = tab.notifications[-1]
    assert title == "Not done" and names in body, body
    assert tab.entries == []
    assert tab.library.path.read_bytes() == before


def test_library_modes_per_tab_and_read_only(tmp_path: Path, warmed: object) -> None:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state = SessionState(scenario_config("paper-variable-force"))
    shared = tmp_path / "shared.sqlite3"
    try:
        per_tab = LibrarySettings(shared, "per-tab")
        a = SessionsTab(server, state, settings=per_tab)  # type: ignore[arg-type]
        b = SessionsTab(server, state, settings=per_tab)  # type: ignore[arg-type]
        assert a.download_library.visible and a.save_button.visible
        a.save_button.value = True
        assert [e.name for e in a.entries] == [a.name.value] and not shared.exists()
        b.refresh_button.value = True
        assert b.entries == []  # the other tab's library is its own
        assert a.library.store is not None and a.library.path != b.library.path
        assert str(a.library.path) not in a.table.content
        writer = SessionsTab(server, state, settings=LibrarySettings(shared))  # type: ignore[arg-type]
        writer.save_button.value = True
        read_only = LibrarySettings(shared, "read-only")
        ro = SessionsTab(server, state, settings=read_only)  # type: ignore[arg-type]
        assert not ro.save_button.visible and not ro.delete_button.visible
        assert not ro.rename_button.visible and not ro.upload_csv.visible
        assert len(ro.entries) == 1
        before = shared.read_bytes()
        for action in (
            ro.save_current,
            lambda: ro.actions.delete(ro.selected_id()),
            lambda: ro.actions.rename(ro.selected_id(), "x"),
        ):
            with pytest.raises(StoreError, match="read-only"):
                action()
        ro.actions.load(ro.selected_id())  # loading and comparing stay
        assert shared.read_bytes() == before
        with pytest.raises(ConfigError, match="--library: 'open' is not a mode"):
            LibrarySettings(mode="open")
    finally:
        state.close()
        server.stop()


def test_default_name_follows_the_preset_and_the_time_of_the_save(
    tmp_path: Path, warmed: object
) -> None:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state = SessionState(scenario_config("paper-variable-force"))
    try:
        settings = LibrarySettings(tmp_path / "lib.sqlite3")
        tab = SessionsTab(server, state, settings=settings)  # type: ignore[arg-type]
        assert tab.name.value.startswith("paper-variable-force ")
        state.load(scenario_config("recovering-patient"))
        assert tab.name.value.startswith("recovering-patient ")
        tab.save_button.value = True
        assert tab.entries[0].name.startswith("recovering-patient ")
        tab.name.value = "Monday"  # a typed name stays
        state.load(scenario_config("paper-constant-force"))
        assert tab.name.value == "Monday"
    finally:
        state.close()
        server.stop()
