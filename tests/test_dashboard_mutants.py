"""Tests written for the dashboard's mutants (``tools/mutation.py --package dashboard``) that the
rest of the fast suite let live.

Each checks what a person reads or sees (a status or refusal line, a summary card's note, the
rule table, the player, the picture saved) against a second computation: the card's own numbers,
the .fis text, the widget read back; none pins the mutated line's text.
"""

from __future__ import annotations

import io
import logging
import re
import threading
import time
from pathlib import Path

import imageio.v3 as iio
import msgspec
import numpy as np
import pytest
from conftest import WireClient, wait_until
from test_dashboard_fis_system import _seen

from rehab_dashboard.core.config import SCENARIOS, Config, ConfigError
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.panel.exports import VIEW_MAX_PX, view_png
from rehab_dashboard.dashboard.panel.later import LaterPlots
from rehab_dashboard.dashboard.panel.notices import Guard, Notifier
from rehab_dashboard.dashboard.panel.player import Player
from rehab_dashboard.dashboard.panel.rules_system import rule_grid, system_table_html
from rehab_dashboard.dashboard.panel.status import check_window
from rehab_dashboard.dashboard.panel.summary import config_line, result_line, summary_html
from rehab_dashboard.dashboard.server import recall
from rehab_dashboard.dashboard.server.address import check_host
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.library.fis import fis_system
from rehab_dashboard.library.replay import SESSION_PERIOD
from rehab_dashboard.library.scenarios import scenario_config

ROOT = Path(__file__).resolve().parents[1]


def _settle(session) -> None:
    assert session.state.wait_idle(20.0)


# -- the sidebar ----------------------------------------------------------------------------
def test_the_start_preset_is_offered_once_among_the_presets(connect) -> None:
    """The dashboard started from a shipped preset lists every preset once, that one selected."""
    _, s = connect()
    options = list(s.gui.preset.options)
    assert sorted(options) == sorted(SCENARIOS) and len(options) == len(set(options))
    assert s.gui.preset.value == s.state.config.scenario


# -- the summary card -------------------------------------------------------------------------
def _card_ttr(card: str) -> dict[str, str]:
    """The TTR the card prints for each run, by the column's heading."""
    rows = _seen(card).rows
    head = rows[0][1:]
    ttr = next(r for r in rows if r and r[0].startswith("TTR"))
    return dict(zip(head, ttr[1:], strict=True))


@pytest.mark.parametrize("scenario", ["paper-variable-force", "paper-constant-force"])
def test_the_ttr_note_names_exactly_the_runs_whose_printed_ttr_is_above_one(
    warmed: Config, scenario: str
) -> None:
    result = run_session(scenario_config(scenario).with_overrides({"session.iterations": 2}))
    for k in (1, 2):
        card = summary_html(result, k, tuple(result.runs))
        printed = _card_ttr(card)
        above = {name: v for name, v in printed.items() if float(v) > 1.0}
        note = re.search(r"TTR above 1 \(([^)]*)\)", card)
        if not above:
            assert note is None, (k, printed)
            continue
        assert note is not None
        assert note.group(1).split(", ") == [f"{n} {v}" for n, v in above.items()]
    # the case the check is about: a run at 1.000 and below it are not named
    assert any(
        float(v) <= 1.0 for v in _card_ttr(summary_html(result, 2, tuple(result.runs))).values()
    )


def test_the_line_under_the_status_names_the_edits_of_the_result_on_screen(warmed: Config) -> None:
    base = scenario_config("paper-constant-force")
    result = run_session(base.with_overrides({"session.iterations": 1, "controller.kp": 7}))
    line = result_line(result, base)
    assert line == config_line(result.config, base)
    assert "no result yet" not in line and "= 7" in line and "paper-constant-force" in line
    assert "no result yet" in result_line(None, base)


# -- the spasm window's refusal ---------------------------------------------------------------
def test_a_spasm_window_leaving_the_period_names_the_field_being_edited() -> None:
    config = Config().with_overrides({"limb.spasm_start": 0.8, "limb.spasm_duration": 0.3})
    start, duration = config.limb.spasm_start, config.limb.spasm_duration
    with pytest.raises(ConfigError) as moved:
        check_window(config, {"limb.spasm_start": start})
    message = str(moved.value)
    assert message.startswith("limb.spasm_start: 0.8 is out of range")
    assert message.endswith(f"allowed: [0, {SESSION_PERIOD - duration:.12g}]")
    with pytest.raises(ConfigError) as longer:
        check_window(config, {"limb.spasm_duration": duration})
    message = str(longer.value)
    assert message.startswith("limb.spasm_duration: 0.3 is out of range")
    assert message.endswith(f"allowed: [0, {SESSION_PERIOD - start:.12g}]")


