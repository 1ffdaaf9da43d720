"""The figures of a cohort report: outcomes per controller, converged and diverged fractions, and
TTR by recovery level. Names and colours from :mod:`..style`.
"""

from __future__ import annotations

import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from rehab_dashboard.core.words import numbered
from rehab_dashboard.library.cohort import CohortSpec
from rehab_dashboard.library.cohort_stats import (
    fractions,
    recovery_groups,
    run_summary,
    ttr_by_recovery,
)
from rehab_dashboard.reporting.figures._base import title_block
from rehab_dashboard.reporting.figures.report import REPORT_LAYOUT
from rehab_dashboard.reporting.style import COLOURS, colour, run_name

__all__ = ["cohort_figures", "fractions_figure", "outcome_figure", "ttr_figure"]

_LAYOUT = REPORT_LAYOUT | {
    "legend": {"orientation": "h", "y": -0.18},
    "margin": REPORT_LAYOUT["margin"] | {"t": 84},  # the title below the toolbar (title_block)
}


def outcome_figure(summary: pd.DataFrame, spec: CohortSpec, *, stacked: bool = False) -> go.Figure:
    """Violin plots of the last force error RMS (log axis) and peak |τ|, per controller; side by
    side, or one above the other when ``stacked`` (a narrow panel)."""
    k = spec.iterations
    titles = (f"torque error RMS at k = {k} [N·m]", f"peak |τ| at k = {k} [N·m]")
    rows, cols = (2, 1) if stacked else (1, 2)
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=titles, vertical_spacing=0.16)
    fig.update_layout(
        title=title_block(f"Outcomes of {numbered(spec.patients, 'patient')}"), **_LAYOUT
    )
    for name in spec.controllers:
        runs = summary[(summary["controller"] == name) & ~summary["diverged"]]
        for i, outcome in ((1, "force_rms_last"), (2, "peak_torque_last")):
            fig.add_trace(
                go.Violin(
                    y=runs[outcome],
                    name=run_name(name),
                    legendgroup=name,
                    showlegend=i == 1,
                    line={"color": colour(name)},
                    box={"visible": True},
                    meanline={"visible": True},
                    points="outliers" if len(runs) > 200 else "all",
                    spanmode="hard",
                ),
                i if stacked else 1,
                1 if stacked else i,
            )
    fig.update_yaxes(type="log", dtick=1, exponentformat="power", row=1, col=1)
    return fig


def fractions_figure(summary: pd.DataFrame, spec: CohortSpec) -> go.Figure:
    """Bars: the fraction of runs that converged and that diverged, per controller."""
    f = fractions(summary)
    fig = go.Figure()
    ratio = spec.converged_ratio
    for what in ("converged", "diverged"):
        fig.add_trace(
            go.Bar(
                x=[run_name(c) for c in f.index],
                y=f[what],
                name=what,
                marker={"color": COLOURS[what]},
                text=[f"{v:.1%}" for v in f[what]],
                textposition="outside",
            )
        )
    fig.update_layout(
        title=title_block(f"Converged (last force RMS ≤ {ratio:g} × first) and diverged"),
        barmode="group",
        yaxis={"range": [0, 1.1], "tickformat": ".0%"},
        **_LAYOUT,
    )
    return fig


def ttr_figure(table: pd.DataFrame, spec: CohortSpec, *, stacked: bool = False) -> go.Figure:
    """Median TTR over the iterations, one line per recovery group (in the order of their
    levels), a panel per controller: side by side, or one above the other when ``stacked``."""
    data = ttr_by_recovery(table)
    names = list(spec.controllers)
    rows, cols = (len(names), 1) if stacked else (1, len(names))
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=[run_name(n) for n in names],
                        vertical_spacing=0.16)  # fmt: skip
    fig.update_layout(title=title_block("TTR over the iterations by recovery level"),
                      **_LAYOUT)  # fmt: skip
    present = set(data["group"])
    groups = [g for g in recovery_groups() if g in present]
    palette = ("#440154", "#3b528b", "#21918c", "#5ec962", "#fde725", "#888")
    for at, name in enumerate(names, start=1):
        for i, group in enumerate(groups):
            d = data[(data["controller"] == name) & (data["group"] == group)]
            fig.add_trace(
                go.Scatter(
                    x=d["k"],
                    y=d["ttr"],
                    mode="lines+markers",
                    name=group,
                    legendgroup=group,
                    showlegend=at == 1,
                    line={"color": palette[i % len(palette)]},
                    customdata=d["patients"],
                    hovertemplate="k %{x}: median TTR %{y:.3f} (%{customdata} patients)",
                ),
                at if stacked else 1,
                1 if stacked else at,
            )
    fig.update_xaxes(title_text="iteration k [–]", dtick=1)
    if stacked:
        fig.update_yaxes(title_text="median TTR [–]")
    else:
        fig.update_yaxes(title_text="median TTR [–]", col=1)
    return fig


def cohort_figures(table: pd.DataFrame, spec: CohortSpec) -> list[tuple[str, go.Figure, str]]:
    """(section, figure, caption) of the report, in order."""
    summary = run_summary(table, spec)
    return [
        ("Outcomes", outcome_figure(summary, spec),
         "Distribution over the patients of each controller's last iteration; diverged runs "
         "left out."),
        ("Converged and diverged", fractions_figure(summary, spec), ""),
        ("Recovery", ttr_figure(table, spec),
         "Median over the patients of each group (recovery level r at the first iteration)."),
    ]  # fmt: skip
