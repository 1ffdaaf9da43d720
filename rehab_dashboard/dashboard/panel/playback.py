"""Playback in the dashboard: the 3D motion of the iteration on screen, the iteration and time
that the *Session* folder's player steps, and the traces' cursor that follows the 3D view.

A mixin of :class:`~rehab_dashboard.dashboard.panel.sidebar.DashboardGui`. While playing, every
3D frame's pose and the traces' cursor at its time go in one message batch
(:data:`~rehab_dashboard.dashboard.panel.status.CURSOR_HZ`); paused, the cursor follows the time
slider. An iteration change sends the new trace and convergence data in a message window of its
own, then the control surface (plotly), then the scene (:meth:`PlaybackMixin._scene_next_window`).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from rehab_dashboard.core.limb import spasm_active
from rehab_dashboard.dashboard.scene.arm import motion_from_traces
from rehab_dashboard.library.replay import is_recording

if TYPE_CHECKING:
    import threading

    import viser

    from rehab_dashboard.core.simulation import SessionResult
    from rehab_dashboard.dashboard.panel.player import Player
    from rehab_dashboard.dashboard.panel.plots import PlotsPanel
    from rehab_dashboard.dashboard.scene.arm import ArmScene

__all__ = ["SCENE_LAG_S", "PlaybackMixin"]

SCENE_LAG_S = 0.02
"""How long the scene's update waits after the plots' has been sent (one message window)."""


class PlaybackMixin:
    """The motion, the player's callbacks and the traces' cursor (see the module docstring)."""

    client: viser.ClientHandle
    scene: ArmScene
    plots: PlotsPanel
    player: Player
    cursor_interval: float
    _lock: threading.RLock
    _shown: SessionResult | None
    _controllers: tuple[str, ...]
    _cursor_sent: float

    def _render_rules(self) -> None:
        raise NotImplementedError

    def _render_surface(self) -> None:
        raise NotImplementedError

    def _scene_next_window(self) -> None:
        """Send what is on the GUI now and let the scene follow in the next message window.

        The page applies a window of GUI messages at once, but holds a window that touches the
        3D scene until its next frame (viser 1.1.1's message queue); on software GL a frame of
        the 3D view takes a tenth of a second, which the plots need not wait for."""
        self.client.flush()
        time.sleep(SCENE_LAG_S)

    def _surface_between_windows(self) -> None:
        """After the plots' window: the control surface (plotly, tens of milliseconds to redraw
        in the page) in a window of its own, then room for the scene's."""
        self._scene_next_window()
        with self.client.atomic():
            self._render_surface()
        self._scene_next_window()

    def _render_traces(self, t: float | None) -> None:
        with self._lock:
            self.plots.move_time(t)

    def _set_motion(self) -> None:
        shown, k = self._shown, self.player.k
        if shown is None:
            self.scene.set_motion(None)
            return
        names = [c for c in self._controllers if c in shown.runs]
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

    def _iteration_changed(self, k: int) -> None:
        """The traces, the convergence charts' cursor, the rule table and the summary first, in
        a message window of their own; then the control surface (plotly: tens of milliseconds
        to redraw in the page); then the 3D view (a frame on software GL takes a tenth of a
        second). The new iteration's data need not wait for either."""
        with self._lock:
            with self.client.atomic():
                self.plots.move_iteration(k, self.player.t)
                self._render_rules()
            self._surface_between_windows()
            self._set_motion()

    def _time_changed(self, t: float, playing: bool) -> None:
        with self._lock, self.client.atomic():  # the pose and its cursor arrive together
            self.scene.show_time(t)
            if not playing:
                self._render_traces(t)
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
