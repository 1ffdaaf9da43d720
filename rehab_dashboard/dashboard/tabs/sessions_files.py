"""The files of the *Sessions* tab. Out: the session on screen as a file, a report or CSV, the
last comparison's report, and a per-tab library as a library file. In: a session file (a
simulation is loaded, a recording goes to the library and plays) and a recorded CSV (evaluated,
saved).

A mixin of :class:`~rehab_dashboard.dashboard.tabs.sessions.SessionsTab`. Also where a per-tab
library lives: a RAM-backed folder when the system has one (``/dev/shm``), else the temporary
folder.
"""

from __future__ import annotations

import atexit
import html
import shutil
import tempfile
import threading
import weakref
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.core.words import numbered
from rehab_dashboard.dashboard.server.uploads import too_large
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.library.io import session_from_bytes, session_from_result
from rehab_dashboard.library.replay import RecordedResult
from rehab_dashboard.library.store import SessionStore, StoreError

if TYPE_CHECKING:
    from collections.abc import Callable

    import viser

    from rehab_dashboard.core.simulation import SessionResult
    from rehab_dashboard.dashboard.session import SessionState
    from rehab_dashboard.library.compare import Comparison
    from rehab_dashboard.library.io import SavedSession
    from rehab_dashboard.library.store import SessionStore, StoredSession

__all__ = [
    "FROM_FILE",
    "MAX_LIBRARY_BYTES",
    "MAX_UPLOAD_BYTES",
    "CsvImport",
    "FilesMixin",
    "add_csv_import",
    "memory_dir",
    "safe_filename",
    "set_value",
    "snapshot",
    "tab_library",
    "writable_dir",
]


def safe_filename(name: str, suffix: str) -> str:
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in name.strip())
    return (keep.strip("._") or "session") + suffix


def memory_dir() -> str | None:
    """A RAM-backed folder for per-tab libraries when the system has one."""
    shm = Path("/dev/shm")
    return str(shm) if shm.is_dir() and writable_dir(shm) else None


_TAB_LIBRARIES: dict[tuple[str, str], Path] = {}
"""The per-tab libraries of tabs with a key, by (role, key): kept while the server runs, so that
a reload of the tab finds its library again (removed when the process ends)."""
_TAB_LIBRARIES_LOCK = threading.Lock()


def _remove_tab_libraries() -> None:
    for path in _TAB_LIBRARIES.values():
        shutil.rmtree(path.parent, ignore_errors=True)


atexit.register(_remove_tab_libraries)


def tab_library(tab: object, state: SessionState) -> Path:
    """The file of a per-tab library: the tab key's own (found again on a reload), or one that
    goes with the tab when it has no key."""
    if state.tab is None:
        private = Path(tempfile.mkdtemp(prefix="rehab-tab-", dir=memory_dir()))
        weakref.finalize(tab, shutil.rmtree, private, True)
        return private / "library.sqlite"
    with _TAB_LIBRARIES_LOCK:
        key = (state.role, state.tab)
        if key not in _TAB_LIBRARIES:
            private = Path(tempfile.mkdtemp(prefix="rehab-tab-", dir=memory_dir()))
            _TAB_LIBRARIES[key] = private / "library.sqlite"
        return _TAB_LIBRARIES[key]


def writable_dir(path: Path) -> bool:
    import os

    return os.access(path, os.W_OK | os.X_OK)


def snapshot(path: Path) -> bytes:
    """A consistent copy of a SQLite library file (its backup API), as bytes."""
    import sqlite3

    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "library.sqlite"
        src = sqlite3.connect(path)
        dst = sqlite3.connect(copy)
        try:
            src.backup(dst)
        finally:
            dst.close()
            src.close()
        return copy.read_bytes()


def set_value(handle: Any, value: Any) -> None:
    """Set a widget's value (fires its callbacks in this thread)."""
    handle.value = value


MAX_UPLOAD_BYTES = 50 * 2**20
MAX_LIBRARY_BYTES = 200 * 2**20
"""The largest library file the tab opens (a per-tab library downloaded before)."""
"""The largest session file or CSV log the tab takes: the command line's limit (``--max-mb``)."""

FROM_FILE = "the file's Fkd columns"
"""*Target of a log*: judge by the file's own target; a log without one is refused."""


class CsvImport(NamedTuple):
    """The widgets of *Import recorded CSV*: the upload, the target stated for a log without
    Fkd1/Fkd2 columns, and the line that says what the last import was judged by."""

    upload: Any
    target: Any
    amplitude: Any
    said: Any


