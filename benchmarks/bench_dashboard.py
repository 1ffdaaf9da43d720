"""Edit-to-plot latency of the dashboard in a real headless Chromium (software GL).

Starts the dashboard server as served (default scenario, with the Sessions and Cohort tabs), opens
it in Debian's Chromium through Playwright at 1600×1000, then makes ``--edits`` edits (20 by
default) of each kind:

* a fuzzy rule cell (a click on a new label in the *Set* row) until the control surface in the
  page holds the new surface;
* the same rule cell with fuzzy adaptation on (the Controller tab's checkbox) until the page holds
  the new surface and the session's new path on it (the path needs the recomputed session);
* with the water tank .fis (a 3×5 Mamdani system, ``tests/data/fis``) opened through *Open .fis*:
  a rule cell of its N×M table (a click on a new term in *Then*) and a membership function's
  parameter (the output term High's peak typed in its field), the cell until the control surface
  in the page holds the new surface, the parameter until both the surface and that term's curve
  in the membership figure are new and drawn;
* the controller gain K_P (a new value typed in its text field) until the uPlot traces in the page
  hold the recomputed traces (a typed number that reads as an allowed value runs as it is typed;
  :data:`~rehab_dashboard.dashboard.panel.bindings.TYPING_PAUSE_S` later the field shows how it was
  read);
* the iteration (typed in its slider's box, then Enter) until the uPlot traces hold the new
  iteration's.

(An arrow key on a slider's thumb would also turn viser's camera: viser 1.1.1 moves the camera
with the arrow keys unless the focus is in a form field, so every arrow press also re-renders
the 3D view.)

Each latency is measured in the page: from the input event (a capture listener on the document
stamps ``performance.now()``) to the first animation frame at which the new data is in the chart
and drawn (uPlot's ``draw`` hook; plotly's ``plotly_afterplot`` event). It also measures the
websocket bytes the page received per update, page loads (navigation to usable controls and to
the fourteen uPlot charts of the Plots panel drawn with data; plotly's figures, in other tabs,
follow 2 s after the first result: ``PLOTLY_AFTER_S``), and what the 3D view does while nothing
moves: WebGL frames per second (counted as calls of ``clear``) and the main thread's long tasks,
idle and while the iteration steps. As a
baseline in the same page and run, it times plotly's ``Plotly.react`` of the former trace figure
(22 traces on 4×2 subplots) against uPlot's ``setData`` of one trace chart, both to a drawn chart.

Run with ``python benchmarks/bench_dashboard.py`` (``--json`` ends with one JSON line; ``--pause``
sets the seconds between edits, 1 by default). Targets: gain edit p95 ≤ 150 ms, rule edit (5×5,
with the path, or N×M) and membership function edit p95 ≤ 100 ms, iteration change p95 ≤ 50 ms,
page usable with drawn plots ≤ 4 s.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from playwright.sync_api import sync_playwright

from rehab_dashboard.core.recovery import LABELS
from rehab_dashboard.dashboard.app import Dashboard, warm_up
from rehab_dashboard.library.scenarios import scenario_config

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-extensions",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1600, "height": 1000}
TARGETS = {
    "gain_edit_ms": 150.0,
    "rule_edit_ms": 100.0,
    "rule_path_edit_ms": 100.0,
    "system_rule_edit_ms": 100.0,
    "term_edit_ms": 100.0,
    "iteration_ms": 50.0,
}
FIS = Path(__file__).parents[1] / "tests/data/fis/water_tank_mamdani_prod_probor_sum_3x5.fis"
TARGET_LOAD_S = 4.0

# Before any page script: count WebGL frames (clear calls) and long tasks.
INIT = """
(() => {
  window.__glClears = 0;
  for (const C of [window.WebGLRenderingContext, window.WebGL2RenderingContext]) {
    if (!C) continue;
    const clear = C.prototype.clear;
    C.prototype.clear = function (...a) { window.__glClears++; return clear.apply(this, a); };
  }
  window.__longTasks = [];
  try {
    new PerformanceObserver(l => { for (const e of l.getEntries())
      window.__longTasks.push([e.startTime, e.duration]); })
      .observe({type: 'longtask', buffered: true});
  } catch (e) {}
  window.__tEdit = null;
  for (const type of ['pointerdown', 'keydown', 'input']) {
    document.addEventListener(type, () => { window.__tEdit = performance.now(); }, true);
  }
})();
"""

# The uPlot charts: hook their draw, and read the first series of the torque chart.
UPLOTS = """() => Object.values((window.__viserTestpoints || {}).uplots || {})"""
HOOK_UPLOTS = (
    """() => { let n = 0; for (const u of ("""
    + UPLOTS
    + """)()) {
    const c = u.chart; if (c.__benchHooked) { n++; continue; }
    c.hooks.draw = c.hooks.draw || [];
    c.hooks.draw.push(() => { window.__tDrawUplot = performance.now(); });
    c.__benchHooked = true; n++; }
  return n; }"""
)
TRACE_SIG = (
    """() => { const ups = ("""
    + UPLOTS
    + """)();
  const u = ups.find(u => u.chart.root.textContent.includes('interaction torque'));
  if (!u || !u.chart.data || !u.chart.data[1]) return null;
  const d = u.chart.data; let s = d[0].length + ':';
  for (let i = 0; i < d[1].length; i += 7) s += d[1][i].toFixed(6) + ',';
  return s; }"""
)
SURFACE = """() => [...document.querySelectorAll('.js-plotly-plot')]
  .find(e => e.data && e.data.length && e.data[0].type === 'heatmap')"""
HOOK_PLOTLY = """() => { const ps = [...document.querySelectorAll('.js-plotly-plot')];
  for (const p of ps) if (p.on && !p.__benchHooked) { p.on('plotly_afterplot', () => {
    window.__tDrawPlotly = performance.now(); }); p.__benchHooked = true; }
  return ps.length > 0; }"""
"""Stamp every plotly figure's draws (the latest in ``__tDrawPlotly``)."""
SURFACE_SIG = (
    """() => { const p = ("""
    + SURFACE
    + """)(); if (!p) return null;
  return JSON.stringify(p.data[0].z); }"""
)
CURVE_SIG = """() => { const p = [...document.querySelectorAll('.js-plotly-plot')]
  .find(e => e._fullData && e._fullData.some(t => t.name === 'Water level current: High'));
  if (!p) return null; const t = p._fullData.find(t => t.name === 'Water level current: High');
  return JSON.stringify(Array.from(t.y)); }"""
