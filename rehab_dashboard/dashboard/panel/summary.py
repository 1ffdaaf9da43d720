"""The summary card above the plots: the iteration on screen in numbers and in a verdict.

For the controllers shown (Controller ▸ Show): force error RMS and band, position error RMS,
peak |τ| (and the time at the actuator limit, when one is set), TTR and F̄ with their units (design
section 10); above them the verdict in three lines, safety first and red when breached
(:func:`rehab_dashboard.reporting.verdict.verdict`, which quotes these numbers); below them an
info line where a person would stumble: TTR above 1, F̄ against the target's amplitude (the mean
of |sin| is 2/π ≈ 0.64), the learning controller's lower TTR than the baseline's early in a
recovering patient, and an ε held at 0 because the target reached its limit (design section 9:
the amplitude stays within [min_scale, max_scale] × the nominal one).

:func:`config_line` says which config the result on screen belongs to. Pure functions of a
result; no viser here.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from typing import Any

from rehab_dashboard.core.config import SCENARIOS, Config
from rehab_dashboard.core.config.fuzzy_system import parse_system
from rehab_dashboard.core.config.texts import key_label
from rehab_dashboard.core.controllers import (
    BASELINE,
    CONTROLLER_SPECS,
    CONTROLLERS,
    LEARNER,
)
from rehab_dashboard.core.glossary import MEASURE_HELP
from rehab_dashboard.core.simulation import IterationMetrics, SessionResult
from rehab_dashboard.dashboard.panel.bindings import format_value, key_info, shown_value
from rehab_dashboard.dashboard.panel.rules_system import system_line
from rehab_dashboard.library.evaluation import next_amplitude
from rehab_dashboard.library.replay import RECORDED, RecordedResult, is_recording
from rehab_dashboard.reporting.style import run_name
from rehab_dashboard.reporting.verdict import Verdict, verdict

__all__ = [
    "MEAN_ABS_SIN",
    "VERDICT_STYLE",
    "config_line",
    "edit_text",
    "recording_summary_html",
    "result_line",
    "summary_html",
    "verdict_html",
]

MEAN_ABS_SIN = 2.0 / math.pi
"""The mean of |sin| over a period (≈ 0.64): F̄ of a sinusoidal target followed exactly, per unit
amplitude."""

_ROWS = (
    ("force error RMS", "force_rms", "N·m", ".3f"),
    ("force error band", "force_band", "N·m", ".3f"),
    ("position error RMS", "position_rms", "rad", ".4f"),
    ("peak |τ|", "peak_torque", "N·m", ".1f"),
    ("at actuator limit", "saturation", "%", ".1f"),
    ("TTR", "ttr", "1", ".3f"),
    ("F̄ (mean |F|)", "mean_force", "N·m", ".3f"),
)

VERDICT_STYLE = {
    "alarm": "background:#ffebee;color:#b71c1c;border-left:4px solid #d32f2f;font-weight:600",
    "caution": "background:#fff3e0;color:#8a4b00;border-left:4px solid #f57c00",
    "ok": "background:#e8f5e9;color:#1b5e20;border-left:4px solid #43a047",
    "info": "background:#f5f5f5;color:#37474f;border-left:4px solid #90a4ae",
}
"""How each level of a verdict line is drawn (red, orange, green, grey)."""


def verdict_html(v: Verdict) -> str:
    """The verdict's three lines, safety first."""
    lines = "".join(
        f"<div id='rehab-verdict-{x.topic}' data-level='{x.level}' "
        f"style='{VERDICT_STYLE[x.level]};padding:2px 6px;margin:2px 0;border-radius:2px'>"
        f"{html.escape(x.text, quote=False)}</div>"
        for x in v.lines
    )
    return f"<div id='rehab-verdict' style='margin:2px 0 4px'>{lines}</div>"


