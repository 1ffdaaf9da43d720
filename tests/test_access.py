"""Who may reach the dashboard: the token, the Origin and the Host of every request.

These run against a real dashboard server: raw WebSocket handshakes with the ``websockets``
package, and pages in a real headless Chromium, one of them served from another origin that tries
to open the dashboard's WebSocket the way a hostile site would.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import http.server
import re
import socket
import threading
import time
import types
import urllib.error
import urllib.request
from collections.abc import Iterator
from typing import Any

import pytest
import viser
import websockets
from conftest import VIEWPORT
from websockets.http11 import Request

from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.server.access import AccessPolicy

SUBPROTOCOL = f"viser-v{viser.__version__}"


async def _handshake(url: str, headers: dict[str, str]) -> int:
    """The HTTP status of a WebSocket upgrade (101 when it is accepted)."""
    try:
        async with websockets.connect(
            url, subprotocols=[SUBPROTOCOL], additional_headers=headers, open_timeout=10
        ):
            return 101
    except websockets.InvalidStatus as exc:
        return exc.response.status_code


def handshake(url: str, **headers: str) -> int:
    """:func:`_handshake` on its own thread (a browser test runs Playwright's loop on this one)."""
    given = {k.replace("_", "-"): v for k, v in headers.items()}
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, _handshake(url, given)).result(timeout=30)


@pytest.fixture
def guarded(warmed: Config) -> Iterator[Dashboard]:
    d = Dashboard(warmed, port=0, extensions=())
    yield d
    d.stop()


def _status(url: str, **headers: str) -> int:
    request = urllib.request.Request(url, headers=headers)
    try:
        with urllib.request.urlopen(request, timeout=10) as r:
            return int(r.status)
    except urllib.error.HTTPError as exc:
        with exc:  # an HTTPError holds the response's socket open until closed
            return int(exc.code)


def _raw(port: int, request: str) -> tuple[int, bytes]:
    """The status and body of a request sent byte for byte (no client normalises its path); 0 when
    the server closes the connection without answering."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as sock:
        sock.sendall(request.encode("latin-1"))
        data = b""
        while chunk := sock.recv(65536):
            data += chunk
    if not data:
        return 0, b""  # closed without an answer
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split()[1]), body


def _get(port: int, path: str, *headers: str) -> tuple[int, bytes]:
    lines = [f"GET {path} HTTP/1.1", f"Host: 127.0.0.1:{port}", *headers, "Connection: close"]
    return _raw(port, "\r\n".join(lines) + "\r\n\r\n")


def _upgrade(port: int, path: str, upgrade: str = "websocket", *headers: str) -> int:
    return _get(
        port,
        path,
        f"Upgrade: {upgrade}",
        "Connection: Upgrade",
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
        "Sec-WebSocket-Version: 13",
        f"Sec-WebSocket-Protocol: {SUBPROTOCOL}",
        *headers,
    )[0]


def test_the_printed_url_carries_a_fresh_token_in_its_path(warmed: Config) -> None:
    a = Dashboard(warmed, port=0, extensions=())
    b = Dashboard(warmed, port=0, extensions=())
    try:
        assert a.access.token and b.access.token and a.access.token != b.access.token
        assert a.url == f"http://127.0.0.1:{a.port}/{a.access.token}/"
        assert a.ws_url == f"ws://127.0.0.1:{a.port}/{a.access.token}"
        assert len(a.access.token) >= 32
    finally:
        a.stop()
        b.stop()


def test_websocket_needs_the_token(guarded: Dashboard) -> None:
    base = f"ws://127.0.0.1:{guarded.port}/"
    token = guarded.access.token
    assert handshake(base) == 403
    assert handshake(base + "wrong") == 403
    assert handshake(base + token[:-1]) == 403
    assert handshake(base + token + "x") == 403
    assert handshake(base + "?token=wrong") == 403
    assert handshake(guarded.ws_url) == 101
    assert handshake(guarded.ws_url + "/") == 101
    assert handshake(base + "?token=" + token) == 101
    assert handshake(base, Authorization=f"token {token}") == 101
    # a cookie is no way in, whatever it is called (a browser sends it to every local port)
    for name in ("rehab_dashboard_token", f"rehab_dashboard_token_{guarded.port}", "token"):
        assert handshake(base, Cookie=f"{name}={token}") == 403


def test_websocket_refuses_another_origin(guarded: Dashboard) -> None:
    port = guarded.port
    url = guarded.ws_url
    assert handshake(url, Origin=f"http://127.0.0.1:{port}") == 101
    assert handshake(url, Origin="http://evil.example") == 403
    assert handshake(url, Origin=f"http://127.0.0.1:{port + 1}") == 403
    assert handshake(url, Origin="null") == 403
    # the token alone does not let another site's page in, nor two Origins
    assert handshake(url, Origin="http://localhost:1") == 403
    assert _upgrade(port, guarded.access.path, "websocket", "Origin: http://localhost:1") == 403
    twice = (f"Origin: http://127.0.0.1:{port}", "Origin: http://evil.example")
    assert _upgrade(port, guarded.access.path, "websocket", *twice) == 403
    # and no request of another origin reads anything, page or not
    assert _get(port, guarded.access.path, "Origin: http://evil.example")[0] == 403


def test_allowed_origins_and_no_token(warmed: Config) -> None:
    policy = AccessPolicy(token=None, allowed_origins=("https://lab.example.org",))
    d = Dashboard(warmed, port=0, extensions=(), access=policy)
    try:
        assert d.url == f"http://127.0.0.1:{d.port}/"
        base = f"ws://127.0.0.1:{d.port}/"
        assert handshake(base) == 101
        assert handshake(base, Origin="https://lab.example.org") == 101
        assert handshake(base, Origin="http://evil.example") == 403
        assert _status(d.url) == 200
        for path in ("//", "/./", "/index.html", "/x"):
            assert _get(d.port, path)[0] == 404, path
    finally:
        d.stop()


def test_no_token_beyond_this_machine_is_refused() -> None:
    """Without a token and without the Host check a DNS-rebinding page would be same-origin."""
    with pytest.raises(ValueError, match="must ask for a token"):
        AccessPolicy(token=None, loopback_only=False)
    AccessPolicy(token=None, loopback_only=True)
    AccessPolicy(loopback_only=False)


def test_a_rebound_host_name_is_refused(guarded: Dashboard) -> None:
    """DNS rebinding: a site's name resolved to 127.0.0.1 reaches the port but not the dashboard."""
    port = guarded.port
    assert _status(guarded.url) == 200
    assert _status(guarded.url, Host=f"evil.example:{port}") == 403
    assert handshake(guarded.ws_url, Host=f"evil.example:{port}") == 403
    assert _status(guarded.url.replace("127.0.0.1", "localhost")) == 200
    # no Host, or two, is no loopback name either
    assert _raw(port, f"GET {guarded.access.path} HTTP/1.0\r\n\r\n")[0] in (0, 400, 403)
    two = f"Host: 127.0.0.1:{port}\r\nHost: evil.example"
    assert _raw(port, f"GET {guarded.access.path} HTTP/1.1\r\n{two}\r\n\r\n")[0] in (0, 400, 403)


