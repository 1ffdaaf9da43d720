"""The report of a patient twin fitted to a recording: one offline HTML file.

It holds the estimates with their standard errors and 95 % intervals, the correlation matrix,
what the recording cannot tell, the goodness of fit per joint, the recorded interaction torque
against the twin's, the residuals over time and their distribution per joint, the estimates per
repetition with their intervals and any stiffness burst, and what the twin took from where.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from rehab_dashboard.library.recording import Recording
from rehab_dashboard.library.twin import TwinFit
from rehab_dashboard.library.twin_model import BLOCK_S
from rehab_dashboard.library.twin_words import label
from rehab_dashboard.reporting.html import esc, fig_html, page
from rehab_dashboard.reporting.style import COLOURS

__all__ = ["twin_figures", "twin_html"]

_JOINT = ("#1f77b4", "#ff7f0e")


def _time(recording: Recording) -> list[np.ndarray]:
    """Each repetition's times on one axis, one after the other [s]."""
    out, offset = [], 0.0
    for rep in recording.repetitions:
        out.append(rep.t + offset)
        step = float(rep.t[1] - rep.t[0]) if rep.t.size > 1 else 0.0
        offset += float(rep.t[-1]) + step
    return out


def twin_figures(fit: TwinFit, recording: Recording) -> list[tuple[go.Figure, str]]:
    """(figure, caption) of the report: torques, residuals over time, their histograms, and
    the estimates per repetition."""
    t = np.concatenate(_time(recording))
    rec = np.concatenate([r.F for r in recording.repetitions])
    model = np.concatenate(fit.model)
    res = rec - model
    figs = []
    torque = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                           subplot_titles=("joint 1", "joint 2"))  # fmt: skip
    resid = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                          subplot_titles=("joint 1", "joint 2"))  # fmt: skip
    hist = make_subplots(rows=1, cols=2, subplot_titles=("joint 1", "joint 2"))
    for j in range(2):
        show = j == 0
        torque.add_trace(
            go.Scatter(
                x=t,
                y=rec[:, j],
                name="recorded",
                showlegend=show,
                line={"color": COLOURS["recorded"], "width": 1},
            ),
            j + 1,
            1,
        )
        torque.add_trace(
            go.Scatter(
                x=t,
                y=model[:, j],
                name="twin",
                showlegend=show,
                line={"color": "#333333", "width": 1, "dash": "dash"},
            ),
            j + 1,
            1,
        )
        resid.add_trace(
            go.Scatter(
                x=t,
                y=res[:, j],
                name=f"joint {j + 1}",
                showlegend=False,
                line={"color": _JOINT[j], "width": 1},
            ),
            j + 1,
            1,
        )
        hist.add_trace(go.Histogram(x=res[:, j], nbinsx=60, showlegend=False,
                                    marker={"color": _JOINT[j]}), 1, j + 1)  # fmt: skip
        torque.update_yaxes(title_text="interaction torque [N·m]", row=j + 1, col=1)
        resid.update_yaxes(title_text="recorded − twin [N·m]", row=j + 1, col=1)
        hist.update_xaxes(title_text="recorded − twin [N·m]", row=1, col=j + 1)
    torque.update_xaxes(title_text="time over the repetitions [s]", row=2, col=1)
    resid.update_xaxes(title_text="time over the repetitions [s]", row=2, col=1)
    hist.update_yaxes(title_text="samples", row=1, col=1)
    for f in (torque, resid, hist):
        f.update_layout(height=460, margin={"t": 40, "b": 50}, template="plotly_white")
    which = "each repetition's own fit" if fit.repetitions else "one fit of the whole recording"
    figs.append((torque, f"Recorded interaction torque and the twin's ({which}) at the recorded "
                 "q and q̇."))  # fmt: skip
    figs.append(
        (resid, "Residuals over the session: a structure in time is what the model misses.")
    )
    figs.append((hist, "Residuals' distribution per joint."))
    if fit.repetitions:
        keys = fit.keys
        per = make_subplots(rows=len(keys), cols=1, shared_xaxes=True, vertical_spacing=0.04)
        for i, key in enumerate(keys):
            ks = [r.k for r in fit.repetitions]
            v = [r.stats.estimates[i].value for r in fit.repetitions]
            err = [1.96 * r.stats.estimates[i].se if math.isfinite(r.stats.estimates[i].se)
                   else 0.0 for r in fit.repetitions]  # fmt: skip
            per.add_trace(go.Scatter(x=ks, y=v, mode="markers+lines", showlegend=False,
                                     error_y={"type": "data", "array": err, "visible": True},
                                     line={"color": "#1f77b4"}), i + 1, 1)  # fmt: skip
            per.update_yaxes(title_text=label(key), row=i + 1, col=1)
        per.update_xaxes(title_text="repetition", dtick=1, row=len(keys), col=1)
        per.update_layout(height=170 * len(keys) + 60, margin={"t": 20}, template="plotly_white")
        figs.append((per, "Estimates per repetition with their 95 % intervals."))
    return figs


