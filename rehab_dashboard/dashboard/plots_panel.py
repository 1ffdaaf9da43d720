"""The *Plots* panel of one client: the per-sample traces of the selected iteration as uPlot
charts, and the convergence panel over the iterations as plotly.

* The traces (:mod:`rehab_dashboard.reporting.figures.traces`) are four uPlot charts for the
  joint chosen in *Joint shown*: F with F_kd, τ, q_d − q and q̇ with q̇_d. A new result, a new
  iteration or a new cursor time sends only the charts' data (the chart options stay, so the
  page keeps each chart and its zoom; drag to zoom, double-click to reset). uPlot draws on a
  canvas in a few milliseconds, where plotly needed 50 ms for the same traces.
* The convergence panel (:func:`~rehab_dashboard.reporting.figures.convergence_figure`) carries a
  ``datarevision`` that changes only with its data: an iteration change moves its cursor, and
  ``Plotly.react`` in the page redraws the shapes, not the traces.
* *Download traces (CSV)* sends every sample of the iteration on screen, both controllers.

The traces and the convergence panel are updated together from one result (:meth:`show`, called
inside the client's ``atomic()`` block by the dashboard).
"""

from __future__ import annotations

import html
import logging
import threading
from collections.abc import Sequence
from typing import Any

import viser

from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.reporting.figures import (
    CHARTS,
    JOINTS,
    PLOT_CONFIG,
    convergence_figure,
    iteration_csv,
    missing_controllers,
    trace_data,
    trace_heading,
    trace_options,
)
from rehab_dashboard.reporting.style import FONT_PX, TITLE_PX

__all__ = ["CHART_CSS", "CHART_HEIGHT", "PlotsPanel", "heading_html"]

log = logging.getLogger(__name__)

CHART_HEIGHT = 190
"""Height of each trace chart [px] (title, plot, axis and legend)."""


CHART_CSS = (
    f".uplot .u-legend{{font-size:{FONT_PX}px;line-height:1.3;margin-top:6px}}"
    f".uplot .u-title{{font-size:{TITLE_PX}px;font-weight:600}}"
)
"""The charts' legend and title fonts (uPlot's own are 10 px); a style element in the heading's
HTML applies it to the page."""


def heading_html(text: str) -> str:
    """The line above the trace charts (and :data:`CHART_CSS`)."""
    return (
        f"<style>{CHART_CSS}</style><div id='rehab-trace-heading' style='font-size:{TITLE_PX}px;"
        f"font-weight:600;padding:2px 0'>{html.escape(text)}</div>"
    )


