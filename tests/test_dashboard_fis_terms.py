"""The membership functions of a loaded general system, edited on the Fuzzy rules tab: each edit
is a new ``fuzzy.system`` that runs (the curves, the surface and the session follow), a value out
of its range is refused in one line and the rule table follows added and removed terms; a
variable's range edited runs with its terms kept, and the figures' axes follow (the resets after
such edits: ``test_dashboard_fis_resets.py``)."""

from __future__ import annotations

import base64
import html
import json

import numpy as np
import pytest
from conftest import membership_shown
from test_dashboard_fis_system import WATER_TANK, _running, _seen, _settle

from rehab_dashboard.core.config.fuzzy_edit import rules_naming
from rehab_dashboard.core.config.fuzzy_range import end_range
from rehab_dashboard.core.config.fuzzy_system import parse_system
from rehab_dashboard.core.recovery.general import rule_strengths


def _opened(connect, *, adapt: bool = True):
    _, s = connect()
    g = s.gui
    if adapt:
        g.bindings.by_key["fuzzy.enabled"].value = True  # the session adapts its target
    g.files.open_fis(WATER_TANK.name, WATER_TANK.read_bytes())
    _settle(s)
    return s, g, g.rules.terms


def _figures(g) -> tuple[str, str]:
    return json.dumps(membership_shown(g)), g.rules.surface._plotly_json_str


def test_a_parameter_a_shape_and_a_name_edited_run(connect) -> None:
    """The output's term that the session's rules conclude (High): its peak typed, then its
    shape, then its name; each runs, and the curves, the surface and the session's Δε follow."""
    s, g, editor = _opened(connect)
    assert editor.folder.visible
    fis = _running(s)
    editor.variable.value = editor.variable.options[2]
    editor.term.value = editor.term.options[2]
    assert editor.selected == (2, 2) and editor.name.value == "High"
    assert editor.shape.value == "trimf" and [p.visible for p in editor.params] == [1, 1, 1, 0]
    assert editor.params[1].label == "b: peak" and editor.params[1].value == "15"
    assert "[12.5, 17.5]" in editor.params[1].hint  # within the range, between a and c
    figures, delta = _figures(g), g.shown.ilic.metric("delta_epsilon")

    editor.params[1].value = "16,5"  # a decimal comma, as in any number field
    _settle(s)
    new = _running(s)
    assert new.output.terms[2].params == (12.5, 16.5, 17.5, 20.0)  # the file's 4th kept
    assert new.rules == fis.rules and new.inputs == fis.inputs
    assert editor.params[1].value == "16.5"
    membership, surface = _figures(g)
    assert membership != figures[0] and surface != figures[1]
    assert not np.allclose(g.shown.ilic.metric("delta_epsilon"), delta)

    delta = g.shown.ilic.metric("delta_epsilon")
    editor.shape.value = "gaussmf"
    _settle(s)
    term = _running(s).output.terms[2]
    assert term.kind == "gaussmf" and len(term.params) == 2 and term.params[0] > 0
    assert term.params[1] == 16.5  # at the same place
    assert editor.params[0].label == "σ: width" and not editor.params[2].visible
    assert not np.allclose(g.shown.ilic.metric("delta_epsilon"), delta)

    editor.name.value = "Full"
    _settle(s)
    assert _running(s).output.terms[2].name == "Full"
    cells = [cell for row in _seen(str(g.rules.table.content)).rows[1:] for cell in row]
    assert "Full" in cells and "High" not in cells  # the table's cells follow
    names = {t["name"] for t in membership_shown(g)}
    assert "Water level current: Full" in names


