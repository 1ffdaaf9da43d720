"""The convergence panel of the dashboard as uPlot charts (viser's ``gui.add_uplot``).

The measures of every iteration against k, one small chart per panel of the plotly
:func:`~rehab_dashboard.reporting.figures.session.convergence_figure` (which the reports keep):
the same panels, titles, measures and units (:data:`~.session.PANEL_TITLES`,
:data:`~.session.PANEL_SERIES`), ILIC and traditional in their colours, a measure's second series
dashed. In the dashboard this panel is redrawn at every result and at every iteration change;
uPlot draws a chart on a canvas in about a millisecond, where ``Plotly.react`` of the ten-panel
figure blocked the page for 80–150 ms in software rendering, longer than a whole iteration
change may take.

As in :mod:`.traces`, the builders are pure: :func:`convergence_options` depends only on the
controllers shown and on whether the session has a spasm iteration or an actuator limit, so a new
result or a new iteration changes the data alone (the page keeps each chart and its zoom); the
iteration shown is a vertical segment of a series on a scale of its own, fixed at 0 (bottom) to 1
(top), drawn at ``k`` (two samples inserted there, the measures repeated, so their lines do not
change); the spasm iteration is a shaded step of the same scale from k − ½ to k + ½. Log axes label
decades (2 and 5 too only when an axis spans less than about a decade: the label spacing is
uPlot's own rule, set by the axis ``space``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rehab_dashboard.core.limb import spasm_active
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.reporting.figures._cache import per_result
from rehab_dashboard.reporting.figures._uplot import (
    AXIS,
    DRAG_ZOOM,
    NOW_SCALE,
    cursor_series,
    line_series,
)
from rehab_dashboard.reporting.figures.session import (
    CONVERGENCE_PANELS,
    LOG_PANELS,
    PANEL_SERIES,
    PANEL_TITLES,
    PANEL_Y_TITLES,
)
from rehab_dashboard.reporting.style import COLOURS, colour, run_name

__all__ = [
    "CONVERGENCE_CHARTS",
    "ConvergenceChart",
    "Extras",
    "convergence_data",
    "convergence_extras",
    "convergence_options",
]

_SAFETY = "safety flag (session.torque_limit)"
_ACTUATOR = "actuator limit (robot.torque_max)"
_DASH = {"solid": [], "dash": [6, 4], "dot": [2, 3]}
_K_INCRS = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000)


@dataclass(frozen=True)
class ConvergenceChart:
    """One panel: its number (1–10, as in the plotly figure), titles, log axis and measures."""

    panel: int
    title: str
    y_title: str
    log: bool
    metrics: tuple[tuple[str, str], ...]
    """``(metric, dash)`` per controller."""


CONVERGENCE_CHARTS = tuple(
    ConvergenceChart(
        panel=i,
        title=PANEL_TITLES[i - 1],
        y_title=PANEL_Y_TITLES[i - 1],
        log=i in LOG_PANELS,
        metrics=tuple((m, dash) for axis, m, dash in PANEL_SERIES if axis == i),
    )
    for i in CONVERGENCE_PANELS
)
"""The charts, top to bottom."""

_TORQUE_PANEL = 9
_EPSILON_PANEL = 6
_FROM_ZERO = (9, 10)


@dataclass(frozen=True)
class Extras:
    """What a session adds to the charts beyond its measures (it changes their series)."""

    spasm: int | None = None
    """The spasm iteration (shaded), if the session has one within its iterations."""
    actuator: bool = False
    """Whether the robot has an actuator limit ``robot.torque_max`` (a line on the |τ| chart)."""


def convergence_extras(result: SessionResult | None) -> Extras:
    """The :class:`Extras` of ``result``."""
    if result is None:
        return Extras()
    lp = result.config.limb
    n = result.config.session.iterations
    ks = lp.spasm_iteration
    spasm = ks if ks <= n and spasm_active(lp, ks) else None
    return Extras(spasm=spasm, actuator=result.config.robot.torque_max is not None)


def _metrics_of(chart: ConvergenceChart, name: str) -> tuple[tuple[str, str], ...]:
    return tuple((m, d) for m, d in chart.metrics if m != "epsilon" or name == "ilic")


def convergence_options(
    chart: ConvergenceChart, controllers: Sequence[str], extras: Extras = Extras()
) -> dict[str, Any]:
    """uPlot options of ``chart`` (everything but the data) for ``controllers``."""
    series: list[dict[str, Any]] = [{"label": "k"}]
    for name in controllers:
        label, col = run_name(name), colour(name)
        for metric, dash in _metrics_of(chart, name):
            series.append(
                {
                    "label": label if dash == "solid" else f"{label} ({metric})",
                    "stroke": col,
                    "width": 1.5 if dash == "solid" else 1.2,
                    "dash": _DASH[dash],
                    "points": {"show": True, "size": 5, "stroke": col, "fill": col},
                    "spanGaps": True,
                }
            )
    if chart.panel == _TORQUE_PANEL:
        safety, actuator = COLOURS["safety"], COLOURS["actuator"]
        series.append(line_series(_SAFETY, safety, width=1.2, dash=[6, 4]))
        if extras.actuator:
            series.append(line_series(_ACTUATOR, actuator, width=1.2, dash=[2, 3]))
    if extras.spasm is not None:
        series.append(
            line_series(
                "spasm",
                "rgba(0,0,0,0)",
                width=0,
                span_gaps=False,
                fill=COLOURS["spasm"],
                scale="now",
            )
        )
    series.append(cursor_series("k shown"))
    y_axis: dict[str, Any] = {**AXIS, "label": chart.y_title, "size": 60}
    scales: dict[str, Any] = {"x": {"time": False}, "now": NOW_SCALE}
    if chart.panel == _EPSILON_PANEL:  # ε is 0 while nothing adapts: a range about 0, not 0–100
        soft = {"soft": -0.05, "mode": 1, "pad": 0.1}
        scales["y"] = {"range": {"min": soft, "max": {**soft, "soft": 0.05}}}
    if chart.panel in _FROM_ZERO:  # |τ| and a share of samples: the axis starts at 0
        zero = {"soft": 0.0, "mode": 1, "pad": 0.1}
        scales["y"] = {"range": {"min": zero, "max": zero}}
    if chart.log:
        scales["y"] = {"distr": 3, "log": 10}
        y_axis["space"] = 48  # uPlot labels decades only unless 9 and 10 are this far apart
    return {
        "title": chart.title,
        "series": tuple(series),
        "axes": (
            {**AXIS, "label": "iteration k [–]", "size": 36, "labelGap": 0, "incrs": _K_INCRS},
            y_axis,
        ),
        "scales": scales,
        "cursor": DRAG_ZOOM,
        "legend": {"show": False},
    }


@per_result
def convergence_data(
    result: SessionResult | None,
    chart: ConvergenceChart,
    controllers: Sequence[str],
    *,
    selected: int | None = None,
    extras: Extras | None = None,
) -> tuple[NDArray[np.float64], ...]:
    """The arrays of ``chart``: k, then one per series of :func:`convergence_options` (NaN where a
    controller has no iteration; log axes get NaN for values ≤ 0), the cursor last."""
    extras = convergence_extras(result) if extras is None else extras
    n = result.config.session.iterations if result is not None else 1
    x = np.arange(1, max(n, 1) + 1, dtype=float)
    ys: list[NDArray[np.float64]] = []
    for name in controllers:
        run = result.runs.get(name) if result is not None else None
        for metric, _dash in _metrics_of(chart, name):
            y = np.full(len(x), np.nan)
            if run is not None and run.iterations:
                values = np.asarray(run.metric(metric), dtype=float)
                if metric == "saturation":
                    values = 100.0 * values
                m = min(len(values), len(x))
                y[:m] = values[:m]
            if chart.log:
                y[~(y > 0)] = np.nan
            ys.append(y)
    if chart.panel == _TORQUE_PANEL:
        limit = result.config.session.torque_limit if result is not None else np.nan
        ys.append(np.full(len(x), limit))
        if extras.actuator:
            tmax = result.config.robot.torque_max if result is not None else None
            ys.append(np.full(len(x), np.nan if tmax is None else float(tmax)))
    steps: list[tuple[float, float]] = []  # inserted (k, band value), in order of k
    band: NDArray[np.float64] | None = None
    if extras.spasm is not None:
        ks = float(extras.spasm)
        steps = [(ks - 0.5, 0.0), (ks - 0.5, 1.0), (ks + 0.5, 1.0), (ks + 0.5, 0.0)]
        band = np.where(np.abs(x - ks) < 0.5, 1.0, 0.0)
    now = np.full(len(x), np.nan)
    for at, value in steps:
        i = int(np.searchsorted(x, at, side="right"))
        x = np.insert(x, i, at)
        ys = [np.insert(y, i, np.nan) for y in ys]
        if band is not None:
            band = np.insert(band, i, value)
        now = np.insert(now, i, np.nan)
    if selected is not None and 1 <= selected <= n:
        i = int(np.searchsorted(x, float(selected), side="left"))
        x = np.insert(x, i, [float(selected)] * 2)
        ys = [np.insert(y, i, [y[i], y[i]]) for y in ys]
        if band is not None:
            band = np.insert(band, i, [band[i], band[i]])
        now = np.insert(now, i, [0.0, 1.0])
    extra = [band] if band is not None else []
    return (x, *ys, *extra, now)
