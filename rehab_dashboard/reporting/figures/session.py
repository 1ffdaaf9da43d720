"""The dashboard's plotly figures: the convergence panel, the control surface and the
membership functions.

* :func:`convergence_figure`: the measures of every iteration against k (force error RMS and band,
  position error RMS, energy E_k (eq. 3), TTR and the hand path length ratio, F̄ with the target
  amplitude A_k, ε (eq. 7), SPARC, LDLJ, peak |τ| with the safety flag ``session.torque_limit``
  and the actuator limit ``robot.torque_max`` as lines, and the share of samples at the actuator
  limit), with a cursor at the selected iteration. The cursor is a layout shape and the layout
  carries a ``datarevision`` that changes only with the data, so moving the cursor makes
  ``Plotly.react`` redraw the shapes, not the traces.
* :func:`surface_figure`: the fuzzy control surface Δε(x_F, x_T) (eqs. 8–10) as a heatmap with the
  session's numbered (x_F, x_T) path;
* :func:`membership_figure`: the five Gaussian terms of the inputs and of the output.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go
from numpy.typing import NDArray

from rehab_dashboard.core.controllers import CONTROLLERS, learns
from rehab_dashboard.core.limb import spasm_active
from rehab_dashboard.core.recovery import (
    LABELS,
    Terms,
    control_surface,
    fuzzy_terms,
    membership_curves,
)
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.library.replay import judged_run
from rehab_dashboard.reporting.figures._base import (
    FONT,
    LEGEND,
    axis_name,
    band_shapes,
    cursor_shapes,
    hline_shape,
    line,
    make_figure,
    subplot_layout,
)
from rehab_dashboard.reporting.figures.system import (
    loaded_system,
    system_membership_figure,
    system_surface_data,
)
from rehab_dashboard.reporting.style import COLOURS, LABEL_COLOURS, colour, run_name

__all__ = [
    "CONVERGENCE_PANELS",
    "LOG_PANELS",
    "PANEL_SERIES",
    "PANEL_TITLES",
    "PANEL_Y_TITLES",
    "SURFACE_POINTS",
    "convergence_figure",
    "convergence_revision",
    "membership_figure",
    "surface_figure",
]

SURFACE_POINTS = 41
"""Grid points per axis of the control surface."""

PANEL_TITLES = (
    "force error RMS; band ···",
    "position error RMS",
    "energy E_k (eq. 3)",
    "TTR; hand path ratio - -",
    "F̄; target A_k - -",
    "target change ε (eq. 7)",
    "smoothness SPARC",
    "jerk LDLJ",
    "peak |τ|; limits - -",
    "time at actuator limit",
)
"""The title of each panel of the convergence panel (plotly here, uPlot in the dashboard)."""
PANEL_Y_TITLES = (
    "F_kd − F [N·m]",
    "q_d − q [rad]",
    "E_k [mixed]",
    "ratio [–]",
    "torque [N·m]",
    "ε [–]",
    "SPARC [–]",
    "LDLJ [–]",
    "|τ| [N·m]",
    "samples [%]",
)
"""The y axis title (with the unit) of each panel."""
LOG_PANELS = (1, 2, 3)
"""The panels with a log y axis."""
CONVERGENCE_PANELS = range(1, 11)
"""The subplots of the convergence panel."""

PANEL_SERIES: tuple[tuple[int, str, str], ...] = (
    (1, "force_rms", "solid"),
    (1, "force_band", "dot"),
    (2, "position_rms", "solid"),
    (3, "energy", "solid"),
    (4, "ttr", "solid"),
    (4, "path_length_ratio", "dash"),
    (5, "mean_force", "solid"),
    (5, "target_amplitude", "dash"),
    (6, "epsilon", "solid"),
    (7, "sparc", "solid"),
    (8, "ldlj", "solid"),
    (9, "peak_torque", "solid"),
    (10, "saturation", "solid"),
)
"""``(panel, metric, dash)`` of every measure drawn against k, per controller (ε: those that
learn)."""


def convergence_revision(result: SessionResult | None, controllers: Sequence[str]) -> str:
    """The ``datarevision`` of the convergence figure: the same for the same data."""
    return f"{id(result)}:{','.join(controllers)}"


def convergence_figure(
    result: SessionResult | None,
    *,
    controllers: Sequence[str] = CONTROLLERS,
    selected: int | None = None,
) -> go.Figure:
    """The measures of every iteration against k, with a cursor at iteration ``selected``."""
    layout = subplot_layout(
        5, 2, PANEL_TITLES, PANEL_Y_TITLES, "iteration k [–]", LOG_PANELS, vertical_spacing=0.06
    )
    data: list[dict[str, Any]] = []
    n = result.config.session.iterations if result else 1
    for name in controllers:
        run = result.runs.get(name) if result else None
        if run is None or not run.iterations:
            continue
        label, col = run_name(name), colour(name)
        k = run.metric("k").astype(np.float32)
        for axis, metric, dash in PANEL_SERIES:
            if metric == "epsilon" and not learns(name):
                continue
            y = run.metric(metric)
            if metric == "saturation":
                y = 100.0 * y
            data.append(
                line(
                    k,
                    y.astype(np.float32),
                    name=label,
                    colour=col,
                    axis=axis,
                    dash=dash,
                    legend=metric == "force_rms",
                    mode="lines+markers",
                )
            )
    fixed: list[dict] = []
    if result is not None:
        lp = result.config.limb
        if lp.spasm_iteration <= n and spasm_active(lp, lp.spasm_iteration):
            ks = lp.spasm_iteration
            fixed += band_shapes(ks - 0.5, ks + 0.5, CONVERGENCE_PANELS)
        fixed.append(hline_shape(result.config.session.torque_limit, 9, COLOURS["safety"]))
        if result.config.robot.torque_max is not None:
            fixed.append(hline_shape(result.config.robot.torque_max, 9, COLOURS["actuator"], "dot"))
    layout["meta"] = {"fixed_shapes": len(fixed)}
    layout["shapes"] = fixed + (cursor_shapes(selected, CONVERGENCE_PANELS) if selected else [])
    layout["datarevision"] = convergence_revision(result, controllers)
    for i in (9, 10):  # |τ| and a share of samples start at 0
        layout[f"yaxis{axis_name(i)}"]["rangemode"] = "tozero"
    for i in CONVERGENCE_PANELS:
        x = layout[f"xaxis{axis_name(i)}"]
        x["range"] = [0.5, max(n, 1) + 0.5]
        x["dtick"] = 1 if n <= 12 else None
    return make_figure(data, layout)


@functools.lru_cache(maxsize=32)
def _surface(rules: tuple[str, ...], terms: Terms) -> tuple[NDArray, NDArray, NDArray]:
    xs, ys, z = control_surface(SURFACE_POINTS, rules, terms=terms)
    return xs.astype(np.float32), ys.astype(np.float32), z.astype(np.float32)


def surface_figure(
    rules: Sequence[str],
    result: SessionResult | None = None,
    *,
    selected: int | None = None,
    terms: Any = None,
) -> go.Figure:
    """The control surface Δε(x_F, x_T) of ``rules`` with the numbered path of the first learning
    controller's run (:data:`LEARNER`).

    ``terms``: the membership terms (a config's ``fuzzy`` group; None: the design's). A group
    whose ``fuzzy.system`` is set draws that system on its own input ranges, with the path as the
    system reads it (clipped to those ranges; design section 9)."""
    system = loaded_system(terms)
    names = ("x_F: normalised ΔF̄ [–]", "x_T: normalised ΔTTR [–]")
    x_range = y_range = (-1.0, 1.0)
    z_range, z_title = (-0.5, 0.5), "Δε [–]"
    if system is None:
        xs, ys, z = _surface(tuple(rules), fuzzy_terms(terms))
    else:
        xs, ys, z = system_surface_data(system, SURFACE_POINTS)
        y_range, x_range = system.inputs[0].range, system.inputs[1].range
        names = (f"{system.inputs[1].name} (x_F)", f"{system.inputs[0].name} (x_T)")
        z_title = f"{system.output.name} (Δε)"
        z_range = (min(system.output.range[0], float(z.min())),
                   max(system.output.range[1], float(z.max())))  # fmt: skip
    data: list[dict[str, Any]] = [
        {
            "type": "heatmap",
            "x": xs,
            "y": ys,
            "z": z,
            "zmin": z_range[0],
            "zmax": z_range[1],
            "colorscale": "RdBu",
            "reversescale": True,  # negative (cut the target) red, positive blue, as the table
            "colorbar": {"title": {"text": z_title, "side": "right"}, "thickness": 12},
            "hovertemplate": "x_F %{x:.2f}<br>x_T %{y:.2f}<br>Δε %{z:+.3f}<extra></extra>",
            "name": "Δε",
        }
    ]
    note = ""
    run = judged_run(result)  # ILIC's adapted iterations, or a recording's repetitions
    if run is not None and len(run.iterations) >= 2:
        ms = run.metrics[1:]
        # Numbers only on the first, the last and the selected point (crowded paths stay
        # readable); every point names its iteration on hover.
        labelled = {ms[0].k, ms[-1].k, selected}
        data.append(
            {
                "type": "scatter",
                "mode": "lines+markers+text",
                "x": np.clip([m.x_f for m in ms], *x_range).astype(np.float32),
                "y": np.clip([m.x_t for m in ms], *y_range).astype(np.float32),
                "text": [str(m.k) if m.k in labelled else "" for m in ms],
                "customdata": [m.k for m in ms],
                "textposition": "top center",
                "textfont": {"size": 11, "color": "#111111"},
                "line": {"color": "#111111", "width": 1},
                "marker": {"color": "#ffd700", "size": 7, "line": {"color": "#111", "width": 1}},
                "name": "session path (k)",
                "hovertemplate": "k %{customdata}: x_F %{x:.2f}, x_T %{y:.2f}<extra></extra>",
            }
        )
        if selected is not None and 2 <= selected <= len(run.iterations):
            m = run.metrics[selected - 1]
            data.append(
                {
                    "type": "scatter",
                    "mode": "markers",
                    "x": [float(np.clip(m.x_f, *x_range))],
                    "y": [float(np.clip(m.x_t, *y_range))],
                    "marker": {"size": 16, "color": "rgba(0,0,0,0)", "line": {"width": 2.5}},
                    "name": f"iteration {selected}",
                    "hoverinfo": "skip",
                }
            )
    elif result is not None:
        note = (
            "adaptation off (Controller tab): no path"
            if run is None
            else "the path needs two iterations"
        )
    layout = {
        "title": {
            "text": note,
            "font": {"size": 12, "color": "#555"},
            "x": 0.02,
            "xanchor": "left",
            "yref": "container",
            "y": 1,
            "yanchor": "top",
            "pad": {"t": 32},
        },
        "xaxis": {"title": {"text": names[0]}, "range": _padded(x_range)},
        "yaxis": {"title": {"text": names[1]}, "range": _padded(y_range)},
        "margin": {"l": 56, "r": 10, "t": 58, "b": 46},
        "font": dict(FONT),
        "showlegend": False,
        "uirevision": "keep",
    }
    return make_figure(data, layout)


def _padded(r: tuple[float, float]) -> list[float]:
    pad = 0.025 * (r[1] - r[0])
    return [r[0] - pad, r[1] + pad]


def membership_figure(terms: Any = None) -> go.Figure:
    """The five Gaussian terms NB … PB of the inputs (x_T, x_F) and of the output (Δε).

    When the ΔF̄ terms differ from the ΔTTR ones (an imported .fis) they are drawn dashed; a
    config group whose ``fuzzy.system`` is set draws that system's terms
    (:func:`~rehab_dashboard.reporting.figures.system.system_membership_figure`)."""
    system = loaded_system(terms)
    if system is not None:
        return system_membership_figure(system)
    return _membership_figure(fuzzy_terms(terms))


@functools.lru_cache(maxsize=16)
def _membership_figure(terms: Terms) -> go.Figure:
    curves = membership_curves(101, terms=terms)
    data: list[dict[str, Any]] = []
    parts = [(1, "input", "solid"), (2, "output", "solid")]
    if (terms.force_centres, terms.force_sigmas) != (terms.ttr_centres, terms.ttr_sigmas):
        parts.insert(1, (1, "force", "dash"))
    for axis, part, dash in parts:
        x = curves[part]["x"].astype(np.float32)
        for label in LABELS:
            data.append(
                line(
                    x,
                    curves[part][label].astype(np.float32),
                    name=label,
                    colour=LABEL_COLOURS[label] if label != "ZE" else "#7f7f7f",
                    axis=axis,
                    dash=dash,
                    legend=axis == 1 and dash == "solid",
                )
            )

    def padded(part: str) -> list[float]:  # the end ticks clear of the μ axis's labels
        x = curves[part]["x"]
        pad = 0.08 * float(x.max() - x.min())
        return [float(x.min()) - pad, float(x.max()) + pad]

    y_axis = {"title": {"text": "μ [–]"}, "range": [-0.04, 1.08], "tickvals": [0, 0.5, 1]}
    layout = {
        "grid": {"rows": 1, "columns": 2, "pattern": "independent"},
        "xaxis": {
            "title": {"text": "x_T, x_F [–]"},
            "domain": [0, 0.44],
            "range": padded("input"),
            "automargin": True,
        },
        "yaxis": dict(y_axis),
        "xaxis2": {
            "title": {"text": "Δε [–]"},
            "domain": [0.58, 1],
            "range": padded("output"),
            "automargin": True,
        },
        "yaxis2": {**y_axis, "anchor": "x2"},
        "margin": {"l": 48, "r": 10, "t": 40, "b": 12},
        "legend": dict(LEGEND),
        "font": dict(FONT),
        "plot_bgcolor": "white",
    }
    return make_figure(data, layout)
