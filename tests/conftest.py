"""Fixtures of the dashboard tests: a warmed-up server, protocol-level clients, a headless browser.

A *wire client* (:class:`WireClient`) is a websocket client speaking viser's protocol: it sends the
first camera message (which makes the server count it as a browser tab, so the dashboard builds
that tab's GUI and scene) and then drains what the server sends. Tests then drive the real GUI
handles of that client's session from Python (``handle.value = ...`` fires the callbacks).

The browser fixtures start Debian's Chromium through Playwright's ``executable_path`` (never a
downloaded browser), in software WebGL.
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import msgspec
import pytest
import viser
import websockets
from viser import _messages

from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.app import ClientSession, Dashboard, warm_up
from rehab_dashboard.library.scenarios import scenario_config

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-extensions",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1280, "height": 800}
START_SCENARIO = "paper-variable-force"


def wait_until(predicate: Callable[[], Any], timeout: float = 10.0, step: float = 0.02) -> Any:
    """Poll ``predicate`` until it returns something truthy; fail the test after ``timeout``."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f"condition not met within {timeout} s")
        time.sleep(step)


class WireClient:
    """A viser client at the protocol level, on its own thread and event loop."""

    def __init__(self, url: str, image_size: tuple[int, int] = (800, 600)) -> None:
        self._url = url
        self.image_size = image_size
        """The page's 3D view [px] its first camera message reports."""
        self._stop = threading.Event()
        self._open = threading.Event()
        self._outbox: asyncio.Queue[bytes] | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self.bytes_received = 0
        self.close_code: int | None = None
        """The code the server closed the connection with (None while it is open)."""
        self._thread = threading.Thread(target=lambda: asyncio.run(self._main()), daemon=True)
        self._thread.start()
        if not self._open.wait(10.0):
            raise TimeoutError("wire client could not connect")

    async def _main(self) -> None:
        camera = _messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0),
            position=(0.0, -2.5, 1.5),
            fov=1.0,
            near=0.01,
            far=100.0,
            image_height=self.image_size[1],
            image_width=self.image_size[0],
            look_at=(0.4, 0.0, 1.1),
            up_direction=(0.0, 0.0, 1.0),
        )
        async with websockets.connect(
            self._url,
            subprotocols=[f"viser-v{viser.__version__}"],
            max_size=None,  # type: ignore[list-item]
        ) as ws:
            await ws.send(msgspec.msgpack.encode(camera.as_serializable_dict()))
            self._loop = asyncio.get_running_loop()
            self._outbox = asyncio.Queue()
            self._open.set()
            while not self._stop.is_set():
                try:
                    while not self._outbox.empty():
                        await ws.send(self._outbox.get_nowait())
                    data = await asyncio.wait_for(ws.recv(), timeout=0.05)
                except TimeoutError:
                    continue
                except websockets.ConnectionClosed as closed:
                    self.close_code = closed.rcvd.code if closed.rcvd is not None else 1006
                    return
                self.bytes_received += len(data)
                self.received(data)

    def received(self, data: bytes | str) -> None:
        """Called on the client's event loop with each frame the server sent (nothing here)."""

    @staticmethod
    def messages(data: bytes | str) -> list[dict[str, Any]]:
        """The messages of one window the server sent (8-byte length, 8-byte compressed length,
        zstd of msgpack ``{"messages": [...]}``)."""
        import zstandard

        assert isinstance(data, bytes)
        size = int.from_bytes(data[8:16], "little")
        inner = zstandard.ZstdDecompressor().decompress(data[16 : 16 + size], max_output_size=2**28)
        return list(msgspec.msgpack.decode(inner)["messages"])

    def send(self, message: dict[str, Any]) -> None:
        """Send one message, given as its serializable dict (``{"type": ..., ...}``)."""
        assert self._loop is not None and self._outbox is not None
        self._loop.call_soon_threadsafe(self._outbox.put_nowait, msgspec.msgpack.encode(message))

    def close(self) -> None:
        """Disconnect."""
        self._stop.set()
        self._thread.join(5.0)


@pytest.fixture
def server() -> Iterator[viser.ViserServer]:
    """A bare viser server on a free loopback port (for the scene and panel parts alone)."""
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


@pytest.fixture(name="wait_until")
def wait_until_fixture() -> Callable[..., Any]:
    """The :func:`wait_until` function, as a fixture."""
    return wait_until


