"""The dashboard in Debian's headless Chromium, driven like a person would through Playwright."""

from __future__ import annotations

import io
import json
import re
import time

import imageio.v3 as iio
import numpy as np
import pytest
from playwright.sync_api import expect

from rehab_dashboard.core.recovery import LABELS

pytestmark = pytest.mark.browser

TRACE_DATA = """() => {
  const ups = Object.values((window.__viserTestpoints || {}).uplots || {})
    .filter(u => u.chart.root.textContent.includes('· joint'));
  const head = document.getElementById('rehab-trace-heading');
  if (!head || ups.length < 4) return null;
  return JSON.stringify([head.textContent, ups.map(u => Array.from(u.chart.data.slice(1),
    a => Array.from(a)))]);
}"""

CONVERGENCE_CURSOR = """() => {
  const ups = Object.values((window.__viserTestpoints || {}).uplots || {})
    .filter(u => !u.chart.root.textContent.includes('· joint'));
  return JSON.stringify(ups.map(u => { const d = u.chart.data, now = d[d.length - 1];
    return [Array.from(d[0]).filter((x, i) => Number.isFinite(now[i])),
            d.slice(1, -1).some(s => s.some(v => Number.isFinite(v)))]; }));
}"""
"""Per convergence chart: the k of the cursor's two samples, and whether it has data."""

SURFACE_DATA = """() => {
  const p = [...document.querySelectorAll('.js-plotly-plot')]
    .find(e => e.data && e.data.length && e.data[0].type === 'heatmap');
  return p ? JSON.stringify(p.data[0].z) : null;
}"""


def _changed(page, script: str, before: str, timeout_ms: int = 20000) -> str:
    page.wait_for_function(
        f"(before) => {{ const now = ({script})(); return now !== null && now !== before; }}",
        arg=before,
        timeout=timeout_ms,
    )
    return page.evaluate(script)


def _canvas(page) -> np.ndarray:
    png = page.locator("canvas").first.screenshot()
    return iio.imread(io.BytesIO(png))[..., :3].astype(int)


def _non_blank(img: np.ndarray) -> float:
    """Fraction of pixels that differ clearly from the background (the corner's colour)."""
    background = img[2, 2]
    return float((np.abs(img - background).sum(axis=-1) > 60).mean())


def _number_box(page, label: str):
    """The number box of a slider (or a number input) labelled ``label``."""
    return page.locator("label", has_text=label).first.locator(
        "xpath=following::input[not(@type='hidden')][1]"
    )


def _row_button(page, label: str, j: int):
    """Button ``j`` of the button group labelled exactly ``label``."""
    return (
        page.locator("label")
        .filter(has_text=re.compile(f"^{re.escape(label)}$"))
        .first.locator(f"xpath=following::button[{j + 1}]")
    )


def test_page_shows_controls_plots_and_a_3d_arm(open_page) -> None:
    page, _ = open_page()
    status = page.locator("#rehab-status")
    assert "done in" in status.inner_text()
    trace = json.loads(page.evaluate(TRACE_DATA))
    assert trace[0].startswith("iteration k = 1") and len(trace[1]) == 4  # four uPlot charts
    assert [len(series) for series in trace[1]] == [5, 3, 3, 4]  # F, τ, q_d − q, q̇ (+ cursor)
    convergence = json.loads(page.evaluate(CONVERGENCE_CURSOR))
    assert len(convergence) == 10 and all(c == [[1, 1], True] for c in convergence)
    img = _canvas(page)
    assert _non_blank(img) > 0.02, "the 3D view looks blank"
    page.screenshot(path="/tmp/rehab-dashboard-page.png")


def test_rule_cell_edit_in_the_browser(open_page) -> None:
    page, session = open_page()
    page.get_by_role("tab", name="Fuzzy rules").click()
    page.wait_for_function(
        "() => [...document.querySelectorAll('.js-plotly-plot')]"
        ".some(e => e.data && e.data.length && e.data[0].type === 'heatmap')",
        timeout=20000,
    )
    before = page.evaluate(SURFACE_DATA)
    _row_button(page, "ΔTTR ZE", 2).click()  # the cell ΔTTR ZE · ΔF̄ ZE ...
    expect(page.locator("#rehab-rules td").nth(12)).to_have_css("outline-style", "solid")
    _row_button(page, "Set", LABELS.index("PB")).click()  # ... set to PB: two clicks
    _changed(page, SURFACE_DATA, before)
    assert session.state.wait_idle(20.0)
    assert session.state.config.fuzzy.rules[12] == "PB"
    page.screenshot(path="/tmp/rehab-dashboard-rules.png")


def test_gain_edit_updates_the_plots(open_page) -> None:
    page, session = open_page()
    before = page.evaluate(TRACE_DATA)
    page.get_by_role("tab", name="Controller").click()
    box = _number_box(page, "K_P [1/s²]")
    box.fill("25")
    box.press("Enter")
    _changed(page, TRACE_DATA, before)
    assert session.state.config.controller.kp == pytest.approx(25.0)
    assert session.gui.shown is not None and session.gui.shown.config.controller.kp == 25.0


def test_iteration_step_and_play_move_the_plots_and_the_arm(open_page) -> None:
    page, session = open_page()
    before = page.evaluate(TRACE_DATA)
    thumb = page.locator("label", has_text="Iteration").first.locator(
        "xpath=following::*[@role='slider'][1]"
    )
    thumb.focus()
    thumb.press("ArrowRight")
    after = _changed(page, TRACE_DATA, before)
    assert json.loads(after)[0].startswith("iteration k = 2")
    assert session.gui.player.k == 2
    page.wait_for_function(  # the convergence charts' cursor follows, their data stay
        "() => (" + CONVERGENCE_CURSOR + ")() === JSON.stringify(Array(10).fill([[2, 2], true]))",
        timeout=20000,
    )
    still = _canvas(page)
    page.get_by_role("button", name="Play", exact=True).click()
    deadline = time.monotonic() + 15.0
    moved = 0.0
    while time.monotonic() < deadline and moved < 0.002:
        time.sleep(0.5)
        moved = float((np.abs(_canvas(page) - still).sum(axis=-1) > 40).mean())
    page.get_by_role("button", name="Pause", exact=True).click()
    assert moved >= 0.002, "the 3D view did not change while playing"
    assert session.gui.player.t > 0
    page.screenshot(path="/tmp/rehab-dashboard-playing.png")


def test_refused_value_shows_a_notification(open_page) -> None:
    page, session = open_page()
    page.get_by_role("tab", name="Controller").click()
    box = _number_box(page, "K_d [s²]")
    box.fill("0")
    box.press("Enter")
    page.get_by_text("Value not accepted", exact=True).wait_for(timeout=20000)
    assert page.locator("#rehab-status").get_attribute("data-kind") == "error"
    assert session.state.config.controller.kd == pytest.approx(0.5)


def test_two_pages_keep_separate_state(open_page) -> None:
    page_a, a = open_page()
    page_b, b = open_page()
    assert a.client.client_id != b.client.client_id
    page_a.get_by_role("tab", name="Controller").click()
    box = _number_box(page_a, "K_P [1/s²]")
    box.fill("30")
    box.press("Enter")
    assert a.state.wait_idle(20.0)
    page_b.get_by_role("tab", name="Controller").click()
    time.sleep(0.5)
    assert a.state.config.controller.kp == pytest.approx(30.0)
    assert b.state.config.controller.kp == pytest.approx(10.0)
    assert _number_box(page_b, "K_P [1/s²]").input_value() == "10"
