"""Who may reach the dashboard: one rule for every request, deny by default.

The dashboard's data (the session library, every parameter, downloads) travels only over viser's
WebSocket, and its page is served on the same port. Any page the user visits may open a WebSocket
to ``ws://127.0.0.1:PORT`` (browsers send no CORS preflight for it), and any other server on this
machine that the browser visits receives the cookies of ``127.0.0.1``, whatever their port
(cookies are not scoped by port). So the dashboard keeps no secret in a cookie. The check:

- **A token in the path**, random per server start (or ``--token``), printed in the URL
  ``http://127.0.0.1:8080/TOKEN/``. viser's page opens its WebSocket at the page's own path
  (``ws://127.0.0.1:8080/TOKEN``), so the token travels only to this port, in requests the
  browser makes to the dashboard itself; the page is sent with ``Referrer-Policy: no-referrer`` so
  a link followed from it does not carry its address away. A client that is not a browser may
  instead put ``?token=`` on the URL or send ``Authorization: token …``; a page asked for with
  ``?token=`` is redirected to the path form.
- **Every request is judged by the same rule**, whatever its path, its spelling (``//``,
  ``/./``, ``/%69ndex.html``) or its ``Upgrade`` header: it must carry the token, and after the
  token the only paths served are a tab's: the page at ``/t/KEY/`` and its WebSocket at
  ``/t/KEY`` (KEY the tab's own, 16 to 64 URL-safe characters; a page asked for at ``/`` is
  sent to a new one, so that a reload of that tab finds its work again,
  :mod:`~rehab_dashboard.dashboard.server.recall`). Everything else is refused (403 without
  the token, 404 with it) before viser sees it.
- **Two tokens in a classroom** (``--classroom``): the teacher's and the students'. Which one a
  request carries is its :data:`Role`; the dashboard reads it again from the connection's upgrade
  request (:meth:`AccessPolicy.admitted`).
- **The Origin**, on every request that has one, must be the server's own (the scheme and the
  ``Host`` the request was sent to) or one listed with ``--allow-origin``. A request without
  ``Origin`` does not come from a script of a web page and is judged by its token alone.
- **The Host**: a server that listens on loopback answers only requests addressed to a loopback
  name, so a DNS-rebinding page (``evil.example`` resolving to 127.0.0.1) is refused too. A
  server on another interface must ask for a token: :class:`AccessPolicy` refuses to be made
  without a token and without the loopback check (``--host 0.0.0.0 --no-token``), since a
  rebinding page would then be same-origin with the dashboard.

viser 1.1.1 offers no hook on the request. :func:`guarded_server` starts the viser server with
its own ``process_request`` wrapped by :meth:`AccessPolicy.wrap`: it substitutes the ``serve``
that viser calls for exactly the time the server takes to bind. It then fails closed twice: it
refuses to start if viser did not go through the substitute, and it sends the bound port one
probe request that only the wrapped check can answer, refusing to start if the answer does not
come from it (so the dashboard is never served unguarded, whatever viser changed inside).
"""

from __future__ import annotations

import dataclasses
import hmac
import html
import http
import re
import secrets
import socket
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Literal
from urllib.parse import parse_qs, urlsplit

import viser
import websockets.asyncio.server
from websockets.asyncio.server import ServerConnection
from websockets.datastructures import Headers
from websockets.http11 import Request, Response

from rehab_dashboard.dashboard.server.address import is_loopback_name

__all__ = [
    "MAX_MESSAGE_BYTES",
    "PROBE_HEADER",
    "AccessPolicy",
    "Admitted",
    "ProcessRequest",
    "Role",
    "guarded_server",
    "new_tab_key",
    "new_token",
]

_PATCH_LOCK = threading.Lock()
PROBE_HEADER = "X-Rehab-Dashboard-Probe"
"""The header of the start-up probe (see :func:`guarded_server`)."""
_PROBE_TIMEOUT_S = 10.0

ProcessRequest = Callable[[ServerConnection, Request], Response | None]

