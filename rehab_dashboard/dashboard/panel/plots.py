"""The *Plots* panel of one client: the per-sample traces of the selected iteration and the
convergence panel over the iterations, all as uPlot charts.

* The traces (:mod:`rehab_dashboard.reporting.figures.traces`) are four uPlot charts for the
  joint chosen in *Joint shown*: F with F_kd, τ, q_d − q and q̇ with q̇_d. A new result, a new
  iteration or a new cursor time sends only the charts' data (the chart options stay, so the
  page keeps each chart and its zoom; drag to zoom, double-click to reset). uPlot draws on a
  canvas in a few milliseconds, where plotly needed 50 ms for the same traces.
* The convergence panel (:mod:`rehab_dashboard.reporting.figures.convergence`) is ten small
  uPlot charts, one per measure against k; an iteration change sends their data with the cursor
  moved (a few hundred numbers) and the page redraws them in about a millisecond each. (The
  reports keep the plotly figure of the same panels; in the page, ``Plotly.react`` of it took
  80–150 ms of the main thread per redraw in software rendering.)
* *Download traces (CSV)* sends every sample of the iteration on screen, both controllers; the
  *⤓ PNG* button under each chart saves it as a picture (:mod:`.exports`).

The traces and the convergence panel are updated together from one result (:meth:`show`, called
inside the client's ``atomic()`` block by the dashboard).
"""

from __future__ import annotations

import html
import threading
from collections.abc import Sequence
from typing import Any

import viser

from rehab_dashboard.core.controllers import CONTROLLERS
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.dashboard.panel.exports import chart_png_html
from rehab_dashboard.dashboard.panel.notices import Guard
from rehab_dashboard.library.replay import RECORDED, fkd_label
from rehab_dashboard.reporting.figures import (
    CHARTS,
    JOINTS,
    iteration_csv,
    missing_controllers,
    trace_data,
    trace_heading,
    trace_options,
)
from rehab_dashboard.reporting.figures.convergence import (
    CONVERGENCE_CHARTS,
    Extras,
    convergence_data,
    convergence_extras,
    convergence_options,
)
from rehab_dashboard.reporting.style import COLOURS, FONT_PX, TITLE_PX, colour, run_name

__all__ = [
    "CHART_CSS",
    "CHART_HEIGHT",
    "CONVERGENCE_HEIGHT",
    "PlotsPanel",
    "convergence_heading_html",
    "heading_html",
]

CHART_HEIGHT = 190
"""Height of each trace chart [px] (title, plot, axis and legend)."""

CONVERGENCE_HEIGHT = 150
"""Height of each chart of the convergence panel [px] (title, plot and axis; no legend: one
line above the charts says what the lines are)."""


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


def convergence_heading_html(controllers: Sequence[str]) -> str:
    """The title and the shared legend of the convergence charts (a recording's: its
    evaluation over the repetitions)."""
    recorded = RECORDED in controllers
    title = (
        "the recording's evaluation over its repetitions"
        if recorded
        else "convergence over the iterations"
    )
    swatches = " ".join(
        f"<span style='color:{colour(name)};font-weight:600'>━ {html.escape(run_name(name))}</span>"
        for name in controllers
    )
    shown = "repetition shown" if recorded else "iteration shown"
    spasm = "" if recorded else " · shaded: the spasm iteration"  # a log says no spasm
    return (
        f"<div id='rehab-convergence-heading' style='font-size:{FONT_PX}px;padding:8px 0 2px'>"
        f"<div style='font-size:{TITLE_PX}px;font-weight:600'>{html.escape(title)}"
        f"</div>{swatches} · a title's second measure dashed ·"
        f" <span style='color:{COLOURS['cursor']}'>┆ {shown}</span>"
        f"{spasm} · drag to zoom, double-click to reset</div>"
    )


def _add_chart(
    gui: viser.GuiApi, data: tuple[Any, ...], opts: dict[str, Any], height: int
) -> viser.GuiUplotHandle:
    """A uPlot chart of ``data`` with the options of a figure builder."""
    return gui.add_uplot(
        data,
        opts["series"],
        title=opts["title"],
        axes=opts["axes"],
        scales=opts["scales"],
        cursor=opts["cursor"],
        legend=opts["legend"],
        height=height,
        padding=opts.get("padding", (4, 12, 0, 0)),
    )


_OPTION_PROPS = ("title", "series", "axes", "scales", "cursor", "legend", "padding")
"""The uPlot options a chart's handle carries besides its data."""


