"""The Fuzzy rules tab with a general system loaded (a MATLAB .fis of another shape than 5×5):
the table a person sees is the system that runs, and editing it changes what runs."""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

from conftest import membership_shown

from rehab_dashboard.core.config.fuzzy_system import parse_system

FIS = Path(__file__).parent / "data" / "fis"
WATER_TANK = FIS / "water_tank_mamdani_prod_probor_sum_3x5.fis"
"""A 3×5 Mamdani system (15 AND rules, one per cell)."""
PLANT = FIS / "plant_control_mamdani_5x3_not.fis"
"""A 5×3 Mamdani system with NOT rules."""


class _Table(HTMLParser):
    """The rows of the rule table's HTML as text, cell by cell, and the listed rules."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[str]] = []
        self.items: list[str] = []
        self.line = ""
        self._in: str | None = None
        self._text = ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "tr":
            self.rows.append([])
        if tag in ("td", "th", "li") or ("class", "rehab-system-line") in attrs:
            self._in, self._text = tag, ""

    def handle_endtag(self, tag: str) -> None:
        if self._in == tag:
            if tag == "li":
                self.items.append(self._text.strip())
            elif tag == "div":
                self.line = self._text.strip()
            else:
                self.rows[-1].append(self._text.strip())
            self._in = None

    def handle_data(self, data: str) -> None:
        if self._in:
            self._text += data


def _seen(html: str) -> _Table:
    table = _Table()
    table.feed(html)
    return table


def _settle(session) -> None:
    assert session.state.wait_idle(20.0)


def test_a_3x5_system_shows_its_own_rule_table_and_figures(connect) -> None:
    """Opening a 3×5 Mamdani file shows its 15 rules in a 3×5 table (rows and columns named by
    its terms), says which system runs, hides the 5×5 buttons and draws its terms and surface."""
    from rehab_dashboard.library.fis import fis_system

    _, s = connect()
    g = s.gui
    g.files.open_fis(WATER_TANK.name, WATER_TANK.read_bytes())
    _settle(s)
    fis = fis_system(WATER_TANK.read_text())
    assert parse_system(s.state.config.fuzzy.system) == fis  # the system that runs
    seen = _seen(str(g.rules.table.content))
    head, *body = seen.rows
    assert head[1:] == [t.name for t in fis.inputs[1].terms]
    assert [row[0] for row in body] == [t.name for t in fis.inputs[0].terms]
    for r in fis.rules:
        (i, j), k = r.antecedent, r.consequent
        assert body[i - 1][j] == fis.output.terms[k - 1].name
    assert "Mamdani" in seen.line and "3 × 5 × 3 terms" in seen.line and "15 rules" in seen.line
    assert "not in use" in str(g.rules.table.content)
    assert not any(row.visible for row in g.rules.rows) and not g.rules.setter.visible
    # the figures are the system's: its three variables' terms, its surface on its ranges
    names = {t["name"] for t in membership_shown(g)}
    assert names == {f"{v.name}: {t.name}" for v in (*fis.inputs, fis.output) for t in v.terms}
    surface = json.loads(g.rules.surface._plotly_json_str)
    assert surface["layout"]["xaxis"]["title"]["text"].startswith(fis.inputs[1].name)
    assert surface["layout"]["yaxis"]["title"]["text"].startswith(fis.inputs[0].name)
    # reset goes back to the design's table
    g.rules.reset.value = True
    _settle(s)
    assert s.state.config.fuzzy.system == ""
    assert all(row.visible for row in g.rules.rows)
    assert "rehab-system-rules" not in str(g.rules.table.content)


def test_not_rules_are_listed_under_the_table(connect) -> None:
    """Rules with a NOT fit no cell: they are written out under the table, the others in it."""
    from rehab_dashboard.dashboard.panel.rules_system import rule_grid, rule_text
    from rehab_dashboard.library.fis import fis_system

    _, s = connect()
    g = s.gui
    g.files.open_fis(PLANT.name, PLANT.read_bytes())
    _settle(s)
    fis = fis_system(PLANT.read_text())
    seen = _seen(str(g.rules.table.content))
    cells, others = rule_grid(fis)
    assert others and len(cells) + len(others) == len(fis.rules)
    assert seen.items == [rule_text(fis, n) for n in others]
    assert any("NOT" in item for item in seen.items)
    body = seen.rows[1:]
    assert len(body) == 5 and all(len(row) == 1 + 3 for row in body)
    for (i, j), n in cells.items():
        assert body[i][j + 1] == fis.output.terms[fis.rules[n].consequent - 1].name


def _running(s):
    """The system the session's config runs and the result on screen ran."""
    text = s.state.config.fuzzy.system
    assert s.gui.shown is not None and s.gui.shown.config.fuzzy.system == text
    return parse_system(text)


def test_editing_the_system_table_changes_the_running_system(connect) -> None:
    """A cell and a consequent clicked, then the rule's weight and AND / OR: each is a new
    ``fuzzy.system`` recomputed (the surface and the session's ε follow); — removes the rule."""
    import numpy as np

    from rehab_dashboard.dashboard.panel.rules_edit import NO_RULE
    from rehab_dashboard.dashboard.panel.rules_system import rule_grid

    _, s = connect()
    g = s.gui
    g.bindings.by_key["fuzzy.enabled"].value = True  # the session adapts its target
    g.files.open_fis(WATER_TANK.name, WATER_TANK.read_bytes())
    _settle(s)
    editor = g.rules.system_rules
    assert editor.folder.visible and len(editor.rows) == 3 and len(editor.rows[0].options) == 5
    fis = _running(s)
    cells, _ = rule_grid(fis)
    assert fis.output.terms[fis.rules[cells[(0, 0)]].consequent - 1].name == "High"
    surface = json.loads(g.rules.surface._plotly_json_str)["data"][0]["z"]
    delta = g.shown.ilic.metric("delta_epsilon")

    editor.set_cell(0, 0, "Low")  # Cheap · Too Low: the cell the session's inputs fall in
    _settle(s)
    new = _running(s)
    cells, _ = rule_grid(new)
    rule = new.rules[cells[(0, 0)]]
    assert new.output.terms[rule.consequent - 1].name == "Low"
    assert new.rules[:0] == () and len(new.rules) == len(fis.rules)
    assert _seen(str(g.rules.table.content)).rows[1][1] == "Low"
    assert json.loads(g.rules.surface._plotly_json_str)["data"][0]["z"] != surface
    assert not np.allclose(g.shown.ilic.metric("delta_epsilon"), delta)  # Δε follows

    editor.weight.value = 0.5
    _settle(s)
    rule = _running(s).rules[cells[(0, 0)]]
    assert rule.weight == 0.5 and rule.connection == 1
    editor.connection.value = "OR"
    _settle(s)
    rule = _running(s).rules[cells[(0, 0)]]
    assert rule.weight == 0.5 and rule.connection == 2
    assert _seen(str(g.rules.table.content)).rows[1][1] == "Low×0.5 OR"

    editor.set_cell(0, 0, NO_RULE)
    _settle(s)
    assert len(_running(s).rules) == len(fis.rules) - 1
    assert _seen(str(g.rules.table.content)).rows[1][1] == "·"
    editor.set_cell(0, 0, "Medium")  # an empty cell given a consequent gets a rule again
    _settle(s)
    cells, _ = rule_grid(_running(s))
    assert _running(s).rules[cells[(0, 0)]].consequent == 2
