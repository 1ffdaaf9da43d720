"""The dashboard in-process: real viser GUI handles of a connected client, driven from Python.

Setting ``handle.value`` fires the same callbacks a browser edit fires (see VISER.md); each test
then waits for the session's worker and checks the plots, the scene and the status.
"""

from __future__ import annotations

import html
import time

import numpy as np
import pytest
from conftest import membership_shown

from rehab_dashboard.core.config import DEFAULT_RULES, Config
from rehab_dashboard.core.controllers import CONTROLLER_NAMES
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.panel.controls import SHOW_CONTROLLERS
from rehab_dashboard.dashboard.panel.rules import cell_option
from rehab_dashboard.library.scenarios import scenario_config

BOTH_RUNS = ["ilic", "impedance"]


def _trace_data(g) -> list:
    return [h.data for h in g.plots.charts.values()]


def _same(a: list, b: list) -> bool:
    return all(
        len(x) == len(y)
        and all(np.array_equal(u, v, equal_nan=True) for u, v in zip(x, y, strict=True))
        for x, y in zip(a, b, strict=True)
    )


def _settle(session) -> None:
    assert session.state.wait_idle(20.0)


def test_gain_edit_recomputes_and_updates_plots_and_scene(connect) -> None:
    _, s = connect()
    g = s.gui
    before = _trace_data(g)
    g.player.time.value = 0.3
    q_before = g.scene.q
    g.bindings.by_key["controller.kp"].value = 3.0
    _settle(s)
    assert g.shown is not None and g.shown.config.controller.kp == pytest.approx(3.0)
    assert not _same(_trace_data(g), before)
    assert g.scene.q != q_before
    assert "done in" in g.status_text


def test_rule_cell_edit_changes_rules_and_surface(connect) -> None:
    _, s = connect()
    g = s.gui
    g.bindings.by_key["fuzzy.enabled"].value = True
    _settle(s)
    surface = g.rules.surface._plotly_json_str
    g.rules.rows[0].value = cell_option("NB", 3)  # a click selects ΔTTR NB · ΔF̄ PS ...
    assert g.rules.selected == (0, 3)
    g.rules.set_cell("ZE", "ZE", "PB")  # ... and two clicks change ΔTTR ZE · ΔF̄ ZE
    _settle(s)
    assert s.state.config.fuzzy.rules[12] == "PB"
    assert g.rules.selected == (2, 2) and g.rules.rows[2].options[2] == cell_option("PB", 2)
    assert "3px solid #ffb300" in g.rules.table.content
    assert g.shown is not None and g.shown.config.fuzzy.rules[12] == "PB"
    assert g.rules.surface._plotly_json_str != surface
    assert "PB" in g.rules.table.content
    g.rules.reset.value = True  # the button's click
    _settle(s)
    assert s.state.config.fuzzy.rules == tuple(DEFAULT_RULES)
    assert g.rules.rows[2].options[2] == cell_option("ZE", 2) and g.rules.selected == (2, 2)


def test_refused_value_is_put_back_and_keeps_the_last_good_result(connect) -> None:
    _, s = connect()
    g = s.gui
    good = g.shown
    kd = g.bindings.by_key["controller.kd"]
    kd.value = "0"  # K_d must be > 0
    assert kd.value == "0.5"
    assert "not accepted" in g.status_text and "controller.kd" in g.status_text
    assert "data-kind='error'" in g.status_text
    _settle(s)
    assert g.shown is good


def test_diverging_gain_shows_red_status_and_keeps_the_last_good_result(connect) -> None:
    _, s = connect()
    g = s.gui
    good = g.shown
    plot = _trace_data(g)
    kp = g.bindings.by_key["controller.kp"]
    kp.value = "5000"
    _settle(s)
    assert "data-kind='diverged'" in g.status_text and "diverged at iteration 1" in g.status_text
    assert g.shown is good and _same(_trace_data(g), plot)
    # The edit is rolled back, in the config and in the field: they describe the shown result.
    assert s.state.config == good.config and kp.value == "10"
    assert "K_P = 10" not in g.config_note.content  # the preset's own value
    g.bindings.by_key["session.seed"].value = "3"  # a later edit runs without the bad gain
    _settle(s)
    assert g.shown is not good and "done in" in g.status_text
    assert g.shown.config.controller.kp == 10 and g.shown.config.session.seed == 3
    assert "; Seed = 3</div>" in g.config_note.content  # by its label


