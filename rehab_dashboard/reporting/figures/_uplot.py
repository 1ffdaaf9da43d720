"""What the uPlot charts (:mod:`.traces`, :mod:`.convergence`) share: the axis fonts, a line
series, the cursor (a series on a 0–1 scale of its own, ``now``, fixed at the bottom and top of
the plot whatever the data) and zoom by dragging along x."""

from __future__ import annotations

from typing import Any

from rehab_dashboard.reporting.style import COLOURS, FONT_PX

__all__ = ["AXIS", "DRAG_ZOOM", "NOW_SCALE", "cursor_series", "line_series"]

_FONT = f"{FONT_PX}px system-ui, sans-serif"

AXIS: dict[str, Any] = {"font": _FONT, "labelFont": _FONT, "labelSize": 16, "gap": 4}
"""The options every axis has (fonts at :data:`~rehab_dashboard.reporting.style.FONT_PX`)."""

NOW_SCALE: dict[str, Any] = {"auto": False, "range": (0.0, 1.0)}
"""The ``now`` scale of the cursor series: 0 = bottom and 1 = top of the plot."""

DRAG_ZOOM: dict[str, Any] = {"drag": {"x": True, "y": False, "setScale": True}}
"""uPlot's ``cursor`` options: drag along x to zoom (double-click resets)."""


def line_series(
    label: str,
    stroke: str,
    *,
    width: float = 1.5,
    dash: list[int] | None = None,
    span_gaps: bool = True,
    **extra: Any,
) -> dict[str, Any]:
    """A line series without point markers (``extra``: more uPlot series options)."""
    out: dict[str, Any] = {"label": label, "stroke": stroke, "width": width}
    if dash is not None:
        out["dash"] = dash
    return {**out, "points": {"show": False}, "spanGaps": span_gaps, **extra}


def cursor_series(label: str) -> dict[str, Any]:
    """The cursor: a dotted red series on the ``now`` scale (NaN but for a vertical segment)."""
    return line_series(
        label, COLOURS["cursor"], width=1.5, dash=[2, 3], span_gaps=False, scale="now"
    )
