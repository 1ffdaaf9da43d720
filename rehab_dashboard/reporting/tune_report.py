"""A tuning's offline HTML report (``DIR/report.html``).

One file, plotly's JavaScript inlined once (:func:`~rehab_dashboard.reporting.html.page`). It
holds the search's identity, then:

1. the objective over the trials (each trial, and the best so far);
2. the best system against the starting one on the validation cohort, whose patients the search
   never ran: each measure of the objective and the objective itself;
3. the rules whose conclusion changed, and the terms that moved.
"""

from __future__ import annotations

import math
from pathlib import Path

import plotly.graph_objects as go

from rehab_dashboard.core.config.fuzzy_system import FuzzySystem
from rehab_dashboard.library.files import write_text_atomic
from rehab_dashboard.library.tune import TuneResult
from rehab_dashboard.library.tune_spec import OBJECTIVE_COLUMNS
from rehab_dashboard.reporting.html import esc, fig_html, page

__all__ = ["changes", "objective_figure", "tune_html", "write_tune_report"]


def objective_figure(result: TuneResult) -> go.Figure:
    """The objective of every finished trial and the best so far, over the trial number."""
    t = result.trials[result.trials["state"] == "COMPLETE"]
    best = t["objective"].cummin()
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=t["trial"], y=t["objective"], mode="markers", name="trial"))
    fig.add_trace(go.Scatter(x=t["trial"], y=best, mode="lines", name="best so far"))
    fig.update_layout(
        title="Objective over the trials (search cohort; lower is better)",
        xaxis_title="trial", yaxis_title="objective", height=380, margin={"t": 50},
    )  # fmt: skip
    return fig


def _term_text(s: FuzzySystem, k: int) -> str:
    if k == 0:
        return "none"
    name = s.output.terms[abs(k) - 1].name
    return f"not {name}" if k < 0 else name


def changes(start: FuzzySystem, best: FuzzySystem) -> list[tuple[str, str, str]]:
    """``(what, start, best)`` for every rule whose conclusion and every term whose parameters
    changed.

    Args:
        start: the starting system.
        best: the best system found.
    """
    out = []
    names = [[t.name for t in v.terms] for v in start.inputs]
    for a, b in zip(start.rules, best.rules, strict=True):
        if a.consequent != b.consequent:
            parts = [
                f"{v.name} is {'not ' if k < 0 else ''}{names[i][abs(k) - 1]}"
                for i, (v, k) in enumerate(zip(start.inputs, a.antecedent, strict=True))
                if k != 0
            ]
            join = " and " if a.connection == 1 else " or "
            out.append((f"if {join.join(parts)}", _term_text(start, a.consequent),
                        _term_text(best, b.consequent)))  # fmt: skip
    for va, vb in zip((*start.inputs, start.output), (*best.inputs, best.output), strict=True):
        for ta, tb in zip(va.terms, vb.terms, strict=True):
            if ta.params != tb.params:
                fmt = (
                    " ".join(f"{p:.4g}" for p in ta.params),
                    " ".join(f"{p:.4g}" for p in tb.params),
                )
                out.append((f"{va.name}: {ta.name} ({ta.kind})", f"[{fmt[0]}]", f"[{fmt[1]}]"))
    return out


def _num(v: float) -> str:
    return "—" if not math.isfinite(v) else f"{v:.5g}"


def _validation_html(result: TuneResult) -> str:
    v = result.validation
    rows = [
        (OBJECTIVE_COLUMNS[col], f"× {w:g}", v["start"][col], v["best"][col])
        for col, w in result.spec.objective
    ]
    rows.append(("objective", "", v["start"]["objective"], v["best"]["objective"]))
    body = "".join(
        f"<tr><td>{esc(a)}</td><td>{esc(w)}</td><td>{_num(s)}</td><td>{_num(b)}</td></tr>"
        for a, w, s, b in rows
    )
    gain = v["start"]["objective"] - v["best"]["objective"]
    verdict = (
        f"The best system's objective is lower by {gain:.4g} on the validation cohort."
        if gain > 0
        else f"The best system did not beat the starting one on the validation cohort (higher "
        f"by {-gain:.4g})."
    )
    head = "<tr><th>measure (mean over runs)</th><th>weight</th><th>start</th><th>best</th></tr>"
    return f"<table>{head}{body}</table><p>{esc(verdict)}</p>"


def tune_html(result: TuneResult) -> str:
    """The whole report as one HTML page.

    Args:
        result: the search's result.
    """
    spec = result.spec
    done = int((result.trials["state"] == "COMPLETE").sum())
    meta = (
        ("search", ", ".join(spec.search)),
        ("trials", str(done)),
        ("sampler seed", str(spec.seed)),
        ("search cohort", f"{spec.cohort.patients} patients, seed {spec.cohort.seed}"),
        ("validation cohort", f"{spec.validation.patients} patients, seed {spec.validation.seed}"),
        ("controller scored", spec.controller),
        ("objective", " + ".join(f"{w:g}·mean({c})" for c, w in spec.objective)),
    )
    parts = [f"<h1>Tuning: {esc(spec.name)}</h1><table class='meta'>"]
    parts += [f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>" for k, v in meta]
    parts.append("</table><h2>Objective over the trials</h2>")
    parts.append(fig_html(objective_figure(result), "Each trial's objective on the search cohort."))
    parts.append("<h2>Best against the start, on the validation cohort</h2>")
    parts.append(_validation_html(result))
    parts.append("<h2>What changed</h2>")
    rows = changes(result.start, result.best)
    if rows:
        parts.append("<table><tr><th>rule or term</th><th>start</th><th>best</th></tr>")
        parts += [
            f"<tr><td>{esc(a)}</td><td>{esc(b)}</td><td>{esc(c)}</td></tr>" for a, b, c in rows
        ]
        parts.append("</table>")
    else:
        parts.append("<p>Nothing: the starting system was the best found.</p>")
    return page(f"{spec.name}: rehab-dashboard tuning report", "".join(parts))


def write_tune_report(result: TuneResult, path: str | Path) -> Path:
    """Write :func:`tune_html` to ``path`` (UTF-8, replaced whole).

    Args:
        result: the search's result.
        path: the file to write.
    """
    return write_text_atomic(path, tune_html(result), "report")
