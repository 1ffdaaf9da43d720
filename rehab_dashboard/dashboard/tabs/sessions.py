"""The *Sessions* tab of the dashboard: save, find, load, compare, download, upload, import.

The dashboard calls :func:`add_sessions_tab` for every browser tab (see
:data:`rehab_dashboard.dashboard.panel.sidebar.ExtensionTab`). The tab works on the session library
(:class:`~rehab_dashboard.library.store.SessionStore`; its file is :data:`STORE_PATH` when set by
:func:`configure`, else the default; it is created by the first save) and on the client's
:class:`~rehab_dashboard.dashboard.session.SessionState`:

* **Save this session**: name and note, *Save to library* (a taken name gets `` (2)``), *Download
  session file*, *Download HTML report*, *Download CSV (zip)* (metrics and traces, units in the
  headers), *Open session file* (an upload: a simulated session is loaded into the dashboard, a
  recording goes to the library and plays in the player), *Import recorded CSV* (judged by its
  own Fkd columns, else by the target stated in *Target of a log*; evaluated and saved to the
  library);
* **Library**: a search box, the saved sessions with date, scenario and headline metrics, the one
  picked: *Load into dashboard* (a recording plays back as recorded:
  :func:`~rehab_dashboard.library.replay.play_recording`), *Rename*, *Delete* (asks first),
  *Download its file*, *Download its report*;
* **Compare**: A (the session on screen, or a saved one) against a saved B, at an iteration: the
  config differences, the convergence curves and the force traces of that iteration overlaid,
  drawn in a *Comparison* tab of the plots panel (wider than the sidebar); *Download comparison
  report*.

The library is shared by every tab (``serve --library shared``, the default), private to each tab
(``per-tab``: a library of its own in a temporary file that goes with the tab, *Download this
library* sends it as a library file for ``serve --store`` or the ``library`` commands), or
``read-only``: sessions can be loaded, compared and downloaded, but not saved, imported, renamed or
deleted (the buttons are hidden and the server refuses the actions). No server file path is shown
to a client: the library is named by its kind, and paths in messages are replaced by that name.
The default session name is the preset of the session on screen and the time of the save.

A refused file or action leaves everything as it was and says why in a notification. viser runs
callbacks concurrently on its thread pool; one lock per tab serialises them. Every write to the
library is one transaction, so two tabs saving at once both land; the list is read again after
each action and by *Refresh*.
"""

from __future__ import annotations

import html
import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import viser

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.dashboard.panel.notices import notifier
from rehab_dashboard.dashboard.server.uploads import (
    UploadLimit,
    library_warning,
    limit_uploads,
)
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.dashboard.tabs.sessions_files import (
    MAX_LIBRARY_BYTES,
    MAX_UPLOAD_BYTES,
    FilesMixin,
    add_csv_import,
    set_value,
    tab_library,
)
from rehab_dashboard.dashboard.tabs.sessions_library import LibraryMixin
from rehab_dashboard.dashboard.tabs.sessions_twin import TwinPanel
from rehab_dashboard.dashboard.tabs.sessions_view import (
    CURRENT,
    MODE_NOTES,
    NONE,
    library_html,
    option,
    option_id,
)
from rehab_dashboard.library.compare import Comparison
from rehab_dashboard.library.store import (
    SessionStore,
    StoredSession,
    StoreError,
    default_store_path,
)
from rehab_dashboard.reporting.figures import PLOT_CONFIG

__all__ = [
    "LIBRARY_MODE", "LIBRARY_MODES", "LIBRARY_WARN_BYTES", "MAX_UPLOAD_BYTES", "PLOT_CONFIG",
    "STORE_PATH", "Colour", "SessionsTab", "add_sessions_tab", "configure", "library_html",
]  # fmt: skip

log = logging.getLogger(__name__)

STORE_PATH: Path | None = None
"""The library file the tab uses; None: :func:`rehab_dashboard.library.store.default_store_path`."""

LIBRARY_MODES = ("shared", "per-tab", "read-only")
"""How tabs share the session library (``serve --library``)."""

LIBRARY_MODE = "shared"
"""The mode of every tab built from now on (:func:`configure`)."""

