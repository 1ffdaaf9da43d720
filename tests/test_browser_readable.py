"""Readable at a glance, checked in Debian's headless Chromium at 1280×800 and 1600×1000.

For every panel on screen (the sidebar with its Fuzzy rules, Sessions and Cohort tabs, the plots
panel with its Plots, Comparison and Population tabs) the test reads the bounding box of every
piece of text from the page (HTML text nodes through ``Range.getClientRects``, plotly's SVG
``text`` elements, and the tick labels uPlot draws on its canvas, from the chart's own axis state)
clipped by the scrolling containers, and fails if any two overlap, if a tick label is cut by the
edge of its chart, or if a text of a figure (plotly, uPlot) or of the dashboard's own HTML is
smaller than 11 px (viser's slider marks are its own). It also checks that each plotly figure
shows its toolbar with a PNG button and that the uPlot charts zoom on a drag. Screenshots go to
``/tmp/shots-plots10/`` (``REHAB_SHOTS`` overrides).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import PLOTS_READY
from test_cohort_gui import make_cohort

from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.tabs.cohort import CohortTab, add_cohort_tab
from rehab_dashboard.dashboard.tabs.sessions import SessionsTab, add_sessions_tab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.store import ENV_STORE

pytestmark = pytest.mark.browser

SHOTS = Path(os.environ.get("REHAB_SHOTS", "/tmp/shots-plots10"))
SIZES = ((1280, 800), (1600, 1000))
MIN_FONT_PX = 11.0
TEXT_BOXES = """(root) => {
  const visible = (el) => {
    for (let e = el; e && e !== document.documentElement; e = e.parentElement) {
      const s = getComputedStyle(e);
      if (s.display === 'none' || s.visibility === 'hidden' || Number(s.opacity) === 0)
        return false;
    }
    return true;
  };
  const clip = (el, r) => {
    let x0 = Math.max(r.left, 0), y0 = Math.max(r.top, 0);
    let x1 = Math.min(r.right, innerWidth), y1 = Math.min(r.bottom, innerHeight);
    for (let e = el.parentElement; e; e = e.parentElement) {
      const s = getComputedStyle(e);
      if (s.overflow === 'visible' && s.overflowX === 'visible' && s.overflowY === 'visible')
        continue;
      const c = e.getBoundingClientRect();
      x0 = Math.max(x0, c.left); y0 = Math.max(y0, c.top);
      x1 = Math.min(x1, c.right); y1 = Math.min(y1, c.bottom);
    }
    return (x1 - x0 > 0.5 && y1 - y0 > 0.5) ? [x0, y0, x1, y1] : null;
  };
  const out = [];
  for (const t of root.querySelectorAll('svg text')) {
    const text = t.textContent.trim();
    if (!text || !visible(t)) continue;
    const box = clip(t, t.getBoundingClientRect());
    if (box) out.push({text, box, px: parseFloat(getComputedStyle(t).fontSize), plot: true});
  }
  // a figure's toolbar (shown on hover or always): its buttons must not cover a title
  for (const g of root.querySelectorAll('.modebar-group')) {
    if (getComputedStyle(g).display === 'none') continue;
    const box = clip(g, g.getBoundingClientRect());
    if (box) out.push({text: 'toolbar', box, px: 99, plot: false});
  }
  const walker = document.createTreeWalker(root, NodeFilter.SHOW_TEXT);
  while (walker.nextNode()) {
    const n = walker.currentNode, el = n.parentElement;
    const text = n.textContent.trim();
    if (!text || !el || el.closest('svg') || el.closest('style, script')) continue;
    if (!visible(el)) continue;
    const range = document.createRange(); range.selectNodeContents(n);
    for (const r of range.getClientRects()) {
      const box = clip(el, r);
      if (box) out.push({text, box, px: parseFloat(getComputedStyle(el).fontSize),
        plot: !!el.closest('.js-plotly-plot, .uplot, [id^=rehab-]')});
    }
  }
  return out;
}"""

PANELS = """() => {
  // The sidebar and the Plots panel: the outermost containers of each one's widgets.
  const up = (el, pred) => { for (let e = el; e; e = e.parentElement) if (pred(e)) return e;
    return null; };
  const wide = (e) => e.getBoundingClientRect().width > 200;
  const plotsTab = [...document.querySelectorAll('[role=tab]')]
    .find(t => t.textContent.trim() === 'Plots');
  const ruleTab = [...document.querySelectorAll('[role=tab]')]
    .find(t => t.textContent.trim() === 'Patient' || t.textContent.trim() === 'Fuzzy rules');
  const status = document.getElementById('rehab-status');
  const contains = (a) => (e) => e.contains(a) && wide(e) &&
    e.getBoundingClientRect().height > innerHeight * 0.6;
  const plots = plotsTab && up(plotsTab, contains(plotsTab));
  const side = status && up(status, (e) => contains(status)(e) && !e.contains(plotsTab));
  return [side, plots];
}"""


CANVAS_TICKS = """(root) => {
  // The tick labels uPlot draws on its canvas: from each chart's axis state (its splits, the
  // labels it drew, the positions of its scale), as boxes in the page, and whether the canvas
  // edge cuts them.
  const charts = Object.values((window.__viserTestpoints || {}).uplots || {}).map(t => t.chart);
  const ctx = document.createElement('canvas').getContext('2d');
  const out = [];
  for (const u of charts) {
    if (!u.root || !root.contains(u.root) || !u.root.isConnected) continue;
    const over = u.over.getBoundingClientRect(), can = u.root.querySelector('canvas');
    const cr = can.getBoundingClientRect();
    if (cr.width < 2 || cr.height < 2) continue;
    u.axes.forEach((a, i) => {
      if (!a._values || !a._splits || a.show === false) return;
      const px = parseFloat(String(Array.isArray(a.font) ? a.font[0] : a.font).match(/\\d+/));
      ctx.font = Array.isArray(a.font) ? a.font[0] : a.font;
      a._splits.forEach((v, j) => {
        const text = a._values[j];
        if (text == null || text === '') return;
        const w = ctx.measureText(String(text)).width, h = px;
        const at = u.valToPos(v, a.scale);
        let box;
        if (a.side === 3) {  // left: right-aligned at the ticks, centred on the split
          const right = over.left - (a.ticks && a.ticks.show !== false ? a.ticks.size : 0) - a.gap;
          box = [right - w, over.top + at - h / 2, right, over.top + at + h / 2];
        } else if (a.side === 2) {  // bottom: centred under the split
          const top = over.bottom + (a.ticks && a.ticks.show !== false ? a.ticks.size : 0) + a.gap;
          box = [over.left + at - w / 2, top, over.left + at + w / 2, top + h];
        } else return;
        const cut = box[0] < cr.left - 1 || box[1] < cr.top - 1 || box[2] > cr.right + 1 ||
          box[3] > cr.bottom + 1;
        // what the scrolling containers around the chart let show of it
        let [x0, y0, x1, y1] = [Math.max(box[0], 0), Math.max(box[1], 0),
                                Math.min(box[2], innerWidth), Math.min(box[3], innerHeight)];
        for (let e = can.parentElement; e; e = e.parentElement) {
          const s = getComputedStyle(e);
          if (s.overflow === 'visible' && s.overflowX === 'visible' && s.overflowY === 'visible')
            continue;
          const c = e.getBoundingClientRect();
          x0 = Math.max(x0, c.left); y0 = Math.max(y0, c.top);
          x1 = Math.min(x1, c.right); y1 = Math.min(y1, c.bottom);
        }
        const seen = (x1 - x0 > 0.5 && y1 - y0 > 0.5) ? [x0, y0, x1, y1] : null;
        out.push({text: String(text), box, seen, px, plot: true, cut,
                  chart: (u.root.querySelector('.u-title') || {}).textContent || ''});
      });
    });
  }
  return out;
}"""


FIRST_CHART_X_MAX = """() => Object.values(window.__viserTestpoints.uplots)
  .find(t => t.chart.root === document.querySelector('.uplot')).chart.scales.x.max"""
"""The x range's end of the first chart on the page (the one dragged), by its element: a chart
rebuilt for new options is registered again, at the end of the page's list."""