# -- the player -------------------------------------------------------------------------------
def _player(server, **callbacks) -> tuple[Player, Notifier]:
    notes = Notifier(server)
    player = Player(
        server.gui,
        iterations=callbacks.pop("iterations", 5),
        on_iteration=callbacks.pop("on_iteration", lambda k: None),
        on_time=callbacks.pop("on_time", lambda t, playing: None),
        guard=Guard(notes),
    )
    return player, notes


def test_a_frame_that_fails_pauses_the_playback_and_is_said_once(server) -> None:
    frames: list[float] = []

    def broken(t: float, playing: bool) -> None:
        frames.append(t)
        raise RuntimeError("the scene went")

    player, notes = _player(server, on_time=broken)
    try:
        player.play()
        wait_until(lambda: notes.said, timeout=5.0)
        time.sleep(0.3)  # 7 frames' time at 25 frames/s
        assert not player.playing
        assert len(frames) == 1 and notes.said == [("Failed", "RuntimeError: the scene went")]
    finally:
        player.close()


def test_fewer_iterations_clamp_the_slider_without_showing_another_iteration(server) -> None:
    shown: list[int] = []
    player, _ = _player(server, iterations=8, on_iteration=shown.append)
    try:
        player.iteration.value = 6
        assert shown == [6]
        player.set_iterations(3)
        assert player.iteration.value == 3 and player.iteration.max == 3 and player.k == 3
        assert shown == [6]  # the dashboard draws the new result's iteration itself
    finally:
        player.close()


# -- the plotly figures added later -----------------------------------------------------------
def test_the_plotly_figures_come_soon_after_the_first_result_not_at_the_latest(server) -> None:
    added = threading.Event()
    later = LaterPlots(threading.RLock(), guard=Guard(Notifier(server)), after_s=0.05, latest_s=30)
    later.adders.append(added.set)
    try:
        assert not added.wait(0.2)  # no result yet: nothing
        later.result_sent()
        assert added.wait(5.0) and wait_until(lambda: later.done, timeout=5.0)
    finally:
        later.cancel()


# -- a value still being typed ----------------------------------------------------------------
def test_the_same_value_typed_again_stays_tentative_until_typing_pauses(warmed: Config) -> None:
    """ "12" then "12." (the same number, still typing): the result of 12 is shown, but a later
    roll-back goes to the value before typing began until typing pauses on it."""
    state = SessionState(warmed, debounce_s=0.01)
    try:
        assert state.wait_idle(20.0)
        before = state.result
        state.edit({"controller.kp": 12}, live=True)
        assert state.wait_idle(10.0)
        live = state.outcome
        assert live is not None and live.ok and state.result is before
        state.edit({"controller.kp": 12}, live=True)  # a keystroke that keeps the number
        assert state.result is before
        state.edit({"controller.kp": 12})  # typing paused
        assert state.result is live.result
    finally:
        state.close()


# -- the server's address ---------------------------------------------------------------------
def test_an_address_not_of_this_machine_is_refused_naming_it_once() -> None:
    with pytest.raises(ConfigError) as refused:
        check_host("192.0.2.1")  # TEST-NET-1: never an address of this machine
    message = str(refused.value)
    assert message.startswith("--host: '192.0.2.1' is not an address of this machine")
    assert message.count("192.0.2.1") == 1


# -- a tab's work kept on the server ----------------------------------------------------------
class _Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def monotonic(self) -> float:
        return self.now


def test_a_tabs_work_is_kept_as_long_as_the_readme_says(monkeypatch, warmed: Config) -> None:
    """README: "kept on the server for the 256 most recent tabs, 12 hours, in memory"."""
    text = " ".join(ROOT.joinpath("README.md").read_text(encoding="utf-8").split())
    m = re.search(
        r"kept on the server for the (\d+) most recent tabs, (\d+) hours, in memory", text
    )
    assert m, "the README's sentence on what a tab finds again"
    tabs, hours = int(m.group(1)), float(m.group(2))
    clock = _Clock()
    monkeypatch.setattr(recall, "time", clock)
    kept = recall.Recall()
    memory = recall.TabMemory(config=warmed)
    kept.put("teacher", "a", memory)
    kept.put("teacher", "b", memory)
    clock.now += hours * 3600.0 - 0.5
    assert kept.get("teacher", "a") is memory
    clock.now += 1.0
    assert kept.get("teacher", "b") is None
    for i in range(tabs + 1):
        kept.put("teacher", str(i), memory)
    assert len(kept) == tabs and kept.get("teacher", "0") is None


