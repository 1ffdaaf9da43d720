"""A loaded general system's membership functions on the Fuzzy rules tab: one figure per
variable, the term being edited drawn wide, and an edit of one variable's terms sends only that
variable's figure (with the surface), so the page redraws no more than changed."""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import numpy as np
from conftest import WireClient, membership_shown
from test_dashboard_fis_system import WATER_TANK, _running, _settle


class _FigureClient(WireClient):
    """A wire client that counts, by uuid, the plotly figures the server sends it."""

    def __init__(self, url: str) -> None:
        self.sent: dict[str, int] = {}
        self._count_lock = threading.Lock()
        super().__init__(url)

    def received(self, data: bytes | str) -> None:
        for m in self.messages(data):
            if m.get("type") == "GuiUpdateMessage" and "_plotly_json_str" in m["updates"]:
                with self._count_lock:
                    self.sent[m["uuid"]] = self.sent.get(m["uuid"], 0) + 1

    def count(self, handle: Any) -> int:
        with self._count_lock:
            return self.sent.get(handle._impl.uuid, 0)

    def quiet(self, seconds: float = 0.4) -> None:
        """Wait until no figure has arrived for ``seconds`` (what was sent is in)."""
        last, since = None, time.monotonic()
        while time.monotonic() - since < seconds:
            with self._count_lock:
                now = dict(self.sent)
            if now != last:
                last, since = now, time.monotonic()
            time.sleep(0.05)


def _widths(handle: Any) -> dict[str, float]:
    """Each curve's line width in a figure as the page receives it."""
    figure = json.loads(handle._plotly_json_str)
    return {t["name"].split(": ", 1)[1]: t["line"]["width"] for t in figure["data"]}


def _opened(connect, kind: type[WireClient] = WireClient):
    client, s = connect(kind)
    g = s.gui
    g.files.open_fis(WATER_TANK.name, WATER_TANK.read_bytes())
    _settle(s)
    return client, s, g


def test_each_variable_has_its_figure_and_the_edited_term_is_drawn_wide(connect) -> None:
    """The 3×5 water tank: three figures (its inputs and output, each on its own range, the 5×5
    figure hidden); choosing a term draws it wide in its variable's figure and no other."""
    _, s, g = _opened(connect)
    fis = _running(s)
    rules, editor = g.rules, g.rules.terms
    assert not rules.membership.visible and all(h.visible for h in rules.variables)
    variables = [*fis.inputs, fis.output]
    for handle, var in zip(rules.variables, variables, strict=True):
        figure = json.loads(handle._plotly_json_str)
        assert [t["name"] for t in figure["data"]] == [f"{var.name}: {t.name}" for t in var.terms]
        assert figure["layout"]["xaxis"]["title"]["text"] == var.name
        lo, hi = figure["layout"]["xaxis"]["range"]
        assert lo < var.range[0] < var.range[1] < hi
    assert editor.selected == (0, 0)
    first = fis.inputs[0].terms
    assert _widths(rules.variables[0]) == {
        t.name: 3.5 if i == 0 else 1.2 for i, t in enumerate(first)
    }
    assert set(_widths(rules.variables[2]).values()) == {1.5}

    editor.variable.value = editor.variable.options[2]
    editor.term.value = editor.term.options[2]
    assert editor.selected == (2, 2)
    out = _widths(rules.variables[2])
    assert out["High"] == 3.5 and [w for n, w in out.items() if n != "High"] == [1.2, 1.2]
    assert set(_widths(rules.variables[0]).values()) == {1.5}  # no longer picked
    names = json.loads(rules.variables[2]._plotly_json_str)["layout"]["annotations"]
    assert [a["text"] for a in names] == ["Low", "Medium", "<b>High</b>"]