def overlaps(boxes: list[dict[str, Any]], tol: float = 1.0) -> list[tuple[str, str]]:
    """Pairs of texts whose boxes overlap by more than ``tol`` px in both directions."""
    found = []
    for i, a in enumerate(boxes):
        ax0, ay0, ax1, ay1 = a["box"]
        for b in boxes[i + 1 :]:
            bx0, by0, bx1, by1 = b["box"]
            if min(ax1, bx1) - max(ax0, bx0) > tol and min(ay1, by1) - max(ay0, by0) > tol:
                found.append((a["text"], b["text"]))
    return found


def _texts(page: Any) -> list[list[dict[str, Any]]]:
    handles = page.evaluate_handle(PANELS)
    out = []
    for i in range(2):
        root = handles.evaluate_handle(f"p => p[{i}]")
        assert root.evaluate("r => r !== null"), "a panel was not found"
        ticks = root.evaluate(CANVAS_TICKS)
        cut = sorted({(t["chart"], t["text"]) for t in ticks if t["cut"]})
        assert not cut, f"tick labels cut by their chart's edge: {cut[:6]}"
        seen = [{**t, "box": t["seen"]} for t in ticks if t["seen"] is not None]
        out.append(root.evaluate(TEXT_BOXES) + seen)
    return out


