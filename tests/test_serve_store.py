"""``serve --store PATH`` points every tab's Sessions library at that file."""

from __future__ import annotations

from pathlib import Path

import rehab_dashboard.dashboard.app as app
import rehab_dashboard.dashboard.tabs.sessions as gui_sessions
from rehab_dashboard.cli.main import main


def test_serve_store_configures_the_library(monkeypatch, tmp_path):
    seen: dict[str, object] = {}

    # the server itself is tested in test_serve.py
    def fake_serve(config, *, host, port, **_access):
        seen["store"] = gui_sessions.STORE_PATH
        seen["port"] = port
        return 0

    monkeypatch.setattr(app, "serve", fake_serve)
    monkeypatch.setattr(gui_sessions, "STORE_PATH", None)
    target = tmp_path / "lib.sqlite3"
    assert main(["serve", "--store", str(target), "--port", "8123"]) == 0
    assert seen == {"store": Path(target), "port": 8123}
