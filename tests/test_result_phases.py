"""A result reaches the screen in two parts: the status, plots and summary first, then the control
surface and the 3D scene (:attr:`DashboardGui.defer`). In a classroom the second parts wait behind
every follower's first part (tested in test_classroom.py); a second part whose result was replaced
meanwhile draws nothing."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rehab_dashboard.dashboard.app import ClientSession


def _run_motion(session: ClientSession) -> np.ndarray:
    result = session.gui.shown
    assert result is not None
    k = session.gui.player.k
    return result.runs[session.gui.screen.controllers[0]].iterations[k - 1].trace.q


def test_the_scene_is_drawn_after_the_status_and_only_for_the_newest_result(
    connect: Callable[[], tuple[object, ClientSession]], wait_until: Callable
) -> None:
    _, session = connect()
    gui = session.gui
    queued: list[Callable[[], None]] = []
    gui.defer = queued.append
    motion_before = gui.scene.motion
    session.state.edit({"controller.kp": 14.0})
    wait_until(lambda: len(queued) == 1 and "done in" in gui.status_text)
    first = gui.shown
    # the status, the plots' heading and the summary speak of the new result ...
    assert first is not None and first.config.controller.kp == 14.0
    assert "K_P = 14 1/s²" in str(gui.config_note.content)
    # ... while the scene still plays the old one, until the second part runs
    assert gui.scene.motion is motion_before
    session.state.edit({"controller.kp": 15.0})
    wait_until(lambda: len(queued) == 2 and gui.shown is not first)
    stale, newest = queued
    stale()  # the first result's second part: replaced meanwhile, it draws nothing
    assert gui.scene.motion is motion_before
    newest()
    assert gui.scene.motion is not None and gui.scene.motion is not motion_before
    np.testing.assert_array_equal(gui.scene.motion.q, _run_motion(session))