def _estimates_table(fit: TwinFit) -> str:
    rows = []
    for e in fit.stats.estimates:
        ok = e.key.removeprefix("limb.") in fit.identifiable
        span = f"{e.low:.4g} – {e.high:.4g}" if math.isfinite(e.se) else "—"
        se = f"{e.se:.3g}" if math.isfinite(e.se) else "—"
        rows.append(
            f'<tr><td class="l">{esc(e.key)}</td><td>{e.value:.4g}</td><td>{se}</td>'
            f"<td>{span}</td><td>{esc('' if e.unit == '1' else e.unit)}</td>"
            f"<td>{'yes' if ok else 'no (see below)'}</td></tr>"
        )
    return (
        "<table><tr><th>parameter</th><th>estimate</th><th>std. error</th><th>95 % interval</th>"
        "<th>unit</th><th>told by this recording</th></tr>" + "".join(rows) + "</table>"
    )


def _correlation_table(fit: TwinFit) -> str:
    keys = fit.stats.keys
    head = "".join(f"<th>{esc(label(k))}</th>" for k in keys)
    rows = "".join(
        f'<tr><th class="l">{esc(label(k))}</th>'
        + "".join(f"<td>{c:+.3f}</td>" if math.isfinite(c) else "<td>—</td>" for c in row)
        + "</tr>"
        for k, row in zip(keys, fit.stats.correlation, strict=True)
    )
    return f"<table><tr><th></th>{head}</tr>{rows}</table>"


def _list(items: Any) -> str:
    return "<ul>" + "".join(f"<li>{esc(w)}</li>" for w in items) + "</ul>" if items else ""


def twin_html(fit: TwinFit, recording: Recording) -> str:
    """The whole twin report as one HTML string."""
    s = fit.stats
    name = f"twin of {recording.source}"
    parts = [
        f"<h1>{esc(name)}</h1>",
        f"<p>{esc(fit.target.describe())}; {len(recording.repetitions)} repetitions, fitted "
        f"to {s.samples} means over {BLOCK_S:g} s in {fit.seconds:.2f} s.</p>",
        "<h2>Estimates</h2>",
        _estimates_table(fit),
        "<h2>Correlations of the estimates</h2>",
        _correlation_table(fit),
        "<h2>What this recording cannot tell</h2>",
        _list(fit.warnings) or "<p>Nothing: every parameter fitted is told by it.</p>",
        "<h2>Goodness of fit</h2>",
        "<table><tr><th>joint</th><th>RMS residual [N·m]</th><th>R² [–]</th></tr>"
        + "".join(
            f"<tr><td>{j + 1}</td><td>{s.rms[j]:.4g}</td><td>{s.r2[j]:.4f}</td></tr>"
            for j in range(2)
        )
        + "</table>",
    ]
    figs = twin_figures(fit, recording)
    parts += [fig_html(f, c, filename="twin") for f, c in figs[:3]]
    if fit.repetitions:
        parts.append("<h2>Per repetition</h2>")
        parts.append(fig_html(*figs[3], filename="twin-repetitions"))
        parts.append(_list([b.describe() for b in fit.bursts]))
    parts.append("<h2>The twin</h2>")
    parts.append(_list(fit.notes))
    return page(f"{name}: rehab-dashboard twin report", "".join(parts))