class PlotsPanel:
    """The widgets of the *Plots* panel (see the module docstring)."""

    def __init__(
        self,
        client: viser.ClientHandle,
        tab: viser.GuiTabHandle,
        *,
        controllers: Sequence[str] = ("ilic", "impedance"),
    ) -> None:
        self.client = client
        self._tab = tab
        self._lock = threading.RLock()
        self._result: SessionResult | None = None
        self._k = 1
        self._t: float | None = None
        self._controllers = tuple(controllers)
        self._joint = 1
        self._missing: tuple[str, ...] = self._controllers
        gui = client.gui
        with tab:
            self.heading = gui.add_html(heading_html("iteration k = 1"))
            self.joint = gui.add_dropdown("Joint shown", options=JOINTS, initial_value=JOINTS[0])
            self.charts: dict[str, viser.GuiUplotHandle] = {}
            for chart in CHARTS:
                opts = trace_options(chart, self._controllers, self._joint, self._missing)
                self.charts[chart.key] = gui.add_uplot(
                    trace_data(None, 1, chart, self._controllers, self._joint),
                    opts["series"],
                    title=opts["title"],
                    axes=opts["axes"],
                    scales=opts["scales"],
                    cursor=opts["cursor"],
                    legend=opts["legend"],
                    height=CHART_HEIGHT,
                    padding=(4, 12, 0, 0),
                )
            self.download = gui.add_button(
                "Download traces (CSV)",
                icon=viser.Icon.DOWNLOAD,
                hint="every sample of the iteration on screen, both controllers",
            )
        self.convergence: viser.GuiPlotlyHandle | None = None
        self.joint.on_update(self._joint_changed)
        self.download.on_click(self._send_csv)

    def add_convergence(self) -> None:
        """Add the convergence panel (plotly: its 4.8 MB script follows the first plotly figure,
        so the dashboard adds it after the other widgets are on their way)."""
        with self._lock, self._tab:
            self.convergence = self.client.gui.add_plotly(
                self._convergence(), aspect=1.9, config=PLOT_CONFIG
            )

    # -- reading (tests) ------------------------------------------------------------------
    @property
    def heading_text(self) -> str:
        """The text above the charts (``iteration k = 3 …``)."""
        return trace_heading(self._result, self._k, self._controllers)

    @property
    def k(self) -> int:
        """The iteration the traces show."""
        return self._k

    @property
    def cursor(self) -> float | None:
        """The cursor time the traces show [s]."""
        return self._t

    # -- updates --------------------------------------------------------------------------
    def show(
        self,
        result: SessionResult | None,
        k: int,
        controllers: Sequence[str],
        t: float | None,
    ) -> None:
        """Draw ``result``: traces of iteration ``k`` with a cursor at ``t`` and the convergence
        panel, together."""
        with self._lock:
            self._result, self._k, self._t = result, k, t
            self._controllers = tuple(controllers)
            self._set_traces()
            self._set_convergence()

    def move_iteration(self, k: int, t: float | None, *, convergence: bool = True) -> None:
        """Show iteration ``k``: the traces' data change, and the convergence panel's cursor
        moves (unless ``convergence`` is False: then :meth:`move_convergence` moves it later)."""
        with self._lock:
            self._k, self._t = k, t
            self._set_traces()
            if convergence:
                self._set_convergence()

    def move_convergence(self) -> None:
        """Move the convergence panel's cursor to the iteration shown."""
        with self._lock:
            self._set_convergence()

    def move_time(self, t: float | None) -> None:
        """Move the traces' cursor to ``t`` [s]."""
        with self._lock:
            if t == self._t:
                return
            self._t = t
            self._set_traces(heading=False)

    # -- internals ------------------------------------------------------------------------
    def _set_options(self) -> None:
        self._missing = missing_controllers(self._result, self._k, self._controllers)
        for chart in CHARTS:
            opts = trace_options(chart, self._controllers, self._joint, self._missing)
            handle = self.charts[chart.key]
            handle.data = trace_data(
                self._result, self._k, chart, self._controllers, self._joint, cursor=self._t
            )
            handle.series = opts["series"]
            handle.title = opts["title"]

    def _set_traces(self, *, heading: bool = True) -> None:
        """New data for the charts; new options only when the series change (other
        controllers, a controller without data), which makes the page rebuild the charts."""
        missing = missing_controllers(self._result, self._k, self._controllers)
        if missing != self._missing or len(self.charts["F"].series) != len(
            trace_options(CHARTS[0], self._controllers, self._joint)["series"]
        ):
            self._set_options()
            if heading:
                self.heading.content = heading_html(self.heading_text)
            return
        for chart in CHARTS:
            self.charts[chart.key].data = trace_data(
                self._result, self._k, chart, self._controllers, self._joint, cursor=self._t
            )
        if heading:
            self.heading.content = heading_html(self.heading_text)

    def _convergence(self) -> Any:
        return convergence_figure(self._result, controllers=self._controllers, selected=self._k)

    def _set_convergence(self) -> None:
        if self.convergence is not None:
            self.convergence.figure = self._convergence()

    def _joint_changed(self, _ev: Any) -> None:
        try:
            with self._lock:
                self._joint = JOINTS.index(str(self.joint.value)) + 1
                with self.client.atomic():
                    self._set_options()
        except Exception:  # the server survives any callback
            log.exception("joint change failed")

    def _send_csv(self, _ev: Any) -> None:
        try:
            with self._lock:
                result, k, controllers = self._result, self._k, self._controllers
            if result is None:
                return
            text = iteration_csv(result, k, controllers)
            self.client.send_file_download(
                f"traces-{result.config.scenario}-k{k}.csv",
                text.encode("utf-8"),
                save_immediately=True,
            )
        except Exception:
            log.exception("trace download failed")