def test_a_value_out_of_its_range_is_refused_and_nothing_is_lost(connect) -> None:
    """b beyond c, a width of 0 and text that is no number: each refused in one line naming the
    field, the value and the range; the system that runs and the fields stay as they were."""
    s, g, editor = _opened(connect, adapt=False)
    editor.select(1, 0)
    before = s.state.config
    said = len(g.feedback.notes.said)
    editor.params[1].value = "9"
    _settle(s)
    assert s.state.config == before
    line = "Water level prev · Too Low trimf b: peak: 9 is out of range; allowed: [5, 7.5]"
    assert g.feedback.notes.said[said:] == [("Value not accepted", line)]
    assert line in g.status_text and line in g.bindings.refusals["fuzzy.system"]
    assert "Traceback" not in g.status_text
    assert editor.params[1].value == "5"  # the field shows the value that runs again

    editor.params[0].value = "abc"
    _settle(s)
    assert s.state.config == before
    assert g.feedback.notes.said[-1][1] == (
        "Water level prev · Too Low trimf a: left foot: 'abc' is not a number; allowed: [5, 5]"
    )
    assert editor.params[0].value == "0"

    editor.shape.value = "gaussmf"
    _settle(s)
    editor.params[0].value = "0"
    _settle(s)
    assert g.feedback.notes.said[-1][1] == (
        "Water level prev · Too Low gaussmf σ: width: 0 is out of range; allowed: (0, 15]"
    )
    assert _running(s).inputs[1].terms[0].kind == "gaussmf"  # the edit before is kept
    editor.params[0].value = "2"
    _settle(s)
    assert _running(s).inputs[1].terms[0].params[0] == 2.0
    assert "fuzzy.system" not in g.bindings.refusals  # a value taken: the line goes


def test_terms_added_and_removed_and_the_rule_table_follows(connect) -> None:
    """A term added to input 1 is a new row with no rules; a term of input 2 removed takes its
    column and the rules naming it (the line under the buttons says how many); at two terms
    *Remove term* is refused in one line."""
    s, g, editor = _opened(connect, adapt=False)
    fis = _running(s)
    editor.select(0, 0)
    editor.add.value = True
    _settle(s)
    new = _running(s)
    assert [t.name for t in new.inputs[0].terms] == ["Cheap", "Expensive", "Medium", "T4"]
    assert new.rules == fis.rules
    assert editor.selected == (0, 3) and editor.name.value == "T4"
    seen = _seen(str(g.rules.table.content))
    assert [row[0] for row in seen.rows[1:]] == ["Cheap", "Expensive", "Medium", "T4"]
    assert seen.rows[4][1:] == ["·"] * 5
    assert len(g.rules.system_rules.rows) == 4

    editor.select(1, 0)
    gone = rules_naming(new, 1, 0)
    assert f"the {len(gone)} rules naming it" in str(editor.removal.content)
    editor.remove.value = True
    _settle(s)
    new = _running(s)
    assert [t.name for t in new.inputs[1].terms] == ["Low", "Medium", "High", "Too High"]
    assert len(new.rules) == len(fis.rules) - len(gone) == 12
    kept = [r for n, r in enumerate(fis.rules) if n not in gone]
    for old, r in zip(kept, new.rules, strict=True):  # same rules, input 2 renumbered
        assert r.antecedent == (old.antecedent[0], old.antecedent[1] - 1)
        assert r.consequent == old.consequent
    head, *body = _seen(str(g.rules.table.content)).rows
    assert head[1:] == ["Low", "Medium", "High", "Too High"] and all(len(r) == 5 for r in body)
    assert len(g.rules.system_rules.rows[0].options) == 4

    editor.select(2, 0)  # the output: 3 terms, down to 2, then refused
    before = _running(s)
    editor.remove.value = True
    _settle(s)
    assert len(_running(s).output.terms) == 2
    said = len(g.feedback.notes.said)
    editor.remove.value = True
    _settle(s)
    assert editor.remove.disabled  # the page cannot click it; a click that comes is refused
    assert g.feedback.notes.said[said:] == [
        (
            "Value not accepted",
            "Water level current: removing a term leaves 1 term; allowed: 2 to 9 terms per "
            "variable",
        )
    ]
    assert len(_running(s).output.terms) == 2 and len(before.output.terms) == 3


def test_the_edited_system_exports_and_reads_back_the_same(connect) -> None:
    """After a parameter, a shape and a term edit, *Download .fis* writes the system that runs:
    read back it is the same system, and written again the same bytes."""
    from rehab_dashboard.library.fis import fis_system, fis_text

    s, g, editor = _opened(connect, adapt=False)
    editor.select(0, 1)
    editor.params[2].value = "1.3"
    _settle(s)
    editor.shape.value = "gbellmf"
    _settle(s)
    editor.select(2, 0)
    editor.add.value = True
    _settle(s)
    running = _running(s)
    assert running.inputs[0].terms[1].kind == "gbellmf" and len(running.output.terms) == 4
    text = fis_text(s.state.config.fuzzy)
    back = fis_system(text)
    assert back == running
    assert fis_text(back) == text
    g.rules.reset.value = True  # the reset to the design's table
    _settle(s)
    assert s.state.config.fuzzy.system == "" and not editor.folder.visible


