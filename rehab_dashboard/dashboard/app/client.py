"""What one browser tab owns (:class:`ClientSession`), and what it had, found again when it comes
back (:func:`restore_tab`, :mod:`~rehab_dashboard.dashboard.server.recall`)."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import viser

from rehab_dashboard.dashboard.panel.sidebar import DashboardGui
from rehab_dashboard.dashboard.server.access import Role
from rehab_dashboard.dashboard.server.recall import TabMemory
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.dashboard.tabs.classroom import Member, place_camera
from rehab_dashboard.library.replay import is_recording

__all__ = ["ClientSession", "restore_tab"]


def restore_tab(client: viser.ClientHandle, gui: DashboardGui, memory: TabMemory) -> None:
    """Put a returning tab's iteration, time and camera back."""
    gui.player.set_iterations(memory.config.session.iterations)
    gui.player.iteration.value = max(1, min(memory.iteration, memory.config.session.iterations))
    gui.player.time.value = memory.time
    if memory.camera is not None:
        place_camera(client, *memory.camera)


@dataclass
class ClientSession:
    """What one browser tab owns."""

    client: viser.ClientHandle
    state: SessionState
    gui: DashboardGui
    role: Role = "teacher"
    tab: str | None = None
    """The tab's key (its work is found again on a reload), None for a client without one."""
    member: Member | None = None
    """Its place in the classroom (``serve --classroom``)."""

    def memory(self) -> TabMemory:
        """What the tab has now, to be found again when it comes back."""
        camera = None
        with contextlib.suppress(Exception):  # a client that never sent its camera
            cam = self.client.camera
            camera = (tuple(map(float, cam.position)), tuple(map(float, cam.look_at)))
        extra: dict[str, object] = {"owned": sorted(self.state.owned)}
        shown = self.gui.shown
        if is_recording(shown) and shown is not None and shown.config == self.state.config:
            extra["recording"] = shown  # a recording in the player comes back as it was
        if self.member is not None:
            extra |= {"name": self.member.name, "following": self.member.following}
        return TabMemory(
            config=self.state.config,
            iteration=int(self.gui.player.k),
            time=float(self.gui.player.t),
            camera=camera,  # type: ignore[arg-type]
            extra=extra,
        )

    def close(self) -> None:
        """Stop its playback and its worker."""
        self.gui.close()
        self.state.close()
