"""*Reset to preset* and *Reset rules to default* after a loaded system's terms were edited (terms
added and removed, a parameter, a shape and a range changed): each runs what it says, the term
editor is hidden, and the file opened again is shown as the file has it, from its first term."""

from __future__ import annotations

import json

from test_dashboard_fis_system import WATER_TANK, _running, _settle
from test_dashboard_fis_terms import _opened


def _edited(s, editor) -> None:
    """Terms added and removed, a parameter, a shape and a range edited."""
    editor.select(0, 0)
    editor.add.value = True
    _settle(s)
    editor.select(1, 0)
    editor.remove.value = True
    _settle(s)
    editor.select(2, 2)
    editor.params[1].value = "16"
    _settle(s)
    editor.shape.value = "gaussmf"
    _settle(s)
    editor.range[1].value = "40"
    _settle(s)
    new = _running(s)
    assert len(new.inputs[0].terms) == 4 and len(new.inputs[1].terms) == 4
    assert new.output.range == (5.0, 40.0) and new.output.terms[2].kind == "gaussmf"


def _shows_the_file(s, g, editor) -> None:
    """The file opened again: the editor shows its terms from the first, as the file has them."""
    from rehab_dashboard.library.fis import fis_system

    fis = fis_system(WATER_TANK.read_text())
    g.files.open_fis(WATER_TANK.name, WATER_TANK.read_bytes())
    _settle(s)
    assert _running(s) == fis and editor.folder.visible
    assert editor.selected == (0, 0) and editor.term.options == (
        "1. Cheap", "2. Expensive", "3. Medium"
    )  # fmt: skip
    assert [f.value for f in editor.range] == ["0.5", "1.5"]
    assert [p.value for p in editor.params] == ["0", "0.5", "0.75", "1"]
    editor.select(2, 2)
    assert editor.shape.value == "trimf" and editor.name.value == "High"
    assert [p.value for p in editor.params[:3]] == ["12.5", "15", "17.5"]
    assert [f.value for f in editor.range] == ["5", "20"]
    assert len(g.rules.system_rules.rows) == 3


def test_reset_to_preset_after_term_edits_runs_the_preset(connect, start_config) -> None:
    """After terms added and removed and a parameter, a shape and a range edited, *Reset to
    preset* runs the preset's config (the file's system was an edit on it, so it goes with the
    others): the 5×5 table and its terms are shown, the term editor hidden; the file opened
    again is shown as the file has it, not as it was edited."""
    from rehab_dashboard.reporting.figures import membership_figure

    s, g, editor = _opened(connect)
    _edited(s, editor)
    g.reset_preset.value = True
    _settle(s)
    assert s.state.config == start_config
    assert s.state.config.fuzzy.system == "" and g.shown.config == start_config
    assert not editor.folder.visible and g.rules.system is None and editor.system is None
    assert all(row.visible for row in g.rules.rows)
    assert g.rules.rules == tuple(start_config.fuzzy.rules)
    assert g.rules.membership.visible and not any(h.visible for h in g.rules.variables)
    shown = json.loads(g.rules.membership._plotly_json_str)
    drawn = json.loads(membership_figure(start_config.fuzzy).to_json())
    assert (shown["data"], shown["layout"]) == (drawn["data"], drawn["layout"])
    _shows_the_file(s, g, editor)


def test_reset_rules_after_term_edits_runs_the_default_table(connect) -> None:
    """After the same edits *Reset rules to default* runs the design's table and terms, the
    other edits kept (fuzzy adaptation on); the term editor is hidden and the file opened again
    is shown as the file has it."""
    from rehab_dashboard.core.config import Config

    s, g, editor = _opened(connect)
    _edited(s, editor)
    g.rules.reset.value = True
    _settle(s)
    cfg = s.state.config
    assert cfg.fuzzy.system == "" and cfg.fuzzy.enabled
    assert tuple(cfg.fuzzy.rules) == tuple(Config().fuzzy.rules)
    assert not editor.folder.visible and g.rules.system is None
    assert "Membership functions: five Gaussian terms" in str(g.rules._end.content)
    _shows_the_file(s, g, editor)


def test_reset_to_preset_of_a_dashboard_started_with_a_fis_goes_back_to_that_file(
    warmed, wait_until
) -> None:
    """A dashboard started from a config file that holds a .fis (``serve --config plan.toml``,
    its own preset beside the named ones) shows that system at once; after its terms were
    edited, *Reset to preset* goes back to the start config: the file's system as the file has
    it, its 3×5 table, and the term editor still on the term being edited (the output's High),
    now with the file's values."""
    from conftest import WireClient

    from rehab_dashboard.dashboard.app import Dashboard
    from rehab_dashboard.library.fis import fis_system, fis_values

    values = {**fis_values(WATER_TANK.read_text()), "fuzzy.enabled": True}
    start = warmed.with_overrides(values, scenario="plan.toml")
    fis = fis_system(WATER_TANK.read_text())
    d = Dashboard(start, port=0, extensions=(), plotly_after_s=0.0)
    client = WireClient(d.ws_url)
    try:
        new = wait_until(lambda: set(d.sessions), timeout=20.0)
        s = d.sessions[min(new)]
        _settle(s)
        wait_until(lambda: s.gui.shown is not None and s.gui.plots_added)
        g, editor = s.gui, s.gui.rules.terms
        assert _running(s) == fis and editor.folder.visible and len(g.rules.system_rules.rows) == 3
        assert g.preset.value == "plan.toml"
        _edited(s, editor)
        assert _running(s) != fis
        g.reset_preset.value = True
        _settle(s)
        assert s.state.config == start and g.shown.config == start and _running(s) == fis
        assert editor.folder.visible and editor.selected == (2, 2)
        assert editor.shape.value == "trimf" and editor.name.value == "High"
        assert [p.value for p in editor.params[:3]] == ["12.5", "15", "17.5"]
        assert [f.value for f in editor.range] == ["5", "20"]
        assert len(g.rules.system_rules.rows) == 3 and not any(r.visible for r in g.rules.rows)
    finally:
        client.close()
        d.stop()