def add_csv_import(gui: Any, *, visible: bool) -> CsvImport:
    """Add *Import recorded CSV* with its target fields to the open folder of ``gui``."""
    import viser

    upload = gui.add_upload_button(
        "Import recorded CSV", icon=viser.Icon.TABLE_IMPORT, mime_type="text/csv", visible=visible
    )
    target = gui.add_dropdown(
        "Target of a log",
        options=(FROM_FILE, "constant", "sinusoidal"),
        initial_value=FROM_FILE,
        hint="the target a log without Fkd1/Fkd2 columns ran at (one with them is judged by them)",
        visible=visible,
    )
    amplitude = gui.add_number(
        "Its amplitude [N·m]", initial_value=1.0, min=0.001, max=50.0, step=0.001, visible=visible
    )
    said = gui.add_html("", visible=visible)
    return CsvImport(upload, target, amplitude, said)


class FilesMixin:
    """The tab's downloads (see the module docstring)."""

    client: viser.ClientHandle
    state: SessionState
    name: Any
    note: Any
    iteration: Any
    mode: str
    comparison: Comparison | None
    csv_import: CsvImport

    _auto_name: str
    play: Callable[[SavedSession], RecordedResult]
    """Put a recording in the player (:class:`~.sessions_library.LibraryMixin`)."""

    def _need_store(self) -> SessionStore:
        raise NotImplementedError

    def _notify(self, title: str, body: str, colour: Any = "green") -> None:
        raise NotImplementedError

    def _guarded(self, action: Callable[[], Any]) -> None:
        raise NotImplementedError

    def _writable(self, what: str) -> SessionStore:
        raise NotImplementedError

    def refresh(self, select: int | None = None) -> list[StoredSession]:
        raise NotImplementedError

    # -- files in --------------------------------------------------------------------------------
    def upload_session(self, filename: str, content: bytes) -> None:
        """What *Open session file* does: :meth:`open_file`, a refusal notified."""
        self._guarded(lambda: self.open_file(filename, content))

    def upload_csv_log(self, filename: str, content: bytes) -> None:
        """What *Import recorded CSV* does: :meth:`import_csv`, a refusal notified."""
        self._guarded(lambda: self.import_csv(filename, content))

    def open_file(self, filename: str, content: bytes) -> SavedSession:
        """An uploaded session file: a simulation is loaded; a recording is saved to the library
        (unless it is read-only) and played back."""
        if len(content) > MAX_UPLOAD_BYTES:
            raise ValueError(too_large("session file", filename, len(content), MAX_UPLOAD_BYTES))
        saved = session_from_bytes(content, source=filename or "upload")
        if saved.kind == "recording":
            if self.mode != "read-only":
                row = self._writable("A recording").save(saved, on_conflict="rename")
                self.refresh(select=row.id)
            self.play(saved)  # says so
            return saved
        self._load_config(saved)
        self._notify("Opened", f"{saved.name!r} ({saved.config.scenario}) is on screen.")
        return saved

    def import_csv(self, filename: str, content: bytes) -> StoredSession:
        """An uploaded CSV log: evaluate its repetitions and save it to the library.

        Judged by the file's own target, else by the one stated in *Target of a log*; the tab's
        fuzzy rules and robot judge it. What was taken from where is said below the button.
        """
        from rehab_dashboard.library.importer import (
            MissingTarget,
            import_bytes,
            next_target,
            recorded_target,
        )
        from rehab_dashboard.library.recorded_target import describe_rules

        if len(content) > MAX_UPLOAD_BYTES:
            raise ValueError(too_large("CSV log", filename, len(content), MAX_UPLOAD_BYTES))
        self._writable("Import")
        chosen = self.csv_import.target.value
        target = None if chosen == FROM_FILE else (chosen, float(self.csv_import.amplitude.value))
        try:
            saved, result = import_bytes(
                content, self.state.config, source=filename or "upload.csv", target=target
            )
        except MissingTarget as exc:
            raise ValueError(f"{exc}: choose it in *Target of a log* and import again") from None
        row = self._writable("Import").save(saved, on_conflict="rename")
        self.refresh(select=row.id)
        n = len(result.runs["recorded"].iterations)
        found = recorded_target(saved.recording, result.config) if saved.recording else None
        said = (
            f"{row.name!r}: {numbered(n, 'repetition')}; {found.describe() if found else ''}; "
            f"judged by {describe_rules(result.config)}; "
            f"next target {next_target(result):.3f} N·m."
        )
        self.csv_import.said.content = f"<p style='font-size:12px'>{html.escape(said)}</p>"
        self._notify("Recording imported", said)
        return row

    def _load_config(self, saved: SavedSession) -> None:
        self.state.load(saved.config)
        set_value(self.name, saved.name)
        set_value(self.note, saved.note)
        set_value(self.iteration, saved.config.session.iterations)

    # -- the session on screen: its name and its result ------------------------------------------
    def _default_name(self) -> str:
        return f"{self.state.config.scenario} {datetime.now().strftime('%Y-%m-%d %H:%M')}"

    def _follow_preset(self) -> None:
        """Keep an untouched session name on the preset of the session on screen."""
        if self.name.value in (self._auto_name, ""):  # no lock: this runs on the worker
            self._auto_name = self._default_name()
            set_value(self.name, self._auto_name)

    def _save_name(self) -> str:
        typed = str(self.name.value).strip()
        if typed in (self._auto_name, ""):  # the default: the preset and the time of the save
            self._auto_name = self._default_name()
            set_value(self.name, self._auto_name)
            return self._auto_name
        return typed

    def current_result(self) -> SessionResult:
        """The result of the config on screen (computed now if the dashboard is still busy)."""
        cfg = self.state.config
        shown = self.state.result
        if shown is not None and shown.config == cfg:
            return shown
        return run_session(cfg)

    def current_session(self) -> SavedSession:
        """The session on screen, with the name and note typed in the tab (a recording played
        back stays a recording, with its repetitions)."""
        result = self.current_result()
        recording = result.saved.recording if isinstance(result, RecordedResult) else None
        return session_from_result(
            result, self._save_name(), note=self.note.value, recording=recording
        )

    def send_current_file(self) -> None:
        """Send the session on screen as a session file download."""
        saved = self.current_session()
        self._send(safe_filename(saved.name, ".json"), saved.to_json().encode("utf-8"))

    def send_current_report(self) -> None:
        """Send the HTML report of the session on screen."""
        from rehab_dashboard.reporting.report import session_html

        saved = self.current_session()
        text = session_html(self.current_result(), saved=saved)
        self._send(safe_filename(saved.name, ".html"), text.encode("utf-8"))

    def send_current_csv(self) -> None:
        """Send the metrics and traces of the session on screen as CSV files in a zip."""
        import tempfile
        import zipfile
        from io import BytesIO

        from rehab_dashboard.library.export import write_csv_dir

        saved = self.current_session()
        buffer = BytesIO()
        with tempfile.TemporaryDirectory() as tmp:
            paths = write_csv_dir(self.current_result(), tmp)
            with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as zf:
                for path in paths:
                    zf.write(path, arcname=path.name)
                zf.writestr("session.json", saved.to_json())
        self._send(safe_filename(saved.name, ".zip"), buffer.getvalue())

    def send_comparison_report(self) -> None:
        """Send the HTML report of the last comparison."""
        from rehab_dashboard.reporting.report import comparison_html

        if self.comparison is None:
            raise StoreError("compare two sessions first")
        cmp = self.comparison
        name = safe_filename(f"{cmp.a_label} vs {cmp.b_label}", ".html")
        self._send(name, comparison_html(cmp).encode("utf-8"))

    def _send(self, filename: str, content: bytes) -> None:
        self.client.send_file_download(filename, content, save_immediately=True)
        self._notify("Download", f"{filename} ({len(content) / 1024:.0f} kB)")

    def open_library(self, filename: str, content: bytes) -> int:
        """A downloaded library file (``per-tab``): its sessions join this tab's library (a name
        already there gets `` (2)``); nothing of the tab's is replaced. Returns how many."""
        if self.mode != "per-tab":
            raise StoreError("a library file is opened into a per-tab library only")
        if len(content) > MAX_LIBRARY_BYTES:
            raise ValueError(too_large("library file", filename, len(content), MAX_LIBRARY_BYTES))
        if not content.startswith(b"SQLite format 3\x00"):
            raise StoreError(f"{filename!r} is not a library file (a SQLite database)")
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "opened.sqlite"
            path.write_bytes(content)
            other = SessionStore(path)
            if other.integrity_check() != "ok":
                raise StoreError(f"{filename!r} is damaged (SQLite integrity check failed)")
            sessions = [other.load(e.id) for e in other.list()]
        store = self._writable("Open a library")
        rows = [store.save(saved, on_conflict="rename") for saved in sessions]
        self.state.owned.update(r.id for r in rows)
        self.refresh(select=rows[-1].id if rows else None)
        self._notify("Opened", f"{len(rows)} session(s) of {filename!r} joined this library.")
        return len(rows)

    def send_library(self) -> None:
        """Send this tab's library as a library file (``per-tab``)."""
        if self.mode != "per-tab":
            raise StoreError("only a per-tab library is downloaded (serve --library per-tab)")
        store = self._need_store()
        if not store.path.exists():
            raise StoreError("this tab's library is empty: save a session first")
        stamp = datetime.now().strftime("%Y-%m-%d_%H%M")
        self._send(f"rehab-library_{stamp}.sqlite", snapshot(store.path))