"""The water tank output term High's curve as the page drew it."""
BOTH_DRAWN = (
    "([bs, bc]) => { const s = ("
    + SURFACE_SIG
    + ")(), c = ("
    + CURVE_SIG
    + """)();
  if (s === null || c === null || s === bs || c === bc) return false;
  const d = window.__tDrawPlotly;
  window.__tDone = (d && d >= window.__tEdit) ? d : performance.now(); return true; }"""
)
"""Both the surface and the curve are new and drawn: the time of the later draw."""
SURFACE_PATH_SIG = (
    """() => { const p = ("""
    + SURFACE
    + """)(); if (!p || !p._fullData || p._fullData.length < 2) return null;
  const t = p._fullData[1];
  return JSON.stringify([p.data[0].z, Array.from(t.x), Array.from(t.y)]); }"""
)
"""The surface and the session's path on it (fuzzy adaptation on) as the page drew them."""
PLOTS_READY = """() => {
  const ups = Object.values((window.__viserTestpoints || {}).uplots || {});
  const drawn = ups.filter(u => u.chart.data && u.chart.data[0].length > 2
    && u.chart.data.slice(1).some(s => s.some(v => Number.isFinite(v))));
  return ups.length >= 14 && drawn.length >= 14;
}"""


class Wire:
    """Bytes the page receives over its websocket."""

    def __init__(self, page: Any) -> None:
        self.total = 0
        page.on("websocket", lambda ws: ws.on("framereceived", self._frame))

    def _frame(self, payload: Any) -> None:
        self.total += len(payload)