def _check(page: Any, where: str) -> int:
    """No two text boxes overlap in either panel (tick labels on uPlot's canvas included, none
    cut by the canvas edge), and none is under the minimum size; returns how many tick labels
    of uPlot charts were in view."""
    ticks = 0
    for name, boxes in zip(("sidebar", "plots"), _texts(page), strict=True):
        assert len(boxes) > (10 if name == "sidebar" else 4), (where, name)
        ticks += sum("cut" in b for b in boxes)
        bad = overlaps(boxes)
        assert not bad, f"{where}, {name}: overlapping text {bad[:6]}"
        small = sorted({(b["text"], b["px"]) for b in boxes if b["plot"] and b["px"] < MIN_FONT_PX})
        assert not small, f"{where}, {name}: text under {MIN_FONT_PX} px: {small[:8]}"
    return ticks


def _scroll_panels(page: Any, fraction: float) -> None:
    page.evaluate(
        """(f) => { for (const e of document.querySelectorAll('*')) {
          const s = getComputedStyle(e);
          const scrolls = s.overflowY === 'auto' || s.overflowY === 'scroll';
          if (scrolls && e.scrollHeight > e.clientHeight)
            e.scrollTop = f * (e.scrollHeight - e.clientHeight); } }""",
        fraction,
    )
    page.wait_for_timeout(400)