def test_preset_loads_a_scenario_into_every_widget(connect) -> None:
    _, s = connect()
    g = s.gui
    g.preset.value = "recovering-patient"
    _settle(s)
    b = g.bindings.by_key
    assert b["limb.recovery"].value == "0.3"
    assert not b["limb.recovery"].disabled and b["limb.rom"].disabled
    assert b["session.iterations"].value == "12"
    assert b["fuzzy.enabled"].value is True
    assert g.player.iteration.max == 12
    assert g.shown is not None and g.shown.config.scenario == "recovering-patient"
    k, ilic_ttr = g.plots.convergence[4].data[0], g.plots.convergence[4].data[1]
    assert np.isfinite(ilic_ttr).sum() >= 12  # a point per iteration (and the cursor's two)
    assert np.nanmax(k) == 12


def test_iteration_slider_and_time_scrubber_move_plots_and_scene(connect) -> None:
    _, s = connect()
    g = s.gui
    rms = g.plots.convergence[1]
    before = rms.data
    g.player.iteration.value = 6
    assert g.plots.heading_text.startswith("iteration k = 6")
    assert "iteration k = 6" in g.plots.heading.content
    # the convergence charts' cursor moved to k = 6, the measures did not change
    after = rms.data
    drawn = np.isfinite(after[-1])
    assert drawn.sum() == 2 and np.all(after[0][drawn] == 6)
    measures = [np.unique(np.stack([d[0], y]), axis=1) for d in (before, after) for y in d[1:-1]]
    half = len(measures) // 2
    for b, a in zip(measures[:half], measures[half:], strict=True):
        assert np.array_equal(b, a, equal_nan=True)
    trace = g.shown.ilic.iterations[5].trace
    f_chart = g.plots.charts["F"].data
    assert np.nanmax(f_chart[1]) == pytest.approx(trace.F[:, 0].max())
    g.player.time.value = 0.42
    assert g.scene.q == pytest.approx(tuple(trace.q[420]))
    x, now = g.plots.charts["F"].data[0], g.plots.charts["F"].data[-1]
    drawn = np.isfinite(now)
    assert drawn.sum() == 2 and np.allclose(x[drawn], 0.42)


def test_play_runs_the_time_and_pause_stops_it(connect, wait_until) -> None:
    _, s = connect()
    g = s.gui
    g.player.speed.value = 2.0
    g.player.buttons.value = "Play"
    assert g.player.playing
    wait_until(lambda: g.player.t > 0.2, timeout=5.0)
    q = g.scene.q
    wait_until(lambda: g.scene.q != q, timeout=5.0)
    g.player.buttons.value = "Pause"
    assert not g.player.playing
    t = g.player.t
    time.sleep(0.3)
    assert g.player.t == pytest.approx(t)


def test_playback_runs_through_iterations(connect, wait_until) -> None:
    _, s = connect()
    g = s.gui
    g.player.speed.value = 2.0
    g.player.time.value = 0.9
    g.player.buttons.value = "Play"
    wait_until(lambda: g.player.k == 2, timeout=5.0)
    g.player.buttons.value = "Pause"
    assert g.plots.heading_text.startswith("iteration k = 2")


def test_show_one_controller(connect) -> None:
    _, s = connect()
    g = s.gui
    g.show.value = "ILIC"
    names = {s["label"] for s in g.plots.charts["F"].series}
    assert "traditional" not in names and "ILIC" in names
    assert len(g.plots.charts["F"].data) == len(g.plots.charts["F"].series)
    assert not g.scene.other_j1.visible


def test_link_length_resizes_the_robot(connect) -> None:
    _, s = connect()
    g = s.gui
    g.bindings.by_key["robot.l1"].value = 0.7
    _settle(s)
    assert g.scene.links[0].dimensions[0] == pytest.approx(0.7)