# -- the rule table of a general system -------------------------------------------------------
_FIS = """[System]
Name='mixed'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules={n}
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='Error'
Range=[-1 1]
NumMFs=3
MF1='neg':'trimf',[-2 -1 0]
MF2='zero':'trimf',[-1 0 1]
MF3='pos':'trimf',[0 1 2]

[Input2]
Name='Rate'
Range=[-1 1]
NumMFs=2
MF1='down':'trimf',[-2 -1 1]
MF2='up':'trimf',[-1 1 2]

[Output1]
Name='Push'
Range=[-1 1]
NumMFs=3
MF1='left':'trimf',[-2 -1 0]
MF2='none':'trimf',[-1 0 1]
MF3='right':'trimf',[0 1 2]

[Rules]
{rules}
"""

_RULES = (
    "1 1, 1 (1) : 1",
    "2 2, 2 (1) : 2",  # an OR rule in its cell
    "3 1, 3 (1) : 1",
    "2 2, 3 (1) : 2",  # a second rule on cell zero · up, an OR: listed under the table
    "1 0, 2 (1) : 1",  # a "don't care": listed
    "3 2, 1 (1) : 1",
)


def test_a_general_systems_rules_sit_in_their_cells_and_the_rest_is_listed() -> None:
    system = fis_system(_FIS.format(n=len(_RULES), rules="\n".join(_RULES)))
    seen = _seen(system_table_html(system))
    head, *body = seen.rows
    assert head == ["Error\\Rate", "down", "up"]  # the corner names input 1, then input 2
    assert [row[0] for row in body] == ["neg", "zero", "pos"]
    # from the file's text: the first rule on each (row, column) pair is that cell's
    firsts: dict[tuple[int, int], tuple[str, bool]] = {}
    listed = []
    for n, line in enumerate(_RULES):
        a, b, out, kind = map(int, re.fullmatch(r"(\d) (\d), (\d) \(1\) : (\d)", line).groups())
        if a and b and (a, b) not in firsts:
            firsts[(a, b)] = (["left", "none", "right"][out - 1], kind == 2)
        else:
            listed.append(n)
    for i, row in enumerate(body, start=1):
        for j, cell in enumerate(row[1:], start=1):
            name, is_or = firsts.get((i, j), ("·", False))
            assert cell == name + ("OR" if is_or else ""), (i, j, cell)
    assert [int(item.split(":")[0][1:]) - 1 for item in seen.items] == listed
    second = seen.items[0]
    assert second == "R4: if Error is zero or Rate is up then Push is right"
    assert seen.items[1] == "R5: if Error is neg then Push is none"
    cells, others = rule_grid(system)
    assert len(cells) + len(others) == len(_RULES)


# -- the controls -----------------------------------------------------------------------------
def test_a_control_once_bound_cannot_be_rebound(server, warmed: Config) -> None:
    """A control's widgets and its read and write functions are read by callbacks on several
    threads: changing one after it is bound is refused."""
    import dataclasses

    from rehab_dashboard.dashboard.panel.bindings import Bindings

    edits: list[tuple] = []
    b = Bindings(lambda *edit: edits.append(edit), guard=Guard(Notifier(server)))
    control = b.simple("controller.kp", b.number(server.gui, "controller.kp", warmed))
    assert float(control.read()["controller.kp"]) == warmed.controller.kp
    with pytest.raises(dataclasses.FrozenInstanceError):
        control.read = lambda: {}  # type: ignore[misc]


