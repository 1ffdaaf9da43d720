"""The composition root of the browser dashboard: the viser server and one session per client.

:class:`Dashboard` starts a viser server (loopback unless told otherwise, share button hidden, so
nothing reaches the internet) and builds, for every browser tab that connects, a
:class:`~.session.SessionState` and a :class:`~.panel.sidebar.DashboardGui` on that client's own
GUI and scene. Each tab's page has an address of its own (:mod:`~.server.access`), and a tab that
reloads or reconnects finds its config (or the recording it played), iteration and camera again
(:mod:`~.server.recall`); a new tab starts from the server's config. ``serve --classroom`` adds
a :class:`~.tabs.classroom.Classroom` that every tab joins.

Recomputes of every client run on one :class:`~rehab_dashboard.dashboard.server.pool.RecomputePool`
sized to the cores, in turns (no client's burst starves another's); ``max_iterations``
(``serve --max-iterations``, default :data:`DEFAULT_MAX_ITERATIONS`) caps what one client may
ask. A disconnecting client's session is closed: its playback thread stops and its pool entry
goes, so it leaves no thread behind. A value of the wrong type sent over the protocol (``"abc"``
for a number) is dropped with a line in the log (:func:`~.server.guards.guard_gui_updates`).

The optional modules ``.tabs.sessions`` and ``.tabs.cohort`` provide ``add_sessions_tab`` and
``add_cohort_tab`` (:data:`~.panel.sidebar.ExtensionTab`); when they exist, every client's sidebar
gets those tabs, the *Sessions* tab with the server's ``library`` settings.
"""

from __future__ import annotations

import functools
import importlib
import logging
import threading
import time
from collections.abc import Callable, Sequence

import viser

from rehab_dashboard.core.config import SCENARIOS, Config
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.dashboard.app.client import ClientSession, restore_tab
from rehab_dashboard.dashboard.panel.later import PLOTLY_AFTER_S
from rehab_dashboard.dashboard.panel.sidebar import DashboardGui, ExtensionTab
from rehab_dashboard.dashboard.scene.arm import SHOULDER_HEIGHT
from rehab_dashboard.dashboard.server.access import (
    AccessPolicy,
    Role,
    guarded_server,
    new_token,
)
from rehab_dashboard.dashboard.server.address import (
    DEFAULT_MAX_ITERATIONS,
    check_host,
    is_loopback_name,
    lan_address,
)
from rehab_dashboard.dashboard.server.callbacks import elastic_callbacks
from rehab_dashboard.dashboard.server.guards import guard_gui_updates, release_memory, tune_process
from rehab_dashboard.dashboard.server.internals import check_internals, upgrade_request
from rehab_dashboard.dashboard.server.pool import DEFAULT_MAX_STEPS, RecomputePool
from rehab_dashboard.dashboard.server.recall import Recall
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.dashboard.tabs.classroom import Classroom, Member
from rehab_dashboard.dashboard.tabs.classroom_tab import ClassroomTab
from rehab_dashboard.dashboard.tabs.sessions_store import LibrarySettings
from rehab_dashboard.library.replay import RecordedResult
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.reporting.figures import (
    CHARTS,
    convergence_figure,
    membership_figure,
    surface_figure,
    trace_data,
)

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "DRAIN_S",
    "TITLE",
    "ClientSession",
    "Dashboard",
    "check_host",
    "extension_tabs",
    "is_loopback",
    "warm_up",
]

log = logging.getLogger(__name__)

TITLE = "Rehab dashboard"
DRAIN_S = 2.0
"""How long a tab's disconnect waits for the callbacks that came before it [s]."""


def is_loopback(host: str) -> bool:
    """Whether ``host`` only accepts connections from this machine."""
    return is_loopback_name(host)


def warm_up(config: Config) -> float:
    """Compile or load every numba kernel and plotly layout a session uses; returns seconds."""
    tune_process()  # before the first large blocks come and go (server.guards)
    start = time.perf_counter()
    short = {"session.iterations": 2}
    result = run_session(config.with_overrides(short))  # its kernels, not its whole cost
    for fuzzy in (False, True):
        run_session(config.with_overrides({**short, "fuzzy.enabled": fuzzy}))
    for name in SCENARIOS:
        run_session(scenario_config(name).with_overrides(short))
    for chart in CHARTS:
        trace_data(result, 1, chart, tuple(result.runs), 1, cursor=0.0)
    convergence_figure(result, selected=1)
    surface_figure(config.fuzzy.rules, result, selected=1)
    membership_figure()
    return time.perf_counter() - start


