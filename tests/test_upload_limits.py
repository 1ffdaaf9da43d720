"""The Sessions tab's uploads: refused by declared size before viser buffers a byte, cut off when
a client sends more than it declared; a library over the set size warns."""

from __future__ import annotations

import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
import viser
from conftest import WireClient, wait_until

from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.dashboard.tabs.sessions import MAX_UPLOAD_BYTES, SessionsTab, add_sessions_tab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.io import session_from_result
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.store import ENV_STORE


@pytest.fixture(autouse=True)
def _private_default_library(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))


@pytest.fixture
def served(tmp_path: Path, warmed: object) -> Iterator[tuple[viser.ViserServer, SessionsTab]]:
    """A Sessions tab on a real server (``warmed``: compiled first, without a time limit)."""
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state = SessionState(scenario_config("paper-variable-force"))
    settings = LibrarySettings(tmp_path / "lib.sqlite3")
    try:
        assert state.wait_idle(30)
        group = server.gui.add_tab_group()
        tab = add_sessions_tab(server, state, group, settings=settings)  # type: ignore[arg-type]
        yield server, tab
    finally:
        state.close()
        server.stop()


def _start(button: object, size: int, parts: int, name: str = "big.json") -> dict[str, object]:
    return {
        "type": "FileTransferStartUpload",
        "source_component_uuid": button._impl.uuid,  # type: ignore[attr-defined]
        "transfer_uuid": str(uuid.uuid4()),
        "filename": name,
        "mime_type": "application/json",
        "part_count": parts,
        "size_bytes": size,
    }


def _part(start: dict[str, object], index: int, content: bytes) -> dict[str, object]:
    return {
        "type": "FileTransferPart",
        "source_component_uuid": start["source_component_uuid"],
        "transfer_uuid": start["transfer_uuid"],
        "part_index": index,
        "content": content,
    }


def test_an_announced_size_over_the_limit_is_refused_before_any_part(served) -> None:
    server, tab = served
    client = WireClient(f"ws://127.0.0.1:{server.get_port()}")
    try:
        for button, what in ((tab.upload, "session file"), (tab.upload_csv, "CSV log")):
            start = _start(button, 210 * 2**20, 210, name="huge.bin")
            client.send(start)
            client.send(_part(start, 0, b"x" * 2**20))  # parts of a refused transfer: dropped
            wait_until(lambda w=what: any(w in body for _, body in tab.notifications))
            title, body = tab.notifications[-1]
            assert title == "Not done"
            assert "'huge.bin' is 210.0 MB; allowed: up to 50 MB" in body
        time.sleep(0.2)
        assert server.gui._current_file_upload_states == {}
        assert tab.entries == []
    finally:
        client.close()


def test_a_client_sending_more_than_it_announced_is_cut_off(served) -> None:
    server, tab = served
    client = WireClient(f"ws://127.0.0.1:{server.get_port()}")
    try:
        states = server.gui._current_file_upload_states
        start = _start(tab.upload, 1000, 3)
        client.send(start)
        wait_until(lambda: start["transfer_uuid"] in states)
        for i in range(3):
            client.send(_part(start, i, b"y" * 2**20))
        wait_until(lambda: any("more than the 1000 bytes" in b for _, b in tab.notifications))
        assert start["transfer_uuid"] not in states
        time.sleep(0.2)
        assert states == {}
    finally:
        client.close()


def test_an_announced_small_file_still_goes_through(served) -> None:
    server, tab = served
    result = run_session(scenario_config("paper-variable-force"))
    content = session_from_result(result, name="ok").to_json().encode()
    client = WireClient(f"ws://127.0.0.1:{server.get_port()}")
    try:
        start = _start(tab.upload, len(content), 1, name="ok.json")
        client.send(start)
        client.send(_part(start, 0, content))
        wait_until(lambda: any(t == "Opened" for t, _ in tab.notifications), timeout=20.0)
    finally:
        client.close()


def test_direct_calls_with_too_much_content_are_refused(served) -> None:
    _server, tab = served
    big = b"0" * (MAX_UPLOAD_BYTES + 1)
    tab.files.upload_session("x.json", big)
    tab.files.upload_csv_log("x.csv", big)
    bodies = [b for t, b in tab.notifications if t == "Not done"]
    assert len(bodies) == 2
    assert all("allowed: up to 50 MB" in b for b in bodies)


def test_a_library_over_the_set_size_warns(tmp_path: Path, warmed: object) -> None:
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    state = SessionState(scenario_config("paper-variable-force"))
    path = tmp_path / "lib.sqlite3"
    try:
        assert state.wait_idle(30)
        small = LibrarySettings.from_options(store=path, warn_mb=0.01)  # 10 kB
        group = server.gui.add_tab_group()
        tab = add_sessions_tab(server, state, group, settings=small)  # type: ignore[arg-type]
        assert "rehab-library-warning" not in tab.table.content  # no library yet
        tab.save_current()
        assert path.stat().st_size > 0.01 * 2**20
        assert "rehab-library-warning" in tab.table.content
        assert "over the 0.01 MB set" in tab.table.content
        never = LibrarySettings.from_options(store=path, warn_mb=None)
        group = server.gui.add_tab_group()
        quiet = add_sessions_tab(server, state, group, settings=never)  # type: ignore[arg-type]
        assert "rehab-library-warning" not in quiet.table.content
    finally:
        state.close()
        server.stop()