@pytest.fixture
def wire_client() -> Iterator[Callable[[int], WireClient]]:
    """``wire_client(url)`` connects a :class:`WireClient` to a ``ws://`` URL (with the access
    token); all are closed after the test."""
    clients: list[WireClient] = []

    def _open(url: str) -> WireClient:
        clients.append(WireClient(url))
        return clients[-1]

    yield _open
    for c in clients:
        c.close()


@pytest.fixture(scope="session")
def start_config() -> Config:
    """The config every dashboard in the tests starts from."""
    return scenario_config(START_SCENARIO)


@pytest.fixture(scope="session")
def warmed(start_config: Config) -> Config:
    """The compiled kernels loaded once for the whole run."""
    warm_up(start_config)
    return start_config


@pytest.fixture
def dashboard(warmed: Config) -> Iterator[Dashboard]:
    """A dashboard server on a free loopback port (without extension tabs)."""
    d = Dashboard(warmed, port=0, extensions=(), plotly_after_s=0.0)  # plotly at once
    yield d
    d.stop()


@pytest.fixture
def connect(dashboard: Dashboard) -> Iterator[Callable[[], tuple[WireClient, ClientSession]]]:
    """``connect()`` opens a wire client (``connect(Kind)``: of that subclass) and returns it
    with its idle session."""
    clients: list[WireClient] = []

    def _connect(kind: type[WireClient] = WireClient) -> tuple[WireClient, ClientSession]:
        before = set(dashboard.sessions)
        client = kind(dashboard.ws_url)
        clients.append(client)
        new = wait_until(lambda: set(dashboard.sessions) - before, timeout=20.0)
        session = dashboard.sessions[min(new)]
        assert session.state.wait_idle(20.0)
        wait_until(lambda: session.gui.shown is not None and session.gui.plots_added)
        return client, session

    yield _connect
    for c in clients:
        c.close()


# -- the browser ---------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def playwright_instance() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        yield p


@pytest.fixture(scope="session")
def browser(playwright_instance: Any) -> Iterator[Any]:
    """Debian's Chromium, headless, software WebGL; an ``expect`` waits up to 15 s (not
    Playwright's 5: a loaded 2-core machine draws a page's 3D view and its charts slowly)."""
    from playwright.sync_api import expect

    expect.set_options(timeout=15_000)
    b = playwright_instance.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
    yield b
    b.close()


@pytest.fixture
def open_page(browser: Any, dashboard: Dashboard) -> Iterator[Callable[[], tuple[Any, Any]]]:
    """``open_page()`` opens a tab on the dashboard, waits for its GUI and plots, and returns
    ``(page, session)``."""
    contexts: list[Any] = []

    def _open() -> tuple[Any, ClientSession]:
        before = set(dashboard.sessions)
        context = browser.new_context(viewport=VIEWPORT)
        contexts.append(context)
        page = context.new_page()
        page.goto(dashboard.url)
        page.get_by_role("button", name="Play", exact=True).wait_for(timeout=60000)
        new = wait_until(lambda: set(dashboard.sessions) - before, timeout=30.0)
        session = dashboard.sessions[min(new)]
        assert session.state.wait_idle(20.0)
        page.wait_for_function(PLOTS_READY, timeout=60000)
        alert = page.get_by_role("alert")
        if alert.count():
            alert.get_by_role("button").first.click()
        return page, session

    yield _open
    for c in contexts:
        c.close()


PLOTS_READY = """() => {
  const ups = Object.values((window.__viserTestpoints || {}).uplots || {});
  const drawn = ups.filter(u => u.chart.data && u.chart.data[0].length > 2
    && u.chart.data.slice(1).some(s => s.some(v => Number.isFinite(v))));
  return ups.length >= 14 && drawn.length >= 14;
}"""
"""The Plots panel is drawn: its four trace charts and ten convergence charts (uPlot), with data."""


def membership_shown(gui) -> list[dict]:
    """The traces of the membership figures a tab shows (the 5×5 table's figure, or a general
    system's variables' figures), as the page receives them."""
    import json as _json

    rules = gui.rules
    return [
        trace
        for handle in [rules.membership, *rules.variables]
        if handle.visible
        for trace in _json.loads(handle._plotly_json_str)["data"]
    ]
