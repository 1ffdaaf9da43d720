"""``serve --store PATH`` points every tab's Sessions library at that file: the settings go from
the command line through ``serve`` and the dashboard to the tab a browser opens, and a save there
lands in that file."""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Any

import pytest
from conftest import WireClient, wait_until

import rehab_dashboard.dashboard.app as app
from rehab_dashboard.cli.main import main
from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.tabs.sessions import SessionsTab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.store import ENV_STORE, SessionStore


def test_serve_store_is_the_library_of_every_tab(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, warmed: Config
) -> None:
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))  # never the user's own
    target = tmp_path / "lib.sqlite3"
    seen: dict[str, Any] = {}
    real_serve = app.serve

    def on_ready(dashboard: app.Dashboard) -> None:
        client = WireClient(dashboard.ws_url)
        try:
            session = wait_until(lambda: next(iter(dashboard.sessions.values()), None), 30.0)
            assert session.state.wait_idle(30.0)
            tab = next(t for t in session.gui.extensions if isinstance(t, SessionsTab))
            seen["settings"] = dashboard.library
            seen["path"] = tab.library.path
            seen["saved"] = tab.save_current().name
        finally:
            client.close()
            signal.raise_signal(signal.SIGTERM)  # serve's own handler: it stops and returns

    def serve_until_ready(config: Config, **options: Any) -> int:
        return real_serve(config, ready=on_ready, **options)

    monkeypatch.setattr(app, "serve", serve_until_ready)
    args = ["serve", "--store", str(target), "--library-warn-mb", "20", "--port", "0"]
    assert main(args) == 0
    assert seen["settings"] == LibrarySettings(target, "shared", 20 * 2**20)
    assert seen["path"] == target
    assert [e.name for e in SessionStore(target).list()] == [seen["saved"]]
    assert not (tmp_path / "default.sqlite3").exists()
