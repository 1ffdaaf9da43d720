"""The files of the *Sessions* tab. Out: the session on screen as a file, a report or CSV, and a
per-tab library as a library file. In: a session file (a simulation is loaded, a recording goes
to the library and plays) and a recorded CSV (evaluated, saved).

:class:`SessionFiles` is a part of :class:`~rehab_dashboard.dashboard.tabs.sessions.SessionsTab`,
handed the tab's client, session, library, notification slot and the widgets of the session on
screen (its name, note and iteration, the CSV import's target), and what redraws the library's
list after a file went into it.
"""

from __future__ import annotations

import html
import tempfile
from collections.abc import Callable
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.core.words import numbered
from rehab_dashboard.dashboard.server.uploads import too_large
from rehab_dashboard.dashboard.tabs.sessions_store import TabLibrary, snapshot
from rehab_dashboard.library.io import session_from_bytes, session_from_result
from rehab_dashboard.library.replay import RECORDED, RecordedResult, play_recording
from rehab_dashboard.library.store import SessionStore, StoreError

if TYPE_CHECKING:
    import viser

    from rehab_dashboard.core.simulation import SessionResult
    from rehab_dashboard.dashboard.panel.notices import Guard, Notifier
    from rehab_dashboard.dashboard.session import SessionState
    from rehab_dashboard.library.io import SavedSession
    from rehab_dashboard.library.store import StoredSession

__all__ = [
    "FROM_FILE",
    "MAX_LIBRARY_BYTES",
    "MAX_UPLOAD_BYTES",
    "CsvImport",
    "SessionFiles",
    "SessionForm",
    "add_csv_import",
    "default_name",
    "safe_filename",
    "send_download",
    "set_value",
]


def safe_filename(name: str, suffix: str) -> str:
    """``name`` as a download's file name (letters, digits, ``-_.``) with ``suffix``."""
    keep = "".join(c if c.isalnum() or c in "-_." else "_" for c in name.strip())
    return (keep.strip("._") or "session") + suffix


def set_value(handle: Any, value: Any) -> None:
    """Set a widget's value (fires its callbacks in this thread)."""
    handle.value = value


MAX_UPLOAD_BYTES = 50 * 2**20
"""The largest session file or CSV log the tab takes: the command line's limit (``--max-mb``)."""
MAX_LIBRARY_BYTES = 200 * 2**20
"""The largest library file the tab opens (a per-tab library downloaded before)."""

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


class SessionForm(NamedTuple):
    """The widgets of the session on screen in the *Sessions* tab."""

    name: Any
    """*Session name* (unchanged, it follows the preset and the time of the save)."""
    note: Any
    """*Session note*."""
    iteration: Any
    """*Compare iteration* (set to a loaded session's last)."""
    csv_import: CsvImport
    """*Import recorded CSV* and its target."""


def default_name(state: SessionState) -> str:
    """The name of a session nobody named: the preset of ``state``'s config and the time now."""
    return f"{state.config.scenario} {datetime.now().strftime('%Y-%m-%d %H:%M')}"


def send_download(client: viser.ClientHandle, notes: Notifier, filename: str, data: bytes) -> None:
    """Send ``data`` to ``client``'s page as the download ``filename``, and say so."""
    client.send_file_download(filename, data, save_immediately=True)
    notes.say("Download", f"{filename} ({len(data) / 1024:.0f} kB)")


