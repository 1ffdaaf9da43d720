"""The *Sessions* tab of the dashboard: save, find, load, compare, download, upload, import.

The dashboard calls :func:`add_sessions_tab` for every browser tab (see
:data:`rehab_dashboard.dashboard.panel.sidebar.ExtensionTab`), with the server's
:class:`~rehab_dashboard.dashboard.tabs.sessions_store.LibrarySettings`. The tab works on the
session library (:class:`~rehab_dashboard.library.store.SessionStore`; its file is the settings'
``store_path``, else the default; it is created by the first save) and on the client's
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

The tab is composed of parts, each handed what it needs:
:class:`~rehab_dashboard.dashboard.tabs.sessions_store.TabLibrary` (the library and its rules),
:class:`~rehab_dashboard.dashboard.tabs.sessions_files.SessionFiles` (files in and out),
:class:`~rehab_dashboard.dashboard.tabs.sessions_library.SavedActions` (what is done with a saved
session), :class:`~rehab_dashboard.dashboard.tabs.sessions_compare.Comparing` and
:class:`~rehab_dashboard.dashboard.tabs.sessions_twin.TwinPanel`.

A refused file or action leaves everything as it was and says why in a notification (the
browser tab's one slot, :class:`~rehab_dashboard.dashboard.panel.notices.Guard`). viser runs
callbacks concurrently on its thread pool; one lock per tab serialises them. Every write to the
library is one transaction, so two tabs saving at once both land; the list is read again after
each action and by *Refresh*.
"""

from __future__ import annotations

import html
import logging
import threading

import viser

from rehab_dashboard.dashboard.panel.notices import Guard, Notifier
from rehab_dashboard.dashboard.server.uploads import (
    UploadLimit,
    library_warning,
    limit_uploads,
)
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.dashboard.tabs.sessions_compare import Comparing
from rehab_dashboard.dashboard.tabs.sessions_files import (
    MAX_LIBRARY_BYTES,
    MAX_UPLOAD_BYTES,
    SessionFiles,
    SessionForm,
    add_csv_import,
    default_name,
    set_value,
)
from rehab_dashboard.dashboard.tabs.sessions_library import SavedActions
from rehab_dashboard.dashboard.tabs.sessions_store import LIBRARY_MODES, LibrarySettings, TabLibrary
from rehab_dashboard.dashboard.tabs.sessions_twin import TwinPanel
from rehab_dashboard.dashboard.tabs.sessions_view import (
    CURRENT,
    MODE_NOTES,
    NONE,
    library_html,
    option,
    option_id,
)
from rehab_dashboard.library.io import SavedSession
from rehab_dashboard.library.store import SessionStore, StoredSession, StoreError
from rehab_dashboard.reporting.figures import PLOT_CONFIG

__all__ = [
    "LIBRARY_MODES", "MAX_UPLOAD_BYTES", "NONE", "PLOT_CONFIG", "LibrarySettings", "SessionsTab",
    "add_sessions_tab", "library_html",
]  # fmt: skip

log = logging.getLogger(__name__)


def add_sessions_tab(
    client: viser.ClientHandle,
    state: SessionState,
    tabs: viser.GuiTabGroupHandle,
    notes: Notifier | None = None,
    *,
    settings: LibrarySettings | None = None,
) -> SessionsTab:
    """Add the *Sessions* tab to ``tabs`` for this client and its session state.

    Args:
        client: The browser tab's viser client.
        state: Its session.
        tabs: The sidebar's tab group.
        notes: The browser tab's notification slot (None: one of the tab's own).
        settings: The server's library settings (None: the defaults).
    """
    with tabs.add_tab("Sessions"):
        return SessionsTab(client, state, notes=notes, settings=settings)


