"""The classroom (``serve --classroom``): a teacher's tab drives students' tabs, and each tab's
work survives a reload.

Protocol-level clients (:class:`conftest.WireClient`) for the server's behaviour, and a real
headless Chromium with a teacher's tab and two students' tabs for what a person sees.
"""

from __future__ import annotations

import gc
import re
import threading
import time
import weakref
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import PLOTS_READY, VIEWPORT, WireClient, wait_until

from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.app import ClientSession, Dashboard
from rehab_dashboard.dashboard.tabs.classroom_tab import qr_terminal
from rehab_dashboard.library.store import SessionStore

Join = Callable[..., tuple[WireClient, ClientSession]]


@pytest.fixture
def classroom(warmed: Config, tmp_path: Path) -> Iterator[Dashboard]:
    store = SessionStore(tmp_path / "class.sqlite3")
    from rehab_dashboard.library.session import session_from_result

    d = Dashboard(
        warmed,
        port=0,
        extensions=(),
        plotly_after_s=0.0,
        classroom=True,
        save_hand_in=lambda name, result: store.save(session_from_result(result, name)),
    )
    d.test_store = store  # type: ignore[attr-defined]
    yield d
    d.stop()


@pytest.fixture
def join(classroom: Dashboard) -> Iterator[Join]:
    """``join(role, tab=None)`` connects a wire client as the teacher or a student (at a tab's
    address when ``tab`` is given) and returns it with its idle session."""
    clients: list[WireClient] = []

    def _join(role: str, tab: str | None = None) -> tuple[WireClient, ClientSession]:
        base = classroom.url if role == "teacher" else str(classroom.student_url)
        url = "ws" + base.removeprefix("http") + (f"t/{tab}" if tab else "")
        before = set(classroom.sessions)
        client = WireClient(url.rstrip("/"))
        clients.append(client)
        new = wait_until(lambda: set(classroom.sessions) - before, timeout=30.0)
        session = classroom.sessions[min(new)]
        assert session.state.wait_idle(30.0)
        return client, session

    yield _join
    for c in clients:
        c.close()


def _settle(*sessions: ClientSession) -> None:
    time.sleep(0.3)
    for s in sessions:
        assert s.state.wait_idle(30.0)


def test_the_tokens_say_who_is_the_teacher(classroom: Dashboard, join: Join) -> None:
    _, teacher = join("teacher")
    _, student = join("student")
    assert (teacher.role, student.role) == ("teacher", "student")
    assert hasattr(teacher.member.tab, "follow_me") and not hasattr(student.member.tab, "follow_me")
    assert teacher.member.tab.counts.content == (
        "**1** student tab(s) connected, **1** following (Follow me is off)"
    )


def test_followers_show_the_teachers_session_without_recomputing_it(
    classroom: Dashboard, join: Join
) -> None:
    _, teacher = join("teacher")
    _, ana = join("student")
    _, ben = join("student")
    teacher.member.tab.follow_me.value = True
    teacher.state.edit({"controller.kp": 33.0, "limb.recovery": 0.4})
    _settle(teacher)
    for s in (ana, ben):
        wait_until(lambda s=s: s.state.config.controller.kp == 33.0, timeout=15.0)
        # the very result the teacher computed, not a recomputation of it
        wait_until(lambda s=s: s.gui.shown is teacher.state.result, timeout=15.0)
        assert s.state.config.limb.recovery == 0.4
    teacher.gui.player.iteration.value = 6
    wait_until(lambda: ana.gui.player.k == 6 and ben.gui.player.k == 6, timeout=15.0)
    assert teacher.member.tab.counts.content == "**2** student tab(s) connected, **2** following"

    # Ana leaves by editing her own copy (which starts from the teacher's) ...
    ana.state.edit({"limb.recovery": 0.9})
    _settle(ana)
    assert not ana.member.following and ana.state.config.controller.kp == 33.0
    assert ana.member.tab.follow.label == "Follow the teacher"
    assert teacher.member.tab.counts.content == "**2** student tab(s) connected, **1** following"
    teacher.state.edit({"controller.kp": 21.0})
    _settle(teacher)
    wait_until(lambda: ben.state.config.controller.kp == 21.0, timeout=15.0)
    time.sleep(0.5)
    assert ana.state.config.controller.kp == 33.0 and ana.state.config.limb.recovery == 0.9
    # ... and comes back with one click
    ana.member.tab.follow.value = True
    wait_until(lambda: ana.state.config.controller.kp == 21.0, timeout=15.0)
    assert ana.member.following and ana.gui.player.k == 6
    assert ana.member.tab.counts.content == "You follow the teacher's screen."