def test_the_page_needs_the_token_and_says_how_to_get_in(guarded: Dashboard) -> None:
    port = guarded.port
    status, body = _get(port, "/")
    assert status == 403
    text = body.decode()
    assert f"http://127.0.0.1:{port}/</code> followed by a long access code" in text
    assert "rehab-dashboard serve" in text
    with urllib.request.urlopen(guarded.url, timeout=10) as r:
        assert r.status == 200
        assert len(r.read()) > 500_000
        assert r.headers["Set-Cookie"] is None
        assert r.headers["Referrer-Policy"] == "no-referrer"
        assert r.headers["X-Frame-Options"] == "DENY"
    assert not guarded.sessions


# every spelling that once served the page without the token, and some more
SPELLINGS = [
    "/",
    "//",
    "/./",
    "/./index.html",
    "//index.html",
    "/index.html",
    "/index.html/",
    "/%69ndex.html",
    "/%2e/",
    "/%2F",
    "/.%2e/index.html",
    "/index.html?x=1",
    "/?",
    "/favicon.ico",
    "/assets/x.js",
    "*",
]


@pytest.mark.parametrize("path", SPELLINGS)
def test_every_spelling_of_a_path_needs_the_token(guarded: Dashboard, path: str) -> None:
    status, body = _get(guarded.port, path)
    assert status in (400, 403), (path, status)
    assert len(body) < 2000, "the page was served"
    for upgrade in ("websocket", "websocket,", "WebSocket", "websocket, h2c", " websocket"):
        assert _upgrade(guarded.port, path, upgrade) in (400, 403), (path, upgrade)


@pytest.mark.parametrize(
    "rest", ["//", "/./", "/index.html", "/%69ndex.html", "/x/", "/t/", "/t/short/"]
)
def test_after_the_token_only_the_page_itself_is_served(guarded: Dashboard, rest: str) -> None:
    status, body = _get(guarded.port, f"/{guarded.access.token}{rest}")
    assert status == 404 and len(body) < 2000, rest