def test_the_general_table_shows_the_rules_firing_strengths(connect) -> None:
    """After an adapted iteration, each rule that fired shows its firing strength at the inputs
    the session gave the system (as the 5×5 table does); the first iteration shows none."""
    s, g, _ = _opened(connect)
    g.player.iteration.value = 3
    _settle(s)
    m = g.shown.ilic.metrics[2]
    mu = rule_strengths(parse_system(s.state.config.fuzzy.system), m.x_t, m.x_f)
    assert (mu > 0.05).any()
    html = str(g.rules.table.content)
    for f in mu[mu > 0.05]:
        assert f"μ {f:.2f}" in html
    g.player.iteration.value = 1
    _settle(s)
    assert "μ " not in str(g.rules.table.content)


def _axes(g) -> tuple[dict, dict, np.ndarray, np.ndarray]:
    """The x axes of input 1's and input 2's membership figures and the surface's x (input 2)
    and y (input 1) grids, as the page is sent them."""
    first, second = (json.loads(h._plotly_json_str)["layout"] for h in g.rules.variables[:2])
    heat = json.loads(g.rules.surface._plotly_json_str)["data"][0]

    def grid(a):
        return np.frombuffer(base64.b64decode(a["bdata"]), dtype=a["dtype"])

    return first["xaxis"], second["xaxis"], grid(heat["x"]), grid(heat["y"])


def test_a_range_edited_runs_and_the_figures_axes_follow(connect) -> None:
    """Input 2's *Range lo* and *Range hi* typed: each runs with every term and rule kept, the
    membership panel's axis and the surface's grid span the new range, the fields' allowed
    ranges follow it (a foot that could not pass the old hi now may), the line under the
    fields names the terms left outside; the output's lo raised, the session's Δε follows."""
    s, g, editor = _opened(connect)
    fis = _running(s)
    editor.select(1, 4)  # Water level prev [5, 20]: Too High trimf [17.5 20 25]
    assert [f.value for f in editor.range] == ["5", "20"]
    assert editor.range[0].label == "Range lo" and editor.range[1].label == "Range hi"
    assert editor.range[0].hint.endswith(end_range((5.0, 20.0), 0))
    assert "[20, 20]" in editor.params[2].hint  # c: right foot, the range ends at 20
    _, x2, xs, _ = _axes(g)
    assert x2["range"] == pytest.approx([5 - 0.45, 20 + 0.45]) and (xs[0], xs[-1]) == (5, 20)
    delta = g.shown.ilic.metric("delta_epsilon")

    editor.range[1].value = "30"
    _settle(s)
    new = _running(s)
    assert new.inputs[1].range == (5.0, 30.0)
    assert new.inputs[1].terms == fis.inputs[1].terms and new.rules == fis.rules
    assert new.inputs[0] == fis.inputs[0] and new.output == fis.output
    assert editor.range[1].value == "30" and "[20, 30]" in editor.params[2].hint
    assert editor.range[0].hint.endswith(end_range((5.0, 30.0), 0))
    x1, x2, xs, ys = _axes(g)
    assert x2["range"] == pytest.approx([5 - 0.75, 30 + 0.75]) and (xs[0], xs[-1]) == (5, 30)
    assert x1["range"] == pytest.approx([0.5 - 0.03, 1.5 + 0.03]) and (ys[0], ys[-1]) == (0.5, 1.5)
    editor.params[2].value = "28"  # refused before: the range ended at 20
    _settle(s)
    assert _running(s).inputs[1].terms[4].params == (17.5, 20.0, 28.0)

    editor.range[0].value = "-1"
    _settle(s)
    new = _running(s)
    assert new.inputs[1].range == (-1.0, 30.0) and editor.range[0].value == "-1"
    _, x2, xs, _ = _axes(g)
    assert x2["range"][0] == pytest.approx(-1 - 0.93) and xs[0] == -1

    editor.range[0].value = "12"  # narrower: the terms whose peak is below 12 are named
    _settle(s)
    assert _running(s).inputs[1].terms[:3] == fis.inputs[1].terms[:3]
    line = "Outside the range (kept as they are; inputs are clipped to it): Too Low, Low, Medium."
    assert line in str(editor.ranges.content)  # Medium: trapmf [7.5 10 12.5 15], centre 11.25
    assert "on [12, 30] (its ends: lo < hi, at least 1e-09 apart, within ±1e+12)." in str(
        editor.ranges.content
    )
    assert _axes(g)[1]["range"] == pytest.approx([12 - 0.54, 30 + 0.54])

    editor.select(2, 0)  # the output [5, 20]: a lo of 16 cuts the rules' sets below it
    editor.range[0].value = "16"
    _settle(s)
    assert _running(s).output.range == (16.0, 20.0)
    assert json.loads(g.rules.variables[2]._plotly_json_str)["layout"]["xaxis"][
        "range"
    ] == pytest.approx([16 - 0.12, 20 + 0.12])
    assert not np.allclose(g.shown.ilic.metric("delta_epsilon"), delta)