def _motion_of(session: ClientSession) -> np.ndarray:
    result = session.gui.shown
    assert result is not None
    run = result.runs[session.gui.screen.controllers[0]]
    return run.iterations[session.gui.player.k - 1].trace.q


def test_followers_second_parts_run_on_the_classrooms_threads(join: Join) -> None:
    _, teacher = join("teacher")
    students = [join("student")[1] for _ in range(3)]
    drawn_on: dict[int, str] = {}
    for s in students:
        draw = s.gui._draw_scene

        def spy(generation: int, s: ClientSession = s, draw: Callable = draw) -> None:
            drawn_on[s.member.client_id] = threading.current_thread().name
            draw(generation)

        s.gui._draw_scene = spy  # type: ignore[method-assign]
    teacher.member.tab.follow_me.value = True
    teacher.state.edit({"controller.kp": 27.0})
    _settle(teacher)
    for s in students:
        wait_until(lambda s=s: s.gui.shown is teacher.state.result, timeout=15.0)
        wait_until(lambda s=s: s.member.client_id in drawn_on, timeout=15.0)
        wait_until(
            lambda s=s: (
                s.gui.scene.motion is not None
                and np.array_equal(s.gui.scene.motion.q, _motion_of(s))
            ),
            timeout=15.0,
        )
    assert all(name.startswith("classroom") for name in drawn_on.values()), drawn_on


def test_the_camera_follows_the_teacher(classroom: Dashboard, join: Join) -> None:
    _, teacher = join("teacher")
    _, student = join("student")
    teacher.member.tab.follow_me.value = True
    classroom.classroom.teacher_camera(teacher.member, (0.5, -2.0, 1.5), (0.4, 0.0, 1.0))

    def seen() -> tuple[tuple[float, ...], tuple[float, ...]]:
        camera = student.client.camera
        return (
            tuple(round(float(x), 6) for x in camera.position),
            tuple(round(float(x), 6) for x in camera.look_at),
        )

    wait_until(lambda: seen() == ((0.5, -2.0, 1.5), (0.4, 0.0, 1.0)), timeout=15.0)


def test_hand_out_gives_every_student_the_teachers_session(
    classroom: Dashboard, join: Join
) -> None:
    _, teacher = join("teacher")
    _, ana = join("student")
    ana.member.tab.follow.value = True  # leaves (she follows from the start)
    assert not ana.member.following
    teacher.state.edit({"controller.kp": 44.0})
    _settle(teacher)
    assert ana.state.config.controller.kp != 44.0
    teacher.member.tab.hand_out.value = True
    wait_until(lambda: ana.gui.shown is teacher.state.result, timeout=15.0)
    assert ana.state.config.controller.kp == 44.0


def test_a_lock_disables_and_refuses_what_students_may_not_change(
    classroom: Dashboard, join: Join
) -> None:
    _, teacher = join("teacher")
    _, ana = join("student")
    teacher.member.tab.lock.value = "the recovery level only"
    kp = ana.gui.bindings.by_key["controller.kp"]
    wait_until(lambda: kp.disabled, timeout=10.0)
    assert not ana.gui.bindings.by_key["limb.recovery"].disabled
    kp.value = "5"  # as a browser that ignores `disabled` would send it
    _settle(ana)
    assert ana.state.config.controller.kp == 10.0
    assert "locked by the teacher" in ana.gui.status_text
    ana.state.edit({"limb.recovery": 0.3})
    assert ana.state.config.limb.recovery == 0.3
    assert "You may change the recovery level only." in ana.member.tab.counts.content
    # the teacher is never locked
    teacher.state.edit({"controller.kp": 12.0})
    assert teacher.state.config.controller.kp == 12.0
    teacher.member.tab.lock.value = "everything"
    wait_until(lambda: not kp.disabled, timeout=10.0)


