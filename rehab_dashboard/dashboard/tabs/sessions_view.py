"""What the *Sessions* tab writes: the library table, the pickers' options, the config differences.

Pure functions of library rows and comparisons (HTML strings); the tab itself is
:mod:`rehab_dashboard.dashboard.tabs.sessions`, and the comparison's figures are
:func:`~rehab_dashboard.reporting.figures.convergence_overlay` and
:func:`~rehab_dashboard.reporting.figures.traces_overlay`. No server file path is ever part of what
is drawn.
"""

from __future__ import annotations

import html
from typing import Any

from rehab_dashboard.core.config.texts import key_label
from rehab_dashboard.core.controllers import LEARNER
from rehab_dashboard.dashboard.panel.bindings import key_hint
from rehab_dashboard.library.compare import Comparison
from rehab_dashboard.library.store import StoredSession

__all__ = [
    "CURRENT",
    "MAX_ROWS",
    "MODE_NOTES",
    "NONE",
    "diff_html",
    "library_html",
    "option",
    "option_id",
]

NONE = "(no saved session)"
"""The placeholder option of an empty library."""
CURRENT = "current session"
"""The option of *Compare A* meaning the session on screen."""
MAX_ROWS = 60
"""Most sessions listed in the tab's table."""


MODE_NOTES = {
    "shared": "The library is shared by every tab of this server.",
    "per-tab": "This tab has a library of its own; it goes when the tab closes. "
    "*Download this library* keeps it.",
    "read-only": "The library is read-only here: load, compare and download.",
}
"""What the tab says of each library mode."""


def option(e: StoredSession) -> str:
    return f"#{e.id} {e.name}"


def option_id(option: str) -> int | None:
    if not option.startswith("#"):
        return None
    head = option[1:].split(" ", 1)[0]
    return int(head) if head.isdigit() else None


def _metric(summary: dict[str, Any], key: str, spec: str) -> str:
    run = summary.get(LEARNER) or summary.get("recorded") or {}
    v = run.get(key) if isinstance(run, dict) else None
    if isinstance(v, bool) or not isinstance(v, int | float):
        return "—"
    return format(v, spec)


def library_html(entries: list[StoredSession], where: str = "the library") -> str:
    """The saved sessions as a compact HTML table (newest first); ``where`` names the library
    to a person (never a server path)."""
    if not entries:
        return (
            f"<p style='font-size:12px;color:#555'>No saved sessions yet in {html.escape(where)}."
            "</p>"
        )
    cell = "padding:2px 4px;border-bottom:1px solid #eee"
    head = "".join(
        f"<th style='{cell};text-align:left'>{h}</th>"
        for h in ("#", "name", "date", "scenario", "F RMS", "TTR", "note")
    )
    rows = []
    for e in entries[:MAX_ROWS]:
        kind = " (recorded)" if e.kind == "recording" else ""
        note = e.note if len(e.note) <= 30 else e.note[:29] + "…"
        cells = (
            str(e.id),
            e.name,
            e.created[:16].replace("T", " "),
            e.scenario + kind,
            _metric(e.summary, "force_rms", ".3f"),
            _metric(e.summary, "ttr", ".3f"),
            note,
        )
        rows.append("<tr>" + "".join(f"<td style='{cell}'>{html.escape(c)}</td>" for c in cells))
    more = (
        f"<p style='font-size:11px'>… and {len(entries) - MAX_ROWS} more: search.</p>"
        if len(entries) > MAX_ROWS
        else ""
    )
    return (
        f"<table id='rehab-library' style='font-size:11px;border-collapse:collapse;width:100%'>"
        f"<tr>{head}</tr>{''.join(rows)}</table>{more}"
    )


def diff_html(cmp: Comparison) -> str:
    if not cmp.config_changes:
        return "<p id='rehab-diff' style='font-size:12px'>The configurations are identical.</p>"
    cell = "padding:2px 4px;border-bottom:1px solid #eee;text-align:left"

    def fmt(v: Any) -> str:
        if isinstance(v, list | tuple):
            text = " ".join(str(x) for x in v)
            return text if len(text) < 40 else text[:39] + "…"
        return f"{v:.4g}" if isinstance(v, float) else str(v)

    rows = "".join(
        f"<tr><td style='{cell}' title='{html.escape(key_hint(c.key))}'>"
        f"{html.escape(key_label(c.key))} <span style='color:#777'>{html.escape(c.key)}</span>"
        f"</td><td style='{cell}'>"
        f"{html.escape(fmt(c.a))}</td><td style='{cell}'>{html.escape(fmt(c.b))}</td>"
        f"<td style='{cell}'>{html.escape(c.unit)}</td></tr>"
        for c in cmp.config_changes
    )
    return (
        "<table id='rehab-diff' style='font-size:11px;border-collapse:collapse;width:100%'>"
        f"<tr><th style='{cell}'>parameter</th><th style='{cell}'>{html.escape(cmp.a_label)}</th>"
        f"<th style='{cell}'>{html.escape(cmp.b_label)}</th><th style='{cell}'>unit</th></tr>"
        f"{rows}</table>"
    )