def test_two_clients_keep_separate_sessions(connect) -> None:
    _, a = connect()
    _, b = connect()
    a.gui.bindings.by_key["controller.kp"].value = 20.0
    b.gui.bindings.by_key["limb.stiffness"].value = 100
    _settle(a)
    _settle(b)
    assert a.state.config.controller.kp == pytest.approx(20.0)
    assert b.state.config.controller.kp == pytest.approx(10.0)
    assert a.state.config.limb.stiffness == pytest.approx(30.0)
    assert b.state.config.limb.stiffness == pytest.approx(100.0)
    assert a.gui.bindings.by_key["controller.kp"] is not b.gui.bindings.by_key["controller.kp"]


def test_a_new_tab_starts_from_the_server_config(connect, dashboard: Dashboard, wait_until) -> None:
    client, a = connect()
    a.gui.bindings.by_key["controller.kp"].value = 20.0
    _settle(a)
    client.close()
    wait_until(lambda: a.client.client_id not in dashboard.sessions)
    _, b = connect()
    assert b.state.config == dashboard.config


def test_one_update_stays_under_200_kb_on_the_wire(connect) -> None:
    client, s = connect()
    time.sleep(0.3)
    start = client.bytes_received
    s.gui.bindings.by_key["controller.rho"].value = 12.0
    _settle(s)
    time.sleep(0.3)
    sent = client.bytes_received - start
    assert 0 < sent < 200_000, sent


def test_extension_tabs_get_client_state_tabs_and_the_notifier(
    warmed: Config, wire_client, wait_until
) -> None:
    calls = []

    def add_tab(client, state, tabs, notes) -> None:
        with tabs.add_tab("Sessions"):
            client.gui.add_markdown("saved sessions")
        calls.append((client, state, notes))

    d = Dashboard(warmed, port=0, extensions=[add_tab])
    try:
        wire_client(d.ws_url)
        session = wait_until(lambda: next(iter(d.sessions.values()), None), timeout=20.0)
        assert calls == [(session.client, session.state, session.gui.notes)]
        assert session.gui.feedback.notes is session.gui.notes  # one slot for the whole tab
    finally:
        d.stop()


def test_one_iteration_session_keeps_the_slider_on_iteration_1(connect) -> None:
    _, s = connect()
    g = s.gui
    g.bindings.by_key["session.iterations"].value = 1
    _settle(s)
    assert g.shown is not None and g.shown.config.session.iterations == 1
    assert g.player.iteration.disabled
    g.player.iteration.value = 2  # the slider's max is 2 (viser needs min < max)
    assert g.player.iteration.value == 1 and g.player.k == 1
    title = g.plots.heading_text
    assert title.startswith("iteration k = 1") and "no data" not in title
    assert g.scene.q is not None
    g.bindings.by_key["session.iterations"].value = 5
    _settle(s)
    assert not g.player.iteration.disabled and g.player.iteration.max == 5


def test_reset_to_preset_undoes_edits_of_the_selected_scenario(connect) -> None:
    _, s = connect()
    g = s.gui
    kp = g.bindings.by_key["controller.kp"]
    start = kp.value
    assert g.preset.value == "paper-variable-force"
    kp.value = 3.0
    _settle(s)
    g.preset.value = "paper-variable-force"  # picking the same preset changes nothing ...
    assert kp.value == "3"
    assert g.reset_preset.order > g.preset.order  # ... the button next to it reloads it
    g.reset_preset.value = True  # the button's click
    _settle(s)
    assert kp.value == start
    assert s.state.config == scenario_config("paper-variable-force")
    assert g.shown is not None and g.shown.config == s.state.config


def test_a_loaded_session_shows_its_scenario_in_the_preset_dropdown(connect) -> None:
    _, s = connect()
    g = s.gui
    loads = []
    s.state.on_config(loads.append)
    config = scenario_config("paper-constant-force").with_overrides({"controller.kp": 7.0})
    s.state.load(config)  # as the Sessions tab does
    _settle(s)
    assert g.preset.value == "paper-constant-force"
    assert loads == [config]  # showing it loaded nothing more
    assert s.state.config == config
    assert g.bindings.by_key["controller.kp"].value == "7"


