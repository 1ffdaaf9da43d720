"""How far the plots' time cursor trails the 3D view during playback, in a real headless Chromium.

Starts the dashboard (default scenario), opens it in Debian's Chromium through Playwright and plays
for ``--seconds`` (8 by default) at the default speed. At every animation frame of the page it
records which cursor time the uPlot traces show (the time of their cursor series). The 3D view
gets a new pose every frame (25 frames/s), in the same message batch as the cursor's update, so
the cursor trails the 3D view by its *age*: how long the cursor has been where it is (0 right
after it moved). Reported over the page's frames: the age's median, p95 and maximum, the page's
own frame interval (SwiftShader on a loaded machine draws slowly: the 3D view cannot be fresher
than that either) and the *staleness*, the wall time since the server sent the pose the cursor
shows (transport and backlog).

It runs twice in the same process: the baseline (the traces' cursor sent every 0.5 s, the former
2 Hz) and the dashboard's way, with every 3D frame
(:data:`~rehab_dashboard.dashboard.panel.status.CURSOR_HZ`).
Target: p95 cursor age ≤ 100 ms.

Run with ``python benchmarks/bench_cursor.py`` (``--seconds 8``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import threading
import time
from typing import Any

from playwright.sync_api import sync_playwright

from rehab_dashboard.dashboard.app import Dashboard, warm_up
from rehab_dashboard.dashboard.panel.player import FPS
from rehab_dashboard.dashboard.panel.status import CURSOR_HZ
from rehab_dashboard.library.scenarios import scenario_config

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
TARGET_MS = 100.0

RECORD = """() => {
  window.__cursor = [];
  const step = () => {
    const ups = Object.values((window.__viserTestpoints || {}).uplots || {}).filter(t =>
      ((t.chart.root.querySelector('.u-title') || {}).textContent || '')
        .startsWith('interaction torque F'));  // by title: a rebuilt chart moves in the list
    if (ups.length) {
      const d = ups[0].chart.data, now = d[d.length - 1];
      let x = null;
      for (let i = 0; i < now.length; i++) if (Number.isFinite(now[i])) { x = d[0][i]; break; }
      window.__cursor.push([Date.now(), x]);
    }
    if (!window.__stop) requestAnimationFrame(step);
  };
  requestAnimationFrame(step);
}"""


def _measure(
    page: Any, dash: Dashboard, interval: float, seconds: float, *, mover: bool
) -> dict[str, float]:
    session = next(iter(dash.sessions.values()))
    gui = session.gui
    sent: list[tuple[float, float]] = []  # (t, wall clock) of every pose sent
    lock = threading.Lock()
    real_show, real_time = gui.scene.show_time, gui.player._on_time
    last = [0.0]

    def recording(t: float) -> None:
        real_show(t)
        with lock:
            sent.append((round(t, 9), time.time() * 1000.0))

    def baseline(t: float, playing: bool) -> None:  # the cursor as before: every 0.5 s
        with gui._lock, gui.client.atomic():
            gui.scene.show_time(t)
            if not playing or time.monotonic() - last[0] >= interval:
                last[0] = time.monotonic()
                gui.playback.render_traces(t)

    gui.scene.show_time = recording  # type: ignore[method-assign]
    gui.playback.cursor_interval = interval
    if not mover:
        gui.player._on_time = baseline
    try:
        page.evaluate("() => { window.__stop = false; }")
        page.evaluate(RECORD)
        page.get_by_role("button", name="Play", exact=True).click()
        time.sleep(seconds)
        page.get_by_role("button", name="Pause", exact=True).click()
        page.evaluate("() => { window.__stop = true; }")
        samples = json.loads(page.evaluate("() => JSON.stringify(window.__cursor)"))
    finally:
        gui.scene.show_time = real_show  # type: ignore[method-assign]
        gui.player._on_time = real_time
    with lock:
        first_sent: dict[float, float] = {}
        for t, wall in sent:
            first_sent.setdefault(t, wall)
    start = sent[0][1] + 1000.0 if sent else 0.0  # skip the first second (warming)
    stale, age, frames = [], [], []
    moved_at, shown, previous = None, None, None
    for wall, x in samples:
        if previous is not None:
            frames.append(wall - previous)
        previous = wall
        if x != shown:
            shown, moved_at = x, wall
        if x is None or wall < start or moved_at is None:
            continue
        age.append(wall - moved_at)
        when = first_sent.get(round(float(x), 9))
        if when is not None:
            stale.append(wall - when)
    if not age or not stale:
        raise SystemExit("no cursor samples matched a pose: is the plot drawn?")
    return {
        "samples": float(len(age)),
        "age50": statistics.median(age),
        "age95": _p95(age),
        "agemax": max(age),
        "frame_ms": statistics.median(frames),
        "stale50": statistics.median(stale),
    }


def _p95(values: list[float]) -> float:
    v = sorted(values)
    return v[min(len(v) - 1, int(0.95 * len(v)))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=8.0)
    args = ap.parse_args()
    config = scenario_config("paper-variable-force")
    warm_up(config)
    dash = Dashboard(config, port=0, extensions=())
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(dash.url)
            page.get_by_role("button", name="Play", exact=True).wait_for(timeout=60000)
            page.wait_for_function(
                "() => Object.keys((window.__viserTestpoints || {}).uplots || {}).length >= 4",
                timeout=60000,
            )
            time.sleep(2.0)
            rows = []
            for label, interval, mover in (
                ("baseline 2 Hz", 0.5, False),
                (f"{CURSOR_HZ:g} Hz", 1 / CURSOR_HZ, True),
            ):
                rows.append((label, _measure(page, dash, interval, args.seconds, mover=mover)))
                time.sleep(1.0)
            browser.close()
    finally:
        dash.stop()
    print(f"3D playback at {FPS:g} frames/s. Cursor age = how long the cursor has been where it")
    print("is, at each frame of the page (it trails the 3D view by that); staleness = time since")
    print("the server sent the pose the cursor shows [ms]")
    print(f"{'cursor':<15}{'frames':>7}{'age p50':>9}{'age p95':>9}{'age max':>9}"
          f"{'page frame':>12}{'stale p50':>11}")  # fmt: skip
    for label, r in rows:
        print(
            f"{label:<15}{r['samples']:>7.0f}{r['age50']:>9.0f}{r['age95']:>9.0f}"
            f"{r['agemax']:>9.0f}{r['frame_ms']:>12.0f}{r['stale50']:>11.0f}"
        )
    ok = rows[-1][1]["age95"] <= TARGET_MS
    print(f"target age p95 ≤ {TARGET_MS:.0f} ms: {'met' if ok else 'NOT met'}")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
