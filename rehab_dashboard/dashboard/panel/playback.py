"""Playback in the dashboard: the 3D motion of the iteration on screen, the iteration and time
that the *Session* folder's player steps, and the traces' cursor that follows the 3D view.

:class:`Playback` is a part of :class:`~rehab_dashboard.dashboard.panel.sidebar.DashboardGui`,
handed what it moves (the client, the scene, the plots, the player), what is on screen
(:class:`OnScreen`) and how the sidebar redraws its rule table and control surface. While
playing, every 3D frame's pose and the traces' cursor at its time go in one message batch
(:data:`~rehab_dashboard.dashboard.panel.status.CURSOR_HZ`); paused, the cursor follows the time
slider. An iteration change sends the new trace and convergence data in a message window of its
own, then the control surface (plotly), then the scene (:meth:`Playback.scene_next_window`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from rehab_dashboard.core.limb import spasm_active
from rehab_dashboard.dashboard.panel.controls import SHOW_CONTROLLERS
from rehab_dashboard.dashboard.panel.status import CURSOR_HZ
from rehab_dashboard.dashboard.scene.arm import motion_from_traces
from rehab_dashboard.library.replay import is_recording

if TYPE_CHECKING:
    import threading

    import viser

    from rehab_dashboard.core.simulation import SessionResult
    from rehab_dashboard.dashboard.panel.player import Player
    from rehab_dashboard.dashboard.panel.plots import PlotsPanel
    from rehab_dashboard.dashboard.scene.arm import ArmScene

__all__ = ["SCENE_LAG_S", "OnScreen", "Playback"]

SCENE_LAG_S = 0.02
"""How long the scene's update waits after the plots' has been sent (one message window)."""


@dataclass
class OnScreen:
    """What one tab's dashboard shows now."""

    shown: SessionResult | None = None
    """The result drawn (None before the first)."""
    controllers: tuple[str, ...] = SHOW_CONTROLLERS["both"]
    """The controllers drawn (*Show*)."""


class Playback:
    """The motion, the player's callbacks and the traces' cursor (see the module docstring).

    Args:
        client: The tab's viser client (its message windows).
        lock: The sidebar's lock, held while plots and scene change together.
        screen: What is on screen (read at every call).
        scene: The 3D view.
        plots: The plots panel.
        player: The *Session* folder's player (its iteration and time).
        render_rules: Redraws the rule table and the summary card for the player's iteration.
        render_surface: Redraws the control surface (a plotly figure).
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        lock: threading.RLock,
        screen: OnScreen,
        *,
        scene: ArmScene,
        plots: PlotsPanel,
        player: Player,
        render_rules: Callable[[], None],
        render_surface: Callable[[], None],
    ) -> None:
        self.client = client
        self._lock = lock
        self.screen = screen
        self.scene = scene
        self.plots = plots
        self.player = player
        self._render_rules = render_rules
        self._render_surface = render_surface
        self.cursor_interval = 1.0 / CURSOR_HZ
        """Seconds between two cursor updates while playing."""
        self._cursor_sent = 0.0

    def scene_next_window(self) -> None:
        """Send what is on the GUI now and let the scene follow in the next message window.

        The page applies a window of GUI messages at once, but holds a window that touches the
        3D scene until its next frame (viser 1.1.1's message queue); on software GL a frame of
        the 3D view takes a tenth of a second, which the plots need not wait for."""
        self.client.flush()
        time.sleep(SCENE_LAG_S)

    def surface_between_windows(self) -> None:
        """After the plots' window: the control surface (plotly, tens of milliseconds to redraw
        in the page) in a window of its own, then room for the scene's."""
        self.scene_next_window()
        with self.client.atomic():
            self._render_surface()
        self.scene_next_window()

    def render_traces(self, t: float | None) -> None:
        """Move the traces' cursor to ``t`` [s] (None: no cursor)."""
        with self._lock:
            self.plots.move_time(t)

    def set_motion(self) -> None:
        """Give the scene the motion of the player's iteration of the controllers on screen."""
        shown, k = self.screen.shown, self.player.k
        if shown is None:
            self.scene.set_motion(None)
            return
        names = [c for c in self.screen.controllers if c in shown.runs]
        traces = []
        for name in names:
            run = shown.runs[name]
            if 1 <= k <= len(run.iterations):
                traces.append(run.iterations[k - 1].trace)
        if not traces:
            self.scene.set_motion(None)
            return
        lp = shown.config.limb
        spasm = spasm_active(lp, k) and not is_recording(shown)  # a log says no spasm
        other = traces[1] if len(traces) > 1 else None
        with self.client.atomic():
            self.scene.set_motion(
                motion_from_traces(traces[0], other, shown.config, k, spasm=spasm)
            )

    def iteration_changed(self, k: int) -> None:
        """The traces, the convergence charts' cursor, the rule table and the summary first, in
        a message window of their own; then the control surface (plotly: tens of milliseconds
        to redraw in the page); then the 3D view (a frame on software GL takes a tenth of a
        second). The new iteration's data need not wait for either."""
        with self._lock:
            with self.client.atomic():
                self.plots.move_iteration(k, self.player.t)
                self._render_rules()
            self.surface_between_windows()
            self.set_motion()

    def time_changed(self, t: float, playing: bool) -> None:
        """The player's time is ``t`` [s]: the pose, and the cursor (every
        :attr:`cursor_interval` while ``playing``)."""
        with self._lock, self.client.atomic():  # the pose and its cursor arrive together
            self.scene.show_time(t)
            if not playing:
                self.render_traces(t)
                return
            now = time.monotonic()
            if now - self._cursor_sent >= self.cursor_interval - 1e-3:
                self._cursor_sent = now
                self._move_cursor(t)

    def _move_cursor(self, t: float) -> None:
        """While playing: move the traces' cursor to ``t`` (their data, not their options, so
        the page keeps each chart and its zoom; see
        :data:`~rehab_dashboard.dashboard.panel.status.CURSOR_HZ`)."""
        self.plots.move_time(t)
