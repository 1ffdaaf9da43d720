"""What the dashboard says: the status line, refusals and roll-backs; the playback cursor's rate.

Pure functions returning text or HTML for
:class:`~rehab_dashboard.dashboard.panel.sidebar.DashboardGui`.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from typing import Any

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.config.texts import key_label
from rehab_dashboard.dashboard.panel.bindings import format_value, shown_value
from rehab_dashboard.dashboard.panel.player import PERIOD
from rehab_dashboard.dashboard.session import Outcome, classify

__all__ = [
    "CURSOR_HZ",
    "check_window",
    "outcome_status_html",
    "refusal",
    "rollback_message",
    "status_html",
]

CURSOR_HZ = 25.0
"""How often the time plots' cursor follows the playback (every frame at 25 frames/s).

While playing, the cursor moves with the 3D pose it matches, sent in the same message batch: the
uPlot traces get new data only (the cursor is a series of their own; their options stay, so the
page keeps each chart and its zoom) and uPlot redraws its canvas in a few milliseconds.
``benchmarks/bench_cursor.py`` measures how far the cursor trails the 3D view."""

_STATUS_STYLE = {
    "busy": ("#e3f2fd", "#0d47a1"),
    "done": ("#e8f5e9", "#1b5e20"),
    "limit": ("#ffebee", "#b71c1c"),
    "diverged": ("#ffebee", "#b71c1c"),
    "error": ("#ffebee", "#b71c1c"),
}


def status_html(text: str, kind: str) -> str:
    """The status line: a coloured bar with one line of text."""
    bg, fg = _STATUS_STYLE.get(kind, _STATUS_STYLE["busy"])
    return (
        f"<div id='rehab-status' data-kind='{kind}' style='background:{bg};color:{fg};"
        f"padding:5px 8px;border-radius:4px;font-size:13px'>● {html.escape(text)}</div>"
    )


def check_window(config: Config, overrides: dict[str, Any]) -> None:
    """Refuse a spasm window that leaves the period (the key named is the one being edited)."""
    lp = config.limb
    end = lp.spasm_start + lp.spasm_duration
    if end <= PERIOD + 1e-9:
        return
    if "limb.spasm_start" in overrides and "limb.spasm_duration" not in overrides:
        key, value = "limb.spasm_start", lp.spasm_start
        allowed = f"[0, {format_value(round(PERIOD - lp.spasm_duration, 9))}]"
    else:
        key, value = "limb.spasm_duration", lp.spasm_duration
        allowed = f"[0, {format_value(round(PERIOD - lp.spasm_start, 9))}]"
    raise ConfigError(
        f"{key}: {format_value(value)} is out of range: the spasm window "
        f"{format_value(lp.spasm_start)}–{format_value(round(end, 9))} s leaves the "
        f"{format_value(PERIOD)} s period; allowed: {allowed}"
    )


def refusal(message: str, overrides: dict[str, Any]) -> str:
    """The refusal shown: the command line's message with the field named by its label and the
    value as typed (``K_P: '1e9' is out of range; allowed: [0, 10000] (controller.kp)``): a
    range error of the parser names the number it read (1000000000.0 for "1e9"). A
    ``fuzzy.system`` is built by the Fuzzy rules tab, never typed: its refusal, which names the
    part, the value and the range, is said as it is."""
    if overrides.get("fuzzy.system"):
        return message
    key = next((k for k in overrides if message.startswith(f"{k}:")), None)
    if key is None:
        typed = [str(v) for v in overrides.values() if isinstance(v, str)]
        if len(typed) == 1 and repr(typed[0]) not in message:
            return f"{message} (typed: {typed[0]!r})"
        return message
    rest = message[len(key) + 1 :].lstrip()
    value = overrides[key]
    if isinstance(value, str) and repr(value) not in rest:
        head, sep, tail = rest.partition(" is ")
        if sep and " " not in head.strip():  # "1000000000.0 is out of range; ..."
            rest = f"{value!r} is {tail}"
        else:
            rest = f"{rest} (typed: {value!r})"
    return f"{key_label(key)}: {rest} ({key})"


def rollback_message(outcome: Outcome) -> str:
    """What a roll-back put back, for its notification: each field by its label, the value
    tried and the value back (``K_P: 5000 → 10``)."""
    items = [
        f"{key_label(k)}: {shown_value(tried)} → {shown_value(back)}"
        for k, (tried, back) in sorted(outcome.rolled_back.items())
    ]
    return f"{outcome.message}. The fields are back at the result on screen: {'; '.join(items)}."


def outcome_status_html(outcome: Outcome, controllers: Sequence[str]) -> str:
    """The status line of a result, its controllers named as Show has them: a danger of one not
    on screen is said, and said to be hidden (:func:`~.session.outcome.classify`).

    Args:
        outcome: The recompute whose line it is.
        controllers: The controllers on screen (Controller ▸ Show).
    """
    message = outcome.message
    if outcome.result is not None and outcome.status in ("diverged", "limit"):
        plain = classify(outcome.result)[1]  # what the session said, before any suffix
        if message.startswith(plain):
            message = classify(outcome.result, controllers)[1] + message[len(plain) :]
    return status_html(message, outcome.status)