def _metrics(result: SessionResult, name: str, k: int) -> IterationMetrics | None:
    run = result.runs.get(name)
    if run is None or not 1 <= k <= len(run.iterations):
        return None
    return run.iterations[k - 1].metrics


def _info_lines(result: SessionResult, k: int, shown: Sequence[str]) -> list[str]:
    cfg = result.config
    lines: list[str] = []
    rows = {n: _metrics(result, n, k) if n in shown else None for n in CONTROLLERS}
    over = [  # above 1 as the card prints it (3 decimals)
        f"{run_name(n)} {m.ttr:.3f}"
        for n, m in rows.items()
        if m and math.isfinite(m.ttr) and float(f"{m.ttr:.3f}") > 1.0
    ]
    if over:
        lines.append(
            f"TTR above 1 ({', '.join(over)}): the arm moved further than the path asks "
            "(TTR is the joints' path length over the desired path's)."
        )
    il = rows[LEARNER]
    first = next((m for m in rows.values() if m is not None), None)
    if first is not None:
        amp = first.target_amplitude
        if cfg.exercise.target == "sinusoidal":
            lines.append(
                f"F̄ is the mean of |F|: a sinusoidal target of amplitude {amp:.2f} N·m followed "
                f"exactly gives F̄ = 0.64 × {amp:.2f} = {MEAN_ABS_SIN * amp:.2f} N·m "
                "(the mean of |sin| is 2/π)."
            )
        else:
            lines.append(
                f"F̄ is the mean of |F|: a constant target of {amp:.2f} N·m followed exactly "
                f"gives F̄ = {amp:.2f} N·m."
            )
    im = rows[BASELINE]
    if il is not None and im is not None and cfg.limb.recovery is not None and il.ttr < im.ttr:
        r = il.recovery
        at = f" (r = {r:.2f} here)" if r is not None else ""
        lines.append(
            f"{CONTROLLER_SPECS[LEARNER].prose}'s TTR is lower ({il.ttr:.2f} vs {im.ttr:.2f}): "
            "it holds the interaction torque "
            "at the target and lets a weak, stiff arm lag the path instead of pushing it along; "
            f"the gap closes as the patient recovers{at}."
        )
    if il is not None and cfg.fuzzy.enabled:
        lines.extend(_limit_line(cfg, il))
    return lines


def _limit_line(cfg: Config, m: IterationMetrics) -> list[str]:
    """An ε the amplitude limit held back (the rules asked for more than was applied)."""
    wanted = max(-0.5, min(0.5, m.delta_epsilon))
    if not math.isfinite(wanted) or abs(wanted - m.epsilon) < 1e-9:
        return []
    nominal = cfg.exercise.amplitude
    lo, hi = cfg.fuzzy.min_scale * nominal, cfg.fuzzy.max_scale * nominal
    at_hi = wanted > m.epsilon
    limit, scale = (hi, cfg.fuzzy.max_scale) if at_hi else (lo, cfg.fuzzy.min_scale)
    side = "upper" if at_hi else "lower"
    key = "fuzzy.max_scale" if at_hi else "fuzzy.min_scale"
    applied = "0" if abs(m.epsilon) < 5e-4 else f"{m.epsilon:+.3f}"
    return [
        f"ε = {applied} after iteration {m.k}, not the rules' {wanted:+.3f}: the target "
        f"has reached its {side} limit {format_value(scale)} × {nominal:g} = {limit:.2f} N·m "
        f"({key})."
    ]


_RECORDED_ROWS = (
    ("force error RMS", "force_rms", "N·m", ".3f"),
    ("force error band", "force_band", "N·m", ".3f"),
    ("position error RMS", "position_rms", "rad", ".4f"),
    ("TTR", "ttr", "1", ".3f"),
    ("F̄ (mean |F|)", "mean_force", "N·m", ".3f"),
    ("x_T", "x_t", "1", "+.3f"),
    ("x_F", "x_f", "1", "+.3f"),
    ("Δε", "delta_epsilon", "1", "+.3f"),
    ("ε", "epsilon", "1", "+.3f"),
    ("target A_k", "target_amplitude", "N·m", ".3f"),
)
"""The rows of a recording's card: its measures and its evaluation (design sections 9, 10)."""