class SessionFiles:
    """The tab's files of the session on screen and of its library (see the module docstring).

    Args:
        client: The tab's viser client (downloads).
        state: The tab's session.
        library: The tab's library.
        notes: The tab's notification slot.
        guard: Runs what an upload does (a refusal said, nothing changed).
        form: The widgets of the session on screen.
        refresh: Redraws the library's list, selecting the session of the id given.
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        state: SessionState,
        library: TabLibrary,
        notes: Notifier,
        guard: Guard,
        form: SessionForm,
        refresh: Callable[..., object],
    ) -> None:
        self.client = client
        self.state = state
        self.library = library
        self._notes = notes
        self._guard = guard
        self.form = form
        self._refresh = refresh
        self._auto_name = str(form.name.value)
        """The name the tab gave (not typed): it follows the preset."""

    # -- files in --------------------------------------------------------------------------------
    def upload_session(self, filename: str, content: bytes) -> None:
        """What *Open session file* does: :meth:`open_file`, a refusal said."""
        self._guard.run(lambda: self.open_file(filename, content))

    def upload_csv_log(self, filename: str, content: bytes) -> None:
        """What *Import recorded CSV* does: :meth:`import_csv`, a refusal said."""
        self._guard.run(lambda: self.import_csv(filename, content))

    def open_file(self, filename: str, content: bytes) -> SavedSession:
        """An uploaded session file: a simulation is loaded; a recording is saved to the library
        (unless it is read-only) and played back."""
        if len(content) > MAX_UPLOAD_BYTES:
            raise ValueError(too_large("session file", filename, len(content), MAX_UPLOAD_BYTES))
        saved = session_from_bytes(content, source=filename or "upload")
        if saved.kind == "recording":
            if self.library.mode != "read-only":
                row = self.library.writable("A recording").save(saved, on_conflict="rename")
                self._refresh(select=row.id)
            self.play(saved)  # says so
            return saved
        self.load_config(saved)
        self._notes.say("Opened", f"{saved.name!r} ({saved.config.scenario}) is on screen.")
        return saved

    def play(self, saved: SavedSession) -> RecordedResult:
        """Put a recording in the player: the arm moves along its q, the plots show its traces
        and its evaluation, the iteration slider steps its repetitions
        (:func:`~rehab_dashboard.library.replay.play_recording`); no recompute."""
        shown = play_recording(saved)
        self.state.show(shown, shown.status_line())
        set_value(self.form.name, saved.name)
        set_value(self.form.note, saved.note)
        repetitions = len(shown.runs[RECORDED].iterations)
        set_value(self.form.iteration, repetitions)
        n = numbered(repetitions, "repetition")
        self._notes.say("Loaded", f"{saved.name!r} is in the player: a recording of {n}.")
        return shown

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
        self.library.writable("Import")
        csv_import = self.form.csv_import
        chosen = csv_import.target.value
        target = None if chosen == FROM_FILE else (chosen, float(csv_import.amplitude.value))
        try:
            saved, result = import_bytes(
                content, self.state.config, source=filename or "upload.csv", target=target
            )
        except MissingTarget as exc:
            raise ValueError(f"{exc}: choose it in *Target of a log* and import again") from None
        row = self.library.writable("Import").save(saved, on_conflict="rename")
        self._refresh(select=row.id)
        n = len(result.runs["recorded"].iterations)
        found = recorded_target(saved.recording, result.config) if saved.recording else None
        said = (
            f"{row.name!r}: {numbered(n, 'repetition')}; {found.describe() if found else ''}; "
            f"judged by {describe_rules(result.config)}; "
            f"next target {next_target(result):.3f} N·m."
        )
        csv_import.said.content = f"<p style='font-size:12px'>{html.escape(said)}</p>"
        self._notes.say("Recording imported", said)
        return row

    def load_config(self, saved: SavedSession) -> None:
        """Put ``saved`` on screen: its config in the dashboard, its name and note here."""
        self.state.load(saved.config)
        set_value(self.form.name, saved.name)
        set_value(self.form.note, saved.note)
        set_value(self.form.iteration, saved.config.session.iterations)

    # -- the session on screen: its name and its result ------------------------------------------
    def default_name(self) -> str:
        """The preset of the session on screen and the time now."""
        return default_name(self.state)

    def follow_preset(self) -> None:
        """Keep an untouched session name on the preset of the session on screen."""
        if self.form.name.value in (self._auto_name, ""):  # no lock: this runs on the worker
            self._auto_name = self.default_name()
            set_value(self.form.name, self._auto_name)

    def _save_name(self) -> str:
        typed = str(self.form.name.value).strip()
        if typed in (self._auto_name, ""):  # the default: the preset and the time of the save
            self._auto_name = self.default_name()
            set_value(self.form.name, self._auto_name)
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
            result, self._save_name(), note=self.form.note.value, recording=recording
        )

    def send_current_file(self) -> None:
        """Send the session on screen as a session file download."""
        saved = self.current_session()
        self.send(safe_filename(saved.name, ".json"), saved.to_json().encode("utf-8"))

    def send_current_report(self) -> None:
        """Send the HTML report of the session on screen."""
        from rehab_dashboard.reporting.report import session_html

        saved = self.current_session()
        text = session_html(self.current_result(), saved=saved)
        self.send(safe_filename(saved.name, ".html"), text.encode("utf-8"))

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
        self.send(safe_filename(saved.name, ".zip"), buffer.getvalue())

    def send(self, filename: str, content: bytes) -> None:
        """Send ``content`` as the download ``filename`` (:func:`send_download`)."""
        send_download(self.client, self._notes, filename, content)

    def open_library(self, filename: str, content: bytes) -> int:
        """A downloaded library file (``per-tab``): its sessions join this tab's library (a name
        already there gets `` (2)``); nothing of the tab's is replaced. Returns how many."""
        if self.library.mode != "per-tab":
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
        store = self.library.writable("Open a library")
        rows = [store.save(saved, on_conflict="rename") for saved in sessions]
        self.state.owned.update(r.id for r in rows)
        self._refresh(select=rows[-1].id if rows else None)
        self._notes.say("Opened", f"{len(rows)} session(s) of {filename!r} joined this library.")
        return len(rows)

    def send_library(self) -> None:
        """Send this tab's library as a library file (``per-tab``)."""
        if self.library.mode != "per-tab":
            raise StoreError("only a per-tab library is downloaded (serve --library per-tab)")
        store = self.library.need()
        if not store.path.exists():
            raise StoreError("this tab's library is empty: save a session first")
        stamp = datetime.now().strftime("%Y-%m-%d_%H%M")
        self.send(f"rehab-library_{stamp}.sqlite", snapshot(store.path))
