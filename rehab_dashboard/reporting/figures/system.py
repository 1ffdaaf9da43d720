"""The figures of a general fuzzy system (the config's ``fuzzy.system``): its membership functions
and its control surface's data, on the system's own ranges (design section 9).

:func:`system_membership_figure` draws every term of the two inputs and of a Mamdani output with
the same membership functions the evaluator runs (:func:`~rehab_dashboard.core.recovery.
membership.curve`); a Sugeno output's terms are listed in the title (constants and planes have no
curve over the output range). :func:`system_surface_data` is the surface
:func:`~rehab_dashboard.reporting.figures.session.surface_figure` draws for such a system.
"""

from __future__ import annotations

import functools
import html
from typing import Any

import numpy as np
import plotly.graph_objects as go
from numpy.typing import NDArray

from rehab_dashboard.core.config.fuzzy_system import FuzzySystem, Variable, parse_system
from rehab_dashboard.core.recovery import system_surface
from rehab_dashboard.core.recovery.membership import curve
from rehab_dashboard.reporting.figures._base import FONT, line, make_figure

__all__ = [
    "TERM_COLOURS",
    "loaded_system",
    "system_membership_figure",
    "system_surface_data",
    "variable_figure",
]

TERM_COLOURS = (
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    "#bcbd22", "#7f7f7f",
)  # fmt: skip
"""The colour of a variable's n-th term (cycled), in the figures and the rule table."""


def loaded_system(terms: Any) -> FuzzySystem | None:
    """The general system a config's ``fuzzy`` group runs (its ``fuzzy.system``), or None when it
    runs the design's 5×5 table (``terms`` None, :class:`~rehab_dashboard.core.recovery.Terms`, or
    a group with an empty ``system``).

    Args:
        terms: a config's ``fuzzy`` group, or anything :func:`fuzzy_terms` takes.
    """
    text = getattr(terms, "system", "")
    return parse_system(text) if isinstance(text, str) and text else None