def test_the_page_is_served_at_a_tab_of_its_own(guarded: Dashboard) -> None:
    """The page at the token's path is sent to an address of a new tab (``/TOKEN/t/KEY/``), so
    that a reload of that tab asks for the same address; each visit gets another key."""
    token = guarded.access.token
    locations = []
    for _ in range(2):
        with socket.create_connection(("127.0.0.1", guarded.port), timeout=10) as sock:
            sock.sendall(
                f"GET /{token}/ HTTP/1.1\r\nHost: 127.0.0.1:{guarded.port}\r\n"
                "Connection: close\r\n\r\n".encode()
            )
            head = sock.recv(65536).decode("latin-1")
        assert head.startswith("HTTP/1.1 303")
        location = next(
            line.split(":", 1)[1].strip()
            for line in head.split("\r\n")
            if line.lower().startswith("location:")
        )
        assert re.fullmatch(rf"/{re.escape(token)}/t/[A-Za-z0-9_-]{{22}}/", location), location
        locations.append(location)
        status, body = _get(guarded.port, location)
        assert status == 200 and len(body) > 500_000
        assert handshake(f"ws://127.0.0.1:{guarded.port}{location.rstrip('/')}") == 101
    assert locations[0] != locations[1]
    # a key of the wrong shape, or a tab path without the token, is no way in
    assert _get(guarded.port, f"/{token}/t/{'x' * 15}/")[0] == 404
    assert _get(guarded.port, locations[0].replace(token, "x" * len(token)))[0] == 403


def test_a_classrooms_two_tokens_open_two_roles(warmed: Config) -> None:
    d = Dashboard(warmed, port=0, extensions=(), classroom=True)
    try:
        teacher, student = d.access.token, d.access.student_token
        assert teacher and student and teacher != student
        assert d.student_url == f"http://127.0.0.1:{d.port}/{student}/"
        for path, role in ((f"/{teacher}/t/{'a' * 22}", "teacher"), (f"/{student}", "student")):
            admitted = d.access.admitted(Request(path, websockets.Headers()))
            assert admitted is not None and admitted.role == role
        assert d.access.admitted(Request("/nobody", websockets.Headers())) is None
        assert handshake(d.student_url.replace("http", "ws").rstrip("/")) == 101
        assert handshake(f"ws://127.0.0.1:{d.port}/{student[:-1]}") == 403
    finally:
        d.stop()
    with pytest.raises(ValueError, match="different student token"):
        AccessPolicy(token="same-token", student_token="same-token")


def test_a_token_in_the_query_is_sent_to_the_path(guarded: Dashboard) -> None:
    """An address of the form ``/?token=`` (a non-browser client's) leads a browser to the page at
    the token's path, where its WebSocket carries the token too."""
    token = guarded.access.token
    request = urllib.request.Request(f"http://127.0.0.1:{guarded.port}/?token={token}")
    with urllib.request.urlopen(request, timeout=10) as r:
        assert r.status == 200
        assert r.url.startswith(guarded.url + "t/")
    assert _get(guarded.port, "/?token=wrong")[0] == 403
    assert _get(guarded.port, f"/?token={token}&token={token}")[0] == 403