@pytest.fixture
def sessions_dashboard(warmed: Config, tmp_path: Path, monkeypatch) -> Iterator[Any]:
    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))
    settings = LibrarySettings(tmp_path / "lib.sqlite3")
    tabs: list[SessionsTab] = []
    cohorts: list[CohortTab] = []
    lock = threading.Lock()

    def add(client, state, group, notes) -> SessionsTab:  # type: ignore[no-untyped-def]
        made = add_sessions_tab(client, state, group, notes, settings=settings)
        with lock:
            tabs.append(made)
        return made  # the dashboard calls its add_wide() at once, add_plots() later

    def add_cohort(client, state, group, notes) -> CohortTab:  # type: ignore[no-untyped-def]
        made = add_cohort_tab(client, state, group, notes)
        with lock:
            cohorts.append(made)
        return made

    d = Dashboard(warmed, port=0, extensions=[add, add_cohort])
    try:
        yield d, tabs, cohorts
    finally:
        d.stop()


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_no_text_overlaps_in_any_panel(
    browser, sessions_dashboard, size, wait_until, tmp_path: Path
) -> None:
    dashboard, tabs, cohorts = sessions_dashboard
    cohort_dir = tmp_path / "ward"
    width, height = size
    SHOTS.mkdir(parents=True, exist_ok=True)
    context = browser.new_context(viewport={"width": width, "height": height})
    try:
        page = context.new_page()
        page.goto(dashboard.url)
        page.get_by_role("button", name="Play", exact=True).wait_for(timeout=60000)
        page.wait_for_function(PLOTS_READY, timeout=60000)
        alert = page.get_by_role("alert")
        if alert.count():
            alert.get_by_role("button").first.click()
        tab = wait_until(lambda: tabs[-1] if tabs else None, timeout=30.0)
        session = wait_until(lambda: next(iter(dashboard.sessions.values()), None))
        assert session.state.wait_idle(30.0)
        page.wait_for_timeout(800)
        tag = f"{width}x{height}"

        # The Plots panel, top and bottom; the toolbar and the uPlot zoom.
        assert _check(page, f"{tag} top") > 0  # the trace charts' ticks are read
        page.screenshot(path=str(SHOTS / f"plots-top-{tag}.png"))
        _scroll_panels(page, 0.55)
        _check(page, f"{tag} middle")
        page.screenshot(path=str(SHOTS / f"plots-middle-{tag}.png"))
        _scroll_panels(page, 1.0)
        _check(page, f"{tag} bottom")
        page.screenshot(path=str(SHOTS / f"plots-bottom-{tag}.png"))
        # every log axis of the convergence panel: labels only at its few decades, none cut
        logs = page.evaluate(
            """() => Object.values(window.__viserTestpoints.uplots).map(t => t.chart)
              .filter(u => u.scales.y && u.scales.y.distr === 3)
              .map(u => [u.axes[1]._splits, u.axes[1]._values])"""
        )
        assert len(logs) == 3, logs
        for splits, values in logs:
            assert 2 <= len(splits) <= 4 and all(values), (splits, values)
        _scroll_panels(page, 0.0)
        chart = page.locator(".uplot").first
        box = chart.locator(".u-over").bounding_box()
        assert box is not None
        before = page.evaluate(FIRST_CHART_X_MAX)
        page.mouse.move(box["x"] + box["width"] * 0.3, box["y"] + box["height"] / 2)
        page.mouse.down()
        page.mouse.move(box["x"] + box["width"] * 0.5, box["y"] + box["height"] / 2, steps=5)
        page.mouse.up()
        after = page.evaluate(FIRST_CHART_X_MAX)
        assert after < before, "a drag did not zoom the uPlot chart"

        # The Fuzzy rules tab: table, surface, membership functions.
        page.get_by_role("tab", name="Fuzzy rules", exact=True).click()
        page.wait_for_function(
            "() => [...document.querySelectorAll('.js-plotly-plot')]"
            ".some(e => e.data && e.data.length && e.data[0].type === 'heatmap')",
            timeout=30000,
        )
        page.wait_for_timeout(600)
        png = page.locator(".modebar-btn[data-title='Download plot as a PNG']")
        assert png.count() >= 2  # the control surface and the membership functions
        _check(page, f"{tag} rules")
        page.screenshot(path=str(SHOTS / f"rules-{tag}.png"))
        _scroll_panels(page, 1.0)
        _check(page, f"{tag} rules bottom")
        page.screenshot(path=str(SHOTS / f"rules-bottom-{tag}.png"))
        _scroll_panels(page, 0.0)

        # The Sessions tab with a comparison drawn, in the plots panel's Comparison tab.
        saved = tab.save_current()
        session.state.edit({"controller.kp": 14.0})
        assert session.state.wait_idle(30.0)
        tab.comparing.compare(saved.id, 3)
        page.get_by_role("tab", name="Sessions", exact=True).click()
        page.get_by_role("tab", name="Comparison", exact=True).click()
        page.wait_for_function(
            "() => document.getElementById('rehab-metric-diff') !== null", timeout=30000
        )
        page.wait_for_function(
            "() => [...document.querySelectorAll('.js-plotly-plot')]"
            ".filter(e => e.data && e.data.length > 4).length >= 2",
            timeout=30000,
        )
        page.wait_for_timeout(800)
        for at in (0.0, 0.5, 1.0):
            _scroll_panels(page, at)
            _check(page, f"{tag} comparison at {at:.0%}")
            page.screenshot(path=str(SHOTS / f"sessions-{at:.0%}-{tag}.png"))

        # The Cohort tab with a cohort open, its population in the plots panel.
        cohort = wait_until(lambda: cohorts[-1] if cohorts else None, timeout=30.0)
        cohort.open(make_cohort(cohort_dir))
        page.get_by_role("tab", name="Cohort", exact=True).click()
        page.get_by_role("tab", name="Population", exact=True).click()
        page.wait_for_function(
            "() => document.getElementById('rehab-cohort-patients') !== null && "
            "[...document.querySelectorAll('.js-plotly-plot')].filter(e => e.data && "
            "e.data.length >= 4).length >= 2",
            timeout=30000,
        )
        page.wait_for_timeout(800)
        for at in (0.0, 0.5, 1.0):
            _scroll_panels(page, at)
            _check(page, f"{tag} cohort at {at:.0%}")
            page.screenshot(path=str(SHOTS / f"cohort-{at:.0%}-{tag}.png"))
        table = page.locator("#rehab-cohort-patients").bounding_box()
        panel = page.get_by_role("tab", name="Population", exact=True).bounding_box()
        assert table is not None and panel is not None
        assert table["width"] > 400  # wider than the sidebar could give it
    finally:
        context.close()


def test_trace_csv_of_the_iteration_on_screen(open_page) -> None:
    page, session = open_page()
    box = page.locator("label", has_text="Iteration").first.locator(
        "xpath=following::input[not(@type='hidden')][1]"
    )
    box.fill("3")
    box.press("Enter")
    page.wait_for_function(
        "() => (document.getElementById('rehab-trace-heading') || {}).textContent"
        " === 'iteration k = 3'",
        timeout=20000,
    )
    with page.expect_download(timeout=20000) as info:
        page.get_by_role("button", name="Download traces (CSV)", exact=True).click()
    text = Path(info.value.path()).read_text(encoding="utf-8")
    lines = text.splitlines()
    assert lines[0].startswith("controller,k [1],t [s],")
    trace = session.gui.shown.ilic.iterations[2].trace
    assert len(lines) == 1 + 2 * len(trace.t)
    assert lines[1].startswith("ILIC,3,") and lines[-1].startswith("traditional,3,")
    assert info.value.suggested_filename.endswith("-k3.csv")