def test_a_refused_range_leaves_the_system_and_the_fields_as_they_were(connect) -> None:
    """lo at hi, hi below lo and text that is no number: each refused in one line naming the
    variable's end, the value and what it may take; the system that runs, the figures and the
    fields stay as they were."""
    s, g, editor = _opened(connect, adapt=False)
    editor.select(2, 0)  # the output, Water level current [5, 20]
    before, figures = s.state.config, _figures(g)
    for end, typed, line in (
        (0, "20", "Water level current range lo: 20 is out of range; allowed: [-1e+12, 20), "
                  "at least 1e-09 below hi"),
        (1, "4,5", "Water level current range hi: 4.5 is out of range; allowed: (5, 1e+12], "
                   "at least 1e-09 above lo"),
        (1, "abc", "Water level current range hi: 'abc' is not a number; allowed: (5, 1e+12], "
                   "at least 1e-09 above lo"),
        (0, "inf", "Water level current range lo: inf is out of range; allowed: [-1e+12, 20), "
                   "at least 1e-09 below hi"),
    ):  # fmt: skip
        said = len(g.feedback.notes.said)
        editor.range[end].value = typed
        _settle(s)
        assert g.feedback.notes.said[said:] == [("Value not accepted", line)]
        assert html.escape(line) in g.status_text and "Traceback" not in g.status_text
        assert s.state.config == before and _figures(g) == figures
        assert [f.value for f in editor.range] == ["5", "20"]  # the fields go back
    editor.range[1].value = "25"
    _settle(s)
    assert _running(s).output.range == (5.0, 25.0)
    assert "fuzzy.system" not in g.bindings.refusals  # a value taken: the line goes


def test_both_ends_typed_at_once_move_the_range_past_its_old_end(connect, wait_until) -> None:
    """lo then hi typed from a page before typing pauses, the new lo above the old hi: the range
    moves (hi first), as it would typed one end at a time."""
    client, s = connect()
    g = s.gui
    g.files.open_fis(WATER_TANK.name, WATER_TANK.read_bytes())
    _settle(s)
    editor = g.rules.terms
    editor.select(1, 0)  # [5, 20]
    for field, text in zip(editor.range, ("30", "40"), strict=True):
        client.send({"type": "GuiUpdateMessage", "uuid": field._impl.uuid,
                     "updates": {"value": text}})  # fmt: skip

    def moved() -> bool:
        return parse_system(s.state.config.fuzzy.system).inputs[1].range == (30.0, 40.0)

    wait_until(lambda: moved() and not g.bindings.pending, timeout=20.0)
    _settle(s)
    from rehab_dashboard.library.fis import fis_system

    assert _running(s).inputs[1].terms == fis_system(WATER_TANK.read_text()).inputs[1].terms
    assert [f.value for f in editor.range] == ["30", "40"]
    assert "fuzzy.system" not in g.bindings.refusals