def test_an_output_term_edit_sends_only_the_output_figure_and_the_surface(connect) -> None:
    """Typing the output term High's peak: the page gets the output's figure and the surface
    again, not the inputs' figures (their curves did not change)."""
    client, s, g = _opened(connect, _FigureClient)
    assert isinstance(client, _FigureClient)
    rules, editor = g.rules, g.rules.terms
    editor.variable.value = editor.variable.options[2]
    editor.term.value = editor.term.options[2]
    _settle(s)
    client.quiet()
    handles = [*rules.variables, rules.surface, rules.membership]
    before = [client.count(h) for h in handles]
    curve = membership_shown(g)
    editor.params[1].value = "16"
    _settle(s)
    assert _running(s).output.terms[2].params[1] == 16.0
    client.quiet()
    after = [client.count(h) for h in handles]
    sent = [b - a for a, b in zip(before, after, strict=True)]
    assert sent[0] == sent[1] == 0 and sent[4] == 0  # the inputs and the hidden 5×5 figure
    assert sent[2] >= 1 and sent[3] >= 1  # the output's curves and the surface
    assert membership_shown(g) != curve


def test_a_sugeno_system_shows_its_inputs_and_names_its_outputs(connect) -> None:
    """A Sugeno output's terms have no curve over its range: two figures, and the line above
    them names the output's terms."""
    path = WATER_TANK.parent / "cruise_control_sugeno_zero_order_3x3.fis"
    _, s = connect()
    g = s.gui
    g.files.open_fis(path.name, path.read_bytes())
    _settle(s)
    fis = _running(s)
    assert fis.type == "sugeno"
    shown = [h.visible for h in g.rules.variables]
    assert shown == [True, True, False] and not g.rules.membership.visible
    assert all(f"{t.name} {t.kind}" in str(g.rules._end.content) for t in fis.output.terms)


def _path(handle: Any) -> list[list[float]]:
    """The session path drawn on a surface figure as the page receives it: x_F, x_T."""
    import base64

    import numpy as np

    data = json.loads(handle._plotly_json_str)["data"]
    assert len(data) >= 2, "no path on the surface"

    def values(a: Any) -> list[float]:
        if isinstance(a, dict):
            return np.frombuffer(base64.b64decode(a["bdata"]), dtype=a["dtype"]).tolist()
        return list(a)

    return [values(data[1]["x"]), values(data[1]["y"])]


def _adapting(connect, kind: type[WireClient], wait_s: float):
    client, s = connect(kind)
    g = s.gui
    g.bindings.by_key["fuzzy.enabled"].value = True  # the session adapts: a path on the surface
    _settle(s)
    g.surface_due._wait_s = wait_s
    assert isinstance(client, _FigureClient)
    client.quiet()
    return client, s, g


def test_with_adaptation_a_rule_edit_draws_the_surface_once_with_the_new_path(connect) -> None:
    """Fuzzy adaptation on: a rule edit's surface waits for the session's new path and is sent
    once, with that path (the page redraws the heatmap once, not twice)."""
    from rehab_dashboard.library.replay import judged_run

    client, s, g = _adapting(connect, _FigureClient, wait_s=10.0)
    path = _path(g.rules.surface)
    before = client.count(g.rules.surface)
    g.rules.set_cell("ZE", "ZE", "PB")
    _settle(s)
    client.quiet()
    assert client.count(g.rules.surface) - before == 1
    run = judged_run(g.shown)
    assert run is not None
    ms = run.metrics[1:]
    new = _path(g.rules.surface)
    assert new != path
    assert new[0] == [float(np.float32(np.clip(m.x_f, -1, 1))) for m in ms]
    assert new[1] == [float(np.float32(np.clip(m.x_t, -1, 1))) for m in ms]


def test_with_adaptation_a_slow_result_still_gets_the_surface_drawn_at_once(connect) -> None:
    """When the result takes longer than the wait, the new surface is drawn with the path on
    screen, and the result's path follows."""
    from rehab_dashboard.library.replay import judged_run

    client, s, g = _adapting(connect, _FigureClient, wait_s=0.0)
    before = client.count(g.rules.surface)
    g.rules.set_cell("ZE", "ZE", "PB")
    _settle(s)
    client.quiet()
    assert client.count(g.rules.surface) - before >= 1
    run = judged_run(g.shown)
    assert run is not None
    new = _path(g.rules.surface)
    assert new[0] == [float(np.float32(np.clip(m.x_f, -1, 1))) for m in run.metrics[1:]]
