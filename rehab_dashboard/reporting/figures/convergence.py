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
change); the spasm iteration is a shaded step of the same scale from k − ½ to k + ½.

A log axis spans the decades around the values drawn, with a tick, a grid line and a label at
each decade only (at 1, 2 and 5 of a single decade; every second or third decade of a wide span,
so that at most :data:`LOG_LABELS` labels share the axis): :func:`log_axis` computes them, and
they are the chart's options, which therefore change when the decades drawn change (uPlot's own
log ticks put a tick and a grid line at every 1 … 9 of each decade, too crowded for a chart this
small). The charts have room above the plot for the label at its top.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rehab_dashboard.core.controllers import learns
from rehab_dashboard.core.limb import spasm_active
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.library.replay import RECORDED, is_recording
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
from rehab_dashboard.reporting.style import COLOURS, METRIC_WORDS, colour, run_name

__all__ = [
    "CONVERGENCE_CHARTS",
    "LOG_LABELS",
    "PADDING",
    "ConvergenceChart",
    "Extras",
    "convergence_data",
    "convergence_extras",
    "convergence_options",
    "log_axis",
]

LOG_LABELS = 4
"""The most labels a log axis of the convergence panel carries."""

PADDING = (10, 12, 0, 0)
"""The charts' padding [px] (top, right, bottom, left): the top leaves room for half a label."""

_SAFETY = "safety flag (session.torque_limit)"
_ACTUATOR = "actuator limit (robot.torque_max)"
_DASH = {"solid": [], "dash": [6, 4], "dot": [2, 3]}
_K_INCRS = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000)
_SECOND = {"force_band": "band", "path_length_ratio": "hand path ratio", "target_amplitude": "A_k"}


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
    if is_recording(result):  # a log says neither when a spasm was nor what τ the motor gave
        return Extras()
    lp = result.config.limb
    n = result.config.session.iterations
    ks = lp.spasm_iteration
    spasm = ks if ks <= n and spasm_active(lp, ks) else None
    return Extras(spasm=spasm, actuator=result.config.robot.torque_max is not None)


def _second(metric: str) -> str:
    """The words of a chart's second measure, as its title gives them (``band``)."""
    return _SECOND.get(metric, METRIC_WORDS.get(metric, metric))


def _metrics_of(chart: ConvergenceChart, name: str) -> tuple[tuple[str, str], ...]:
    adapts = name == RECORDED or learns(name)  # ε: a learner's adapted target, a recording's
    return tuple((m, d) for m, d in chart.metrics if m != "epsilon" or adapts)


def _decade_text(v: float) -> str:
    e = math.floor(math.log10(v) + 1e-9)
    if -4 <= e <= 4:
        return f"{v:.{max(0, -e)}f}"
    mantissa = v / 10.0**e
    return f"{mantissa:g}e{e}" if round(mantissa) != 1 else f"1e{e}"


def log_axis(values: Sequence[NDArray[Any]]) -> dict[str, Any] | None:
    """The range, ticks and labels of a log axis drawing ``values`` (None: nothing to draw).

    The range runs from the decade at or below the least positive value to the decade at or
    above the largest; the ticks are at the decades (at 1, 2, 5 and 10 when the range is one
    decade; every second or third decade when there are more than :data:`LOG_LABELS`).
    """
    arrays = [np.asarray(v, dtype=float).ravel() for v in values]
    drawn = np.concatenate([v[np.isfinite(v) & (v > 0)] for v in arrays] or [np.zeros(0)])
    if len(drawn) == 0:
        return None
    lo = math.floor(math.log10(float(np.min(drawn))) + 1e-9)
    hi = math.ceil(math.log10(float(np.max(drawn))) - 1e-9)
    hi = max(hi, lo + 1)
    if hi - lo == 1:
        splits = [m * 10.0**lo for m in (1, 2, 5)] + [10.0**hi]
    else:
        step = math.ceil((hi - lo) / (LOG_LABELS - 1))
        hi = lo + step * math.ceil((hi - lo) / step)
        splits = [10.0**e for e in range(lo, hi + 1, step)]
    splits = [float(f"{s:.12g}") for s in splits]
    return {
        "range": (splits[0], splits[-1]),
        "splits": tuple(splits),
        "values": tuple(_decade_text(s) for s in splits),
    }


def _log_values(
    result: SessionResult | None, chart: ConvergenceChart, controllers: Sequence[str]
) -> list[NDArray[Any]]:
    out = []
    for name in controllers:
        run = result.runs.get(name) if result is not None else None
        if run is None or not run.iterations:
            continue
        out += [np.asarray(run.metric(m), dtype=float) for m, _d in _metrics_of(chart, name)]
    return out


def convergence_options(
    chart: ConvergenceChart,
    controllers: Sequence[str],
    extras: Extras = Extras(),
    result: SessionResult | None = None,
) -> dict[str, Any]:
    """uPlot options of ``chart`` (everything but the data) for ``controllers``; a log axis
    spans the decades of ``result``'s values (:func:`log_axis`)."""
    series: list[dict[str, Any]] = [{"label": "k"}]
    for name in controllers:
        label, col = run_name(name), colour(name)
        for metric, dash in _metrics_of(chart, name):
            series.append(
                {
                    "label": label if dash == "solid" else f"{label} ({_second(metric)})",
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
        ticks = log_axis(_log_values(result, chart, controllers))
        if ticks is not None:
            scales["y"]["range"] = ticks["range"]
            y_axis["splits"], y_axis["values"] = ticks["splits"], ticks["values"]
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
        "padding": PADDING,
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