# -- the 3D view ------------------------------------------------------------------------------
def test_a_torque_arcs_arrowhead_points_along_the_sweep_and_is_symmetric() -> None:
    from rehab_dashboard.dashboard.scene.geometry import torque_arc

    centre = np.array([0.2, -0.1])
    for torque in (0.3, -0.3, 1.0, -2.0):
        arc = torque_arc(centre, 0.4, torque, 1.0, 0.13)
        shaft, head = arc[:-2], arc[-2:]
        tip = shaft[-1, 1]
        assert np.allclose(head[:, 0], tip)  # both strokes start at the tip
        radial = (tip - centre) / np.linalg.norm(tip - centre)
        forward = np.array([-radial[1], radial[0]])  # the arc's direction at its tip
        forward *= np.sign(forward @ (tip - shaft[-1, 0]))  # the way it was going
        barbs = head[:, 1] - tip
        assert np.all(barbs @ forward < 0.0), torque  # the strokes go back from the tip
        lengths = np.linalg.norm(barbs, axis=1)
        assert lengths[0] == pytest.approx(lengths[1], rel=1e-9)
        assert 0.0 < lengths[0] < 0.13  # shorter than the arc's radius
        # mirror images about the arc's direction at the tip
        assert barbs[0] @ radial == pytest.approx(-(barbs[1] @ radial), rel=1e-9)
        assert barbs[0] @ forward == pytest.approx(barbs[1] @ forward, rel=1e-9)


def _world(handles) -> np.ndarray:
    """Where the origin of the last of ``handles`` (a chain of parent to child nodes) is, in the
    frame of the first's parent, composed from each node's position and wxyz."""
    from scipy.spatial.transform import Rotation

    pos, rot = np.zeros(3), Rotation.identity()
    for h in handles:
        pos = pos + rot.apply(np.asarray(h.position, dtype=float))
        w, x, y, z = h.wxyz
        rot = rot * Rotation.from_quat([x, y, z, w])
    return pos


def test_the_cuffs_sit_on_the_limb_and_their_straps_reach_the_robots_links(
    server, warmed: Config
) -> None:
    from rehab_dashboard.dashboard.scene.arm import ArmScene

    scene = ArmScene(server.scene, warmed.robot)
    scene.show_time(0.0)
    for cuff, segment, length in zip(
        scene.cuffs, (scene.upper, scene.fore), (warmed.robot.l1, warmed.robot.l2), strict=True
    ):
        # the limb segment is a cylinder centred on its axis; the cuff on that axis, within it
        assert np.allclose(cuff.position[1:], segment.position[1:])
        assert 0.0 < cuff.position[0] < length
        assert cuff.radius > segment.radius  # around it, not inside it
    for cuff, strap, link in zip(scene.cuffs, scene.straps, scene.links, strict=True):
        # the strap ties the cuff to the robot's link behind it: at the cuff, from the limb's
        # plane to the link's
        x, y, z = strap.position
        depth = strap.dimensions[1]
        assert x == pytest.approx(cuff.position[0]) and z == pytest.approx(cuff.position[2])
        assert z == pytest.approx(link.position[2])
        assert (y - depth / 2, y + depth / 2) == pytest.approx((cuff.position[1], link.position[1]))


def test_the_desired_path_passes_through_the_ghost_arm_over_the_whole_period(
    server, warmed: Config
) -> None:
    """The grey path is the hand's path at q_d(t) over a period: the wire-frame arm at the
    desired pose has its hand on it at every time."""
    from rehab_dashboard.dashboard.scene.arm import ArmScene
    from rehab_dashboard.dashboard.scene.geometry import motion_from_traces

    result = run_session(warmed.with_overrides({"session.iterations": 1}))
    scene = ArmScene(server.scene, warmed.robot)
    scene.set_motion(
        motion_from_traces(result.ilic.iterations[0].trace, None, warmed, 1, spasm=False)
    )
    path = np.asarray(scene.desired_path.points, dtype=float).reshape(-1, 3)
    reach = []
    for t in np.linspace(0.0, 0.95, 12):
        scene.show_time(float(t))
        hand = _world([scene.ghost_j1, scene.ghost_j2, scene.ghost_hand])
        gap = np.min(np.linalg.norm(path - hand, axis=1))
        assert gap < 0.02, (t, gap)
        reach.append(hand)
    assert np.ptp(np.array(reach)[:, 0]) > 0.1  # the ghost did move round the path


