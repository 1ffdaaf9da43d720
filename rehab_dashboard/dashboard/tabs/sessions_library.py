"""The *Sessions* tab's actions on saved sessions: load, rename, delete (asking first), download
their file or report, and compare two sessions.

A mixin of :class:`~rehab_dashboard.dashboard.tabs.sessions.SessionsTab`; every action that writes
goes through the tab's ``_writable``, which refuses in a read-only library.
"""

from __future__ import annotations

import html
from typing import TYPE_CHECKING, Any

import viser

from rehab_dashboard.core.words import numbered
from rehab_dashboard.dashboard.tabs.sessions_files import safe_filename, set_value
from rehab_dashboard.dashboard.tabs.sessions_view import diff_html
from rehab_dashboard.library.compare import Comparison, compare
from rehab_dashboard.library.replay import RECORDED, RecordedResult, play_recording
from rehab_dashboard.library.store import StoreError
from rehab_dashboard.reporting.figures import PLOT_CONFIG, convergence_overlay, traces_overlay
from rehab_dashboard.reporting.tables import metric_diff_table

if TYPE_CHECKING:
    from collections.abc import Callable

    from rehab_dashboard.core.simulation import SessionResult
    from rehab_dashboard.dashboard.session import SessionState
    from rehab_dashboard.library.io import SavedSession
    from rehab_dashboard.library.store import SessionStore, StoredSession

__all__ = ["LibraryMixin", "comparison_heading_html"]


def comparison_heading_html(cmp: Comparison) -> str:
    """The title of a comparison: which sessions, at which iteration."""
    return (
        "<div id='rehab-compare-heading' style='font-size:13px;font-weight:600;padding:2px 0 4px'>"
        f"A: {html.escape(cmp.a_label)} (solid) against B: {html.escape(cmp.b_label)} (dashed), "
        f"iteration {cmp.iteration}</div>"
    )


def _note(cmp: Comparison | None) -> str:
    what = (
        f"A: {html.escape(cmp.a_label)} against B: {html.escape(cmp.b_label)} at iteration "
        f"{cmp.iteration} is drawn"
        if cmp is not None
        else "A comparison is drawn"
    )
    return (
        f"<p id='rehab-compare-note' style='font-size:12px;margin:2px 0'>{what} in the "
        "<b>Comparison</b> tab of the plots panel (right).</p>"
    )