def test_the_server_refuses_to_start_when_viser_binds_without_the_guard(
    warmed: Config, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A viser that reached websockets' ``serve`` another way is never served unguarded."""
    import viser.infra._infra as infra

    real = websockets.asyncio.server.serve
    bypass = types.SimpleNamespace(
        asyncio=types.SimpleNamespace(server=types.SimpleNamespace(serve=real)),
        datastructures=websockets.datastructures,
        exceptions=websockets.exceptions,
    )
    monkeypatch.setattr(infra, "websockets", bypass)
    with pytest.raises(RuntimeError, match="without the access check"):
        Dashboard(warmed, port=0, extensions=())


def test_the_server_refuses_to_start_when_its_requests_skip_the_check(
    warmed: Config, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A viser that went through the guarded ``serve`` but no longer hands it its requests (say,
    one that sets ``process_request`` after the call) fails the start-up probe."""
    monkeypatch.setattr(AccessPolicy, "wrap", lambda self, inner: inner)
    started = time.monotonic()
    with pytest.raises(RuntimeError, match="did not pass the access check"):
        Dashboard(warmed, port=0, extensions=())
    assert time.monotonic() - started < 10.0


# -- in a real browser ---------------------------------------------------------------------------
HOSTILE_PAGE = """<!doctype html><html><body><p>A page of another site.</p><script>
window.events = [];
const ws = new WebSocket("ws://127.0.0.1:%(port)d/", ["%(subprotocol)s"]);
ws.binaryType = "arraybuffer";
ws.onopen = () => { window.events.push("open"); };
ws.onmessage = (m) => { window.events.push("message"); };
ws.onerror = () => { window.events.push("error"); };
ws.onclose = () => { window.events.push("close"); };
fetch("http://127.0.0.1:%(port)d/", {credentials: "include"})
  .then(r => r.text()).then(t => window.events.push("read:" + t.length))
  .catch(() => window.events.push("fetch-blocked"));
</script></body></html>"""


class HostileSite:
    """Another web server on this machine (another port): it serves a page that attacks the
    dashboard from the browser, and keeps every request header the browser sent it."""

    def __init__(self, dashboard_port: int) -> None:
        page = (HOSTILE_PAGE % {"port": dashboard_port, "subprotocol": SUBPROTOCOL}).encode()
        self.received: list[list[tuple[str, str]]] = []
        received = self.received

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                received.append([("path", self.path), *self.headers.items()])
                self.send_response(200)
                self.send_header("Content-Type", "text/html; charset=utf-8")
                self.send_header("Content-Length", str(len(page)))
                self.end_headers()
                self.wfile.write(page)

            def log_message(self, *_args: Any) -> None:
                pass

        self._server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.port = int(self._server.server_address[1])
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._server.shutdown()
        self._server.server_close()


@pytest.fixture
def hostile_site(guarded: Dashboard) -> Iterator[HostileSite]:
    site = HostileSite(guarded.port)
    yield site
    site.close()


@pytest.mark.browser
def test_another_local_server_receives_nothing_that_opens_the_dashboard(
    browser: Any, guarded: Dashboard, hostile_site: HostileSite, wait_until: Any
) -> None:
    """The user has the dashboard open, then visits pages of another server on this machine (the
    same host names, another port) in the same browser. Nothing the browser sends that server
    holds the token, its page's WebSocket is refused, and the server itself, replaying every
    header it received, cannot open the dashboard either."""
    context = browser.new_context(viewport=VIEWPORT)
    try:
        page = context.new_page()
        page.goto(guarded.url)
        page.get_by_role("button", name="Play", exact=True).wait_for(timeout=60000)
        wait_until(lambda: len(guarded.sessions) == 1, timeout=30.0)
        assert context.cookies() == [], "the dashboard set a cookie"

        for host in ("127.0.0.1", "localhost"):
            hostile = context.new_page()
            hostile.goto(f"http://{host}:{hostile_site.port}/from-{host}")
            hostile.wait_for_function(
                "window.events.includes('close') && window.events.some("
                "e => e === 'fetch-blocked' || e.startsWith('read:'))",
                timeout=30000,
            )
            events = hostile.evaluate("window.events")
            assert "open" not in events and "message" not in events, events
            assert not any(e.startswith("read:") for e in events), events
        time.sleep(1.0)
        assert len(guarded.sessions) == 1, "the other site's page got a session of its own"

        token = guarded.access.token
        assert len(hostile_site.received) >= 2
        for headers in hostile_site.received:
            assert not any(token in value for _, value in headers), headers
            replayed = {k: v for k, v in headers if k.lower() in ("cookie", "authorization")}
            assert handshake(f"ws://127.0.0.1:{guarded.port}/", **replayed) == 403
    finally:
        context.close()


@pytest.mark.browser
def test_a_page_without_the_token_gets_no_gui(browser: Any, guarded: Dashboard) -> None:
    context = browser.new_context(viewport=VIEWPORT)
    try:
        page = context.new_page()
        response = page.goto(f"http://127.0.0.1:{guarded.port}/")
        assert response is not None and response.status == 403
        assert page.get_by_text("This dashboard needs its access link").is_visible()
        time.sleep(2.0)
        assert page.get_by_role("button", name="Play", exact=True).count() == 0
        assert not guarded.sessions
        # the printed URL then works in the same tab
        page.goto(guarded.url)
        page.get_by_role("button", name="Play", exact=True).wait_for(timeout=60000)
        assert len(guarded.sessions) == 1
        # an address with the token in its query lands on the page at the token's path
        page.goto(f"http://127.0.0.1:{guarded.port}/?token={guarded.access.token}")
        assert page.url.startswith(guarded.url + "t/")
        page.get_by_role("button", name="Play", exact=True).wait_for(timeout=60000)
    finally:
        context.close()
