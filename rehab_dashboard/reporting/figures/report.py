"""The figures of the HTML reports: the paper's figures 2–13 drawn from this model's results.

* :func:`force_tracking_figure`: F and F_kd over one iteration (figures 2–7, 9);
* :func:`error_figure`: F_kd − F of every iteration, later ones darker (figure 8);
* :func:`iterations_figure`: force error RMS and band per iteration, every run (log, decades);
* :func:`joint_figure`: position or speed tracking of one joint, first and last iteration
  (figures 10–13);
* :func:`report_surface_figure`: the control surface Δε(x_F, x_T) (eqs. 8–10) with the path;
* :func:`session_figures`: a session report's figures, in order.

Colours and names come from :mod:`..style`; every axis carries its unit.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from rehab_dashboard.core.adaptation import normalised_force, recovery_inputs
from rehab_dashboard.core.controllers import CONTROLLER_SPECS, LEARNER
from rehab_dashboard.core.recovery import control_surface
from rehab_dashboard.core.simulation import ControllerRun, SessionResult, Trace
from rehab_dashboard.reporting.style import COLOURS, FONT_PX, TITLE_PX, colour, run_name

__all__ = [
    "PAPER_ITERATIONS",
    "REPORT_LAYOUT",
    "error_figure",
    "force_tracking_figure",
    "iterations_figure",
    "joint_figure",
    "recovery_path",
    "report_surface_figure",
    "session_figures",
]

PAPER_ITERATIONS = (1, 3, 5, 8)
"""The iterations of the paper's figures 4–7."""

REPORT_LAYOUT: dict[str, Any] = {
    "template": "plotly_white",
    "height": 360,
    "font": {"size": FONT_PX},
    "margin": {"l": 60, "r": 20, "t": 64, "b": 45},
    "legend": {"orientation": "h", "y": -0.25, "yanchor": "top"},
}
"""The layout every report figure starts from."""
_LAYOUT = REPORT_LAYOUT


def _fig(title: str, rows: int = 1, cols: int = 2, subtitles: Sequence[str] = ()) -> go.Figure:
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=list(subtitles) or None)
    fig.update_layout(title={"text": title, "x": 0.01, "font": {"size": TITLE_PX}}, **_LAYOUT)
    fig.update_xaxes(automargin=True)
    fig.update_yaxes(automargin=True)
    return fig


def _line(x: np.ndarray, y: np.ndarray, name: str, colour: str, **kw: Any) -> go.Scatter:
    return go.Scatter(
        x=x, y=y, name=name, mode="lines", line={"color": colour, **kw.pop("line", {})}, **kw
    )


def force_tracking_figure(trace: Trace, title: str, run: str) -> go.Figure:
    """F and F_kd over one iteration, joint 1 left, joint 2 right."""
    fig = _fig(title, subtitles=("joint 1", "joint 2"))
    for j in range(2):
        first = j == 0
        fig.add_trace(
            _line(
                trace.t,
                trace.Fkd[:, j],
                "target F_kd",
                COLOURS["target"],
                line={"dash": "dash"},
                showlegend=first,
            ),
            1,
            j + 1,
        )
        fig.add_trace(
            _line(
                trace.t,
                trace.F[:, j],
                f"F ({run_name(run)})",
                colour(run),
                showlegend=first,
            ),
            1,
            j + 1,
        )
        fig.update_xaxes(title_text="t [s]", row=1, col=j + 1)
        fig.update_yaxes(title_text="interaction torque [N·m]", row=1, col=j + 1)
    return fig


def _shade(i: int, n: int) -> str:
    a = i / max(n - 1, 1)
    return f"rgb({int(200 - 170 * a)},{int(200 - 120 * a)},{int(230 - 50 * a)})"