def test_the_ground_grid_lies_under_the_robots_foot_and_the_arms_reach(connect, dashboard) -> None:
    """The grid is the floor: at the height of the robot foot's sole, and wide enough to hold
    the foot, the limb's plane and everything the arm can reach."""
    _, s = connect()
    grid = dashboard.server.scene.get_handle_by_name("/ground")
    assert grid is not None
    gx, gy, gz = grid.position
    w, h = grid.width, grid.height
    scene = s.gui.scene
    root = np.asarray(scene.root.position, dtype=float)
    foot = root + np.asarray(scene.base.position, dtype=float)
    fw, fd, ft = scene.base.dimensions
    assert gz == pytest.approx(foot[2] - ft / 2, abs=1e-9)  # the foot stands on it
    reach = scene.robot.l1 + scene.robot.l2
    inside_x = (gx - w / 2, gx + w / 2)
    inside_y = (gy - h / 2, gy + h / 2)
    for x in (foot[0] - fw / 2, foot[0] + fw / 2, root[0] - reach, root[0] + reach):
        assert inside_x[0] < x < inside_x[1], x
    for y in (foot[1] - fd / 2, foot[1] + fd / 2, -0.07 - 0.1, 0.1 + 0.1):  # the arms' planes
        assert inside_y[0] < y < inside_y[1], y


class _RenderingClient(WireClient):
    """A wire client that answers the server's render requests the way a page does: with a PNG
    of the size asked for (transparent, one opaque pixel), after a camera of ``size``."""

    def __init__(self, url: str, size: tuple[int, int]) -> None:
        self.asked: list[tuple[int, int]] = []
        super().__init__(url, image_size=size)

    def received(self, data: bytes | str) -> None:
        assert self._outbox is not None
        for m in self.messages(data):
            if m.get("type") == "GetRenderRequestMessage":
                self.asked.append((m["width"], m["height"]))
                rgba = np.zeros((m["height"], m["width"], 4), dtype=np.uint8)
                rgba[0, 0] = (10, 20, 30, 255)
                buf = io.BytesIO()
                iio.imwrite(buf, rgba, extension=".png")
                reply = {
                    "type": "GetRenderResponseMessage",
                    "payload": buf.getvalue(),
                    "render_uuid": m["render_uuid"],
                }
                self._outbox.put_nowait(msgspec.msgpack.encode(reply))


@pytest.mark.parametrize("size", [(800, 600), (3840, 1600)])
def test_the_saved_3d_view_is_the_pages_own_size_at_most_the_limit(
    dashboard, size: tuple[int, int]
) -> None:
    before = set(dashboard.sessions)
    page = _RenderingClient(dashboard.ws_url, size)
    try:
        new = wait_until(lambda: set(dashboard.sessions) - before, timeout=20.0)
        session = dashboard.sessions[min(new)]
        wait_until(lambda: session.client.camera.image_width == size[0], timeout=10.0)
        picture = iio.imread(io.BytesIO(view_png(session.client, timeout=10.0)), extension=".png")
        w, h = size
        scale = min(1.0, VIEW_MAX_PX / max(w, h))
        assert picture.shape == (int(h * scale), int(w * scale), 3)
        assert max(picture.shape[:2]) <= VIEW_MAX_PX
        assert tuple(picture[0, 0]) == (10, 20, 30) and tuple(picture[-1, -1]) == (255, 255, 255)
    finally:
        page.close()


# -- the 5×5 rule table -----------------------------------------------------------------------
def _outlined(table: str) -> list[tuple[str, str]]:
    """``(row, column)`` labels of the cells drawn outlined as the one being edited."""
    rows = re.findall(r"<tr>(.*?)</tr>", table)
    heads = re.findall(r"<th[^>]*>([^<]*)</th>", rows[0])[-5:]  # after the corner's
    out = []
    for row in rows[1:]:
        label = re.search(r"<th[^>]*>([^<]*)</th>", row).group(1)
        for j, cell in enumerate(re.findall(r"<td style='([^']*)'", row)):
            if "3px solid" in cell:
                out.append((label, heads[j]))
    return out


def test_the_cell_edited_at_first_is_the_centre_of_the_table(connect) -> None:
    """The table opens with ΔTTR ZE · ΔF̄ ZE outlined, the cell *Set* changes."""
    from rehab_dashboard.dashboard.panel.rules import LABELS

    _, s = connect()
    g = s.gui
    assert _outlined(str(g.rules.table.content)) == [("ZE", "ZE")]
    g.rules.setter.value = "PB"  # one click on Set: the outlined cell changes
    _settle(s)
    centre = LABELS.index("ZE") * 5 + LABELS.index("ZE")
    assert s.state.config.fuzzy.rules[centre] == "PB"
    assert s.gui.shown is not None and s.gui.shown.config.fuzzy.rules[centre] == "PB"