def extension_tabs(library: LibrarySettings | None = None) -> list[ExtensionTab]:
    """The optional extension tabs that are installed (*Sessions*, *Cohort*).

    Args:
        library: The session library's settings the *Sessions* tab is built with (None: the
            defaults).
    """
    tabs: list[ExtensionTab] = []
    for name, attr in (
        ("rehab_dashboard.dashboard.tabs.sessions", "add_sessions_tab"),
        ("rehab_dashboard.dashboard.tabs.cohort", "add_cohort_tab"),
    ):
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        add_tab = getattr(module, attr)
        if attr == "add_sessions_tab":
            add_tab = functools.partial(add_tab, settings=library or LibrarySettings())
        tabs.append(add_tab)
    return tabs


class Dashboard:
    """A running dashboard server (see the module docstring)."""

    def __init__(
        self,
        config: Config,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        extensions: Sequence[ExtensionTab] | None = None,
        debounce_s: float = 0.01,
        access: AccessPolicy | None = None,
        max_iterations: int | None = DEFAULT_MAX_ITERATIONS,
        workers: int | None = None,
        plotly_after_s: float = PLOTLY_AFTER_S,
        classroom: bool = False,
        save_hand_in: Callable[[str, SessionResult], object] | None = None,
        max_steps: int | None = DEFAULT_MAX_STEPS,
        library: LibrarySettings | None = None,
    ) -> None:
        tune_process()  # the heap kept small, viser's handles quicker (server.guards)
        self.config = config
        self.max_steps = max_steps
        self._plotly_after_s = plotly_after_s
        self.max_iterations = max_iterations
        self.pool = RecomputePool(workers, name="recompute")
        if access is None:
            access = AccessPolicy(
                loopback_only=is_loopback(host), student_token=new_token() if classroom else None
            )
        if classroom and access.student_token is None:
            raise ValueError("a classroom needs an access policy with a student token")
        self.access = access
        self.recall = Recall()
        """Each tab's work, found again when it reloads (:mod:`.server.recall`)."""
        self.library = library or LibrarySettings()
        """The session library's settings (``serve --store``, ``--library``)."""
        self._extensions = list(extension_tabs(self.library) if extensions is None else extensions)
        self._debounce_s = debounce_s
        self._lock = threading.Lock()
        self.sessions: dict[int, ClientSession] = {}
        self._connected = threading.Condition(self._lock)
        try:
            check_internals()
            self.server = guarded_server(
                self.access, host=host, port=port, label=TITLE, verbose=False
            )
        except BaseException:
            self.pool.close()
            raise
        try:
            self._callbacks = elastic_callbacks(self.server)  # threads end when idle
            check_internals(self.server)
        except BaseException:
            self.server.stop()
            self.pool.close()
            raise
        self.host = host
        self.classroom: Classroom | None = None
        if classroom:
            self.classroom = Classroom(student_url=str(self.student_url), save_hand_in=save_hand_in)
        gui = self.server.gui
        gui.configure_theme(show_share_button=False, control_width="large", dark_mode=False)
        gui.main_panel.dock_left()
        gui.main_panel.set_width(370)
        scene = self.server.scene
        scene.set_up_direction("+z")
        # Shadow maps cost more than anything else in software WebGL (no GPU): leave them off.
        # The environment map (image-based light, sampled at every pixel) is next: it more than
        # doubles a 3D frame's time there (benchmarks/bench_dashboard.py); a sky light and an
        # ambient light in its place give the same look.
        scene.configure_default_lights(enabled=True, cast_shadow=False)
        scene.configure_environment_map(hdri=None)
        scene.add_light_hemisphere(
            "/light/sky", sky_color=(255, 255, 255), ground_color=(120, 120, 130), intensity=2.0
        )
        scene.add_light_ambient("/light/ambient", intensity=0.8)
        scene.add_grid(
            "/ground",
            width=3.0,
            height=2.0,
            plane="xy",
            cell_size=0.1,
            section_size=0.5,
            position=(0.3, 0.0, 0.0),
        )
        self.server.initial_camera.position = (1.0, -2.75, SHOULDER_HEIGHT + 0.5)
        self.server.initial_camera.look_at = (0.45, 0.0, SHOULDER_HEIGHT + 0.1)
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)

    @property
    def port(self) -> int:
        """The port actually bound (viser moves on when the one asked for is busy)."""
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        """Where a browser opens the dashboard (``http://HOST:PORT/TOKEN/``; the token in the
        path, see :mod:`~rehab_dashboard.dashboard.server.access`)."""
        host = self.host if self.host not in ("0.0.0.0", "::") else "127.0.0.1"
        if ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{self.port}{self.access.path}"

    @property
    def student_url(self) -> str | None:
        """Where students open the dashboard (``serve --classroom``), None otherwise. With
        ``--host 0.0.0.0`` it names this machine's address on the network."""
        path = self.access.student_path
        if path is None:
            return None
        host = lan_address() if self.host in ("0.0.0.0", "::") else self.host
        if ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{self.port}{path}"

    @property
    def ws_url(self) -> str:
        """The WebSocket address, as viser's page opens it (the page's path, no trailing ``/``)."""
        url = "ws" + self.url.removeprefix("http")
        return url.removesuffix("/") if self.access.token is not None else url

    def _connect(self, client: viser.ClientHandle) -> None:
        began = time.perf_counter()
        request = upgrade_request(self.server, client.client_id)
        admitted = self.access.admitted(request) if request is not None else None
        role: Role = admitted.role if admitted is not None else "teacher"
        tab = admitted.tab if admitted is not None else None
        memory = self.recall.get(role, tab) if tab is not None else None
        state = SessionState(
            memory.config if memory is not None else self.config,
            debounce_s=self._debounce_s,
            name=f"client-{client.client_id}",
            pool=self.pool,
            max_iterations=self.max_iterations,
            role=role,
            tab=tab,
            max_steps=self.max_steps,
        )
        if memory is not None:
            state.owned = set(memory.extra.get("owned", ()))
        member = None
        try:
            gui = DashboardGui(
                client,
                state,
                start=self.config,
                extensions=self._extensions,
                plotly_after_s=self._plotly_after_s,
            )
            if memory is not None:
                recording = memory.extra.get("recording")
                if isinstance(recording, RecordedResult):
                    state.show(recording, recording.status_line())
                restore_tab(client, gui, memory)
            if self.classroom is not None:
                member = Member(client, role, state, gui)
                if memory is not None:
                    member.name = str(memory.extra.get("name", ""))
                    member.following = bool(memory.extra.get("following", True))
                ClassroomTab(self.classroom, member, gui.tabs, gui.notes)
                self.classroom.join(member)
            guard_gui_updates(client.gui)
        except Exception:
            if member is not None and self.classroom is not None:
                self.classroom.leave_class(client.client_id)
            state.close()
            raise
        with self._lock:
            self.sessions[client.client_id] = ClientSession(client, state, gui, role, tab, member)
            self._connected.notify_all()
        log.info(
            "client %d (%s) connected, dashboard built in %.0f ms",
            client.client_id,
            role,
            (time.perf_counter() - began) * 1000,
        )

    def _disconnect(self, client: viser.ClientHandle) -> None:
        # the tab's last clicks came before its disconnect: they finish first, so what is kept
        # of the tab (server.recall) has them
        if not self._callbacks.wait_for_earlier(DRAIN_S, client.client_id):
            log.warning("client %d left with callbacks still running", client.client_id)
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if self.classroom is not None:
            self.classroom.leave_class(client.client_id)
        if session is not None:
            if session.tab is not None:
                try:
                    self.recall.put(session.role, session.tab, session.memory())
                except Exception:
                    log.exception("the work of client %d could not be kept", client.client_id)
            session.close()
            del session
            release_memory()
        log.info("client %d disconnected", client.client_id)

    def wait_for_session(self, client_id: int, timeout: float = 30.0) -> ClientSession:
        """The session of a client, waiting for its GUI to be built (tests)."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while client_id not in self.sessions:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no session for client {client_id}")
                self._connected.wait(left)
            return self.sessions[client_id]

    def stop(self) -> None:
        """Close every session and stop the server (the port is free afterwards)."""
        with self._lock:
            sessions = list(self.sessions.values())
            self.sessions.clear()
        for session in sessions:
            session.close()
        if self.classroom is not None:
            self.classroom.close()
        self.server.stop()
        self.pool.close()