def test_hand_ins_are_collected_named_and_compared(classroom: Dashboard, join: Join) -> None:
    _, teacher = join("teacher")
    _, ana = join("student")
    _, ben = join("student")
    ana.state.edit({"limb.recovery": 0.2})
    ben.state.edit({"limb.recovery": 0.8})
    _settle(ana, ben)
    for s, name in ((ana, "  Ana  "), (ben, "Ben")):
        s.member.tab.your_name.value = name
        s.member.tab.hand_in.value = True
    wait_until(lambda: len(classroom.classroom.hand_ins) == 2, timeout=10.0)
    titles = [h.title for h in classroom.classroom.hand_ins]
    assert titles == ["1. Ana", "2. Ben"]
    assert [h.result.config.limb.recovery for h in classroom.classroom.hand_ins] == [0.2, 0.8]
    wait_until(lambda: tuple(teacher.member.tab.side_b.options)[1:] == tuple(titles))
    # kept in the teacher's library too
    assert sorted(e.name for e in classroom.test_store.list()) == [
        "hand-in 1. Ana",
        "hand-in 2. Ben",
    ]
    teacher.member.tab.side_a.value = "1. Ana"
    teacher.member.tab.side_b.value = "2. Ben"
    table = teacher.member.tab.comparison.content
    assert "limb.recovery" in table and "0.2" in table and "0.8" in table
    # an empty name is refused, nothing handed in
    ana.member.tab.your_name.value = "   "
    ana.member.tab.hand_in.value = True
    time.sleep(0.3)
    assert len(classroom.classroom.hand_ins) == 2


def test_a_hand_in_the_library_cannot_keep_is_said_to_both_and_stays_listed(
    warmed: Config, tmp_path: Path
) -> None:
    path = tmp_path / "library.sqlite3"
    store = SessionStore(path)
    from rehab_dashboard.library.session import session_from_result

    d = Dashboard(
        warmed, port=0, extensions=(), plotly_after_s=0.0, classroom=True,
        save_hand_in=lambda name, result: store.save(session_from_result(result, name)),
    )  # fmt: skip
    clients: list[WireClient] = []
    try:
        sessions = []
        for base in (d.url, str(d.student_url)):
            before = set(d.sessions)
            clients.append(WireClient(("ws" + base.removeprefix("http")).rstrip("/")))
            new = wait_until(lambda before=before: set(d.sessions) - before, timeout=30.0)
            sessions.append(d.sessions[min(new)])
        teacher, ana = sessions
        assert ana.state.wait_idle(30.0)
        path.unlink()
        path.mkdir()  # the library's file is gone, a folder in its place: SQLite cannot open it
        ana.member.tab.your_name.value = "Ana"
        ana.member.tab.hand_in.value = True
        wait_until(lambda: d.classroom is not None and len(d.classroom.hand_ins) == 1)
        hand_in = d.classroom.hand_ins[0]
        assert hand_in.title == "1. Ana" and hand_in.unsaved  # listed, with why it is not kept
        title, body = wait_until(lambda: ana.gui.notes.shown, timeout=10.0)
        assert title == "Handed in, not saved" and hand_in.unsaved in body
        wait_until(
            lambda: "1 hand-in(s) not kept in the library" in teacher.member.tab.counts.content
        )
        assert "1. Ana" in teacher.member.tab.side_a.options  # the teacher can still compare it
    finally:
        for c in clients:
            c.close()
        d.stop()


def test_a_reloaded_tab_finds_its_work_again(classroom: Dashboard, join: Join) -> None:
    """A tab's key is in its address: the same address after a reload (a new viser client) gets
    back the unsaved config, the iteration and the follow state; another tab starts afresh."""
    key = "k" * 22
    client, first = join("student", tab=key)
    first.member.tab.follow.value = True  # leaves
    first.state.edit({"controller.kp": 17.5})
    _settle(first)
    first.gui.player.iteration.value = 4
    client.close()
    wait_until(lambda: first.client.client_id not in classroom.sessions, timeout=15.0)
    _, again = join("student", tab=key)
    assert again.client.client_id != first.client.client_id
    assert again.state.config.controller.kp == 17.5
    assert again.gui.player.k == 4 and not again.member.following
    _, other = join("student", tab="o" * 22)
    assert other.state.config.controller.kp == 10.0 and other.member.following
    # the teacher's tabs and the students' are kept apart
    _, teacher = join("teacher", tab=key)
    assert teacher.state.config.controller.kp == 10.0