def _number_box(page: Any, label: str) -> Any:
    """The number box of the slider labelled ``label`` (typing there, as a person does, keeps
    the arrow keys from also turning viser's camera, which they do on a slider's thumb)."""
    return page.locator("label", has_text=label).first.locator(
        "xpath=following::input[not(@type='hidden')][1]"
    )


def _wait_drawn(page: Any, sig: str, before: str, stamp: str) -> float:
    """Wait for ``sig()`` to differ from ``before`` and a draw stamped after the input event;
    returns ms from the input event to that draw (or to the frame that saw the data)."""
    page.wait_for_function(
        "([before]) => { const now = (" + sig + ")();"
        " if (now === null || now === before) return false;"
        f" const d = window.{stamp};"
        " window.__tDone = (d && d >= window.__tEdit) ? d : performance.now(); return true; }",
        arg=[before],
        polling="raf",
        timeout=30000,
    )
    return float(page.evaluate("window.__tDone - window.__tEdit"))


def _load(browser: Any, url: str) -> tuple[Any, Any, Wire, float, float]:
    context = browser.new_context(viewport=VIEWPORT)
    context.add_init_script(INIT)
    page = context.new_page()
    wire = Wire(page)
    t0 = time.perf_counter()
    page.goto(url)
    page.get_by_role("button", name="Play", exact=True).wait_for(timeout=60000)
    usable = time.perf_counter() - t0
    page.wait_for_function(PLOTS_READY, timeout=60000, polling="raf")
    drawn = time.perf_counter() - t0
    return context, page, wire, usable, drawn


def _edits(
    page: Any,
    wire: Wire,
    n: int,
    edit: Callable[[int], None],
    sig: str,
    stamp: str,
    pause: float,
) -> tuple[list[float], list[int]]:
    latencies, sizes = [], []
    for i in range(n):
        page.evaluate(HOOK_UPLOTS)
        page.evaluate(HOOK_PLOTLY)
        before = page.evaluate(sig)
        start = wire.total
        edit(i)
        latencies.append(_wait_drawn(page, sig, before, stamp))
        time.sleep(pause)  # the rest of the update (status, scene) arrives; a person looks
        sizes.append(wire.total - start)
    return latencies, sizes


