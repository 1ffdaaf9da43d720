"""What the screen says is true, safe and explained: the dashboard in Debian's headless Chromium.

Labels follow Controller ▸ Show in every legend, the summary's columns and the verdict; the
verdict says safety first, in red, when the peak torque passes the safety flag; every field
explains itself on hover with the words of ``--show-config``, the measures on the summary card too,
and *How to read this* holds the glossary; typing a value says one thing, once, and a refusal
stays under its field; every uPlot chart and the 3D view save as PNG pictures.
"""

from __future__ import annotations

import io
import json
import re
import time
from pathlib import Path
from typing import Any

import imageio.v3 as iio
import numpy as np
import pytest
from playwright.sync_api import expect

from rehab_dashboard.core.config.texts import KEY_TEXTS
from rehab_dashboard.core.glossary import MEASURE_HELP, TERMS
from rehab_dashboard.dashboard.panel.bindings import key_label
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.reporting.style import colour, run_name
from rehab_dashboard.reporting.verdict import verdict

pytestmark = pytest.mark.browser

LEGENDS = """() => [...document.querySelectorAll('.uplot')].filter(u => u.isConnected)
  .map(u => ({title: (u.querySelector('.u-title') || {}).textContent || '',
    series: [...u.querySelectorAll('.u-legend .u-series')]
      .filter(s => !s.classList.contains('u-off') && s.style.display !== 'none')
      .map(s => [s.querySelector('.u-label').textContent,
                 getComputedStyle(s.querySelector('.u-marker')).borderColor])}))"""
"""Each uPlot chart's title and the legend it shows: (label, marker colour) per series."""


def _rgb(hex_colour: str) -> str:
    h = hex_colour.lstrip("#")
    return "rgb({}, {}, {})".format(*(int(h[i : i + 2], 16) for i in (0, 2, 4)))


def _field(page: Any, label: str) -> Any:
    return (
        page.locator("label")
        .filter(has_text=re.compile(f"^{re.escape(label)}$"))
        .first.locator("xpath=following::input[not(@type='hidden')][1]")
    )