def test_a_tab_that_goes_right_after_a_click_keeps_that_click(
    classroom: Dashboard, join: Join
) -> None:
    """A reload sends the page's last messages and closes: the disconnect waits for their
    callbacks, so what the tab is given back has them (here a click whose callback is slow)."""
    key = "c" * 22
    client, first = join("student", tab=key)
    slow = first.client.gui.add_button("slow")

    @slow.on_click
    def _(_: object) -> None:  # what Leave does, late
        time.sleep(0.6)
        assert classroom.classroom is not None and first.member is not None
        classroom.classroom.follow(first.member, False)

    client.send({"type": "GuiUpdateMessage", "uuid": slow._impl.uuid, "updates": {"value": True}})
    time.sleep(0.1)  # the click is on the server; the page reloads at once
    client.close()
    wait_until(lambda: first.client.client_id not in classroom.sessions, timeout=15.0)
    _, again = join("student", tab=key)
    assert first.member is not None and not first.member.following
    assert again.member is not None and not again.member.following


def test_a_tab_that_leaves_leaves_nothing_of_its_dashboard_behind(
    classroom: Dashboard, join: Join
) -> None:
    """What a tab built (its dashboard, its session, its result) goes when it leaves, also while
    the classroom it was in goes on: nothing of it stays listening to the classroom."""
    _, teacher = join("teacher")
    client, ana = join("student")
    teacher.member.tab.follow_me.value = True
    gone = [weakref.ref(x) for x in (ana.gui, ana.state, ana.member, ana.state.result)]
    ana_id = ana.client.client_id
    del ana
    client.close()
    wait_until(lambda: ana_id not in classroom.sessions, timeout=15.0)
    teacher.state.edit({"controller.kp": 12.5})  # the classroom goes on without her
    _settle(teacher)
    gc.collect()
    assert [ref() is None for ref in gone] == [True] * 4
    assert teacher.member.tab.counts.content == "**0** student tab(s) connected, **0** following"


def test_the_terminal_qr_code_draws_the_students_address() -> None:
    import segno

    url = "http://192.168.1.20:8080/abcdefghijklmnopqrstuvwxyzABCDEF/"
    drawn = qr_terminal(url).splitlines()
    matrix = [list(row) for row in segno.make(url, error="m").matrix_iter(scale=1, border=2)]
    assert len(drawn) == (len(matrix) + 1) // 2 and len(drawn[0]) == len(matrix[0])
    # each character is two modules, top and bottom; light ones are drawn, dark ones blank
    for i, line in enumerate(drawn):
        for j, ch in enumerate(line):
            top = bool(matrix[2 * i][j])
            bottom = bool(matrix[2 * i + 1][j]) if 2 * i + 1 < len(matrix) else False
            top, bottom = int(top), int(bottom)
            assert ch == {(1, 1): " ", (1, 0): "▄", (0, 1): "▀", (0, 0): "█"}[top, bottom]


# -- in a real browser ---------------------------------------------------------------------------
def _open(browser: Any, url: str) -> tuple[Any, Any]:
    context = browser.new_context(viewport=VIEWPORT)
    page = context.new_page()
    page.goto(url)
    page.get_by_role("button", name="Play", exact=True).wait_for(timeout=90000)
    page.wait_for_function(PLOTS_READY, timeout=90000)
    alert = page.get_by_role("alert")
    if alert.count():
        alert.get_by_role("button").first.click()
    page.get_by_role("tab", name="Classroom").click()
    return context, page


def _session_of(classroom: Dashboard, page: Any) -> ClientSession:
    key = re.search(r"/t/([A-Za-z0-9_-]+)/", page.url).group(1)
    return wait_until(
        lambda: next((s for s in classroom.sessions.values() if s.tab == key), None), 30.0
    )


def _kp(page: Any) -> Any:
    """The K_P field (text fields carry no id in viser 1.1.1: the input after its label)."""
    return page.locator("label", has_text="K_P [1/s²]").first.locator(
        "xpath=following::input[not(@type='hidden')][1]"
    )