_INPUT_HELP = {
    "x_t": "ΔTTR against the repetition before, normalised to ±1: the rules' first input",
    "x_f": "relative ΔF̄ against the repetition before, normalised to ±1: the rules' second input",
    "delta_epsilon": "the rules' output Δε before the limits (design section 9)",
}


def recording_summary_html(result: SessionResult, k: int) -> str:
    """The card for repetition ``k`` of a recording: what was measured and what the rules
    recommend after it, with the target for the next repetition; no verdict on the robot's
    torque, which a log does not have (said in the card)."""
    run = result.runs[RECORDED]
    n = len(run.iterations)
    m = run.iterations[min(max(k, 1), n) - 1].metrics
    name = f" {result.name!r}" if isinstance(result, RecordedResult) else ""
    cell = "padding:1px 6px;text-align:right;white-space:nowrap"
    rows = []
    for label, attr, unit, spec in _RECORDED_ROWS:
        v = getattr(m, attr)
        text = format(v, spec) if v is not None and math.isfinite(v) else "—"
        words = html.escape(MEASURE_HELP.get(attr) or _INPUT_HELP[attr])
        rows.append(
            f"<tr data-measure='{attr}'><td style='padding:1px 6px;cursor:help' tabindex='0' "
            f"title='{words}'>{html.escape(label)} <span style='color:#777'>[{unit}]</span></td>"
            f"<td style='{cell}'>{text}</td></tr>"
        )
    after = next_amplitude(m)
    note = (
        "A recording: no controller was simulated, and the robot's torque τ was not recorded, "
        "so there is no safety verdict on it."
    )
    return (
        "<div id='rehab-summary' style='font-size:12px;line-height:1.35;padding:0 16px 4px 4px'>"
        f"<div style='font-weight:600'>Repetition {m.k} of {n} · recording"
        f"{html.escape(name)}</div>"
        f"<div id='rehab-verdict' style='margin:2px 0 4px'><div id='rehab-verdict-recording' "
        f"data-level='info' style='{VERDICT_STYLE['info']};padding:2px 6px;margin:2px 0;"
        f"border-radius:2px'>{html.escape(note)}</div></div>"
        "<table style='border-collapse:collapse;width:100%'>"
        f"<tr><th></th><th style='{cell}'>recorded</th></tr>{''.join(rows)}</table>"
        f"<div id='rehab-next-target' style='margin-top:3px'>next target after repetition {m.k}: "
        f"<b>{after:.3f} N·m</b></div></div>"
    )