_WHERE = {
    "shared": "the shared library",
    "per-tab": "this tab's library",
    "read-only": "the library (read-only)",
}

LIBRARY_WARN_BYTES: int | None = 500 * 2**20
"""Above this size the tab warns that the library is large (``serve --library-warn-mb``)."""


Colour = Literal["red", "green", "blue", "orange"]


def configure(
    *,
    store_path: str | Path | None = None,
    library: str = "shared",
    warn_mb: float | None = 500.0,
) -> None:
    """Choose the library file and mode of every tab built from now on (``serve --store PATH
    --library MODE``) and the size above which the tab warns (``--library-warn-mb``; None:
    never)."""
    global STORE_PATH, LIBRARY_MODE, LIBRARY_WARN_BYTES
    if library not in LIBRARY_MODES:
        raise ConfigError(
            f"--library: {library!r} is not a mode; allowed: {' | '.join(LIBRARY_MODES)}"
        )
    STORE_PATH = Path(store_path) if store_path is not None else None
    LIBRARY_MODE = library
    LIBRARY_WARN_BYTES = int(warn_mb * 2**20) if warn_mb is not None else None


def add_sessions_tab(
    client: viser.ClientHandle, state: SessionState, tabs: viser.GuiTabGroupHandle
) -> SessionsTab:
    """Add the *Sessions* tab to ``tabs`` for this client and its session state."""
    with tabs.add_tab("Sessions"):
        return SessionsTab(client, state)