def _choose(page: Any, label: str, option: str) -> None:
    page.get_by_role("combobox", name=label, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()


def _general_edits(page: Any, wire: Wire, n: int, pause: float) -> tuple[Any, Any, Any, Any]:
    """Open the water tank .fis in the page, then time rule cell and term parameter edits."""
    before = page.evaluate(SURFACE_SIG)
    with page.expect_file_chooser() as chooser:
        page.get_by_role("button", name="Open .fis", exact=True).click()
    chooser.value.set_files(str(FIS))
    page.wait_for_function(
        "([b]) => { const s = (" + SURFACE_SIG + ")(); return s !== null && s !== b; }",
        arg=[before],
        timeout=30000,
    )
    time.sleep(2.0)  # its result and figures arrive
    row = page.locator("label").filter(has_text=re.compile("^Cheap$")).first
    row.locator("xpath=following::button[1]").click()  # the cell Cheap · Too Low
    then = page.locator("label").filter(has_text=re.compile("^Then$")).first

    def edit_cell(i: int) -> None:
        then.locator(f"xpath=following::button[{1 if i % 2 == 0 else 3}]").click()  # Low, High

    cell = _edits(page, wire, n, edit_cell, SURFACE_SIG, "__tDrawPlotly", pause)
    _choose(page, "Variable", "Output: Water level current")
    _choose(page, "Term", "3. High")
    peak = _number_box(page, "b: peak")
    term: tuple[list[float], list[int]] = ([], [])
    for i in range(n):  # typed: runs as it is typed; until the curve and the surface are drawn
        page.evaluate(HOOK_PLOTLY)
        before, start = [page.evaluate(SURFACE_SIG), page.evaluate(CURVE_SIG)], wire.total
        peak.fill("16" if i % 2 == 0 else "15")
        page.wait_for_function(BOTH_DRAWN, arg=before, polling="raf", timeout=30000)
        term[0].append(float(page.evaluate("window.__tDone - window.__tEdit")))
        time.sleep(pause)
        term[1].append(wire.total - start)
    return (*cell, *term)


def _adaptation(page: Any, on: bool) -> None:
    """Turn fuzzy adaptation on or off on the Controller tab, then show the Fuzzy rules tab."""
    page.get_by_role("tab", name="Controller", exact=True).click()
    box = page.get_by_role("checkbox", name="Fuzzy adaptation", exact=True)
    box.check() if on else box.uncheck()
    time.sleep(1.5)  # its result arrives
    page.get_by_role("tab", name="Fuzzy rules", exact=True).click()
    page.wait_for_function(f"() => ({SURFACE_SIG})() !== null", timeout=30000)
    time.sleep(1.0)


def _adapted_rule_edits(
    page: Any, wire: Wire, n: int, edit: Callable[[int], None], pause: float
) -> tuple[list[float], list[int]]:
    """With fuzzy adaptation on: rule cell edits until the surface and the session's new path
    on it are drawn (the path needs the recomputed session); adaptation is off again after."""
    _adaptation(page, True)
    page.wait_for_function(f"() => ({SURFACE_PATH_SIG})() !== null", timeout=30000)
    try:
        # the cell goes on from where the n edits before left it, so the first one changes it
        return _edits(
            page, wire, n, lambda i: edit(i + n), SURFACE_PATH_SIG, "__tDrawPlotly", pause
        )
    finally:
        _adaptation(page, False)


def _stats(ms: list[float]) -> dict[str, float]:
    return {
        "median": round(statistics.median(ms), 1),
        "p95": round(float(np.percentile(ms, 95)), 1),
    }


def _idle(page: Any, seconds: float) -> tuple[float, float]:
    """(WebGL frames per second, long-task ms per second) while nothing moves."""
    c0, t0 = page.evaluate("[window.__glClears, performance.now()]")
    n0 = page.evaluate("window.__longTasks.length")
    time.sleep(seconds)
    c1, t1 = page.evaluate("[window.__glClears, performance.now()]")
    tasks = page.evaluate(f"window.__longTasks.slice({n0})")
    dt = (t1 - t0) / 1000.0
    return (c1 - c0) / dt, sum(d for _, d in tasks) / dt


BASELINE = """async ([figs, reps]) => {
  // The same page, the same moment: plotly's React of the former trace figure (22 traces,
  // 4×2 subplots) against uPlot's setData of the torque chart, each to a drawn chart.
  const div = document.createElement('div');
  div.style.cssText = 'position:fixed;left:0;top:0;width:440px;height:700px;z-index:-1';
  document.body.appendChild(div);
  await Plotly.newPlot(div, figs[0].data, {...figs[0].layout, width: 440, height: 700});
  const plotly = [];
  for (let i = 0; i < reps; i++) {
    const f = figs[(i + 1) % 2], t0 = performance.now();
    await Plotly.react(div, f.data, {...f.layout, width: 440, height: 700});
    plotly.push(performance.now() - t0);
  }
  Plotly.purge(div); div.remove();
  const ups = Object.values(window.__viserTestpoints.uplots);
  const chart = ups.find(u => u.chart.root.textContent.includes('interaction torque')).chart;
  const keep = chart.data, other = keep.map((a, j) => j ? a.map(v => -v) : a);
  const uplot = [];
  for (let i = 0; i < reps; i++) {
    const t0 = performance.now();
    chart.setData(i % 2 ? keep : other);
    await new Promise(r => requestAnimationFrame(r));
    uplot.push((window.__tDrawUplot || performance.now()) - t0);
  }
  chart.setData(keep);
  return [plotly, uplot];
}"""


def _plotly_trace_figures(config: Any) -> list[dict[str, Any]]:
    """Two iterations as the former plotly trace figure (4 rows × 2 joints, both controllers,
    22 traces of at most 200 points): the baseline uPlot replaced."""
    from plotly.subplots import make_subplots

    from rehab_dashboard.core.simulation import run_session
    from rehab_dashboard.reporting.figures import decimation_indices

    result = run_session(config)
    out = []
    for k in (1, 2):
        fig = make_subplots(rows=4, cols=2, shared_xaxes=True)
        for name in ("ilic", "impedance"):
            tr = result.runs[name].iterations[k - 1].trace
            for j in range(2):
                rows = [tr.F[:, j], tr.Fkd[:, j], tr.Fkd[:, j] - tr.F[:, j]]
                rows += [tr.qd[:, j] - tr.q[:, j], tr.qdot[:, j]]
                if name == "ilic":
                    rows.append(tr.qd_dot[:, j])
                for n, y in enumerate(rows):
                    idx = decimation_indices(y, 200)
                    fig.add_scatter(
                        x=tr.t[idx].astype("float32"),
                        y=y[idx].astype("float32"),
                        row=(1, 1, 2, 3, 4, 4)[n],
                        col=j + 1,
                        mode="lines",
                    )
        out.append(json.loads(fig.to_json()))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--edits", type=int, default=20, help="edits of each kind (default 20)")
    parser.add_argument("--loads", type=int, default=3, help="page loads to time (default 3)")
    parser.add_argument("--scenario", default="paper-variable-force")
    parser.add_argument("--json", action="store_true", help="end with one JSON line")
    parser.add_argument(
        "--pause", type=float, default=1.0, help="seconds between edits (default 1.0)"
    )
    args = parser.parse_args(argv)

    config = scenario_config(args.scenario)
    print(f"warm-up {warm_up(config):.1f} s")
    dashboard = Dashboard(config, port=0)  # with the Sessions and Cohort tabs, as served
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            loads = []
            for _ in range(args.loads):
                context, page, wire, usable, drawn = _load(browser, dashboard.url)
                loads.append((usable, drawn))
                context.close()
            context, page, wire, usable, drawn = _load(browser, dashboard.url)
            alert = page.get_by_role("alert")
            if alert.count():
                alert.get_by_role("button").first.click()
            time.sleep(1.5)
            idle_fps, idle_busy = _idle(page, 5.0)

            box_k = _number_box(page, "Iteration")

            def edit_iteration(i: int) -> None:
                box_k.fill(str(2 + i % 2 * 2))  # 2, 4, 2, 4, …
                box_k.press("Enter")

            it_ms, it_bytes = _edits(
                page, wire, args.edits, edit_iteration, TRACE_SIG, "__tDrawUplot", args.pause
            )
            after_fps, _ = _idle(page, 3.0)

            page.get_by_role("tab", name="Fuzzy rules", exact=True).click()
            page.wait_for_function(f"() => ({SURFACE_SIG})() !== null", timeout=30000)
            cell = page.locator("label").filter(has_text=re.compile("^ΔTTR ZE$")).first
            cell.locator("xpath=following::button[3]").click()  # select ΔTTR ZE · ΔF̄ ZE
            setter = page.locator("label").filter(has_text=re.compile("^Set$")).first

            def edit_rule(i: int) -> None:
                j = LABELS.index("PB" if i % 2 == 0 else "NS")
                setter.locator(f"xpath=following::button[{j + 1}]").click()

            rule_ms, rule_bytes = _edits(
                page, wire, args.edits, edit_rule, SURFACE_SIG, "__tDrawPlotly", args.pause
            )
            path_ms, path_bytes = _adapted_rule_edits(page, wire, args.edits, edit_rule, args.pause)
            sys_ms, sys_bytes, term_ms, term_bytes = _general_edits(
                page, wire, args.edits, args.pause
            )

            page.get_by_role("tab", name="Controller", exact=True).click()
            box_kp = _number_box(page, "K_P [1/s²]")
            box_kp.wait_for(timeout=30000)
            kp0 = float(box_kp.input_value())

            def edit_gain(i: int) -> None:  # typed: runs as it is typed
                box_kp.fill(f"{kp0 + (0.5 if i % 2 == 0 else 0.0):g}")

            gain_ms, gain_bytes = _edits(
                page, wire, args.edits, edit_gain, TRACE_SIG, "__tDrawUplot", args.pause
            )
            page.evaluate(HOOK_UPLOTS)
            plotly_ms, uplot_ms = page.evaluate(
                BASELINE, [_plotly_trace_figures(config), args.edits]
            )
            context.close()
            browser.close()
    finally:
        dashboard.stop()

    print(f"\nedit → new data drawn in the page, {args.edits} edits each, 1600×1000")
    rows = (
        ("gain_edit_ms", "typed K_P", gain_ms, gain_bytes),
        ("rule_edit_ms", "rule cell", rule_ms, rule_bytes),
        ("rule_path_edit_ms", "rule cell, path too", path_ms, path_bytes),
        ("system_rule_edit_ms", "3×5 .fis rule cell", sys_ms, sys_bytes),
        ("term_edit_ms", ".fis term (curve+surf)", term_ms, term_bytes),
        ("iteration_ms", "iteration slider", it_ms, it_bytes),
    )
    ok = True
    out: dict[str, Any] = {}
    for key, name, ms, sizes in rows:
        s = _stats(ms)
        out[key] = s
        allowed = TARGETS[key]
        met = s["p95"] <= allowed
        ok &= met
        print(
            f"  {name:<22} median {s['median']:6.1f} ms  p95 {s['p95']:6.1f} ms  "
            f"max {max(ms):6.1f} ms  (target p95 ≤ {allowed:.0f} ms: "
            f"{'met' if met else 'MISSED'})  bytes/update median "
            f"{statistics.median(sizes) / 1000:6.1f} KB"
        )
    print(
        f"\nbaseline, same page and run: the former plotly trace figure redrawn "
        f"(Plotly.react) median {statistics.median(plotly_ms):.1f} ms, "
        f"p95 {np.percentile(plotly_ms, 95):.1f} ms; the uPlot torque chart (setData to "
        f"drawn) median {statistics.median(uplot_ms):.1f} ms, "
        f"p95 {np.percentile(uplot_ms, 95):.1f} ms"
    )
    print(f"\npage load at 1600×1000 (target usable with drawn plots ≤ {TARGET_LOAD_S:.0f} s)")
    for i, (u, d) in enumerate(loads, 1):
        print(f"  load {i}: controls usable {u:4.1f} s, plots drawn {d:4.1f} s")
    worst = max(d for _, d in loads)
    ok &= worst <= TARGET_LOAD_S
    print(
        f"\n3D view while nothing moves: {idle_fps:.1f} WebGL frames/s (viser 1.1.1 renders on "
        f"demand with a 1 s heartbeat), long tasks {idle_busy:.0f} ms/s; "
        f"after the iteration edits {after_fps:.1f} frames/s"
    )
    print(f"\n{'all targets met' if ok else 'a target was missed'}")
    out["page_usable_s"] = round(worst, 2)
    out["bytes_per_update"] = int(statistics.median(gain_bytes))
    out["bytes_per_update_kind"] = {
        "gain": int(statistics.median(gain_bytes)),
        "rule": int(statistics.median(rule_bytes)),
        "rule_path": int(statistics.median(path_bytes)),
        "system_rule": int(statistics.median(sys_bytes)),
        "term": int(statistics.median(term_bytes)),
        "iteration": int(statistics.median(it_bytes)),
    }
    out["idle_webgl_fps"] = round(idle_fps, 2)
    out["baseline_plotly_traces_ms"] = _stats(plotly_ms)
    out["baseline_uplot_traces_ms"] = _stats(uplot_ms)
    if args.json:
        print(json.dumps(out))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
