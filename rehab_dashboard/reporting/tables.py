"""The tables of the HTML reports, in the dashboard's words with units (``force error RMS
[N·m]``, never ``force_rms``), narrow enough for the page: the metrics are transposed (one row
per measure, one column per iteration) and split into blocks of :data:`ITERATIONS_PER_TABLE`
iterations.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rehab_dashboard.core.config import Config, param_table
from rehab_dashboard.core.recovery import LABELS
from rehab_dashboard.core.simulation import METRIC_KEYS, ControllerRun, SessionResult
from rehab_dashboard.library.compare import Comparison
from rehab_dashboard.library.evaluation import next_amplitude
from rehab_dashboard.reporting.figures import recovery_path
from rehab_dashboard.reporting.html import esc
from rehab_dashboard.reporting.numbers import fmt, fmt_diff
from rehab_dashboard.reporting.style import metric_label, run_name

__all__ = [
    "ITERATIONS_PER_TABLE",
    "config_diff_table",
    "config_table",
    "metric_diff_table",
    "metrics_table",
    "recovery_table",
    "rule_table",
]

ITERATIONS_PER_TABLE = 10
"""Iterations per block of a metrics table (so it fits the page)."""

_TABLE_KEYS = tuple(k for k in METRIC_KEYS if k not in ("k", "force_max"))


def metrics_table(run: ControllerRun) -> str:
    """Every iteration's measures: one row per measure (words and unit), one column per
    iteration, in blocks of :data:`ITERATIONS_PER_TABLE` iterations."""
    rows = [m.to_dict() for m in run.metrics]
    blocks = []
    for start in range(0, len(rows), ITERATIONS_PER_TABLE):
        chunk = rows[start : start + ITERATIONS_PER_TABLE]
        head = '<th class="l">measure</th>' + "".join(f"<th>k = {r['k']}</th>" for r in chunk)
        body = "".join(
            f'<tr><th class="l">{esc(metric_label(key))}</th>'
            + "".join(f"<td>{esc(fmt(r[key]))}</td>" for r in chunk)
            + "</tr>"
            for key in _TABLE_KEYS
        )
        blocks.append(f'<table class="metrics"><tr>{head}</tr>{body}</table>')
    tail = f"<p>Diverged at iteration {run.diverged_at}.</p>" if run.diverged else ""
    return "".join(blocks) + tail


def rule_table(rules: Sequence[str]) -> str:
    """The 5×5 rule table: rows ΔTTR, columns ΔF̄."""
    head = "<tr><th>ΔTTR \\ ΔF̄</th>" + "".join(f"<th>{c}</th>" for c in LABELS) + "</tr>"
    rows = []
    for i, r in enumerate(LABELS):
        cells = "".join(f'<td class="{rules[5 * i + j]}">{rules[5 * i + j]}</td>' for j in range(5))
        rows.append(f"<tr><th>{r}</th>{cells}</tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def config_table(cfg: Config) -> str:
    """Every key with value, unit and description; keys differing from the defaults in bold."""
    defaults = {p.key: p.value for p in param_table(Config())}
    rows = []
    for p in param_table(cfg):
        value = " ".join(p.value) if p.key == "fuzzy.rules" else p.value
        cls = ' class="l changed"' if defaults.get(p.key) != p.value else ' class="l"'
        rows.append(
            f'<tr><td{cls}>{esc(p.key)}</td><td class="l">{esc(fmt(value))}</td>'
            f'<td class="l">{esc(p.unit)}</td><td class="l">{esc(p.doc)}</td></tr>'
        )
    return (
        '<table class="wide"><colgroup><col style="width:24%"><col style="width:22%">'
        '<col style="width:9%"><col></colgroup><tr><th class="l">key</th>'
        '<th class="l">value</th><th class="l">unit'
        f'</th><th class="l">meaning</th></tr>{"".join(rows)}</table>'
        '<p class="cap">Bold: differs from the defaults.</p>'
    )


def recovery_table(result: SessionResult) -> str:
    """Per iteration: TTR, F̄, the rules' inputs x_T, x_F, their Δε, ε applied and the target."""
    name, path = recovery_path(result)
    run = result.runs.get(name)
    if run is None:
        return ""
    applied = name == "recorded" or result.config.fuzzy.enabled
    by_k = {k: (xt, xf, de) for k, xt, xf, de in path}
    rows = []
    for m in run.metrics:
        xt, xf, de = by_k.get(m.k, (0.0, 0.0, 0.0))
        nxt = next_amplitude(m)
        rows.append(
            f"<tr><td>{m.k}</td><td>{fmt(m.ttr, '.4f')}</td><td>{fmt(m.mean_force, '.4f')}"
            f"</td><td>{fmt(xt, '+.3f')}</td><td>{fmt(xf, '+.3f')}</td>"
            f"<td>{fmt(de, '+.3f')}</td><td>{fmt(m.epsilon, '+.3f')}</td>"
            f"<td>{fmt(m.target_amplitude, '.3f')}</td><td>{fmt(nxt, '.3f')}</td></tr>"
        )
    note = (
        ""
        if applied
        else (
            '<p class="cap">Adaptation is off: Δε is what the rules recommend; '
            "the target stayed.</p>"
        )
    )
    return (
        "<table><tr><th>iteration k</th><th>tracking ratio TTR [–]</th><th>mean |F| F̄ [N·m]</th>"
        "<th>x_T [–]</th><th>x_F [–]</th><th>Δε [–]</th><th>ε applied [–]</th>"
        "<th>target A_k [N·m]</th><th>next target [N·m]</th></tr>"
        f"{''.join(rows)}</table>{note}"
    )