class SessionsTab(FilesMixin, LibraryMixin):
    """The widgets and callbacks of one client's *Sessions* tab (see the module docstring)."""

    def __init__(
        self,
        client: viser.ClientHandle,
        state: SessionState,
        *,
        store: SessionStore | None = None,
        mode: str | None = None,
    ) -> None:
        self.client = client
        self.state = state
        self.mode = mode or LIBRARY_MODE
        """``shared``, ``per-tab`` or ``read-only`` (see the module docstring)."""
        if self.mode not in LIBRARY_MODES:
            raise ConfigError(f"library mode: {self.mode!r}; allowed: {' | '.join(LIBRARY_MODES)}")
        if self.mode == "per-tab" and store is None:
            store = SessionStore(tab_library(self, state))
        self._lock = threading.RLock()
        self.entries: list[StoredSession] = []
        self.comparison: Comparison | None = None
        self.notifications: list[tuple[str, str]] = []
        """``(title, body)`` of every notification shown (for tests and logs)."""
        self.store: SessionStore | None = store
        """The library, opened (and created) when first needed."""
        self.store_path = store.path if store is not None else (STORE_PATH or default_store_path())
        gui = client.gui

        writable = self.mode != "read-only"
        self._auto_name = self._default_name()
        with gui.add_folder("Save this session", expand_by_default=True):
            self.name = gui.add_text(
                "Session name",
                initial_value=self._auto_name,
                hint="unchanged, it follows the preset and takes the time of the save",
            )
            self.note = gui.add_text("Session note", initial_value="")
            self.save_button = gui.add_button("Save to library", icon=viser.Icon.DEVICE_FLOPPY)
            self.download_file = gui.add_button("Download session file", icon=viser.Icon.DOWNLOAD)
            self.download_report = gui.add_button(
                "Download HTML report", icon=viser.Icon.FILE_DOWNLOAD
            )
            self.download_csv = gui.add_button("Download CSV (zip)", icon=viser.Icon.TABLE_EXPORT)
            self.upload = gui.add_upload_button(
                "Open session file", icon=viser.Icon.UPLOAD, mime_type="application/json"
            )
            self.csv_import = add_csv_import(gui, visible=writable)
            self.upload_csv = self.csv_import.upload
            self.save_button.visible = writable
        with gui.add_folder("Library", expand_by_default=True):
            self.search = gui.add_text("Search saved", initial_value="")
            self.table = gui.add_html("")
            self.pick = gui.add_dropdown("Saved session", options=(NONE,))
            self.refresh_button = gui.add_button("Refresh list", icon=viser.Icon.REFRESH)
            self.load_button = gui.add_button("Load into dashboard", icon=viser.Icon.PLAYER_PLAY)
            self.new_name = gui.add_text("New name", initial_value="", visible=writable)
            self.rename_button = gui.add_button("Rename", icon=viser.Icon.PENCIL, visible=writable)
            self.delete_button = gui.add_button(
                "Delete", icon=viser.Icon.TRASH, color="red", visible=writable
            )
            self.download_library = gui.add_button(
                "Download this library",
                icon=viser.Icon.DATABASE_EXPORT,
                hint="the library file (open it with serve --store or the library commands)",
                visible=self.mode == "per-tab",
            )
            self.upload_library = gui.add_upload_button(
                "Open a library file",
                icon=viser.Icon.DATABASE_IMPORT,
                hint="a downloaded library: its sessions join this tab's",
                visible=self.mode == "per-tab",
            )
            self.mode_note = gui.add_markdown(MODE_NOTES[self.mode])
            self.get_file = gui.add_button("Download its session file", icon=viser.Icon.DOWNLOAD)
            self.get_report = gui.add_button("Download its report", icon=viser.Icon.FILE_DOWNLOAD)
        with gui.add_folder("Compare", expand_by_default=True) as self._compare_folder:
            self.compare_a = gui.add_dropdown("Compare A", options=(CURRENT,))
            self.compare_with = gui.add_dropdown("Compare B", options=(NONE,))
            self.iteration = gui.add_number(
                "Compare iteration",
                initial_value=state.config.session.iterations,
                min=1,
                max=1000,
                step=1,
            )
            self.compare_button = gui.add_button("Compare", icon=viser.Icon.ARROWS_DIFF)
            self.get_comparison = gui.add_button(
                "Download comparison report", icon=viser.Icon.FILE_DOWNLOAD
            )
            self.diff = gui.add_html("<p id='rehab-diff' style='font-size:12px'>—</p>")
        self.convergence_plot: viser.GuiPlotlyHandle | None = None  # see add_plots
        self.trace_plot: viser.GuiPlotlyHandle | None = None
        self.twin = TwinPanel(self)

        self._wire()
        limit_uploads(
            gui,
            [
                (self.upload, UploadLimit(MAX_UPLOAD_BYTES, "session file")),
                (self.upload_csv, UploadLimit(MAX_UPLOAD_BYTES, "CSV log")),
                (self.upload_library, UploadLimit(MAX_LIBRARY_BYTES, "library file")),
            ],
            lambda message: self._notify("Not done", message, "red"),
        )
        try:
            self.refresh()
        except StoreError as exc:
            self.table.content = (
                f"<p style='color:#b71c1c'>{html.escape(self._scrub(str(exc)))}</p>"
            )
        state.on_config(lambda _cfg: self._follow_preset())
        state.on_outcome(lambda _o: self._follow_preset())

    # -- wiring ----------------------------------------------------------------------------------

    def _wire(self) -> None:
        def cb(action: Callable[[], Any]) -> Callable[[viser.GuiEvent], None]:
            def run(_event: viser.GuiEvent) -> None:
                self._guarded(action)

            return run

        self.save_button.on_click(cb(lambda: self.save_current()))
        self.download_library.on_click(cb(self.send_library))
        self.download_file.on_click(cb(self.send_current_file))
        self.download_report.on_click(cb(self.send_current_report))
        self.download_csv.on_click(cb(self.send_current_csv))
        self.get_comparison.on_click(cb(self.send_comparison_report))
        self.upload.on_upload(
            lambda _e: self.upload_session(self.upload.value.name, self.upload.value.content)
        )
        up = self.upload_library
        up.on_upload(cb(lambda: self.open_library(up.value.name, up.value.content)))
        self.upload_csv.on_upload(
            lambda _e: self.upload_csv_log(
                self.upload_csv.value.name, self.upload_csv.value.content
            )
        )
        self.search.on_update(cb(self.refresh))
        self.refresh_button.on_click(cb(self.refresh))
        self.pick.on_update(cb(self._picked))
        self.load_button.on_click(cb(lambda: self.load(self.selected_id())))
        self.rename_button.on_click(
            cb(lambda: self.rename(self.selected_id(), self.new_name.value))
        )
        self.delete_button.on_click(cb(self._confirm_delete))
        self.get_file.on_click(cb(lambda: self.send_saved_file(self.selected_id())))
        self.get_report.on_click(cb(lambda: self.send_saved_report(self.selected_id())))
        self.compare_button.on_click(
            cb(
                lambda: self.compare(
                    option_id(self.compare_with.value),
                    int(self.iteration.value),
                    a=option_id(self.compare_a.value),
                )
            )
        )

    def _guarded(self, action: Callable[[], Any]) -> None:
        """Run a callback; a refusal becomes a notification and changes nothing."""
        try:
            with self._lock:
                action()
        except (ConfigError, StoreError, ValueError) as exc:
            self._notify("Not done", self._scrub(str(exc)), "red")
        except Exception as exc:  # keep the tab alive; log the details
            log.exception("sessions tab action failed")
            self._notify("Failed", self._scrub(f"{type(exc).__name__}: {exc}"), "red")

    def _scrub(self, text: str) -> str:
        """``text`` with the server's paths replaced by the library's name."""
        where = _WHERE[self.mode]
        for path in (self.store_path, self.store_path.parent, Path.home()):
            text = text.replace(str(path), where if path == self.store_path else "…")
        return text

    def _writable(self, what: str) -> SessionStore:
        if self.mode == "read-only":
            raise StoreError(f"{what}: the library is read-only here (serve --library read-only)")
        return self._need_store()

    def _notify(self, title: str, body: str, colour: Colour = "green") -> None:
        self.notifications.append((title, body))
        notifier(self.client).say(title, body, colour)  # the tab's one notification slot

    def _need_path(self) -> Path:
        """The library file of this tab (a per-tab library's own)."""
        return self.store.path if self.store is not None else self.store_path

    def _need_store(self) -> SessionStore:
        if self.store is None:
            self.store = SessionStore(self.store_path)
        return self.store

    # -- the session on screen (its name and result: FilesMixin) ---------------------------------
    def save_current(self) -> StoredSession:
        """Save the session on screen to the library (a taken name gets `` (2)``)."""
        row = self._writable("Save").save(self.current_session(), on_conflict="rename")
        self.state.owned.add(row.id)
        self.refresh(select=row.id)
        self._notify("Saved", f"{row.name!r} is in the library (#{row.id}).")
        return row

    # -- the library -----------------------------------------------------------------------------
    def refresh(self, select: int | None = None) -> list[StoredSession]:
        """Read the library again and redraw its table and the two pickers."""
        if self.store is None and not self.store_path.exists():
            self.entries = []  # nothing saved yet: no file is made until the first save
        else:
            self.entries = self._need_store().list(self.search.value)
        skipped = self.store.skipped if self.store is not None else []
        self.table.content = (
            library_warning(self._need_path(), LIBRARY_WARN_BYTES)
            + library_html(self.entries, _WHERE[self.mode])
            + (
                "<p style='font-size:11px;color:#a33'>"
                + html.escape(
                    self._scrub(
                        f"Skipped {len(skipped)} damaged row(s): " + "; ".join(skipped)[:300]
                    )
                )
                + "</p>"
                if skipped
                else ""
            )
        )
        options = tuple(option(e) for e in self.entries) or (NONE,)
        keep = select if select is not None else option_id(self.pick.value)
        chosen = next((o for o in options if option_id(o) == keep), options[0])
        self.pick.options = options
        set_value(self.pick, chosen)
        first = option_id(self.compare_a.value)
        a_options = (CURRENT, *(o for o in options if o != NONE))
        self.compare_a.options = a_options
        found = [o for o in a_options if first is not None and option_id(o) == first]
        set_value(self.compare_a, found[0] if found else CURRENT)
        other = option_id(self.compare_with.value)
        self.compare_with.options = options
        set_value(self.compare_with, next((o for o in options if option_id(o) == other), chosen))
        self._picked()
        return self.entries

    def _picked(self) -> None:
        sid = option_id(self.pick.value)
        entry = next((e for e in self.entries if e.id == sid), None)
        set_value(self.new_name, entry.name if entry else "")

    def selected_id(self) -> int | None:
        """The id of the session picked in *Saved session*."""
        return option_id(self.pick.value)
