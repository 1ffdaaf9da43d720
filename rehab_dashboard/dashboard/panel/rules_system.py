"""The Fuzzy rules tab when the config runs a general system (``fuzzy.system``, design section 9).

:func:`system_table_html` shows that system's rules as they are: an N×M table, rows input 1's
terms, columns input 2's, each cell the consequent of the AND or OR rule on that pair (its weight
when not 1, ``OR`` when it is one); the rules that fit no cell (a NOT, a "don't care", a second
rule on one cell) are listed under it as text. After an adapted iteration each rule that fired
(μ > 0.05) shows its firing strength, as the 5×5 table does. :func:`system_line` names the
system.
"""

from __future__ import annotations

import html
from collections.abc import Sequence

import numpy as np

from rehab_dashboard.core.config.fuzzy_system import FuzzySystem, Rule
from rehab_dashboard.reporting.figures.system import TERM_COLOURS

__all__ = ["rule_grid", "rule_text", "system_line", "system_table_html"]


def _e(text: str) -> str:
    return html.escape(text, quote=True)


def rule_grid(system: FuzzySystem) -> tuple[dict[tuple[int, int], int], list[int]]:
    """``(cells, others)``: the index of the rule shown in each cell ``(i, j)`` (0-based terms of
    input 1 and input 2; the first rule naming both terms without NOT) and the indices of the
    rules listed under the table.

    Args:
        system: the fuzzy system.
    """
    cells: dict[tuple[int, int], int] = {}
    others: list[int] = []
    for n, r in enumerate(system.rules):
        a, b = r.antecedent
        if a > 0 and b > 0 and (a - 1, b - 1) not in cells:
            cells[(a - 1, b - 1)] = n
        else:
            others.append(n)
    return cells, others


def _consequent(system: FuzzySystem, c: int) -> str:
    if c == 0:
        return "—"
    name = system.output.terms[abs(c) - 1].name
    return name if c > 0 else f"NOT {name}"


def rule_text(system: FuzzySystem, n: int) -> str:
    """Rule ``n`` (0-based) in words: ``R3: if Cost is NOT Cheap or Level is Low then Out is High
    (weight 0.5)``; a "don't care" input is left out.

    Args:
        system: the fuzzy system.
        n: the rule's index.
    """
    r: Rule = system.rules[n]
    parts = []
    for var, a in zip(system.inputs, r.antecedent, strict=True):
        if a != 0:
            parts.append(f"{var.name} is {'NOT ' if a < 0 else ''}{var.terms[abs(a) - 1].name}")
    joint = " or " if r.connection == 2 else " and "
    weight = f" (weight {r.weight:g})" if r.weight != 1.0 else ""
    then = _consequent(system, r.consequent)
    return f"R{n + 1}: if {joint.join(parts)} then {system.output.name} is {then}{weight}"


def system_line(system: FuzzySystem) -> str:
    """One line naming ``system``: name, type, terms per variable and rule count.

    Args:
        system: the fuzzy system.
    """
    kind = "Mamdani" if system.type == "mamdani" else "Sugeno"
    counts = " × ".join(str(len(v.terms)) for v in (*system.inputs, system.output))
    names = f"{system.inputs[0].name}, {system.inputs[1].name} → {system.output.name}"
    return f"{system.name}: {kind}, {counts} terms ({names}), {len(system.rules)} rules"


def _mu(strengths: np.ndarray | None, n: int) -> float:
    return float(strengths[n]) if strengths is not None and n < len(strengths) else 0.0


def _cell(system: FuzzySystem, r: Rule, outline: str, mu: float) -> str:
    c = r.consequent
    colour = TERM_COLOURS[(abs(c) - 1) % len(TERM_COLOURS)] if c else "#9e9e9e"
    notes = []
    if r.weight != 1.0:
        notes.append(f"×{r.weight:g}")
    if r.connection == 2:
        notes.append("OR")
    if mu > 0.05:
        notes.append(f"μ {mu:.2f}")
    note = f"<div style='font-size:10px'>{' '.join(notes)}</div>" if notes else ""
    return (
        f"<td style='background:{colour}26;border-left:4px solid {colour};text-align:center;"
        f"padding:3px 2px;outline:{outline};outline-offset:-2px;overflow-wrap:anywhere'>"
        f"{_e(_consequent(system, c))}{note}</td>"
    )


def system_table_html(
    system: FuzzySystem,
    selected: tuple[int, int] | None = None,
    strengths: np.ndarray | None = None,
    *,
    hint: str = "",
) -> str:
    """The rule table of ``system`` as HTML (see the module's docstring); ``selected``, a cell
    ``(i, j)`` outlined; ``strengths``, each rule's firing strength; ``hint``, a line under the
    table (how to edit it).

    Args:
        system: the fuzzy system.
        selected: the cell outlined (0-based terms of input 1 and input 2), or None.
        strengths: (R,) each rule's firing strength, or None (none shown).
        hint: the text under the table.
    """
    cells, others = rule_grid(system)
    cols: Sequence[str] = [t.name for t in system.inputs[1].terms]
    head = "".join(f"<th style='padding:2px 3px;overflow-wrap:anywhere'>{_e(c)}</th>" for c in cols)
    rows = []
    for i, term in enumerate(system.inputs[0].terms):
        tds = []
        for j in range(len(cols)):
            outline = "3px solid #ffb300" if selected == (i, j) else "none"
            if (i, j) in cells:
                n = cells[(i, j)]
                tds.append(_cell(system, system.rules[n], outline, _mu(strengths, n)))
            else:
                tds.append(
                    f"<td style='text-align:center;color:#9e9e9e;outline:{outline};"
                    f"outline-offset:-2px'>·</td>"
                )
        rows.append(
            f"<tr><th style='padding:2px 4px;text-align:right;overflow-wrap:anywhere'>"
            f"{_e(term.name)}</th>{''.join(tds)}</tr>"
        )
    listed = "".join(
        f"<li>{_e(rule_text(system, n))}"
        + (f" — μ {_mu(strengths, n):.2f}" if _mu(strengths, n) > 0.05 else "")
        + "</li>"
        for n in others
    )
    below = (
        f"<div style='margin-top:4px'>Rules not in the table:<ul class='rehab-other-rules' "
        f"style='margin:2px 0;padding-left:18px'>{listed}</ul></div>"
        if others
        else ""
    )
    corner = f"{_e(system.inputs[0].name)}\\<wbr>{_e(system.inputs[1].name)}"
    hint_html = f"<div style='margin-top:2px;color:#555'>{_e(hint)}</div>" if hint else ""
    return (
        "<div id='rehab-system-rules' style='font-size:12px'>"
        f"<div class='rehab-system-line' style='margin-bottom:2px'><b>{_e(system_line(system))}"
        "</b>. This system runs; the 5×5 table of <code>fuzzy.rules</code> is not in use.</div>"
        f"<div style='margin-bottom:2px'>{_e(system.output.name)} per rule: rows "
        f"{_e(system.inputs[0].name)} (input 1), columns {_e(system.inputs[1].name)} (input 2)."
        "</div><table style='border-collapse:separate;border-spacing:2px;width:97%;"
        f"table-layout:fixed'><tr><th style='font-size:10px'>{corner}</th>{head}</tr>"
        f"{''.join(rows)}</table>{below}{hint_html}</div>"
    )
