"""What is typed is what runs, and the screen says what happened: the dashboard in Chromium.

Numbers typed as a person types them (decimal comma, scientific notation, spaces, fractions in an
integer field, words), a diverging edit rolled back, the ranges of the period, the summary card,
the rule table's buttons at 1280×800, the library modes of ``serve --library`` and the cursor
during playback.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Iterator
from functools import partial
from pathlib import Path
from typing import Any

import pytest
from playwright.sync_api import expect

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.recovery import LABELS
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.tabs.sessions import add_sessions_tab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings

pytestmark = pytest.mark.browser


def _field(page: Any, label: str) -> Any:
    """The text box of the field labelled exactly ``label``."""
    return (
        page.locator("label")
        .filter(has_text=re.compile(f"^{re.escape(label)}$"))
        .first.locator("xpath=following::input[not(@type='hidden')][1]")
    )


def _button(page: Any, label: str, j: int) -> Any:
    return (
        page.locator("label")
        .filter(has_text=re.compile(f"^{re.escape(label)}$"))
        .first.locator(f"xpath=following::button[{j + 1}]")
    )


def _type(page: Any, session: Any, label: str, text: str, *, paste: bool = False) -> None:
    """Type ``text`` into a field as a person would (key by key), or with ``paste`` put it
    there at once, and wait for what it did."""
    box = _field(page, label)
    box.fill("")
    if paste:  # no prefix of it is read for good, however long a loaded machine stalls a key
        box.fill(text)
    else:
        box.press_sequentially(text, delay=15)
    handle = next(h for c in session.gui.bindings.controls for h in c.handles if h.label == label)
    deadline = time.monotonic() + 30.0
    while handle.value != text and time.monotonic() < deadline:  # every keystroke arrived
        time.sleep(0.02)
    time.sleep(0.05)
    while session.gui.bindings.pending and time.monotonic() < deadline:  # the pause, the edit
        time.sleep(0.02)
    assert session.state.wait_idle(30.0)
    time.sleep(0.3)  # the result's messages reach the page


# Each string of the issue, typed into a float and an integer field: what ran, or the refusal.
FLOAT_CASES = [  # limb.stiffness, allowed [0, 10000]
    ("45,5", 45.5),
    ("1e9", None),
    ("1e2", 100.0),
    (" 12 ", 12.0),
    ("3.7", 3.7),
    ("abc", None),
]
INT_CASES = [  # session.seed, allowed [0, 4294967295]
    ("45,5", None),
    ("1e9", 1_000_000_000),
    ("1e2", 100),
    (" 12 ", 12),
    ("3.7", None),
    ("abc", None),
]


def test_typed_numbers_run_exactly_or_are_refused_out_loud(open_page) -> None:
    page, session = open_page()
    # typed key by key: a loaded machine can stall a keystroke past the 0.6 s pause, which reads
    # a prefix ("1" of "1e9") for good, as it would for a person who paused there
    session.gui.bindings._pause = 3.0
    for tab, label, key, cases in (
        ("Patient", "Limb stiffness K [N·m/rad]", "limb.stiffness", FLOAT_CASES),
        ("Controller", "Seed", "session.seed", INT_CASES),
    ):
        page.get_by_role("tab", name=tab).click()
        for text, expected in cases:
            before = session.gui.shown.config.get(key)
            _type(page, session, label, text)
            ran = session.gui.shown.config.get(key)
            box = _field(page, label)
            if expected is None:
                assert ran == before, (key, text, ran)
                assert session.state.config.get(key) == before
                # named key, text typed and range, as on the command line; the field is back
                note = page.locator(".mantine-Notification-root").filter(has_text=key).last
                expect(note).to_contain_text(repr(text))
                expect(note).to_contain_text("allowed: [")
                expect(box).to_have_value(re.sub(r"\.0$", "", str(before)))
            else:
                assert ran == expected and type(ran) is type(expected), (key, text, ran)
                expect(box).to_have_value(re.sub(r"\.0$", "", str(expected)))
            for close in page.locator(".mantine-Notification-closeButton").all():
                close.click()


def test_a_diverging_edit_is_rolled_back_and_the_screen_says_which_config_is_shown(
    open_page,
) -> None:
    page, session = open_page()
    good = session.gui.shown
    config_line = page.locator("#rehab-config")
    expect(config_line).to_contain_text("paper-variable-force")
    expect(config_line).to_contain_text("preset as loaded")
    page.get_by_role("tab", name="Controller").click()
    # pasted: typed key by key, a stall of 0.6 s before the last key reads 500 for good, which
    # converges, and the roll-back then goes to 500
    _type(page, session, "K_P [1/s²]", "5000", paste=True)
    page.get_by_text("Edit undone: diverged", exact=True).wait_for(timeout=20000)
    expect(page.locator(".mantine-Notification-root").last).to_contain_text("K_P: 5000 → 10")
    expect(_field(page, "K_P [1/s²]")).to_have_value("10")
    assert session.state.config == good.config and session.gui.shown is good
    # a later edit runs with the fields as shown, not with the diverging gain
    _type(page, session, "Seed", "4")
    assert session.gui.shown.config.session.seed == 4
    assert session.gui.shown.config.controller.kp == 10
    expect(config_line).to_contain_text("Seed = 4")  # the field's label, not the key
    expect(page.locator("#rehab-status")).to_contain_text("done in")
    # ranges: the iteration count's is the config's; a spasm window must stay in the period
    _type(page, session, "Iterations N", "40")
    assert session.gui.shown.config.session.iterations == 40
    thumb = page.locator("label", has_text="Iteration").first.locator(
        "xpath=following::*[@role='slider'][1]"
    )
    expect(thumb).to_have_attribute("aria-valuemax", "40")
    page.get_by_role("tab", name="Patient").click()
    _type(page, session, "Spasm start [s]", "0,8")
    note = page.locator(".mantine-Notification-root").filter(has_text="limb.spasm_start").last
    expect(note).to_contain_text("leaves the 1 s period")
    expect(_field(page, "Spasm start [s]")).to_have_value("0.3")
    assert session.state.config.limb.spasm_start == pytest.approx(0.3)
    time_box = _field(page, "Time [s]")
    time_box.fill("7")
    time_box.press("Enter")
    expect(time_box).to_have_value("1")
    assert session.gui.player.t == pytest.approx(1.0)


def test_summary_card_reads_the_iteration_on_screen(open_page) -> None:
    page, session = open_page()
    card = page.locator("#rehab-summary")
    expect(card).to_contain_text("Iteration 1 of 8")
    for unit in ("force error RMS [N·m]", "position error RMS [rad]", "peak |τ| [N·m]", "TTR [1]"):
        expect(card).to_contain_text(unit)
    m = session.gui.shown.ilic.metrics[0]
    safety = page.locator("#rehab-verdict-safety")
    expect(safety).to_have_attribute("data-level", "ok")
    expect(safety).to_contain_text(f"Safe: peak motor torque ILIC {m.peak_torque:.1f} N·m")
    expect(page.locator("#rehab-verdict-comparison")).to_contain_text(
        re.compile(r"Against traditional control: ILIC's torque error is \d+\.\d× smaller")
    )
    expect(card).to_contain_text(f"{m.force_rms:.3f}")
    expect(card).to_contain_text("0.64 ×")  # F̄ against a sinusoid's amplitude
    page.get_by_role("tab", name="Patient").click()
    page.get_by_role("combobox", name="Preset", exact=True).click()
    page.get_by_role("option", name="recovering-patient", exact=True).click()
    assert session.state.wait_idle(30.0)
    expect(card).to_contain_text("Iteration 1 of 12", timeout=20000)
    expect(card).to_contain_text("ILIC's TTR is lower")
    thumb = page.locator("label", has_text="Iteration").first.locator(
        "xpath=following::*[@role='slider'][1]"
    )
    thumb.focus()
    thumb.press("End")
    expect(card).to_contain_text("Iteration 12 of 12", timeout=20000)
    expect(card).to_contain_text("has reached its upper limit 1.5 × 2 = 3.00 N·m")


def test_rule_table_fits_the_sidebar_and_is_edited_by_two_clicks(open_page) -> None:
    page, session = open_page()
    page.get_by_role("tab", name="Fuzzy rules").click()
    table = page.locator("#rehab-rules table")
    table.wait_for()
    panel = page.get_by_role("tablist").first  # as wide as the sidebar
    t, p = table.bounding_box(), panel.bounding_box()
    assert t["x"] >= p["x"] and t["x"] + t["width"] <= p["x"] + p["width"] - 8, (t, p)
    row = _button(page, "ΔTTR NS", 4)
    r = row.bounding_box()
    assert r["x"] + r["width"] <= p["x"] + p["width"], (r, p)
    row.click()  # ΔTTR NS · ΔF̄ PB: NB by default
    expect(page.locator("#rehab-rules td").nth(9)).to_have_css("outline-color", "rgb(255, 179, 0)")
    _button(page, "Set", LABELS.index("ZE")).click()
    deadline = time.monotonic() + 20
    while session.state.config.fuzzy.rules[9] != "ZE" and time.monotonic() < deadline:
        time.sleep(0.1)
    assert session.state.config.fuzzy.rules[9] == "ZE"
    expect(page.locator("#rehab-rules td").nth(9)).to_contain_text("ZE")
    expect(_button(page, "ΔTTR NS", 4)).to_have_text("ZE")


def test_playback_cursor_follows_every_few_frames(open_page) -> None:
    page, session = open_page()
    # the first trace chart, found by its title (a chart rebuilt for new options is registered
    # again, at the end of the page's list)
    cursor = """() => {
      const ups = Object.values((window.__viserTestpoints || {}).uplots || {}).filter(t =>
        ((t.chart.root.querySelector('.u-title') || {}).textContent || '')
          .startsWith('interaction torque F'));
      if (!ups.length) return null;
      const d = ups[0].chart.data, now = d[d.length - 1];
      for (let i = 0; i < now.length; i++) if (Number.isFinite(now[i])) return d[0][i];
      return null;
    }"""
    playback = session.gui.playback
    frames: list[float] = []  # the player's times while playing, and the cursor's moves
    moves: list[float] = []
    time_changed, move_cursor = playback.time_changed, playback._move_cursor

    def _frame(t: float, playing: bool) -> None:
        if playing:
            frames.append(t)
        time_changed(t, playing)

    def _move(t: float) -> None:
        moves.append(t)
        move_cursor(t)

    playback.time_changed, playback._move_cursor = _frame, _move
    page.get_by_role("button", name="Play", exact=True).click()
    seen = set()
    start = time.monotonic()
    while time.monotonic() - start < 30.0 and (len(seen) <= 15 or time.monotonic() - start < 3):
        seen.add(page.evaluate(cursor))
        time.sleep(0.05)
    page.get_by_role("button", name="Pause", exact=True).click()
    playback.time_changed, playback._move_cursor = time_changed, move_cursor
    # The cursor moves with the frames: every frame of 25 a second sends it (a 2 Hz redraw would
    # send it with one frame in twelve). Counted against the frames the player drew, not against
    # the clock: a loaded machine draws fewer frames a second, and the page is polled less often.
    assert len(frames) > 15 and len(moves) >= 0.8 * len(frames), (len(moves), len(frames))
    # and the page draws them: many positions, each one the server sent
    assert len(seen) > 15, sorted(x for x in seen if x is not None)
    sent = set(moves)
    assert all(any(abs(x - m) < 1e-9 for m in sent) for x in seen if x is not None)
    time.sleep(0.5)
    t = session.gui.player.t
    page.wait_for_function(f"() => Math.abs(({cursor})() - {t}) < 1e-9", timeout=10000)


# -- serve --library ------------------------------------------------------------------------------
@pytest.fixture
def library_server(warmed: Config, tmp_path: Path) -> Iterator[Any]:
    """``library_server(mode)``: a dashboard with the Sessions tab on a library in ``tmp_path``;
    the pages opened on them (:func:`_open`) are closed after the test, before the servers stop
    (a page left open keeps drawing, and reconnecting, for the rest of the run)."""
    servers: list[Dashboard] = []
    _CONTEXTS.clear()

    def _start(mode: str) -> Dashboard:
        settings = LibrarySettings(tmp_path / "library.sqlite3", mode)
        d = Dashboard(warmed, port=0, extensions=[partial(add_sessions_tab, settings=settings)])
        servers.append(d)
        return d

    yield _start
    for context in _CONTEXTS:
        context.close()
    _CONTEXTS.clear()
    for d in servers:
        d.stop()


_CONTEXTS: list[Any] = []
"""The browser contexts :func:`_open` made (closed by :func:`library_server`)."""


def _open(browser: Any, dash: Dashboard) -> Any:
    context = browser.new_context(viewport={"width": 1280, "height": 800}, accept_downloads=True)
    _CONTEXTS.append(context)
    page = context.new_page()
    page.goto(dash.url)
    page.get_by_role("button", name="Play", exact=True).wait_for(timeout=60000)
    page.get_by_role("tab", name="Sessions").click()
    page.get_by_role("button", name="Refresh list").wait_for(timeout=30000)
    return page


def _close(*pages: Any) -> None:
    """Close the contexts of ``pages`` (opened by :func:`_open`)."""
    for page in pages:
        _CONTEXTS.remove(page.context)
        page.context.close()


def _sessions_text(page: Any) -> str:
    return (
        str(page.locator("#rehab-library").inner_text())
        if page.locator("#rehab-library").count()
        else ""
    )


def test_library_modes_in_the_browser(browser: Any, library_server: Any, tmp_path: Path) -> None:
    # shared: what one tab saves, another sees; no server path on the page
    shared = library_server("shared")
    a, b = _open(browser, shared), _open(browser, shared)
    _field(a, "Session name").fill("lecture 1")
    time.sleep(0.3)
    a.get_by_role("button", name="Save to library").click()
    a.get_by_text("Saved", exact=True).wait_for(timeout=20000)
    b.get_by_role("button", name="Refresh list").click()
    expect(b.locator("#rehab-library")).to_contain_text("lecture 1")
    for page in (a, b):
        assert str(tmp_path) not in page.content()
        expect(page.get_by_text("shared by every tab")).to_be_visible()
    _close(a, b)  # two pages drawing their 3D views starve the next ones on a loaded machine
    # per-tab: a library of each tab's own, downloadable
    per_tab = library_server("per-tab")
    c, d = _open(browser, per_tab), _open(browser, per_tab)
    expect(c.locator("#rehab-library")).to_have_count(0)  # not the shared one
    _field(c, "Session name").fill("my own")
    time.sleep(0.3)
    c.get_by_role("button", name="Save to library").click()
    expect(c.locator("#rehab-library")).to_contain_text("my own", timeout=20000)
    d.get_by_role("button", name="Refresh list").click()
    time.sleep(1.0)
    assert "my own" not in _sessions_text(d)
    with c.expect_download() as dl:
        c.get_by_role("button", name="Download this library").click()
    data = Path(dl.value.path()).read_bytes()
    assert data.startswith(b"SQLite format 3") and b"my own" in data
    assert str(tmp_path) not in c.content()
    _close(c, d)
    # read-only: load and compare, no save, rename or delete
    read_only = library_server("read-only")
    e = _open(browser, read_only)
    expect(e.locator("#rehab-library")).to_contain_text("lecture 1")
    for name in ("Save to library", "Rename", "Delete"):
        expect(e.get_by_role("button", name=name, exact=True)).to_have_count(0)
    e.get_by_role("button", name="Load into dashboard").click()
    e.get_by_text("Loaded", exact=True).wait_for(timeout=20000)
    e.get_by_role("button", name="Compare", exact=True).click()
    expect(e.locator("#rehab-compare-note")).to_contain_text("against B:", timeout=20000)
    e.get_by_role("tab", name="Comparison", exact=True).click()  # drawn in the plots panel
    expect(e.locator("#rehab-diff")).not_to_have_text("—", timeout=20000)
    assert json.loads(json.dumps(str(tmp_path))) not in e.content()


def test_a_typed_gain_runs_as_it_is_typed_and_is_read_for_good_when_typing_pauses(
    open_page,
) -> None:
    """Each keystroke that reads as an allowed value runs at once (the plots follow the typing);
    the field keeps the text as typed until typing pauses, then shows how it was read."""
    page, session = open_page()
    bindings = session.gui.bindings
    bindings._pause = 4.0  # a long pause, so that what happens before it can be seen
    page.get_by_role("tab", name="Controller").click()
    box = _field(page, "K_P [1/s²]")
    box.fill("")
    box.press_sequentially("12", delay=30)
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        shown = session.gui.shown
        if shown is not None and shown.config.controller.kp == 12.0:
            break
        time.sleep(0.02)
    assert bindings.pending, "typing has not paused yet"
    assert session.gui.shown.config.controller.kp == 12.0  # "12" ran, before the pause
    assert session.state.result.config.controller.kp == 10.0  # but is not yet the good result
    box.press_sequentially(",", delay=30)
    time.sleep(0.5)
    expect(box).to_have_value("12,")  # not rewritten as "12" under the cursor
    box.press_sequentially("5", delay=30)
    while bindings.pending:
        time.sleep(0.05)
    assert session.state.wait_idle(30.0)
    expect(box).to_have_value("12.5")  # read for good: how it was read
    assert session.gui.shown.config.controller.kp == 12.5
    assert session.state.result is session.gui.shown