def test_a_gain_edit_draws_the_control_surface_once(connect, monkeypatch) -> None:
    import rehab_dashboard.dashboard.panel.rules as rules_module

    _, s = connect()
    g = s.gui
    calls: list[str] = []
    real = rules_module.surface_figure

    def counted(*args, **kwargs):
        calls.append("surface")
        return real(*args, **kwargs)

    monkeypatch.setattr(rules_module, "surface_figure", counted)
    g.bindings.by_key["controller.kp"].value = 4.0
    _settle(s)
    assert len(calls) == 1, calls
    calls.clear()
    surface = g.rules.surface._plotly_json_str
    g.rules.set_cell("ZE", "ZE", "PB")
    assert calls[:1] == ["surface"]  # adaptation off: a rule edit redraws the surface at once
    assert g.rules.surface._plotly_json_str != surface
    _settle(s)


def test_serve_refuses_an_unresolvable_host_at_once(capsys) -> None:
    import threading

    from rehab_dashboard.cli.main import main

    codes: list[int] = []
    # On a thread, so that a hang in viser's port search fails the test instead of blocking it.
    run = threading.Thread(
        target=lambda: codes.append(main(["serve", "--host", "999.1.1.1", "--port", "0"])),
        daemon=True,
    )
    run.start()
    run.join(30.0)
    assert codes == [2]
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("rehab-dashboard: error: --host: '999.1.1.1' cannot be resolved: ")
    assert "use an address of this machine, e.g. 127.0.0.1 or 0.0.0.0" in err
    assert "allowed: 127.0.0.1, 0.0.0.0, :: or this machine's own addresses" in err


def test_serve_says_when_the_port_asked_for_is_busy(warmed: Config) -> None:
    import io
    import signal
    import socket

    from rehab_dashboard.dashboard.app import serve

    out = io.StringIO()
    served: list[int] = []

    def ready(d: Dashboard) -> None:
        served.append(d.port)
        signal.raise_signal(signal.SIGINT)  # serve's handler stops it

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert serve(warmed, port=port, out=out, ready=ready) == 0
    assert served and served[0] != port
    assert f"port {port} is in use; serving on {served[0]}" in out.getvalue()