@functools.lru_cache(maxsize=16)
def system_surface_data(
    system: FuzzySystem, n: int
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """``(xs, ys, Z)`` of ``system``'s control surface on an n×n grid of its input ranges
    (:func:`~rehab_dashboard.core.recovery.system_surface`), as float32 for plotly.

    Args:
        system: the fuzzy system.
        n: points per axis.
    """
    xs, ys, z = system_surface(system, n)
    return xs.astype(np.float32), ys.astype(np.float32), z.astype(np.float32)


def _curves(
    var: Variable, axis: int, selected: int | None = None
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The curves of ``var``'s terms on subplot ``axis`` and each one's name at its peak; term
    ``selected`` (if any) drawn wide and named in bold, the others thinner."""
    x = np.linspace(var.range[0], var.range[1], 201)
    traces, names = [], []
    placed: list[tuple[float, float]] = []  # where the names on the lower line are
    suffix = "" if axis == 1 else str(axis)
    for i, t in enumerate(var.terms):
        mu = curve(t.kind, t.params, x)
        colour = TERM_COLOURS[i % len(TERM_COLOURS)]
        width = 1.5 if selected is None else 3.5 if i == selected else 1.2
        trace = line(
            x.astype(np.float32), mu.astype(np.float32), name=f"{var.name}: {t.name}",
            colour=colour, axis=axis, legend=False, width=width,
        )  # fmt: skip
        trace["hovertemplate"] = f"{trace['name']}<br>%{{x:.3g}}: μ %{{y:.2f}}<extra></extra>"
        traces.append(trace)
        peak = float(np.mean(x[mu >= mu.max() - 1e-9]))
        at = (peak - var.range[0]) / (var.range[1] - var.range[0])
        anchor = "left" if at < 0.1 else "right" if at > 0.9 else "center"  # names inside
        w = 0.025 * len(t.name)  # about a 10 px character on a 250 px wide panel
        lo = at if anchor == "left" else at - w if anchor == "right" else at - w / 2
        near = any(lo < b and a < lo + w for a, b in placed)  # names would overlap: a line up
        if not near:
            placed.append((lo, lo + w))
        label = html.escape(t.name, quote=False)  # plotly reads the text as HTML
        names.append(
            {"x": peak, "y": 1.0, "xref": f"x{suffix}", "yref": f"y{suffix}",
             "text": f"<b>{label}</b>" if i == selected else label,
             "showarrow": False, "yanchor": "bottom", "xanchor": anchor,
             "yshift": 10 if near else 0, "font": {"size": 10, "color": colour}}
        )  # fmt: skip
    return traces, names


@functools.lru_cache(maxsize=16)
def system_membership_figure(system: FuzzySystem) -> go.Figure:
    """The terms of ``system``: input 1, input 2 and (Mamdani) the output, one panel each (one
    above the other), on the variables' own ranges, each term named at its peak (design section
    9).

    Args:
        system: the fuzzy system.
    """
    mamdani = system.type == "mamdani"
    variables = [*system.inputs, system.output] if mamdani else list(system.inputs)
    data: list[dict[str, Any]] = []
    notes: list[dict[str, Any]] = []
    n = len(variables)
    gap = 0.12
    height = (1.0 - gap * (n - 1)) / n
    layout: dict[str, Any] = {
        "margin": {"l": 40, "r": 10, "t": 24, "b": 8},
        "font": dict(FONT),
        "plot_bgcolor": "white",
        "showlegend": False,
    }
    for k, var in enumerate(variables):
        axis = k + 1
        traces, names = _curves(var, axis)
        data += traces
        notes += names
        suffix = "" if axis == 1 else str(axis)
        lo, hi = var.range
        pad = 0.03 * (hi - lo)
        top = 1.0 - k * (height + gap)
        layout[f"xaxis{suffix}"] = {
            "title": {"text": var.name, "standoff": 2},
            "range": [lo - pad, hi + pad],
            "anchor": f"y{suffix}",
            "automargin": True,
        }
        layout[f"yaxis{suffix}"] = {
            "title": {"text": "μ"}, "range": [-0.04, 1.2], "tickvals": [0, 0.5, 1],
            "domain": [max(0.0, top - height), min(1.0, top)], "anchor": f"x{suffix}",
        }  # fmt: skip
    layout["annotations"] = notes
    if not mamdani:
        terms = ", ".join(f"{t.name} {t.kind}" for t in system.output.terms)
        layout["title"] = {"text": f"output {system.output.name}: {terms}", "font": {"size": 11}}
    return make_figure(data, layout)


def variable_figure(system: FuzzySystem, v: int, selected: int | None = None) -> go.Figure:
    """The terms of one variable of ``system`` on its own range, each named at its peak, term
    ``selected`` drawn wide (the term being edited): one panel of
    :func:`system_membership_figure`, so an edit of one variable redraws only its curves
    (design section 9).

    Args:
        system: the fuzzy system.
        v: the variable: 0, 1 the inputs, 2 the output (a Mamdani output only: a Sugeno
            output's terms have no curve over its range).
        selected: the index of the term drawn wide, or None.
    """
    variables = [*system.inputs, system.output]
    if v == 2 and system.type != "mamdani":
        raise ValueError("a Sugeno output's terms have no curves")
    return _variable_figure(variables[v], selected)


@functools.lru_cache(maxsize=64)
def _variable_figure(var: Variable, selected: int | None) -> go.Figure:
    traces, names = _curves(var, 1, selected)
    lo, hi = var.range
    pad = 0.03 * (hi - lo)
    layout: dict[str, Any] = {
        "margin": {"l": 40, "r": 10, "t": 30, "b": 8},  # the names below the toolbar
        "font": dict(FONT),
        "plot_bgcolor": "white",
        "showlegend": False,
        "xaxis": {
            "title": {"text": var.name, "standoff": 2},
            "range": [lo - pad, hi + pad],
            "automargin": True,
        },
        "yaxis": {"title": {"text": "μ"}, "range": [-0.04, 1.2], "tickvals": [0, 0.5, 1]},
        "annotations": names,
    }
    return make_figure(traces, layout)
