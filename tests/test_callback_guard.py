"""A callback that raises, in any tab of the dashboard, is said once in the browser tab's one
notification slot and logged with its traceback, and the server goes on serving.

A real server with every tab (the sidebar, *Sessions* with its *Patient twin* folder, *Cohort*
and the teacher's *Classroom*); the button is pressed over the protocol, as a browser does, so the
callback runs on viser's callback threads. What the callback calls is made to fail.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import WireClient, wait_until

import rehab_dashboard.dashboard.tabs.cohort as cohort_module
from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.app import ClientSession, Dashboard, extension_tabs
from rehab_dashboard.dashboard.tabs.cohort import CohortTab
from rehab_dashboard.dashboard.tabs.sessions import SessionsTab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.store import ENV_STORE, SessionStore


@pytest.fixture
def house(
    warmed: Config, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> Iterator[tuple[Dashboard, WireClient, ClientSession]]:
    """A dashboard with every tab, and the teacher's tab connected over the protocol."""
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))
    library = LibrarySettings(tmp_path / "lib.sqlite3")
    d = Dashboard(
        warmed, port=0, extensions=extension_tabs(library), plotly_after_s=0.0, classroom=True
    )
    client = None
    try:
        client = WireClient(d.ws_url)
        session = wait_until(lambda: next(iter(d.sessions.values()), None), timeout=30.0)
        assert session.state.wait_idle(30.0)
        yield d, client, session
    finally:
        if client is not None:
            client.close()
        d.stop()


def _tab(session: ClientSession, kind: type) -> Any:
    return next(t for t in session.gui.extensions if isinstance(t, kind))


def _boom(what: str) -> Callable[..., Any]:
    def fail(*_args: Any, **_kwargs: Any) -> Any:
        raise RuntimeError(f"broken on purpose ({what})")

    return fail


def _panel(d: Dashboard, s: ClientSession, mp: pytest.MonkeyPatch, tmp: Path) -> Any:
    mp.setattr(s.state, "load", _boom("panel"))  # what *Reset to preset* calls
    return s.gui.reset_preset


def _sessions(d: Dashboard, s: ClientSession, mp: pytest.MonkeyPatch, tmp: Path) -> Any:
    mp.setattr(SessionStore, "save", _boom("sessions"))  # the library fails under the save
    return _tab(s, SessionsTab).save_button


def _twin(d: Dashboard, s: ClientSession, mp: pytest.MonkeyPatch, tmp: Path) -> Any:
    tab = _tab(s, SessionsTab)
    tab.save_current()  # a session picked in *Saved session*, whose reading then fails
    mp.setattr(SessionStore, "load", _boom("twin"))
    return tab.twin.fit_button


def _cohort(d: Dashboard, s: ClientSession, mp: pytest.MonkeyPatch, tmp: Path) -> Any:
    tab = _tab(s, CohortTab)
    tab.path.value = str(tmp)
    mp.setattr(cohort_module, "read_cohort", _boom("cohort"))
    return tab.open_button


def _classroom(d: Dashboard, s: ClientSession, mp: pytest.MonkeyPatch, tmp: Path) -> Any:
    assert d.classroom is not None and s.member is not None
    mp.setattr(d.classroom, "hand_out", _boom("classroom"))
    return s.member.tab.hand_out


CASES = {
    "panel": _panel,
    "sessions": _sessions,
    "twin": _twin,
    "cohort": _cohort,
    "classroom": _classroom,
}


@pytest.mark.parametrize("tab", list(CASES))
def test_a_callback_that_raises_is_said_once_and_the_server_goes_on(
    house: tuple[Dashboard, WireClient, ClientSession],
    tab: str,
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    caplog: pytest.LogCaptureFixture,
) -> None:
    d, client, session = house
    notes = session.gui.notes
    button = CASES[tab](d, session, monkeypatch, tmp_path)
    before = len(notes.said)
    caplog.set_level(logging.ERROR)
    client.send({"type": "GuiUpdateMessage", "uuid": button._impl.uuid, "updates": {"value": True}})
    wait_until(lambda: len(notes.said) > before, timeout=20.0)
    time.sleep(0.5)  # nothing more comes of it
    said = ("Failed", f"RuntimeError: broken on purpose ({tab})")
    assert notes.said[before:] == [said]
    assert notes.shown == said  # delivered to the browser tab, in its one slot
    faults = [
        r
        for r in caplog.records
        if r.exc_info and str(r.exc_info[1]) == f"broken on purpose ({tab})"
    ]
    assert len(faults) == 1, [r.getMessage() for r in caplog.records]
    # the server goes on: the same tab's next edit runs, and a new tab is served
    kp = session.gui.bindings.by_key["controller.kp"]
    client.send({"type": "GuiUpdateMessage", "uuid": kp._impl.uuid, "updates": {"value": "14"}})
    wait_until(lambda: session.state.config.controller.kp == pytest.approx(14.0), timeout=20.0)
    assert client.close_code is None
    other = WireClient(d.ws_url)
    try:
        wait_until(lambda: len(d.sessions) == 2, timeout=30.0)
    finally:
        other.close()


def test_every_tab_says_what_it_has_to_say_in_one_slot(
    house: tuple[Dashboard, WireClient, ClientSession],
) -> None:
    _, _, session = house
    notes = session.gui.notes
    assert session.gui.feedback.notes is notes
    assert _tab(session, SessionsTab).notes is notes
    assert _tab(session, CohortTab).notes is notes
    assert session.member is not None and session.member.tab.notes is notes
