"""A cohort's figures and its offline HTML report (``DIR/report.html``).

The report is built like the session reports (:mod:`rehab_dashboard.reporting.report`): one file,
plotly's
JavaScript inlined once, opening without a network. It holds the cohort's identity, then:

1. the distribution of the last iteration's force error RMS and peak |τ| per controller;
2. the fraction of runs that converged and that diverged, per controller;
3. the median TTR over the iterations, grouped by the patients' recovery level;
4. the sensitivity table: Spearman's ρ of each varied key with both outcomes, per controller.
"""

from __future__ import annotations

import html
import math
from pathlib import Path

import pandas as pd

from rehab_dashboard.library.cohort import CohortSpec
from rehab_dashboard.library.cohort_stats import (
    OUTCOMES,
    run_summary,
    sensitivity,
)
from rehab_dashboard.library.files import write_text_atomic
from rehab_dashboard.reporting.figures.cohort import (
    cohort_figures,
    fractions_figure,
    outcome_figure,
    ttr_figure,
)
from rehab_dashboard.reporting.html import fig_html, page
from rehab_dashboard.reporting.style import run_name

__all__ = [
    "cohort_figures",
    "cohort_html",
    "fractions_figure",
    "outcome_figure",
    "sensitivity_html",
    "ttr_figure",
    "write_cohort_report",
]


def _rho(v: float) -> str:
    return "—" if not math.isfinite(v) else f"{v:+.2f}"


def sensitivity_html(summary: pd.DataFrame, spec: CohortSpec) -> str:
    """The sensitivity table: ρ of each varied key with each outcome, per controller."""
    table = sensitivity(summary, spec)
    if table.empty:
        return "<p>No key varies across the patients: nothing to correlate.</p>"
    head1 = "".join(
        f"<th colspan='{len(OUTCOMES)}'>{html.escape(run_name(c))}</th>" for c in spec.controllers
    )
    head2 = "".join(
        f"<th>{html.escape(OUTCOMES[o])}</th>" for _ in spec.controllers for o in OUTCOMES
    )
    rows = []
    for key, row in table.iterrows():
        cells = "".join(f"<td>{_rho(float(v))}</td>" for v in row.to_numpy())
        rows.append(f"<tr><td class='l'>{html.escape(str(key))}</td>{cells}</tr>")
    return (
        "<table id='sensitivity'><tr><th class='l' rowspan='2'>varied key</th>"
        f"{head1}</tr><tr>{head2}</tr>{''.join(rows)}</table>"
        "<p class='cap'>Spearman's rank correlation over the runs that did not diverge; — where "
        "the key is not numeric or does not vary.</p>"
    )


def _identity(spec: CohortSpec, table: pd.DataFrame) -> str:
    vary = ", ".join(f"{v.key} ({v.kind})" for v in spec.vary) or "none"
    rows = (
        ("patients", f"{spec.patients}"),
        ("controllers", ", ".join(run_name(c) for c in spec.controllers)),
        ("iterations", f"{spec.iterations}"),
        ("seed", f"{spec.seed}"),
        ("base scenario", spec.base.scenario),
        ("varied keys", vary),
        ("rows", f"{len(table)}"),
    )
    cells = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in rows)
    return f"<table class='meta'>{cells}</table>"


def cohort_html(table: pd.DataFrame, spec: CohortSpec) -> str:
    """The whole report as one HTML page."""
    parts = [f"<h1>Cohort: {html.escape(spec.name)}</h1>", _identity(spec, table)]
    for section, fig, caption in cohort_figures(table, spec):
        parts.append(f"<h2>{html.escape(section)}</h2>{fig_html(fig, caption)}")
    parts.append("<h2>Sensitivity</h2>")
    parts.append(sensitivity_html(run_summary(table, spec), spec))
    return page(f"{spec.name}: rehab-dashboard cohort report", "".join(parts))


def write_cohort_report(table: pd.DataFrame, spec: CohortSpec, path: str | Path) -> Path:
    """Write :func:`cohort_html` to ``path`` (UTF-8, replaced whole)."""
    return write_text_atomic(path, cohort_html(table, spec), "report")