class PlotsPanel:
    """The widgets of the *Plots* panel (see the module docstring)."""

    def __init__(
        self,
        client: viser.ClientHandle,
        tab: viser.GuiTabHandle,
        *,
        guard: Guard,
        controllers: Sequence[str] = CONTROLLERS,
    ) -> None:
        """``guard`` runs the panel's callbacks (*Joint shown*, *Download traces*)."""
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
            self._sent: dict[object, dict[str, Any]] = {}
            """The options each chart shows (by chart key or panel number)."""
            self.png: dict[object, viser.GuiHtmlHandle] = {}
            """The *⤓ PNG* button under each chart (:mod:`.exports`)."""
            for chart in CHARTS:
                opts = trace_options(chart, self._controllers, self._joint, self._missing)
                self.charts[chart.key] = _add_chart(
                    gui, trace_data(None, 1, chart, self._controllers, self._joint), opts,
                    CHART_HEIGHT,
                )  # fmt: skip
                self.png[chart.key] = gui.add_html(chart_png_html(chart.title, opts["series"]))
                self._sent[chart.key] = opts
            self.download = gui.add_button(
                "Download traces (CSV)",
                icon=viser.Icon.DOWNLOAD,
                hint="every sample of the iteration on screen, both controllers",
            )
            self._extras = Extras()
            self._convergence_heading = convergence_heading_html(self._controllers)
            self.convergence_heading = gui.add_html(self._convergence_heading)
            self.convergence: dict[int, viser.GuiUplotHandle] = {}
            for conv in CONVERGENCE_CHARTS:
                opts = convergence_options(conv, self._controllers, self._extras)
                self.convergence[conv.panel] = _add_chart(
                    gui, convergence_data(None, conv, self._controllers, extras=self._extras),
                    opts, CONVERGENCE_HEIGHT,
                )  # fmt: skip
                self.png[conv.panel] = gui.add_html(chart_png_html(conv.title, opts["series"]))
                self._sent[conv.panel] = opts
        self.joint.on_update(guard.on_event(self._joint_changed))
        self.download.on_click(guard.on_event(self.send_csv))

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

    def move_iteration(self, k: int, t: float | None) -> None:
        """Show iteration ``k``: the traces' data change, and the convergence charts' cursor
        moves."""
        with self._lock:
            self._k, self._t = k, t
            self._set_traces()
            self._set_convergence()

    def move_time(self, t: float | None) -> None:
        """Move the traces' cursor to ``t`` [s]."""
        with self._lock:
            if t == self._t:
                return
            self._t = t
            self._set_traces(heading=False)

    # -- internals ------------------------------------------------------------------------
    def _apply(self, key: object, handle: viser.GuiUplotHandle, opts: dict[str, Any]) -> bool:
        """Send the options of a chart where they differ from those it shows (compared whole:
        labels, colours, titles, axes and scales follow what is drawn now, whatever changed it);
        True if anything was sent (the page then rebuilds that chart)."""
        last = self._sent.get(key)
        if last == opts:
            return False
        for prop in _OPTION_PROPS:
            if prop in opts and (last is None or last.get(prop) != opts[prop]):
                setattr(handle, prop, opts[prop])
        if last is None or last["series"] != opts["series"]:  # the picture's legend
            self.png[key].content = chart_png_html(str(opts["title"]), opts["series"])
        self._sent[key] = opts
        return True

    def _set_traces(self, *, heading: bool = True) -> None:
        """New data for the charts, and their options where those changed (other controllers,
        another joint, a controller without data); a recording's τ chart is hidden (no τ)."""
        self._missing = missing_controllers(self._result, self._k, self._controllers)
        for chart in CHARTS:
            handle = self.charts[chart.key]
            drawn = chart.key != "tau" or RECORDED not in self._controllers  # a log has no τ
            if handle.visible != drawn:
                handle.visible = self.png[chart.key].visible = drawn
            if not drawn:
                continue
            handle.data = trace_data(
                self._result, self._k, chart, self._controllers, self._joint, cursor=self._t
            )
            opts = trace_options(
                chart, self._controllers, self._joint, self._missing,
                target=fkd_label(self._result),
            )  # fmt: skip
            self._apply(chart.key, handle, opts)
        if heading:
            self.heading.content = heading_html(self.heading_text)

    def _set_convergence(self) -> None:
        """The convergence charts' data (the cursor at the iteration shown), and their options
        where those changed (the controllers shown, the session's extras: spasm, actuator limit;
        the decades of a log axis)."""
        extras = convergence_extras(self._result)
        self._extras = extras
        heading = convergence_heading_html(self._controllers)
        if heading != self._convergence_heading:
            self.convergence_heading.content = self._convergence_heading = heading
        for conv in CONVERGENCE_CHARTS:
            handle = self.convergence[conv.panel]
            handle.data = convergence_data(
                self._result, conv, self._controllers, selected=self._k, extras=extras
            )
            opts = convergence_options(conv, self._controllers, extras, self._result)
            self._apply(conv.panel, handle, opts)

    def _joint_changed(self) -> None:
        with self._lock:
            self._joint = JOINTS.index(str(self.joint.value)) + 1
            with self.client.atomic():
                self._set_traces(heading=False)

    def send_csv(self) -> None:
        """What *Download traces (CSV)* does: every sample of the iteration on screen."""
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