class SessionsTab:
    """The widgets and callbacks of one client's *Sessions* tab (see the module docstring).

    Args:
        client: The browser tab's viser client.
        state: Its session.
        notes: The browser tab's notification slot (None: one of the tab's own).
        settings: The server's library settings (None: the defaults).
        store: A library to use in place of the settings' file.
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        state: SessionState,
        *,
        notes: Notifier | None = None,
        settings: LibrarySettings | None = None,
        store: SessionStore | None = None,
    ) -> None:
        self.client = client
        self.state = state
        self.library = TabLibrary(settings or LibrarySettings(), state, owner=self, store=store)
        """The tab's library and what the tab may do with it."""
        self.mode = self.library.mode
        """``shared``, ``per-tab`` or ``read-only`` (see the module docstring)."""
        self._lock = threading.RLock()
        self.notes = notes if notes is not None else Notifier(client)
        """The browser tab's notification slot."""
        self.guard = Guard(self.notes, lock=self._lock, scrub=self.library.scrub, name="sessions")
        """Runs every callback of the tab, one at a time; paths in what it says are scrubbed."""
        self.entries: list[StoredSession] = []
        gui = client.gui

        writable = self.mode != "read-only"
        with gui.add_folder("Save this session", expand_by_default=True):
            self.name = gui.add_text(
                "Session name",
                initial_value=default_name(state),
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
        with gui.add_folder("Compare", expand_by_default=True) as compare_folder:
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
            diff = gui.add_html("<p id='rehab-diff' style='font-size:12px'>—</p>")
        form = SessionForm(self.name, self.note, self.iteration, self.csv_import)
        self.files = SessionFiles(client, state, self.library, self.notes, self.guard, form,
                                  self.refresh)  # fmt: skip
        """Files in and out: the session on screen, uploads, a per-tab library's file."""
        self.actions = SavedActions(
            client, self.library, self.files, self.notes, self.guard,
            saved=self.saved, refresh=self.refresh, selected=self.selected_id,
        )  # fmt: skip
        """Load, rename, delete and download a saved session."""
        self.comparing = Comparing(
            client, self._lock, self.files, saved=self.saved, diff=diff, folder=compare_folder
        )
        """The comparison of two sessions."""
        self.twin = TwinPanel(
            client, state, self.notes, self.guard,
            saved=self.saved, selected=self.selected_id, put_on_screen=self.files.load_config,
        )  # fmt: skip
        """The *Patient twin* folder."""

        self._wire()
        limit_uploads(
            gui,
            [
                (self.upload, UploadLimit(MAX_UPLOAD_BYTES, "session file")),
                (self.upload_csv, UploadLimit(MAX_UPLOAD_BYTES, "CSV log")),
                (self.upload_library, UploadLimit(MAX_LIBRARY_BYTES, "library file")),
            ],
            lambda message: self.notes.say("Not done", message, "red"),
        )
        try:
            self.refresh()
        except StoreError as exc:
            message = html.escape(self.library.scrub(str(exc)))
            self.table.content = f"<p style='color:#b71c1c'>{message}</p>"
        state.on_config(lambda _cfg: self.files.follow_preset())
        state.on_outcome(lambda _o: self.files.follow_preset())

    # -- what the sidebar calls (its ExtensionTab protocol) ---------------------------------------
    def add_wide(self, panel: object) -> None:
        """Draw comparisons in a tab of the plots panel (:meth:`.Comparing.add_wide`)."""
        self.comparing.add_wide(panel)

    def add_plots(self) -> None:
        """Add the comparison's figures (:meth:`.Comparing.add_plots`)."""
        self.comparing.add_plots()

    @property
    def notifications(self) -> list[tuple[str, str]]:
        """``(title, body)`` of every notification shown in the browser tab (tests, logs)."""
        return self.notes.said

    # -- wiring ----------------------------------------------------------------------------------
    def _wire(self) -> None:
        on, files, actions = self.guard.on_event, self.files, self.actions
        self.save_button.on_click(on(lambda: self.save_current()))
        self.download_library.on_click(on(lambda: files.send_library()))
        self.download_file.on_click(on(lambda: files.send_current_file()))
        self.download_report.on_click(on(lambda: files.send_current_report()))
        self.download_csv.on_click(on(lambda: files.send_current_csv()))
        self.get_comparison.on_click(on(lambda: self.comparing.send_report()))
        up, csv, library = self.upload, self.upload_csv, self.upload_library
        up.on_upload(on(lambda: files.open_file(up.value.name, up.value.content)))
        csv.on_upload(on(lambda: files.import_csv(csv.value.name, csv.value.content)))
        library.on_upload(on(lambda: files.open_library(library.value.name, library.value.content)))
        self.search.on_update(on(lambda: self.refresh()))
        self.refresh_button.on_click(on(lambda: self.refresh()))
        self.pick.on_update(on(lambda: self._picked()))
        self.load_button.on_click(on(lambda: actions.load(self.selected_id())))
        self.rename_button.on_click(
            on(lambda: actions.rename(self.selected_id(), self.new_name.value))
        )
        self.delete_button.on_click(on(lambda: actions.confirm_delete()))
        self.get_file.on_click(on(lambda: actions.send_saved_file(self.selected_id())))
        self.get_report.on_click(on(lambda: actions.send_saved_report(self.selected_id())))
        self.compare_button.on_click(
            on(
                lambda: self.comparing.compare(
                    option_id(self.compare_with.value),
                    int(self.iteration.value),
                    a=option_id(self.compare_a.value),
                )
            )
        )

    # -- the session on screen -------------------------------------------------------------------
    def save_current(self) -> StoredSession:
        """Save the session on screen to the library (a taken name gets `` (2)``)."""
        row = self.library.writable("Save").save(self.files.current_session(), on_conflict="rename")
        self.state.owned.add(row.id)
        self.refresh(select=row.id)
        self.notes.say("Saved", f"{row.name!r} is in the library (#{row.id}).")
        return row

    # -- the library -----------------------------------------------------------------------------
    def saved(self, sid: int | None) -> SavedSession:
        """Saved session ``sid`` (the list is read again when it has gone)."""
        try:
            return self.library.load(sid)
        except StoreError:
            if sid is not None:
                self.refresh()
            raise

    def refresh(self, select: int | None = None) -> list[StoredSession]:
        """Read the library again and redraw its table and the two pickers."""
        library = self.library
        self.entries = library.entries(self.search.value)
        skipped = library.skipped
        self.table.content = (
            library_warning(library.path, library.settings.warn_bytes)
            + library_html(self.entries, library.where)
            + (
                "<p style='font-size:11px;color:#a33'>"
                + html.escape(
                    library.scrub(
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