@pytest.mark.browser
@pytest.mark.slow
def test_a_teacher_drives_two_students_tabs_in_the_browser(
    browser: Any, classroom: Dashboard
) -> None:
    contexts = []
    try:
        ctx, teacher_page = _open(browser, classroom.url)
        contexts.append(ctx)
        students = []
        for _ in range(2):
            ctx, page = _open(browser, str(classroom.student_url))
            contexts.append(ctx)
            students.append(page)
        teacher = _session_of(classroom, teacher_page)
        ana, ben = (_session_of(classroom, p) for p in students)
        assert (teacher.role, ana.role, ben.role) == ("teacher", "student", "student")
        teacher_page.get_by_text("2 student tab(s) connected, 2 following").wait_for(timeout=20000)

        # follow: the teacher shares the screen and changes the gain
        teacher_page.get_by_role("checkbox", name="Follow me", exact=True).check()
        teacher_page.get_by_role("tab", name="Controller").click()
        kp = _kp(teacher_page)
        kp.fill("37")
        kp.press("Enter")
        for page, s in ((students[0], ana), (students[1], ben)):
            wait_until(lambda s=s: s.state.config.controller.kp == 37.0, timeout=30.0)
            page.get_by_role("tab", name="Controller").click()
            field = _kp(page)
            wait_until(lambda field=field: field.input_value() == "37", timeout=20.0)
            page.get_by_role("tab", name="Classroom").click()
            page.get_by_text("You follow the teacher's screen.").wait_for(timeout=20000)

        # leave and return
        students[0].get_by_role("button", name="Leave (edit my own copy)").click()
        students[0].get_by_text("You edit your own copy.").wait_for(timeout=20000)
        teacher_page.get_by_role("tab", name="Classroom").click()
        teacher_page.get_by_text("2 student tab(s) connected, 1 following").wait_for(timeout=20000)
        students[0].get_by_role("button", name="Follow the teacher").click()
        students[0].get_by_text("You follow the teacher's screen.").wait_for(timeout=20000)

        # lock: only the recovery level
        teacher_page.get_by_role("combobox", name="Students may change", exact=True).click()
        teacher_page.get_by_role("option", name="the recovery level only", exact=True).click()
        students[1].get_by_text("You may change the recovery level only.").wait_for(timeout=20000)
        students[1].get_by_role("tab", name="Controller").click()
        assert _kp(students[1]).is_disabled()
        students[1].get_by_role("tab", name="Classroom").click()

        # hand out: Ben leaves, the teacher hands out a new session
        students[1].get_by_role("button", name="Leave (edit my own copy)").click()
        teacher.state.edit({"controller.kp": 41.0})
        assert teacher.state.wait_idle(30)
        time.sleep(0.5)
        assert ben.state.config.controller.kp == 37.0
        teacher_page.get_by_role("button", name="Hand out my session").click()
        wait_until(lambda: ben.state.config.controller.kp == 41.0, timeout=30.0)

        # collect: Ben hands in under his name
        name = (
            students[1].locator("label", has_text="Your name").locator("xpath=following::input[1]")
        )
        name.fill("Ben")
        name.press("Enter")
        students[1].get_by_role("button", name="Hand in this session").click()
        students[1].get_by_text("your session went to the teacher as 1. Ben").wait_for(
            timeout=20000
        )
        assert [h.title for h in classroom.classroom.hand_ins] == ["1. Ben"]
        teacher_page.get_by_role("combobox", name="Compare", exact=True).click()
        teacher_page.get_by_role("option", name="1. Ben", exact=True).click()
        teacher_page.get_by_text("Pick two different sessions.").wait_for(
            state="detached", timeout=20000
        )

        # the QR code of the students' address is on the teacher's tab
        assert teacher_page.get_by_role("img", name="QR code of the students’ address").is_visible()
        for path, page in (("teacher", teacher_page), ("student", students[0])):
            page.screenshot(path=str(Path("/tmp") / f"classroom-{path}.png"))
    finally:
        for c in contexts:
            c.close()