def _choose(page: Any, name: str, option: str) -> None:
    page.get_by_role("combobox", name=name, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()


def _wait_for(predicate: Any, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, "condition not met"
        time.sleep(0.05)


def test_show_switches_every_legend_colour_and_column(open_page) -> None:
    page, session = open_page()
    page.get_by_role("tab", name="Controller", exact=True).click()
    for mode, names in (
        ("traditional", ["impedance"]),
        ("ILIC", ["ilic"]),
        ("both", ["ilic", "impedance"]),
        ("traditional", ["impedance"]),
    ):
        _choose(page, "Show", mode)
        want = [[run_name(n), _rgb(colour(n))] for n in names]
        _wait_for(lambda want=tuple(names): session.gui.screen.controllers == want)
        expected = json.dumps([*want, ["now", _rgb("#d62728")]], separators=(",", ":"))
        page.wait_for_function(  # what the page draws, once the options have arrived
            f"""() => {{ const t = ({LEGENDS})().find(c => c.title.startsWith('robot torque'));
              return t && JSON.stringify(t.series) === {json.dumps(expected)}; }}""",
            timeout=20000,
        )
        charts = page.evaluate(LEGENDS)
        torque = next(c for c in charts if c.get("title", "").startswith("robot torque τ"))
        assert torque["series"] == [*want, ["now", _rgb("#d62728")]], (mode, torque)
        force = next(c for c in charts if c["title"].startswith("interaction torque F"))
        assert [s[0] for s in force["series"][:-1]] == [
            x for n in names for x in (run_name(n), f"F_kd {run_name(n)}")
        ]
        heads = page.locator("#rehab-summary table tr").first.locator("th")
        expect(heads).to_have_text(["", *[run_name(n) for n in names]])
        swatches = page.locator("#rehab-convergence-heading")
        for n in ("ilic", "impedance"):
            check = expect(swatches).to_contain_text if n in names else None
            (check or expect(swatches).not_to_contain_text)(f"━ {run_name(n)}")
        comparison = page.locator("#rehab-verdict-comparison")
        if len(names) == 1:
            expect(comparison).to_contain_text("is hidden (Controller ▸ Show: both, to compare)")
        else:
            expect(comparison).to_contain_text("Against traditional control: ILIC's torque error")


def test_the_verdict_says_safety_first_and_red_when_the_peak_passes_the_flag(open_page) -> None:
    page, session = open_page()
    stiff = scenario_config("recovering-patient").with_overrides(
        {"limb.stiffness": 100.0, "controller.kp": 100.0}
    )
    session.state.load(stiff)
    assert session.state.wait_idle(30.0)
    expected = verdict(session.gui.shown, 1, ("ilic", "impedance"))
    lines = page.locator("#rehab-verdict > div")
    expect(lines).to_have_count(3, timeout=20000)
    expect(lines.first).to_have_attribute("id", "rehab-verdict-safety")
    expect(lines.first).to_have_attribute("data-level", "alarm")
    expect(lines.first).to_have_text(expected.lines[0].text)
    expect(lines.first).to_have_css("color", "rgb(183, 28, 28)")  # red
    peak = session.gui.shown.ilic.metrics[0].peak_torque
    assert peak > 200 and f"{peak:.1f} N·m, {peak / 200:.1f}× the 200 N·m safety flag" in (
        expected.lines[0].text
    )
    expect(page.locator("#rehab-summary")).to_contain_text(f"{peak:.1f}")  # the number it quotes
    expect(lines.nth(1)).to_have_text(expected.lines[1].text)
    expect(lines.nth(2)).to_have_text(expected.lines[2].text)


def test_fields_and_measures_explain_themselves_and_the_status_line_names_labels(
    open_page,
) -> None:
    page, session = open_page()
    label = key_label("limb.stiffness")
    box = _field(page, label)
    box.hover()
    tip = page.get_by_role("tooltip")
    expect(tip).to_contain_text(KEY_TEXTS["limb.stiffness"].help, timeout=10000)
    expect(tip).to_contain_text("Allowed: [0, 10000]. Key: limb.stiffness.")
    row = page.locator("#rehab-summary tr[data-measure='force_band'] td").first
    expect(row).to_have_attribute("title", MEASURE_HELP["force_band"])
    # How to read this: closed until opened, then the glossary's words
    page.get_by_text("How to read this", exact=True).click()
    howto = page.locator("#rehab-howto")
    expect(howto).to_contain_text(TERMS["NB … PB"])
    expect(howto).to_contain_text(MEASURE_HELP["energy"])
    page.get_by_text("How to read this", exact=True).click()
    # the status line names an edited parameter by its label, rounded as typed
    box.fill("")
    box.press_sequentially("100.0004", delay=20)
    _wait_for(lambda: session.gui.shown.config.limb.stiffness == pytest.approx(100.0004))
    _wait_for(lambda: not session.gui.bindings.pending)
    expect(page.locator("#rehab-config")).to_contain_text(
        "Limb stiffness K = 100 N·m/rad", timeout=10000
    )
    expect(page.locator("#rehab-config")).not_to_contain_text("limb.stiffness")


def test_typing_says_one_thing_once_and_a_refusal_stays_under_its_field(open_page) -> None:
    page, session = open_page()
    session.state.edit({"session.torque_limit": 20.0})  # every result passes this flag
    assert session.state.wait_idle(30.0)
    notes = page.locator(".mantine-Notification-root")
    expect(notes).to_have_count(1, timeout=20000)  # that edit's own notification
    page.get_by_role("tab", name="Controller", exact=True).click()
    # typing pauses when no keystroke came for this long: longer than a loaded machine takes
    # between two keystrokes here, so that "100" is one edit
    session.gui.bindings._pause = 2.0
    box = _field(page, "K_P [1/s²]")
    before = len(session.gui.feedback.notes.said)
    box.fill("")  # the field emptied, then typed into before typing pauses
    seen = 0
    for key in "100":
        box.press(key)
        time.sleep(0.15)  # each keystroke runs (live) and is drawn
        seen = max(seen, notes.count())
    _wait_for(lambda: not session.gui.bindings.pending and session.state.wait_idle(1.0))
    assert session.gui.shown.config.controller.kp == 100.0
    expect(notes).to_have_count(1, timeout=10000)  # said once, when typing paused
    expect(notes.first).to_contain_text("Safety limit exceeded")
    assert seen <= 1
    said = [t for t, _ in session.gui.feedback.notes.said[before:]]
    assert said == ["Safety limit exceeded"]  # one edit, one notification
    # a refused value: the notification replaces the last one; the refusal stays by its field
    kd = _field(page, "K_d [s²]")
    kd.fill("")
    kd.press_sequentially("0", delay=20)
    expect(notes.filter(has_text="Value not accepted")).to_have_count(1, timeout=20000)
    expect(notes).to_have_count(1)
    line = page.locator(".rehab-refusal[data-key='controller.kd']")
    expect(line).to_contain_text("K_d: '0' is out of range; allowed: [1e-06, 1000]")
    field_box, line_box = kd.bounding_box(), line.bounding_box()
    assert field_box is not None and line_box is not None
    assert 0 <= line_box["y"] - (field_box["y"] + field_box["height"]) < 20  # right under it
    page.wait_for_timeout(600)  # the notification has come in
    notes.first.locator(".mantine-Notification-closeButton").click()
    expect(notes).to_have_count(0, timeout=10000)
    expect(line).to_be_visible()  # it stays when the notification goes
    kd.fill("")
    kd.press_sequentially("0.6", delay=20)
    expect(line).to_have_count(0, timeout=20000)  # gone once the field takes a value


def test_every_chart_and_the_3d_view_save_as_png(open_page, tmp_path: Path) -> None:
    page, _ = open_page()
    buttons = page.locator("button.rehab-png")
    expect(buttons).to_have_count(14)  # 4 trace charts and 10 convergence charts
    for i, name in ((0, "interaction-torque-F"), (5, "position-error-RMS")):
        with page.expect_download(timeout=20000) as info:
            buttons.nth(i).click()
        path = tmp_path / f"chart{i}.png"
        info.value.save_as(path)
        assert info.value.suggested_filename.startswith(name), info.value.suggested_filename
        image = iio.imread(path)
        canvas = page.locator(".uplot canvas").nth(i)
        width = canvas.evaluate("c => c.width")
        assert image.shape[1] == width and image.shape[0] > canvas.evaluate("c => c.height")
        rgb = image[..., :3].astype(int)
        # the series' colours are in the picture: ILIC's blue and traditional's orange
        for run in ("ilic", "impedance"):
            want = np.array([int(colour(run)[k : k + 2], 16) for k in (1, 3, 5)])
            assert (np.abs(rgb - want).sum(axis=-1) < 40).sum() > 50, run
    with page.expect_download(timeout=30000) as info:
        page.get_by_role("button", name="Save 3D view as PNG", exact=True).click()
    assert info.value.suggested_filename == "rehab-3d-view.png"
    data = Path(info.value.path()).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    view = iio.imread(io.BytesIO(data))
    assert view.ndim == 3 and view.shape[0] > 200 and view.shape[1] > 200
    assert len(np.unique(view.reshape(-1, view.shape[2]), axis=0)) > 50  # a scene, not a blank