def error_figure(run: ControllerRun, title: str) -> go.Figure:
    """F_kd − F over time for every iteration, darker for later ones."""
    fig = _fig(title, subtitles=("joint 1", "joint 2"))
    n = len(run.iterations)
    for i, it in enumerate(run.iterations):
        tr = it.trace
        for j in range(2):
            fig.add_trace(
                _line(
                    tr.t,
                    tr.Fkd[:, j] - tr.F[:, j],
                    f"k = {it.k}",
                    _shade(i, n),
                    showlegend=j == 0,
                    legendgroup=str(it.k),
                ),
                1,
                j + 1,
            )
    for j in range(2):
        fig.update_xaxes(title_text="t [s]", row=1, col=j + 1)
        fig.update_yaxes(title_text="F_kd − F [N·m]", row=1, col=j + 1)
    return fig


def iterations_figure(result: SessionResult, title: str) -> go.Figure:
    """Force error RMS and band per iteration, every run (log scale)."""
    fig = _fig(title, subtitles=("force error RMS", "force error band (t ≥ 0.1 s)"))
    for name, run in result.runs.items():
        k = run.metric("k")
        for col, metric in ((1, "force_rms"), (2, "force_band")):
            fig.add_trace(
                go.Scatter(
                    x=k,
                    y=run.metric(metric),
                    name=run_name(name),
                    mode="lines+markers",
                    showlegend=col == 1,
                    line={"color": colour(name)},
                ),
                1,
                col,
            )
    for col in (1, 2):
        fig.update_xaxes(title_text="iteration k [–]", dtick=1, row=1, col=col)
        fig.update_yaxes(
            title_text="F_kd − F [N·m]", type="log", dtick=1, exponentformat="power", row=1, col=col
        )
    return fig


def joint_figure(run: ControllerRun, joint: int, what: str, title: str) -> go.Figure:
    """q_j (``what="position"``) or q̇_j (``"speed"``) against the desired, first and last k."""
    fig = _fig(title, cols=2, subtitles=("tracking", "tracking error"))
    j = joint - 1
    its = [run.iterations[0], run.iterations[-1]] if len(run.iterations) > 1 else run.iterations[:1]
    first = its[0].trace
    desired = first.qd if what == "position" else first.qd_dot
    unit = "rad" if what == "position" else "rad/s"
    sym = "q" if what == "position" else "q̇"
    fig.add_trace(
        _line(first.t, desired[:, j], f"{sym}_d{joint}", COLOURS["target"], line={"dash": "dash"}),
        1,
        1,
    )
    for n, it in enumerate(its):
        tr = it.trace
        actual = tr.q if what == "position" else tr.qdot
        ref = tr.qd if what == "position" else tr.qd_dot
        col = "#9ecae1" if n == 0 and len(its) > 1 else colour(run.controller)
        fig.add_trace(_line(tr.t, actual[:, j], f"{sym}{joint}, k = {it.k}", col), 1, 1)
        fig.add_trace(
            _line(tr.t, ref[:, j] - actual[:, j], f"error, k = {it.k}", col, showlegend=False),
            1,
            2,
        )
    for c in (1, 2):
        fig.update_xaxes(title_text="t [s]", row=1, col=c)
    fig.update_yaxes(title_text=f"{sym}{joint} [{unit}]", row=1, col=1)
    fig.update_yaxes(title_text=f"{sym}_d{joint} − {sym}{joint} [{unit}]", row=1, col=2)
    return fig


def recovery_path(result: SessionResult) -> tuple[str, list[tuple[int, float, float, float]]]:
    """The run read by the recovery evaluation and its ``[(k, x_t, x_f, Δε), ...]`` for k ≥ 2.

    The run is the recording, or else the first controller that learns (:data:`LEARNER`). With
    adaptation off the path is what the rules would have recommended (nothing was applied).
    """
    name = "recorded" if "recorded" in result.runs else LEARNER
    run = result.runs.get(name)
    if run is None or len(run.iterations) < 2:
        return name, []
    ms = run.metrics
    if name == "recorded" or result.config.fuzzy.enabled:
        return name, [(m.k, m.x_t, m.x_f, m.delta_epsilon) for m in ms[1:]]
    p = result.config.fuzzy
    out = []
    for prev, cur in itertools.pairwise(ms):
        x_t, x_f, delta = recovery_inputs(
            p,
            (prev.ttr, normalised_force(p, prev.mean_force, prev.target_amplitude)),
            cur.ttr,
            normalised_force(p, cur.mean_force, cur.target_amplitude),
        )
        out.append((cur.k, x_t, x_f, delta))
    return name, out