_PAGE_HEADERS = (
    ("Cache-Control", "no-store"),
    ("Referrer-Policy", "no-referrer"),
    ("X-Content-Type-Options", "nosniff"),
    ("X-Frame-Options", "DENY"),
    ("Content-Security-Policy", "frame-ancestors 'none'"),
)


def new_token() -> str:
    """A fresh random token (32 URL-safe characters, 192 bits)."""
    return secrets.token_urlsafe(24)


def _hostname(host_header: str) -> str:
    """The host name of a ``Host`` header value (``[::1]:8080`` → ``::1``)."""
    try:
        return (urlsplit(f"//{host_header}").hostname or "").lower()
    except ValueError:
        return ""


def _header(request: Request, name: str) -> str | None:
    """A header's value; None when it is missing or given more than once (ambiguous)."""
    values = request.headers.get_all(name)
    return values[0] if len(values) == 1 else None


def _is_upgrade(request: Request) -> bool:
    """Whether any spelling of the ``Upgrade`` headers asks for a WebSocket (``websocket,`` too)."""
    return any(
        part.strip().lower() == "websocket"
        for value in request.headers.get_all("Upgrade")
        for part in value.split(",")
    )


def _page(status: http.HTTPStatus, title: str, body: str) -> Response:
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>Rehab dashboard</title>"
        "<style>body{font:16px system-ui,sans-serif;max-width:40em;margin:4em auto;"
        "padding:0 1em;color:#222}code{background:#eee;padding:0 .2em}</style></head>"
        f"<body><h1>{html.escape(title)}</h1><p>{body}</p></body></html>"
    ).encode()
    headers = Headers([("Content-Type", "text/html; charset=utf-8"), *_PAGE_HEADERS])
    headers["Content-Length"] = str(len(page))
    return Response(status.value, status.phrase, headers, page)


def _not_found() -> Response:
    return _page(http.HTTPStatus.NOT_FOUND, "Not found", "This dashboard has one page.")


def _redirect(location: str) -> Response:
    headers = Headers([("Location", location), ("Content-Length", "0"), *_PAGE_HEADERS])
    status = http.HTTPStatus.SEE_OTHER
    return Response(status.value, status.phrase, headers, b"")


Role = Literal["teacher", "student"]
"""Who a request comes from: the token it carries. Without ``--classroom`` every tab is the
teacher's (one person, all rights)."""

_TAB_KEY = re.compile(r"[A-Za-z0-9_-]{16,64}")


def new_tab_key() -> str:
    """A fresh key for one browser tab (22 URL-safe characters)."""
    return secrets.token_urlsafe(16)


@dataclass(frozen=True)
class Admitted:
    """A request that may pass: who sent it, its tab's key (None without one) and the path viser
    is to serve it at."""

    role: Role
    tab: str | None
    path: str


