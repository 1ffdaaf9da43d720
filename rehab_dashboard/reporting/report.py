"""Self-contained HTML reports of a session and of a comparison.

A report is one HTML file with plotly's JavaScript inlined once in its head and every figure's data
inside it (:mod:`.html`): it opens by double-click, offline, with no server. A session report holds
the session's identity and headline metrics, the force tracking of iterations 1, 3, 5 and 8 (the
paper's figures 4–7), the force error of every iteration and the convergence curves (figure 8),
the traditional controller's force tracking (figure 9), position and speed tracking per joint
(figures 10–13), the recovery evaluation (the rule table and the control surface Δε(x_F, x_T)
with the session's path), the metrics of every iteration and the whole config. The figures are in
:mod:`.figures`, the tables in :mod:`.tables`, the paper's reproduction in :mod:`.report_paper`.

Example::

    write_session_report(saved_session, "monday.html")
"""

from __future__ import annotations

from pathlib import Path

from rehab_dashboard.core.config.texts import key_label
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.library.compare import Comparison
from rehab_dashboard.library.evaluation import next_target
from rehab_dashboard.library.io import SavedSession
from rehab_dashboard.library.recorded_target import describe_rules, recorded_target
from rehab_dashboard.reporting.figures import (
    comparison_figures,
    recovery_path,
    report_surface_figure,
    session_figures,
)
from rehab_dashboard.reporting.html import esc, fig_html, page, write_html
from rehab_dashboard.reporting.report_paper import claims_table, reproduction_html
from rehab_dashboard.reporting.style import run_name
from rehab_dashboard.reporting.tables import (
    config_diff_table,
    config_table,
    metric_diff_table,
    metrics_table,
    recovery_table,
    rule_table,
)

__all__ = [
    "claims_table",
    "comparison_html",
    "recovery_path",
    "reproduction_html",
    "session_figures",
    "session_html",
    "write_html",
    "write_session_report",
]


def session_html(
    result: SessionResult, *, saved: SavedSession | None = None, title: str | None = None
) -> str:
    """The whole session report as one HTML string."""
    cfg = result.config
    name = saved.name if saved else (title or cfg.scenario)
    recording = saved.recording if saved is not None else None
    if recording is not None:  # judged by what the file says: no seed, law or adaptation
        meta = [
            ("name", name),
            ("repetitions", len(recording.repetitions)),
            ("target", recorded_target(recording, cfg).describe()),
            ("judged by", f"{describe_rules(cfg)}, next target {next_target(result):.3f} N·m"),
        ]
    else:
        meta = [
            ("name", name),
            ("scenario", cfg.scenario),
            ("seed", cfg.session.seed),
            ("iterations", cfg.session.iterations),
            ("target", f"{cfg.exercise.target}, {cfg.exercise.amplitude:g} N·m"),
            (key_label("controller.law"), cfg.controller.law),
            ("fuzzy adaptation", "on" if cfg.fuzzy.enabled else "off"),
        ]
    if saved is not None:
        meta[1:1] = [
            ("note", saved.note or "—"),
            ("created", saved.created),
            ("kind", saved.kind),
            ("written by", f"rehab-dashboard {saved.software_version}"),
        ]
        if recording is not None:
            meta.append(
                ("recorded from", f"{recording.source} (sha256 {recording.source_sha256[:12]}…)")
            )
    parts = [f"<h1>{esc(name)}</h1>", '<table class="meta">']
    parts += [f'<tr><th class="l">{esc(k)}</th><td>{esc(v)}</td></tr>' for k, v in meta]
    parts.append("</table>")
    for name_of_run, run in result.runs.items():
        if run.diverged:
            parts.append(
                f"<p><b>{esc(run_name(name_of_run))} diverged at iteration "
                f"{run.diverged_at}.</b></p>"
            )
    figs = session_figures(result)
    parts.append("<h2>Force tracking</h2>")
    parts += [fig_html(f, c) for s, f, c in figs if s == "force"]
    parts.append("<h2>Position and speed tracking</h2>")
    parts += [fig_html(f, c) for s, f, c in figs if s == "motion"]
    parts.append("<h2>Recovery evaluation</h2>")
    parts.append(rule_table(cfg.fuzzy.rules))
    parts.append(
        fig_html(
            report_surface_figure(result, "Control surface Δε(x_F, x_T) and the session path"),
            "Numbers: the iteration k after which the rules read (x_F, x_T).",
        )
    )
    parts.append(recovery_table(result))
    parts.append("<h2>Metrics</h2>")
    for name_of_run, run in result.runs.items():
        parts.append(f"<h3>{esc(run_name(name_of_run))}</h3>{metrics_table(run)}")
    parts.append("<h2>Configuration</h2>")
    parts.append(config_table(cfg))
    return page(f"{name}: rehab-dashboard session report", "".join(parts))


def write_session_report(
    session: SavedSession | SessionResult, path: str | Path, *, title: str | None = None
) -> Path:
    """Compute (if given a session file) and write a session report."""
    if isinstance(session, SavedSession):
        return write_html(session_html(session.result(), saved=session), path)
    return write_html(session_html(session, title=title), path)


def comparison_html(cmp: Comparison) -> str:
    """A comparison report as one HTML string: the settings that differ beside the numbers
    that differ, then the figures (A solid, B dashed)."""
    parts = [
        f"<h1>A: {esc(cmp.a_label)} — B: {esc(cmp.b_label)}</h1>",
        "<h2>What differs</h2>",
        '<div class="side"><div><h3>Settings</h3>',
        config_diff_table(cmp),
        "</div><div><h3>Results</h3>",
        metric_diff_table(cmp),
        "</div></div>",
        "<h2>Results</h2>",
    ]
    parts += [fig_html(f, filename="comparison") for f in comparison_figures(cmp)]
    return page(f"Comparison: {cmp.a_label} vs {cmp.b_label}", "".join(parts))