def report_surface_figure(result: SessionResult, title: str) -> go.Figure:
    """The control surface Δε(x_F, x_T) of the session's rules, with its numbered path."""
    xs, ys, z = control_surface(41, result.config.fuzzy.rules, terms=result.config.fuzzy)
    fig = go.Figure(
        go.Heatmap(
            x=xs,
            y=ys,
            z=z,
            zmin=-0.5,
            zmax=0.5,
            colorscale="RdBu",
            colorbar={"title": {"text": "Δε [–]"}},
            name="Δε",
        )
    )
    _, path = recovery_path(result)
    if path:
        fig.add_trace(
            go.Scatter(
                x=[p[2] for p in path],
                y=[p[1] for p in path],
                text=[str(p[0]) for p in path],
                mode="lines+markers+text",
                textposition="top center",
                name="session path (k)",
                line={"color": "#111", "width": 1},
                marker={"color": "#ffd700", "size": 8, "line": {"color": "#111", "width": 1}},
            )
        )
    fig.update_layout(
        title={"text": title, "x": 0.01},
        **(_LAYOUT | {"height": 440}),
        xaxis_title="x_F: normalised ΔF̄ [–]",
        yaxis_title="x_T: normalised ΔTTR [–]",
        xaxis_range=[-1.05, 1.05],
        yaxis_range=[-1.05, 1.05],
    )
    return fig


def session_figures(result: SessionResult) -> list[tuple[str, go.Figure, str]]:
    """``[(section, figure, caption), ...]`` of a session report, in order: the recording's or
    the first learning controller's figures, then the last iteration of each controller that does
    not learn (the baseline's is the paper's figure 3 or 9)."""
    name = "recorded" if "recorded" in result.runs else LEARNER
    out: list[tuple[str, go.Figure, str]] = []
    main = result.runs.get(name)
    label = run_name(name)
    constant = result.config.exercise.target == "constant"
    like = "As" if name == "recorded" else "Like"  # the paper's figures of its experiments
    if main is not None and main.iterations:
        by_k = {it.k: it for it in main.iterations}
        ks = [k for k in PAPER_ITERATIONS if k in by_k]
        if main.iterations[-1].k not in ks:
            ks.append(main.iterations[-1].k)
        for k in ks:
            fig = force_tracking_figure(
                by_k[k].trace, f"{label}: force tracking, iteration {k}", name
            )
            paper = {1: "4", 3: "5", 5: "6", 8: "7"}.get(k)
            if constant:
                paper = "2" if k == main.iterations[-1].k else None
            out.append(("force", fig, f"{like} the paper's figure {paper}." if paper else ""))
        out.append(
            (
                "force",
                error_figure(main, f"{label}: force error of every iteration"),
                f"{like} the paper's figure 8: F_kd − F, later iterations darker.",
            )
        )
        out.append(("force", iterations_figure(result, "Convergence over the iterations"), ""))
    for other, spec in CONTROLLER_SPECS.items():
        run = result.runs.get(other)
        if spec.learns or run is None or not run.iterations:
            continue
        last = run.iterations[-1]
        title = spec.description[:1].upper() + spec.description[1:]
        caption = "no learning: every iteration looks alike"
        out.append(
            (
                "force",
                force_tracking_figure(
                    last.trace, f"{title}: force tracking, iteration {last.k}", other
                ),
                f"{like} the paper's figure {3 if constant else 9} ({caption})."
                if spec.baseline
                else f"{caption[:1].upper()}{caption[1:]}.",
            )
        )
    if main is not None and main.iterations:
        for n, (what, joint) in enumerate(
            (("position", 1), ("position", 2), ("speed", 1), ("speed", 2))
        ):
            fig = joint_figure(main, joint, what, f"{label}: {what} tracking of joint {joint}")
            out.append(
                ("motion", fig, f"{like} the paper's figure {10 + n}: first and last iteration.")
            )
    return out