class LibraryMixin:
    """What the tab does with a saved session (see the module docstring)."""

    client: viser.ClientHandle
    state: SessionState
    mode: str
    comparison: Comparison | None
    diff: Any
    convergence_plot: Any
    trace_plot: Any
    name: Any
    note: Any
    iteration: Any
    compare_note: Any = None
    """The sidebar's line saying where the comparison is drawn (with a plots panel)."""
    _wide: Any = None
    """The plots panel's *Comparison* tab, once :meth:`add_wide` made it."""
    _compare_folder: Any
    _lock: Any

    def _need_store(self) -> SessionStore:
        raise NotImplementedError

    def _writable(self, what: str) -> SessionStore:
        raise NotImplementedError

    def _may_change(self, what: str, sid: int) -> SessionStore:
        """The library, when this tab may rename or delete session ``sid``: a student's tab only
        what it saved (in a shared library), the teacher's everything."""
        store = self._writable(what)
        if self.state.role == "student" and self.mode == "shared" and sid not in self.state.owned:
            raise StoreError(
                f"{what}: #{sid} was not saved from this tab; a student may rename or delete "
                "only the sessions their own tab saved"
            )
        return store

    def _notify(self, title: str, body: str, colour: Any = "green") -> None:
        raise NotImplementedError

    def _guarded(self, action: Callable[[], Any]) -> None:
        raise NotImplementedError

    def _load_config(self, saved: SavedSession) -> None:
        raise NotImplementedError

    def _send(self, filename: str, content: bytes) -> None:
        raise NotImplementedError

    def refresh(self, select: int | None = None) -> list[StoredSession]:
        raise NotImplementedError

    def selected_id(self) -> int | None:
        raise NotImplementedError

    def current_result(self) -> SessionResult:
        raise NotImplementedError

    def _saved(self, sid: int | None) -> SavedSession:
        if sid is None:
            raise StoreError("pick a saved session first")
        try:
            return self._need_store().load(sid)
        except StoreError:
            self.refresh()
            raise StoreError(f"session #{sid} is no longer in the library") from None

    def load(self, sid: int | None) -> SavedSession:
        """Load a saved session into the dashboard."""
        saved = self._saved(sid)
        if saved.kind == "recording":
            self.play(saved)
            return saved
        self._load_config(saved)
        self._notify("Loaded", f"{saved.name!r} ({saved.config.scenario}) is on screen.")
        return saved

    def play(self, saved: SavedSession) -> RecordedResult:
        """Put a recording in the player: the arm moves along its q, the plots show its traces
        and its evaluation, the iteration slider steps its repetitions
        (:func:`~rehab_dashboard.library.replay.play_recording`); no recompute."""
        shown = play_recording(saved)
        self.state.show(shown, shown.status_line())
        set_value(self.name, saved.name)
        set_value(self.note, saved.note)
        set_value(self.iteration, len(shown.runs[RECORDED].iterations))
        n = numbered(len(shown.runs[RECORDED].iterations), "repetition")
        self._notify("Loaded", f"{saved.name!r} is in the player: a recording of {n}.")
        return shown

    def rename(self, sid: int | None, new_name: str) -> StoredSession:
        """Rename a saved session."""
        if sid is None:
            raise StoreError("pick a saved session first")
        row = self._may_change("Rename", sid).rename(sid, new_name)
        self.refresh(select=row.id)
        self._notify("Renamed", f"#{row.id} is now {row.name!r}.")
        return row

    def _confirm_delete(self) -> None:
        sid = self.selected_id()
        if sid is None:
            raise StoreError("pick a saved session first")
        entry = self._may_change("Delete", sid).entry(sid)
        with self.client.gui.add_modal("Delete saved session?") as modal:
            self.client.gui.add_markdown(
                f"Delete **{html.escape(entry.name)}** (#{sid})? This cannot be undone."
            )
            yes = self.client.gui.add_button("Delete it", color="red")
            no = self.client.gui.add_button("Keep it")

        def _yes(_event: viser.GuiEvent) -> None:
            modal.close()
            self._guarded(lambda: self.delete(sid))

        yes.on_click(_yes)
        no.on_click(lambda _event: modal.close())

    def delete(self, sid: int | None) -> StoredSession:
        """Delete a saved session (no question asked: the button asks first)."""
        if sid is None:
            raise StoreError("pick a saved session first")
        row = self._may_change("Delete", sid).delete(sid)
        self.refresh()
        self._notify("Deleted", f"{row.name!r} (#{row.id}) is gone.")
        return row

    def send_saved_file(self, sid: int | None) -> None:
        """Send a saved session's file."""
        saved = self._saved(sid)
        self._send(safe_filename(saved.name, ".json"), saved.to_json().encode("utf-8"))

    def send_saved_report(self, sid: int | None) -> None:
        """Send a saved session's HTML report."""
        from rehab_dashboard.reporting.report import session_html

        saved = self._saved(sid)
        text = session_html(saved.result(), saved=saved)
        self._send(safe_filename(saved.name, ".html"), text.encode("utf-8"))

    # -- compare ---------------------------------------------------------------------------------
    def add_wide(self, panel: Any) -> None:
        """Draw comparisons in a *Comparison* tab of the plots panel (their table and figures
        need more room than the sidebar); the sidebar's *Compare* folder keeps the controls and
        a line that says where the comparison is."""
        with self._lock:
            gui = self.client.gui
            self._wide = panel.add_tab("Comparison", icon=viser.Icon.ARROWS_DIFF)
            with self._wide:
                wide = gui.add_html(self.diff.content)
            self.compare_note = self.diff
            self.compare_note.content = _note(self.comparison)
            self.diff = wide

    def add_plots(self) -> None:
        """Add the comparison's plotly figures under its table (in the *Comparison* tab, or at
        the end of the *Compare* folder without one), with the last comparison (the dashboard
        calls this after its first result: :mod:`.gui_later`)."""
        place = self._wide if self._wide is not None else self._compare_folder
        with self._lock, place:
            add, cmp = self.client.gui.add_plotly, self.comparison
            self.convergence_plot = add(convergence_overlay(cmp), aspect=1.5, config=PLOT_CONFIG)
            self.trace_plot = add(traces_overlay(cmp), aspect=1.5, config=PLOT_CONFIG)

    def compare(self, sid: int | None, iteration: int, *, a: int | None = None) -> Comparison:
        """Compare session A (``a``; None: the one on screen) with the saved ``sid``; draw it."""
        if iteration < 1:
            raise ValueError(f"Compare iteration: {iteration} must be 1 or more")
        saved = self._saved(sid)
        if a is None:
            a_result = self.current_result()
            a_label = "current"
            if isinstance(a_result, RecordedResult):
                a_label = f"current: recording {a_result.name}"
        else:
            first = self._saved(a)
            a_label, a_result = first.name, first.result()
        cmp = compare(a_label, a_result, saved.name, saved.result(), iteration=iteration)
        self.comparison = cmp
        self.diff.content = (
            comparison_heading_html(cmp) + diff_html(cmp) + metric_diff_table(cmp, compact=True)
        )
        if self.compare_note is not None:
            self.compare_note.content = _note(cmp)
        if self.convergence_plot is not None:  # else add_plots draws it
            self.convergence_plot.figure = convergence_overlay(cmp)
        if self.trace_plot is not None:
            self.trace_plot.figure = traces_overlay(cmp)
        return cmp