@pytest.mark.browser
def test_a_reload_loses_nothing(browser: Any, classroom: Dashboard) -> None:
    ctx, page = _open(browser, str(classroom.student_url))
    try:
        session = _session_of(classroom, page)
        address = page.url
        page.get_by_role("button", name="Leave (edit my own copy)").click()
        wait_until(lambda: not session.member.following, timeout=20.0)  # the click reached it
        session.state.edit({"controller.kp": 23.5, "limb.recovery": 0.35})
        assert session.state.wait_idle(30)
        session.gui.player.iteration.value = 5
        page.reload()
        page.get_by_role("button", name="Play", exact=True).wait_for(timeout=90000)
        assert page.url == address
        again = wait_until(
            lambda: next(
                (
                    s
                    for s in classroom.sessions.values()
                    if s.tab == session.tab and s is not session
                ),
                None,
            ),
            30.0,
        )
        assert again.state.config.controller.kp == 23.5
        assert again.state.config.limb.recovery == 0.35
        assert again.gui.player.k == 5 and not again.member.following
        page.get_by_role("tab", name="Controller").click()
        field = _kp(page)
        wait_until(lambda: field.input_value() == "23.5", timeout=20.0)
    finally:
        ctx.close()


# -- the library in a classroom ------------------------------------------------------------------
@pytest.fixture
def sessions_server(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    import viser

    from rehab_dashboard.library.store import ENV_STORE

    monkeypatch.setenv(ENV_STORE, str(tmp_path / "default.sqlite3"))
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    states: list[Any] = []
    yield server, states
    for s in states:
        s.close()
    server.stop()


def _tab(sessions_server: Any, settings: Any, role: str, tab: str | None = None) -> Any:
    from rehab_dashboard.dashboard.session import SessionState
    from rehab_dashboard.dashboard.tabs.sessions import SessionsTab
    from rehab_dashboard.library.scenarios import scenario_config

    server, states = sessions_server
    state = SessionState(scenario_config("paper-variable-force"), role=role, tab=tab)
    states.append(state)
    assert state.wait_idle(30)
    return SessionsTab(server, state, settings=settings)  # a real server stands in for the client


def test_in_a_shared_library_a_student_changes_only_what_their_tab_saved(
    sessions_server: Any, tmp_path: Path
) -> None:
    from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
    from rehab_dashboard.library.store import StoreError

    shared = LibrarySettings(tmp_path / "shared.sqlite3", "shared")
    teacher, ana, ben = (
        _tab(sessions_server, shared, r) for r in ("teacher", "student", "student")
    )
    mine = teacher.save_current()
    anas = ana.save_current()
    with pytest.raises(StoreError, match=rf"#{mine.id} was not saved from this tab"):
        ana.actions.delete(mine.id)
    with pytest.raises(StoreError, match="only the sessions their own tab saved"):
        ben.actions.rename(anas.id, "not mine")
    ana.actions.rename(anas.id, "Ana's try")
    teacher.actions.rename(anas.id, "Ana, checked")  # the teacher may do all
    ben.refresh()
    assert sorted(e.name for e in ben.entries) == sorted([mine.name, "Ana, checked"])
    teacher.actions.delete(anas.id)
    assert [e.id for e in teacher.refresh()] == [mine.id]


def test_a_per_tab_library_survives_a_reload_and_opens_again_when_downloaded(
    sessions_server: Any, tmp_path: Path
) -> None:
    from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings, snapshot

    per_tab = LibrarySettings(mode="per-tab")
    key = "p" * 22
    first = _tab(sessions_server, per_tab, "student", key)
    saved = first.save_current()
    again = _tab(sessions_server, per_tab, "student", key)  # the same tab after a reload
    assert [e.name for e in again.refresh()] == [saved.name]
    assert _tab(sessions_server, per_tab, "student", "q" * 22).refresh() == []  # its own
    assert _tab(sessions_server, per_tab, "teacher", key).refresh() == []

    # the downloaded library opens with --store ...
    download = tmp_path / "downloaded.sqlite"
    download.write_bytes(snapshot(again.library.path))
    import subprocess
    import sys

    listed = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", "sessions", "list", "--store", str(download)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert listed.returncode == 0, listed.stderr
    assert saved.name in listed.stdout
    # ... and uploaded back into a tab, beside what that tab has
    other = _tab(sessions_server, per_tab, "student", "r" * 22)
    own = other.save_current()
    assert other.files.open_library("downloaded.sqlite", download.read_bytes()) == 1
    names = sorted(e.name for e in other.refresh())
    assert names == sorted([own.name, saved.name if saved.name != own.name else f"{own.name} (2)"])
    with pytest.raises(Exception, match="not a library file"):
        other.files.open_library("notes.txt", b"hello")