def test_redrawing_the_rule_tab_redraws_its_surface_unless_told_not_to(connect) -> None:
    import json

    _, s = connect()
    g = s.gui
    wait_until(lambda: g.rules.surface is not None)
    before = json.loads(g.rules.surface._plotly_json_str)["data"][0]["z"]
    cfg = s.state.config
    rules = ["PB"] * 25
    g.rules.render(rules, g.shown, 2, cfg.fuzzy, surface=False)
    assert json.loads(g.rules.surface._plotly_json_str)["data"][0]["z"] == before
    g.rules.render(rules, g.shown, 2, cfg.fuzzy)
    after = json.loads(g.rules.surface._plotly_json_str)["data"][0]["z"]
    assert after != before  # every cell PB: another surface


# -- the start URDF -----------------------------------------------------------------------------
def test_a_start_urdf_that_cannot_be_drawn_is_logged_with_its_reason(
    warmed: Config, tmp_path: Path, caplog
) -> None:
    gone = tmp_path / "gone.urdf"
    start = warmed.with_overrides({"robot.urdf": str(gone)})
    d = Dashboard(start, port=0, extensions=(), plotly_after_s=0.0)
    page = None
    try:
        with caplog.at_level(logging.WARNING, logger="rehab_dashboard.dashboard.panel.files"):
            before = set(d.sessions)
            page = WireClient(d.ws_url)
            new = wait_until(lambda: set(d.sessions) - before, timeout=20.0)
            session = d.sessions[min(new)]
            wait_until(lambda: any("cannot draw" in r.getMessage() for r in caplog.records))
        assert session.gui.scene.urdf is None  # the plain links
        record = next(r for r in caplog.records if "cannot draw" in r.getMessage())
        assert str(gone) in record.getMessage()
        assert record.exc_info is not None and "robot.urdf" in str(record.exc_info[1])
    finally:
        if page is not None:
            page.close()
        d.stop()


# -- the classroom's address in a terminal ------------------------------------------------------
_BLOCKS = {"█": (True, True), "▀": (True, False), "▄": (False, True), " ": (False, False)}
"""A character of the terminal's QR code: (top, bottom) module drawn light."""


@pytest.mark.parametrize("length", [12, 24, 36, 60, 90, 130])
def test_the_terminal_qr_code_is_the_addresss_qr_code(length: int) -> None:
    """Read back from its block characters (two rows a line, light modules drawn), the code
    printed is segno's code of the address (the versions 1 to 7 of these lengths)."""
    import segno

    from rehab_dashboard.dashboard.tabs.classroom_tab import qr_terminal

    url = ("http://192.168.1.20:8080/" + "k" * length)[:length]
    lines = qr_terminal(url).split("\n")
    assert len({len(line) for line in lines}) == 1
    dark = []
    for line in lines:
        pairs = [_BLOCKS[ch] for ch in line]
        dark.append([not top for top, _ in pairs])
        dark.append([not bottom for _, bottom in pairs])
    drawn = np.array(dark)
    rows = np.flatnonzero(drawn.any(axis=1))  # the light margin left out
    cols = np.flatnonzero(drawn.any(axis=0))
    code = drawn[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    matrix = np.array([[bool(v) for v in row] for row in segno.make(url, error="m").matrix])
    assert code.shape == matrix.shape and np.array_equal(code, matrix)
    assert rows[0] >= 1 and cols[0] >= 1  # a quiet margin round it


class _FolderClient(WireClient):
    """A wire client that keeps, by label, whether each folder the server creates is open."""

    def __init__(self, url: str) -> None:
        self.folders: dict[str, bool] = {}
        super().__init__(url)

    def received(self, data: bytes | str) -> None:
        for m in self.messages(data):
            if m.get("type") == "GuiFolderMessage":
                props = m["props"]
                self.folders[props["label"]] = bool(props["expand_by_default"])


def test_a_new_tab_opens_the_folders_the_readme_names_and_folds_the_advanced_ones(
    dashboard: Dashboard,
) -> None:
    """README (The dashboard): "A new tab opens the Session and Spasm folders; the exercise, the
    law's repairs, the robot and safety, the disturbance and sensing, and How to read this start
    folded" — as the page is told when it opens."""
    page = _FolderClient(dashboard.ws_url)
    try:
        names = ("Session", "Spasm", "Exercise", "Repairs of the law", "Robot and safety",
                 "Disturbance and sensing", "How to read this")  # fmt: skip
        wait_until(lambda: all(n in page.folders for n in names), timeout=30.0)
        assert {n: page.folders[n] for n in names} == {n: n in ("Session", "Spasm") for n in names}
    finally:
        page.close()
