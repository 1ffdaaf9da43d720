"""A term of a loaded .fis edited in the page: its curve in the membership figure follows."""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import pytest
from conftest import wait_until

pytestmark = pytest.mark.browser

WATER_TANK = Path(__file__).parent / "data" / "fis" / "water_tank_mamdani_prod_probor_sum_3x5.fis"

CURVE = """(name) => {
  const p = [...document.querySelectorAll('.js-plotly-plot')]
    .find(e => e.data && e.data.some(t => t.name === name));
  if (!p) return null;
  const t = (p._fullData || []).find(t => t.name === name);
  if (!t || !t.x || !t.x.length) return null;
  return JSON.stringify([Array.from(t.x), Array.from(t.y)]);
}"""
"""The x and y of the membership figure's trace ``name`` as the page drew them (plotly's full
data: the figure sends them as binary arrays, decoded there)."""


def _field(page, label: str):
    return (
        page.locator("label")
        .filter(has_text=re.compile(f"^{re.escape(label)}$"))
        .first.locator("xpath=following::input[not(@type='hidden')][1]")
    )


def _shows(box, value: str) -> str:
    """Wait until the field ``box`` reads ``value`` (a choice in a dropdown redraws the fields
    a moment later, so the old variable's value can still be there) and return what it reads."""
    wait_until(lambda: box.input_value() == value, timeout=10.0)
    return box.input_value()


def _choose(page, label: str, option: str) -> None:
    page.get_by_role("combobox", name=label, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()


def _opened(open_page, sig: str, name: str):
    """A page with the water tank .fis opened by *Open .fis* on the Fuzzy rules tab, once
    ``sig(name)`` reads the figure of the trace ``name`` in it and the session is idle."""
    page, session = open_page()
    page.get_by_role("tab", name="Fuzzy rules", exact=True).click()
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Open .fis", exact=True).click()
    chooser.value.set_files(str(WATER_TANK))
    page.wait_for_function(f"() => ({sig})({json.dumps(name)}) !== null", timeout=30000)
    assert session.state.wait_idle(30.0)
    return page, session


def test_a_term_parameter_typed_in_the_page_moves_its_curve(open_page) -> None:
    """Open the water tank .fis with *Open .fis*, choose the output's term High, type a new
    peak: the config runs it and the page's curve of that term changes to the new triangle."""
    name = "Water level current: High"
    page, session = _opened(open_page, CURVE, name)
    before = page.evaluate(CURVE, name)

    _choose(page, "Variable", "Output: Water level current")
    _choose(page, "Term", "3. High")
    box = _field(page, "b: peak")
    box.wait_for(timeout=10000)
    assert _shows(box, "15") == "15"
    box.fill("16.5")
    page.wait_for_function(
        f"(before) => {{ const now = ({CURVE})({json.dumps(name)});"
        " return now !== null && now !== before; }",
        arg=before,
        timeout=30000,
    )
    assert session.state.wait_idle(30.0)
    x, y = json.loads(page.evaluate(CURVE, name))
    peak = x[max(range(len(y)), key=y.__getitem__)]
    assert peak == pytest.approx(16.5, abs=0.08)  # the 201-point grid's step is 0.075
    from rehab_dashboard.core.config.fuzzy_system import parse_system

    assert parse_system(session.state.config.fuzzy.system).output.terms[2].params[1] == 16.5

    # typed key by key, as a person does: each keystroke that reads runs at once, and a result
    # arriving while typing goes on never rewrites the field under the cursor
    box.fill("")
    box.press_sequentially("13.75", delay=60)
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and (
        session.gui.bindings.pending or str(session.gui.rules.terms.params[1].value) != "13.75"
    ):
        time.sleep(0.05)
    assert session.state.wait_idle(30.0)
    assert parse_system(session.state.config.fuzzy.system).output.terms[2].params[1] == 13.75
    assert box.input_value() == "13.75"


AXIS = """(name) => {
  const p = [...document.querySelectorAll('.js-plotly-plot')]
    .find(e => e.data && e.data.some(t => t.name === name));
  return p && p._fullLayout && p._fullLayout.xaxis ? JSON.stringify(p._fullLayout.xaxis.range)
    : null;
}"""
"""The x axis's range of the membership figure holding the trace ``name`` (a variable's figure)
as the page drew it."""


def test_a_range_typed_in_the_page_runs_and_the_axis_follows(open_page) -> None:
    """Input 2's *Range hi* typed in the page: the system runs with the new range, the page's
    axis of input 2 spans it, and a range refused puts the field back."""
    name = "Water level prev: Too Low"
    page, session = _opened(open_page, AXIS, name)
    assert json.loads(page.evaluate(AXIS, name)) == pytest.approx([5 - 0.45, 20 + 0.45])

    _choose(page, "Variable", "Input 2: Water level prev")
    box = _field(page, "Range hi")
    box.wait_for(timeout=10000)
    assert _shows(box, "20") == "20"
    box.fill("30")
    page.wait_for_function(
        f"() => {{ const r = ({AXIS})({json.dumps(name)}); return r !== null && "
        "JSON.parse(r)[1] > 30; }",
        timeout=30000,
    )
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and session.gui.bindings.pending:  # read for good
        time.sleep(0.05)
    assert session.state.wait_idle(30.0)
    from rehab_dashboard.core.config.fuzzy_system import parse_system

    assert parse_system(session.state.config.fuzzy.system).inputs[1].range == (5.0, 30.0)
    assert json.loads(page.evaluate(AXIS, name)) == pytest.approx([5 - 0.75, 30 + 0.75])

    box.fill("2")  # below lo: refused once typing pauses, the field shows 30 again
    page.wait_for_function("(el) => el.value === '30'", arg=box.element_handle(), timeout=30000)
    assert parse_system(session.state.config.fuzzy.system).inputs[1].range == (5.0, 30.0)
    page.get_by_text("Water level prev range hi: 2 is out of range", exact=False).first.wait_for(
        timeout=10000
    )
