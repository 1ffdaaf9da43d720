"""The per-sample traces of one iteration as uPlot charts (viser's ``gui.add_uplot``).

Four charts per joint, one above the other: the interaction torque F with its target F_kd
(dashed), the robot torque τ (the issue of torque safety: beside F, for both controllers), the
position error q_d − q and the joint speed q̇ with the desired q̇_d (dashed grey). Each controller
has its colour (:mod:`..style`) and the legend names it as the dashboard does (ILIC, traditional).

The builders here are pure: :func:`trace_options` gives a chart's options (title, series, axes,
scales, cursor), which depend only on the controllers shown, so a new iteration or a new result
changes the data alone and the page keeps the chart (and the user's zoom); :func:`trace_data`
gives the arrays. Samples are reduced to an envelope of at most ``max_points`` points: each bucket
of samples contributes its first and last time and, per series, its minimum and maximum (in time
order), so chatter and one-sample spikes stay visible. The playback cursor is one more series, on a
scale of its own fixed at 0 (bottom) to 1 (top), that is NaN except for a vertical segment at the
cursor's time (two samples inserted at that time; the other series are interpolated there, so
their lines do not change).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rehab_dashboard.core.limb import spasm_active
from rehab_dashboard.core.simulation import ControllerRun, SessionResult, Trace
from rehab_dashboard.library.replay import RECORDED, RecordedResult, is_recording
from rehab_dashboard.reporting.figures._cache import per_result
from rehab_dashboard.reporting.figures._uplot import (
    AXIS,
    DRAG_ZOOM,
    NOW_SCALE,
    cursor_series,
    line_series,
)
from rehab_dashboard.reporting.style import COLOURS, colour, run_name

__all__ = [
    "CHARTS",
    "JOINTS",
    "TRACE_POINTS",
    "Chart",
    "chart_title",
    "envelope",
    "iteration_csv",
    "iteration_trace",
    "missing_controllers",
    "trace_data",
    "trace_heading",
    "trace_options",
]

TRACE_POINTS = 300
"""Most points per series of a uPlot chart."""

JOINTS = ("joint 1 (shoulder)", "joint 2 (elbow)")
"""The joints as the plots name them."""


@dataclass(frozen=True)
class Chart:
    """One trace chart: its key, its title and the title of its y axis (with the unit)."""

    key: str
    title: str
    y_title: str


CHARTS = (
    Chart("F", "interaction torque F; target F_kd - -", "F [N·m]"),
    Chart("tau", "robot torque τ", "τ [N·m]"),
    Chart("pos", "position error q_d − q", "q_d − q [rad]"),
    Chart("speed", "joint speed q̇; desired q̇_d - -", "q̇ [rad/s]"),
)
"""The charts, top to bottom."""


def iteration_trace(run: ControllerRun, k: int) -> Trace | None:
    """The traces of iteration ``k`` of ``run`` (the diverging one too), or None."""
    if 1 <= k <= len(run.iterations):
        return run.iterations[k - 1].trace
    if run.diverged_at == k:
        return run.diverged_trace
    return None


def _series_of(chart: str, trace: Trace, j: int) -> list[NDArray[Any]]:
    if chart == "F":
        return [trace.F[:, j], trace.Fkd[:, j]]
    if chart == "tau":
        return [trace.tau[:, j]]
    if chart == "pos":
        return [trace.qd[:, j] - trace.q[:, j]]
    return [trace.qdot[:, j]]


def _series_options(chart: str, name: str, target: str = "F_kd") -> list[dict[str, Any]]:
    label, col = run_name(name), colour(name)
    if chart == "F":
        fkd = target if name == RECORDED else f"{target} {label}"
        return [
            line_series(label, col),
            line_series(fkd, col, width=1.0, dash=[6, 4]),
        ]
    return [line_series(label, col)]


def chart_title(chart: Chart, controllers: Sequence[str]) -> str:
    """A chart's title; a recording's names the recording (and says it has no τ)."""
    if RECORDED not in controllers:
        return chart.title
    if chart.key == "tau":
        return "recording: robot torque τ (not recorded)"
    return f"recording: {chart.title}"


def trace_options(
    chart: Chart,
    controllers: Sequence[str],
    joint: int,
    missing: Sequence[str] = (),
    *,
    target: str = "F_kd",
) -> dict[str, Any]:
    """uPlot options of ``chart`` (everything but the data) for ``controllers`` and ``joint``
    (1 or 2): constant while the controllers, the joint and the ``missing`` controllers (those
    without data for the iteration shown: their series are hidden, so their NaN do not reach
    uPlot's y range) stay. ``target`` names a recording's F_kd line
    (:func:`~rehab_dashboard.library.replay.fkd_label`: the file's, or a stated one)."""
    series: list[dict[str, Any]] = [{"label": "t [s]"}]
    for name in controllers:
        own = _series_options(chart.key, name, target)
        if name in missing or (name == RECORDED and chart.key == "tau"):  # a log has no τ
            own = [{**s, "show": False} for s in own]
        series += own
    if chart.key == "speed":
        series.append(line_series("desired q̇_d", COLOURS["desired"], width=1.0, dash=[3, 3]))
    series.append(cursor_series("now"))
    return {
        "title": f"{chart_title(chart, controllers)} · {JOINTS[joint - 1]}",
        "series": tuple(series),
        "axes": (
            {**AXIS, "label": "t [s]", "size": 42, "labelGap": 2},
            {**AXIS, "label": chart.y_title, "size": 56},
        ),
        "scales": {"x": {"time": False}, "now": NOW_SCALE},
        "cursor": DRAG_ZOOM,
        "legend": {"show": True, "live": False},
    }


def envelope(
    t: NDArray[Any], ys: Sequence[NDArray[Any]], max_points: int = TRACE_POINTS
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]]]:
    """``(x, [y, ...])`` reduced to at most ``max_points`` points (see the module docstring)."""
    n = len(t)
    t = np.asarray(t, dtype=float)
    if n <= max_points:
        return t.copy(), [np.asarray(y, dtype=float).copy() for y in ys]
    buckets = max(max_points // 2, 1)
    size = math.ceil(n / buckets)
    pad = buckets * size - n

    def blocks(a: NDArray[Any]) -> NDArray[np.float64]:
        return np.pad(np.asarray(a, dtype=float), (0, pad), mode="edge").reshape(buckets, size)

    tb = blocks(t)
    x = np.stack([tb[:, 0], tb[:, -1]], axis=1).ravel()
    out = []
    for y in ys:
        yb = blocks(y)
        gap = np.isnan(yb)  # a bucket of NaN only (a recording has no τ) stays NaN
        lo = np.argmin(np.where(gap, np.inf, yb), axis=1)
        hi = np.argmax(np.where(gap, -np.inf, yb), axis=1)
        rows = np.arange(buckets)
        first = np.where(lo <= hi, yb[rows, lo], yb[rows, hi])
        last = np.where(lo <= hi, yb[rows, hi], yb[rows, lo])
        out.append(np.stack([first, last], axis=1).ravel())
    return x, out


def _with_cursor(
    x: NDArray[np.float64], ys: list[NDArray[np.float64]], cursor: float | None
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]], NDArray[np.float64]]:
    if cursor is None or len(x) == 0 or not (x[0] <= cursor <= x[-1]):
        return x, ys, np.full(len(x), np.nan)
    i = int(np.searchsorted(x, cursor))
    x2 = np.insert(x, i, [cursor, cursor])
    ys2 = []
    for y in ys:
        ok = np.isfinite(y)
        at = float(np.interp(cursor, x[ok], y[ok])) if ok.any() else np.nan
        ys2.append(np.insert(y, i, [at, at]))
    now = np.full(len(x2), np.nan)
    now[i], now[i + 1] = 0.0, 1.0
    return x2, ys2, now