def summary_html(result: SessionResult | None, k: int, controllers: Sequence[str]) -> str:
    """The card for iteration ``k`` of ``result`` (the controllers shown as columns; a
    recording's card: :func:`recording_summary_html`)."""
    if result is None:
        return "<div id='rehab-summary' style='font-size:12px'>No result yet.</div>"
    if is_recording(result):
        return recording_summary_html(result, k)
    names = [n for n in CONTROLLERS if n in result.runs]
    metrics = {n: _metrics(result, n, k) for n in names}
    shown = [n for n in names if n in controllers or len(controllers) == 0]
    cell = "padding:1px 6px;text-align:right;white-space:nowrap"
    head = "".join(
        f"<th style='{cell}'>{html.escape(run_name(n))}</th>"
        for n in names
        if n in controllers or len(controllers) == 0
    )
    rows = []
    for label, attr, unit, spec in _ROWS:
        if attr == "saturation" and result.config.robot.torque_max is None:
            continue
        cells = []
        for n in names:
            if controllers and n not in controllers:
                continue
            m = metrics[n]
            v = getattr(m, attr) if m is not None else math.nan
            v = 100.0 * v if attr == "saturation" else v
            text = format(v, spec) if math.isfinite(v) else "—"
            cells.append(f"<td style='{cell}'>{text}</td>")
        words = html.escape(MEASURE_HELP[attr])  # on hover, and on focus (Tab)
        rows.append(
            f"<tr data-measure='{attr}'><td style='padding:1px 6px;cursor:help' tabindex='0' "
            f"title='{words}'>{html.escape(label)} "
            f"<span style='color:#777'>[{unit}]</span></td>{''.join(cells)}</tr>"
        )
    info = "".join(
        "<div class='rehab-info' style='color:#455a64;margin-top:3px;display:flex;gap:4px'>"
        "<span style='flex:none;width:14px;height:14px;border-radius:50%;background:#607d8b;"
        "color:#fff;font-size:11px;line-height:14px;text-align:center;font-weight:700'>i</span>"
        f"<span>{html.escape(line)}</span></div>"
        for line in _info_lines(result, k, shown)
    )
    return (
        "<div id='rehab-summary' style='font-size:12px;line-height:1.35;padding:0 16px 4px 4px'>"
        f"<div style='font-weight:600'>Iteration {k} of {result.config.session.iterations}</div>"
        f"{verdict_html(verdict(result, k, shown))}"
        "<table style='border-collapse:collapse;width:100%'>"
        f"<tr><th></th>{head}</tr>{''.join(rows)}</table>{info}</div>"
    )


def edit_text(key: str, value: Any, base: Any = None) -> str:
    """One edit as the status line says it: the key's label and the value rounded as a person
    types it, with its unit (``Limb damping B = 0.3975 N·m·s/rad``); a rule table by the cells
    that differ from ``base``'s, a general fuzzy system by its name and shape."""
    label = key_label(key)
    if key == "fuzzy.rules" and isinstance(base, list | tuple):
        changed = sum(a != b for a, b in zip(value, base, strict=False))
        return f"{label}: {changed} of 25 cells changed"
    if key == "fuzzy.system" and isinstance(value, str):  # a system by its name, not its JSON
        return f"{label}: {system_line(parse_system(value))}" if value else f"{label}: none"
    unit = key_info(key).unit
    after = "" if unit in ("", "1") or unit.startswith("mixed") else f" {unit}"
    return f"{label} = {shown_value(value)}{after if value is not None else ''}"


def result_line(shown: SessionResult | None, base: Config) -> str:
    """Which result is on screen: a recording by its name, target and rules, else the config
    it belongs to (:func:`config_line`)."""
    if not isinstance(shown, RecordedResult):
        return config_line(shown.config if shown is not None else None, base)
    return (
        "<div id='rehab-config' style='font-size:11px;color:#37474f;overflow-wrap:anywhere;"
        "padding-right:14px'>"
        f"Result on screen: <b>recording {html.escape(shown.name)!s}</b>; "
        f"{html.escape(shown.judged_by(), quote=False)}</div>"
    )


def config_line(shown: Config | None, base: Config, *, limit: int = 4) -> str:
    """Which config the result on screen belongs to: the preset and its edits, each named by its
    label (:func:`edit_text`)."""
    if shown is None:
        return "<div id='rehab-config' style='font-size:11px;color:#555'>no result yet</div>"
    diff = shown.diff(base)
    edits = [edit_text(k, a, b) for k, (a, b) in sorted(diff.items())]
    where = shown.scenario if shown.scenario in SCENARIOS else f"{shown.scenario} (file)"
    text = "preset as loaded" if not edits else "; ".join(edits[:limit])
    if len(edits) > limit:
        text += f" and {len(edits) - limit} more"
    return (
        "<div id='rehab-config' style='font-size:11px;color:#37474f;overflow-wrap:anywhere'>"
        f"Result on screen: <b>{html.escape(where)}</b>; {html.escape(text, quote=False)}</div>"
    )
