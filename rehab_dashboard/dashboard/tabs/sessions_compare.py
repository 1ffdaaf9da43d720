"""The *Compare* folder of the *Sessions* tab: session A (the one on screen, or a saved one)
against a saved B at an iteration, drawn in a *Comparison* tab of the plots panel, and its report.

:class:`Comparing` is a part of :class:`~rehab_dashboard.dashboard.tabs.sessions.SessionsTab`,
handed the tab's client and lock, the saved-session lookup, the tab's files (the session on
screen, downloads), the line of the comparison's table and the folder its figures go to without
a plots panel.
"""

from __future__ import annotations

import html
import threading
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import viser

from rehab_dashboard.dashboard.tabs.sessions_files import SessionFiles, safe_filename
from rehab_dashboard.dashboard.tabs.sessions_view import diff_html
from rehab_dashboard.library.compare import Comparison, compare
from rehab_dashboard.library.replay import RecordedResult
from rehab_dashboard.library.store import StoreError
from rehab_dashboard.reporting.figures import PLOT_CONFIG, convergence_overlay, traces_overlay
from rehab_dashboard.reporting.tables import metric_diff_table

if TYPE_CHECKING:
    from rehab_dashboard.library.io import SavedSession

__all__ = ["Comparing", "comparison_heading_html"]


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


class Comparing:
    """The tab's comparisons (see the module docstring).

    Args:
        client: The tab's viser client (its GUI takes the figures).
        lock: The tab's lock (the plots panel's tab and the figures are added under it).
        files: The tab's files (the session on screen as A, the report's download).
        saved: The saved session of an id (refreshing the list when it has gone).
        diff: The HTML handle of the comparison's table (in the *Compare* folder).
        folder: The *Compare* folder (where the figures go without a plots panel).
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        lock: threading.RLock,
        files: SessionFiles,
        *,
        saved: Callable[[int | None], SavedSession],
        diff: Any,
        folder: Any,
    ) -> None:
        self.client = client
        self._lock = lock
        self._files = files
        self._saved = saved
        self.diff = diff
        """The comparison's table (moved to the *Comparison* tab by :meth:`add_wide`)."""
        self._folder = folder
        self.comparison: Comparison | None = None
        """The last comparison drawn."""
        self.compare_note: Any = None
        """The sidebar's line saying where the comparison is drawn (with a plots panel)."""
        self._wide: Any = None
        """The plots panel's *Comparison* tab, once :meth:`add_wide` made it."""
        self.convergence_plot: viser.GuiPlotlyHandle | None = None  # see add_plots
        self.trace_plot: viser.GuiPlotlyHandle | None = None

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
        calls this after its first result: :mod:`.later`)."""
        place = self._wide if self._wide is not None else self._folder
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
            a_label, a_result = "current", self._files.current_result()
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

    def send_report(self) -> None:
        """Send the HTML report of the last comparison."""
        from rehab_dashboard.reporting.report import comparison_html

        if self.comparison is None:
            raise StoreError("compare two sessions first")
        cmp = self.comparison
        name = safe_filename(f"{cmp.a_label} vs {cmp.b_label}", ".html")
        self._files.send(name, comparison_html(cmp).encode("utf-8"))