def config_diff_table(cmp: Comparison, *, compact: bool = False) -> str:
    """The keys whose values differ between A and B (``compact``: the sidebar's style)."""
    if not cmp.config_changes:
        return "<p>The two configurations are identical.</p>"
    style = _compact_style(compact)
    rows = "".join(
        f'<tr><td class="l"{style}>{esc(c.key)}</td><td class="l"{style}>'
        f"{esc(fmt(c.a, width=40))}</td>"
        f'<td class="l"{style}>{esc(fmt(c.b, width=40))}</td><td class="l"{style}>'
        f"{esc(c.unit)}</td></tr>"
        for c in cmp.config_changes
    )
    return (
        f'<table class="wide"{_table_style(compact)}><tr><th class="l"{style}>setting</th>'
        f'<th class="l"{style}>A: {esc(cmp.a_label)}</th>'
        f'<th class="l"{style}>B: {esc(cmp.b_label)}</th><th class="l"{style}>unit</th></tr>'
        f"{rows}</table>"
    )


_DIFF_KEYS = ("force_rms", "force_band", "position_rms", "ttr", "mean_force", "energy")


def _last(values: Any) -> float | None:
    vals = [float(v) for v in values]
    return vals[-1] if vals else None


def metric_diff_table(cmp: Comparison, *, compact: bool = False) -> str:
    """The numbers that differ: each compared measure at the last iteration of A and of B, and
    B − A, for every pair of runs."""
    style = _compact_style(compact)
    rows = []
    for p in cmp.pairs:
        for key in _DIFF_KEYS:
            if key not in p.curves:
                continue
            a, b = _last(p.curves[key][0]), _last(p.curves[key][1])
            rows.append(
                f'<tr><td class="l"{style}>{esc(run_name(p.a_run))}: {esc(metric_label(key))}'
                f"</td><td{style}>{esc(fmt(a))}</td><td{style}>{esc(fmt(b))}</td>"
                f"<td{style}>{esc(fmt_diff(a, b))}</td></tr>"
            )
    if not rows:
        return "<p>No runs to compare.</p>"
    return (
        f'<table class="wide" id="rehab-metric-diff"{_table_style(compact)}>'
        f'<tr><th class="l"{style}>at the last iteration</th><th{style}>A</th>'
        f"<th{style}>B</th><th{style}>B − A</th></tr>{''.join(rows)}</table>"
    )


def _compact_style(compact: bool) -> str:
    return " style='padding:2px 4px;border-bottom:1px solid #eee'" if compact else ""


def _table_style(compact: bool) -> str:
    return " style='font-size:12px;border-collapse:collapse;width:100%'" if compact else ""
