"""The *Sessions* tab's actions on saved sessions: load, rename, delete (asking first), and
download their file or report.

:class:`SavedActions` is a part of :class:`~rehab_dashboard.dashboard.tabs.sessions.SessionsTab`,
handed the tab's library (every action that writes goes through
:meth:`~rehab_dashboard.dashboard.tabs.sessions_store.TabLibrary.may_change`, which refuses in a
read-only library), the tab's files (a loaded session goes on screen as an opened file does),
the saved-session lookup and the list's redraw.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import TYPE_CHECKING

from rehab_dashboard.dashboard.tabs.sessions_files import SessionFiles, safe_filename
from rehab_dashboard.dashboard.tabs.sessions_store import TabLibrary
from rehab_dashboard.library.store import StoreError

if TYPE_CHECKING:
    import viser

    from rehab_dashboard.dashboard.panel.notices import Guard, Notifier
    from rehab_dashboard.library.io import SavedSession
    from rehab_dashboard.library.store import StoredSession

__all__ = ["SavedActions"]


class SavedActions:
    """What the tab does with a saved session (see the module docstring).

    Args:
        client: The tab's viser client (the question before a delete).
        library: The tab's library.
        files: The tab's files (a loaded session goes on screen; downloads).
        notes: The tab's notification slot.
        guard: Runs the delete once the question is answered.
        saved: The saved session of an id (refreshing the list when it has gone).
        refresh: Redraws the library's list, selecting the session of the id given.
        selected: The id picked in *Saved session*.
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        library: TabLibrary,
        files: SessionFiles,
        notes: Notifier,
        guard: Guard,
        *,
        saved: Callable[[int | None], SavedSession],
        refresh: Callable[..., object],
        selected: Callable[[], int | None],
    ) -> None:
        self.client = client
        self.library = library
        self._files = files
        self._notes = notes
        self._guard = guard
        self._saved = saved
        self._refresh = refresh
        self._selected = selected

    def load(self, sid: int | None) -> SavedSession:
        """Load a saved session into the dashboard."""
        saved = self._saved(sid)
        if saved.kind == "recording":
            self._files.play(saved)  # a recording is played back, not recomputed
            return saved
        self._files.load_config(saved)
        self._notes.say("Loaded", f"{saved.name!r} ({saved.config.scenario}) is on screen.")
        return saved

    def rename(self, sid: int | None, new_name: str) -> StoredSession:
        """Rename a saved session."""
        if sid is None:
            raise StoreError("pick a saved session first")
        row = self.library.may_change("Rename", sid).rename(sid, new_name)
        self._refresh(select=row.id)
        self._notes.say("Renamed", f"#{row.id} is now {row.name!r}.")
        return row

    def confirm_delete(self) -> None:
        """What *Delete* does: ask, in a dialog, before :meth:`delete`."""
        sid = self._selected()
        if sid is None:
            raise StoreError("pick a saved session first")
        entry = self.library.may_change("Delete", sid).entry(sid)
        gui = self.client.gui
        with gui.add_modal("Delete saved session?") as modal:
            gui.add_markdown(
                f"Delete **{html.escape(entry.name)}** (#{sid})? This cannot be undone."
            )
            yes = gui.add_button("Delete it", color="red")
            no = gui.add_button("Keep it")

        def _yes() -> None:
            modal.close()
            self.delete(sid)

        yes.on_click(self._guard.on_event(_yes))
        no.on_click(self._guard.on_event(modal.close))

    def delete(self, sid: int | None) -> StoredSession:
        """Delete a saved session (no question asked: the button asks first)."""
        if sid is None:
            raise StoreError("pick a saved session first")
        row = self.library.may_change("Delete", sid).delete(sid)
        self._refresh()
        self._notes.say("Deleted", f"{row.name!r} (#{row.id}) is gone.")
        return row

    def send_saved_file(self, sid: int | None) -> None:
        """Send a saved session's file."""
        saved = self._saved(sid)
        self._files.send(safe_filename(saved.name, ".json"), saved.to_json().encode("utf-8"))

    def send_saved_report(self, sid: int | None) -> None:
        """Send a saved session's HTML report."""
        from rehab_dashboard.reporting.report import session_html

        saved = self._saved(sid)
        text = session_html(saved.result(), saved=saved)
        self._files.send(safe_filename(saved.name, ".html"), text.encode("utf-8"))