@per_result
def trace_data(
    result: SessionResult | None,
    k: int,
    chart: Chart,
    controllers: Sequence[str],
    joint: int,
    *,
    cursor: float | None = None,
    max_points: int = TRACE_POINTS,
) -> tuple[NDArray[np.float64], ...]:
    """The arrays of ``chart`` for iteration ``k``: x, then one per series of
    :func:`trace_options` (NaN where a controller has no data), the cursor last."""
    j = joint - 1
    traces: list[Trace | None] = []
    for name in controllers:
        run = result.runs.get(name) if result else None
        traces.append(iteration_trace(run, k) if run else None)
    have = [tr for tr in traces if tr is not None and len(tr.t)]
    base = max(have, key=lambda tr: len(tr.t)).t if have else np.array([0.0, 1.0])
    raw: list[NDArray[Any]] = []
    for name, tr in zip(controllers, traces, strict=True):
        width = len(_series_options(chart.key, name))
        if tr is None or len(tr.t) == 0:
            raw += [np.full(len(base), np.nan)] * width
            continue
        for y in _series_of(chart.key, tr, j):
            full = np.full(len(base), np.nan)
            full[: len(y)] = y[: len(base)]
            raw.append(full)
    if chart.key == "speed":
        desired = next((tr.qd_dot[:, j] for tr in have), None)
        raw.append(desired[: len(base)] if desired is not None else np.full(len(base), np.nan))
    x, ys = envelope(base, raw, max_points)
    x, ys, now = _with_cursor(x, ys, cursor)
    return (x, *ys, now)