@dataclass(frozen=True)
class AccessPolicy:
    """What a request to the dashboard must show (see the module docstring).

    ``token`` None means no token is asked for (``--no-token``, loopback only);
    ``student_token`` (``--classroom``) is a second token whose requests come from students;
    ``allowed_origins`` are origins (``scheme://host[:port]``) besides the server's own whose
    pages may use the dashboard, ``*`` for any; ``loopback_only`` refuses requests addressed to a
    non-loopback host name. Raises ValueError for no token without the loopback check (any
    DNS-rebinding page would get in), or for a student token without a teacher's.
    """

    token: str | None = field(default_factory=new_token)
    allowed_origins: tuple[str, ...] = ()
    loopback_only: bool = True
    student_token: str | None = None
    _probe: str = field(default_factory=new_token, repr=False, compare=False)
    _probed: threading.Event = field(default_factory=threading.Event, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.token is None and not self.loopback_only:
            raise ValueError(
                "a dashboard that listens beyond this machine must ask for a token "
                "(--no-token is allowed only with a loopback --host such as 127.0.0.1)"
            )
        if self.student_token is not None and (
            self.token is None or self.student_token == self.token
        ):
            raise ValueError("a classroom needs a teacher's token and a different student token")

    @property
    def path(self) -> str:
        """The teacher's page path: ``/TOKEN/``, or ``/`` without a token."""
        return f"/{self.token}/" if self.token is not None else "/"

    @property
    def student_path(self) -> str | None:
        """The students' page path (``/STUDENT_TOKEN/``), None outside a classroom."""
        return f"/{self.student_token}/" if self.student_token is not None else None

    def _role_of_token(self, given: str) -> Role | None:
        role: Role | None = None
        for token, who in ((self.token, "teacher"), (self.student_token, "student")):
            if token is not None and hmac.compare_digest(given.encode(), token.encode()):
                role = who  # type: ignore[assignment]
        return role

    def _split(self, request: Request) -> tuple[Role | None, str, str]:
        """``(role, rest, query)``: who the token says sent it (None without a token of this
        server), the path after the token and the raw query."""
        raw_path, _, query = request.path.partition("?")
        if self.token is None:
            return "teacher", raw_path, query
        first, slash, rest = raw_path.removeprefix("/").partition("/")
        role = self._role_of_token(first) if raw_path.startswith("/") else None
        if role is not None:
            return role, slash + rest or "/", query
        try:
            given = parse_qs(query, max_num_fields=16).get("token", [])
        except ValueError:
            given = []
        if len(given) == 1 and (role := self._role_of_token(given[0])) is not None:
            return role, raw_path, query
        auth = _header(request, "Authorization") or ""
        if auth[:6].lower() == "token " and (role := self._role_of_token(auth[6:].strip())):
            return role, raw_path, query
        return None, raw_path, query

    def origin_ok(self, request: Request) -> bool:
        """Whether a request's Origin (if it has one) may use the dashboard."""
        if not request.headers.get_all("Origin"):
            return True
        origin = _header(request, "Origin")
        if origin is None:
            return False
        origin = origin.rstrip("/").lower()
        if "*" in self.allowed_origins or origin in {
            o.rstrip("/").lower() for o in self.allowed_origins
        }:
            return True
        host = (_header(request, "Host") or "").lower()
        return bool(host) and origin in (f"http://{host}", f"https://{host}")

    def judge(self, request: Request, port: int) -> Response | Admitted:
        """The refusal (or redirect) for a request, or what it is admitted as.

        After the token the page is served at ``/t/KEY/`` (and its WebSocket at ``/t/KEY``),
        KEY a tab's own: a page asked for at ``/`` is sent to a new key, so that a reload of
        that tab (the same address) finds its work again. Nothing else is served."""
        host = _header(request, "Host")
        if host is None or (self.loopback_only and not is_loopback_name(_hostname(host))):
            return _page(
                http.HTTPStatus.FORBIDDEN,
                "Not this address",
                "This dashboard listens on this machine only; open the address that "
                "<code>rehab-dashboard serve</code> printed, which begins with "
                f"<code>http://127.0.0.1:{port}/</code>.",
            )
        if not self.origin_ok(request):
            return _page(
                http.HTTPStatus.FORBIDDEN,
                "Another site may not use this dashboard",
                "The page that asked comes from another origin.",
            )
        role, rest, query = self._split(request)
        if role is None:
            return _page(
                http.HTTPStatus.FORBIDDEN,
                "This dashboard needs its access link",
                "Open the address that <code>rehab-dashboard serve</code> printed: "
                f"<code>http://127.0.0.1:{port}/</code> followed by a long access code and "
                "<code>/</code>. The code is made anew each time the server starts "
                "(<code>--token</code> sets one).",
            )
        upgrade = _is_upgrade(request)
        base = self.path if role == "teacher" else str(self.student_path)
        tab: str | None = None
        if rest.startswith("/t/"):
            key, _, tail = rest[3:].partition("/")
            if not _TAB_KEY.fullmatch(key) or tail or (not upgrade and not rest.endswith("/")):
                return _not_found()
            tab = key
        elif rest != "/":
            return _not_found()
        if not upgrade and tab is None:
            # a page without its tab's key (or asked for with ?token=): give it one
            return _redirect(f"{base}t/{new_tab_key()}/")
        return Admitted(role, tab, "/" + ("?" + query if query else ""))

    def admitted(self, request: Request) -> Admitted | None:
        """Who sent a request that passed, and its tab's key, judged again from the request as
        it came (a connection's role and tab after the upgrade); None if it would be refused."""
        role, rest, _query = self._split(request)
        if role is None:
            return None
        tab = None
        if rest.startswith("/t/"):
            key = rest[3:].rstrip("/")
            tab = key if _TAB_KEY.fullmatch(key) else None
        return Admitted(role, tab, "/")

    def wrap(self, inner: ProcessRequest | None) -> ProcessRequest:
        """viser's ``process_request`` with this check in front of it."""

        def process_request(connection: ServerConnection, request: Request) -> Response | None:
            if _header(request, PROBE_HEADER) == self._probe:
                self._probed.set()
                return Response(http.HTTPStatus.NO_CONTENT.value, "No Content", Headers(), b"")
            verdict = self.judge(request, int(connection.local_address[1]))
            if isinstance(verdict, Response):
                return verdict
            request = dataclasses.replace(request, path=verdict.path)
            response = inner(connection, request) if inner is not None else None
            if response is not None:
                for name, value in _PAGE_HEADERS:
                    response.headers[name] = value
            return response

        return process_request

    def probe(self, host: str, port: int) -> bool:
        """Whether a request sent to ``host:port`` reaches this policy's check (start-up)."""
        self._probed.clear()
        address = {"0.0.0.0": "127.0.0.1", "::": "::1", "": "127.0.0.1"}.get(host, host)
        request = (
            f"GET / HTTP/1.1\r\nHost: {address}\r\n{PROBE_HEADER}: {self._probe}\r\n"
            "Connection: close\r\n\r\n"
        ).encode()
        try:
            with socket.create_connection((address, port), timeout=_PROBE_TIMEOUT_S) as sock:
                sock.sendall(request)
                sock.recv(1024)
        except OSError:
            return False
        return self._probed.wait(1.0)  # set before the answer was sent, when the check ran


MAX_MESSAGE_BYTES = 16 * 2**20
"""The largest message a client may send [bytes]; a larger one closes its connection (1009)
before it is held. viser asks websockets for 50 MB; what a page sends at most is the 3D view as
PNG for a picture (at most 1920 × 1920 RGBA: under 15 MB even incompressible) or an upload's
512 KB part, so 16 MB passes both and one message can no longer hold 50 MB of the server."""


@contextmanager
def _serve_guarded_by(policy: AccessPolicy) -> Iterator[list[bool]]:
    used: list[bool] = []
    original = websockets.asyncio.server.serve

    def serve(*args: Any, **kwargs: Any) -> Any:
        kwargs["process_request"] = policy.wrap(kwargs.get("process_request"))
        kwargs["max_size"] = MAX_MESSAGE_BYTES
        used.append(True)
        return original(*args, **kwargs)

    with _PATCH_LOCK:
        websockets.asyncio.server.serve = serve  # type: ignore[assignment,misc]
        try:
            yield used
        finally:
            websockets.asyncio.server.serve = original  # type: ignore[misc]


def guarded_server(policy: AccessPolicy, **kwargs: Any) -> viser.ViserServer:
    """A :class:`viser.ViserServer` (``kwargs`` as viser's) whose every request passes ``policy``.

    Raises RuntimeError, with the server stopped, if viser bound its socket without the guard (a
    viser that no longer calls ``websockets.asyncio.server.serve``) or if a probe request to the
    bound port is not answered by the guard: the dashboard is never served unprotected.
    """
    with _serve_guarded_by(policy) as used:
        server = viser.ViserServer(**kwargs)
    if not used:
        server.stop()
        raise RuntimeError(
            "viser started its server without the access check; refusing to serve unprotected"
        )
    if not policy.probe(str(kwargs.get("host", "0.0.0.0")), int(server.get_port())):
        server.stop()
        raise RuntimeError(
            "a request to the dashboard's port did not pass the access check; refusing to serve "
            "unprotected"
        )
    return server