def test_serve_says_it_prepares_the_simulation_and_when_it_compiled(
    warmed: Config, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A first start compiles the kernels (about a minute, with nothing else on the screen):
    serve says so before it starts, and after a start that compiled (``core.jit.compiled_here``
    grew), that later ones reuse it; a start that found them all in numba's cache says nothing
    more."""
    import importlib
    import io
    import itertools
    import signal

    from rehab_dashboard.dashboard.app import serve

    serve_module = importlib.import_module("rehab_dashboard.dashboard.app.serve")

    def run() -> list[str]:
        out = io.StringIO()
        assert (
            serve(warmed, port=0, out=out, ready=lambda d: signal.raise_signal(signal.SIGINT)) == 0
        )
        return out.getvalue().splitlines()

    lines = run()  # the kernels are loaded: no word of compiling
    assert lines[0].startswith("rehab-dashboard: preparing the simulation (the first start")
    assert [i for i, line in enumerate(lines) if " serving " in line] == [1]
    assert not any("compiled in" in line for line in lines)
    misses = itertools.count(7)  # one machine code compiled during the warm-up
    monkeypatch.setattr(serve_module, "compiled_here", lambda: next(misses))
    lines = run()
    assert lines[1].startswith("rehab-dashboard: compiled in ")
    assert lines[1].endswith(" s; later starts reuse it")
    assert " serving " in lines[2]


def test_a_late_busy_timer_never_covers_the_result(connect, monkeypatch) -> None:
    """The "computing…" timer of a finished computation must not overwrite its "done" status."""
    _, s = connect()
    g = s.gui
    g.bindings.by_key["controller.kp"].value = 4.0
    _settle(s)
    assert "done in" in g.status_text
    monkeypatch.setattr(type(s.state), "busy", property(lambda self: True))
    g._show_busy(g._rendered - 1)  # the timer started before the result arrived
    assert "done in" in g.status_text
    g._show_busy(g._rendered)  # a computation still running after that result: say so
    assert "computing" in g.status_text


def test_fis_upload_sets_rules_and_terms_and_a_bad_one_is_refused(connect) -> None:
    from test_fis import MATLAB_FIS

    from rehab_dashboard.library.fis import fis_text, fis_values

    _, s = connect()
    g = s.gui
    membership = membership_shown(g)
    g.files.open_fis("clinic.fis", MATLAB_FIS.encode())
    _settle(s)
    fuzzy = s.state.config.fuzzy
    assert fuzzy.fis == "clinic.fis" and fuzzy.ttr_centres[0] == pytest.approx(-0.9)
    assert g.rules.rows[0].options[1] == cell_option(fuzzy.rules[1], 1) == cell_option("NB", 1)
    assert membership_shown(g) != membership
    # the .fis the tab downloads is the uploaded system
    assert fis_text(fuzzy) == fis_text(Config().with_overrides(fis_values(MATLAB_FIS)).fuzzy)
    g.files.open_fis("sugeno.fis", MATLAB_FIS.replace("'mamdani'", "'sugeno'").encode())
    assert "Sugeno" in g.status_text
    assert s.state.config.fuzzy == fuzzy  # what the user had is kept


def test_urdf_upload_sets_the_robot_and_draws_it(connect) -> None:
    from test_urdf import arm_urdf

    _, s = connect()
    g = s.gui
    assert g.scene.urdf is None
    g.files.open_urdf("mine.urdf", arm_urdf(m=(2.0, 0.8)).encode())
    _settle(s)
    robot = s.state.config.robot
    assert robot.m1 == pytest.approx(2.0) and robot.l1 == pytest.approx(0.42)
    assert robot.urdf == "mine.urdf"
    assert g.scene.urdf is not None
    assert not g.scene.links[0].visible and g.scene.upper.visible and g.scene.torque.visible
    assert g.shown is not None and g.shown.config.robot.m1 == pytest.approx(2.0)
    g.player.time.value = 0.4
    assert g.scene.q == pytest.approx(tuple(g.shown.ilic.iterations[g.player.k - 1].trace.q[400]))
    g.files.open_urdf("bad.urdf", arm_urdf(types=("revolute", "prismatic")).encode())
    assert "prismatic" in g.status_text
    assert s.state.config.robot == robot


def test_plotly_figures_follow_the_first_result_by_a_pause(warmed: Config) -> None:
    """plotly's 4.8 MB script must not travel with the page's first result: the figures that
    bring it come PLOTLY_AFTER_S later (the uPlot charts are drawn by then)."""
    from conftest import WireClient, wait_until

    from rehab_dashboard.dashboard.panel.later import PLOTLY_AFTER_S

    d = Dashboard(warmed, port=0, extensions=())
    client = WireClient(d.ws_url)
    try:
        session = wait_until(lambda: next(iter(d.sessions.values()), None), timeout=20.0)
        g = wait_until(lambda: session.gui if session.gui.shown is not None else None)
        shown_at = time.monotonic()
        assert not g.plots_added and g.rules.surface is None
        assert g.plots.convergence[1].data[0].size > 2  # the uPlot charts came with the result
        wait_until(lambda: g.plots_added, timeout=PLOTLY_AFTER_S + 10.0)
        assert time.monotonic() - shown_at >= PLOTLY_AFTER_S - 0.5
        assert g.rules.surface is not None and g.rules.membership is not None
        g.rules.set_cell("ZE", "ZE", "PB")  # and the figures follow edits from then on
        before = g.rules.surface._plotly_json_str
        g.rules.set_cell("ZE", "ZE", "NB")
        assert g.rules.surface._plotly_json_str != before
    finally:
        client.close()
        d.stop()


def test_show_switches_every_label_colour_and_column(connect) -> None:
    """Each Show mode draws its controllers' names in their colours; switching back and forth
    never leaves the names or colours of the mode before (the charts keep their options only
    while what they draw is the same)."""
    from rehab_dashboard.reporting.style import colour, run_name

    _, s = connect()
    g = s.gui
    for mode, names in (("ILIC", ["ilic"]), ("traditional", ["impedance"]), ("both", BOTH_RUNS),
                        ("traditional", ["impedance"]), ("ILIC", ["ilic"])):  # fmt: skip
        g.show.value = mode
        want = [(run_name(n), colour(n)) for n in names]
        for handle in (g.plots.charts["tau"], g.plots.convergence[2]):
            got = [(x["label"], x["stroke"]) for x in handle.series[1:-1]]
            assert got == want, (mode, got)
            assert len(handle.data) == len(handle.series)
        card = g.summary.content
        head = card.split("<table")[1].split("</tr>")[0]
        assert [f">{run_name(n)}<" in head for n in BOTH_RUNS] == [n in names for n in BOTH_RUNS]
        comparison = card.split("id='rehab-verdict-comparison'")[1].split("</div>")[0]
        if len(names) == 1:  # a hidden controller is not compared with
            assert "is hidden (Controller ▸ Show: both, to compare)" in comparison
        else:
            assert "Against traditional control: ILIC's torque error is" in comparison


def test_the_status_line_names_a_danger_by_what_is_on_screen(connect) -> None:
    """A safety flag passed by a controller that Show hides is still said, and said to be
    hidden: the line never reads as a verdict on the traces drawn."""
    _, s = connect()
    g = s.gui
    s.state.edit({"session.torque_limit": 20.0, "controller.kp": 100.0})
    _settle(s)
    over = [
        n for n, run in g.shown.runs.items() if any(m.torque_limit_exceeded for m in run.metrics)
    ]
    assert over, "the edit was meant to pass the safety flag"
    for mode in ("ILIC", "traditional", "both", "ILIC"):
        g.show.value = mode
        text = html.unescape(g.status_text)
        assert "safety limit exceeded" in text
        named = text.split("safety limit exceeded: ")[1].split(" |τ|")[0]
        hidden = [n for n in BOTH_RUNS if n not in SHOW_CONTROLLERS[mode]]
        first = next(n for n in sorted(over, key=lambda n: n in hidden))
        want = CONTROLLER_NAMES[first] + (" (not shown)" if first in hidden else "")
        assert named == want, (mode, text)


def _control(g, key: str):
    return next(c for c in g.bindings.controls if g.bindings.by_key[key] in c.handles)


def test_typing_says_one_thing_once_typing_pauses(connect) -> None:
    """Each keystroke of "100" runs (live) and is drawn, but only the finished edit is
    announced, in the tab's one notification slot."""
    _, s = connect()
    g = s.gui
    s.state.edit({"session.torque_limit": 20.0})  # every result is over this safety flag
    _settle(s)
    said = len(g.feedback.notes.said)
    kp = _control(g, "controller.kp")
    for text in ("1", "10", "100"):
        g.edits.edit({"controller.kp": text}, kp, True)  # a keystroke, as the browser sends it
        _settle(s)
        assert g.shown.config.controller.kp == float(text)  # drawn at once
        assert "safety limit exceeded" in g.status_text
    assert len(g.feedback.notes.said) == said  # nothing announced while typing
    g.edits.edit({"controller.kp": "100"}, kp, False)  # typing paused: the same value, for good
    _settle(s)
    assert g.feedback.notes.said[said:] == [("Safety limit exceeded", s.state.outcome.message)]


def test_a_refusal_stays_under_its_field_until_it_takes_a_value(connect) -> None:
    _, s = connect()
    g = s.gui
    kd = _control(g, "controller.kd")
    g.edits.edit({"controller.kd": "0"}, kd, False)
    note = g.bindings.refusals["controller.kd"]
    assert "⚠ K_d: '0' is out of range" in note  # the field's label and the text typed
    assert "allowed: [1e-06, 1000] (controller.kd)" in note
    assert g.feedback.notes.said[-1][0] == "Value not accepted"
    g.edits.edit({"controller.kp": "12"}, _control(g, "controller.kp"), False)  # another field
    _settle(s)
    assert "controller.kd" in g.bindings.refusals  # still there
    g.edits.edit({"controller.kd": "0.6"}, kd, False)
    _settle(s)
    assert "controller.kd" not in g.bindings.refusals and s.state.config.controller.kd == 0.6