def missing_controllers(
    result: SessionResult | None, k: int, controllers: Sequence[str]
) -> tuple[str, ...]:
    """The controllers of ``controllers`` with no traces for iteration ``k``."""
    out = []
    for name in controllers:
        run = result.runs.get(name) if result else None
        tr = iteration_trace(run, k) if run else None
        if tr is None or len(tr.t) == 0:
            out.append(name)
    return tuple(out)


def trace_heading(result: SessionResult | None, k: int, controllers: Sequence[str]) -> str:
    """The line above the charts: ``iteration k = 3``, what has no data, and the spasm; for a
    recording, ``recording 'name': repetition k = 3 of 12`` (a log says no spasm)."""
    if result is not None and is_recording(result) and RECORDED in controllers:
        name = f" {result.name!r}" if isinstance(result, RecordedResult) else ""
        n = len(result.runs[RECORDED].iterations)
        return f"recording{name}: repetition k = {k} of {n}"
    text = f"iteration k = {k}"
    missing = [run_name(name) for name in missing_controllers(result, k, controllers)]
    if missing:
        text += f" — no data for {', '.join(missing)}"
    if result is not None:
        lp = result.config.limb
        if spasm_active(lp, k):
            end = lp.spasm_start + lp.spasm_duration
            text += f" — spasm {lp.spasm_start:g}–{end:g} s"
    return text


def iteration_csv(result: SessionResult, k: int, controllers: Sequence[str]) -> str:
    """Every sample of iteration ``k`` of ``controllers`` as CSV: a ``controller`` column, then
    ``t [s]``, ``q1 [rad]``, … (units in the headers), at full resolution."""
    buf = io.StringIO()
    header_done = False
    for name in controllers:
        run = result.runs.get(name)
        tr = iteration_trace(run, k) if run else None
        if tr is None:
            continue
        cols = tr.columns()
        if not header_done:
            buf.write(",".join(["controller", "k [1]", *cols]) + "\n")
            header_done = True
        block = np.column_stack([np.asarray(a, dtype=float) for a in cols.values()])
        label = run_name(name)
        for row in block:
            buf.write(f"{label},{k}," + ",".join(repr(float(v)) for v in row) + "\n")
    return buf.getvalue()
