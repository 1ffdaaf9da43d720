"""The address the dashboard listens on: whether it is this machine's loopback, and whether this
machine can listen on it at all. One definition for the command line (before viser loads) and
the server.
"""

from __future__ import annotations

import contextlib
import dataclasses
import ipaddress
import socket

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fields import cut, echo
from rehab_dashboard.core.config.groups import SessionParams

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "MAX_ITERATIONS",
    "check_host",
    "is_loopback_name",
    "lan_address",
]

DEFAULT_MAX_ITERATIONS = 100
"""What one client may ask for ``session.iterations`` unless ``serve --max-iterations`` says."""
MAX_ITERATIONS = int(
    next(f for f in dataclasses.fields(SessionParams) if f.name == "iterations").metadata["hi"]
)
"""The config's own upper bound of ``session.iterations``, from its metadata."""


def is_loopback_name(host: str) -> bool:
    """Whether a host name or address (``localhost``, ``127.0.0.1``, ``[::1]``) is this machine's
    loopback: the one definition the server's binding and the Host check share."""
    host = host.lower().strip("[]")
    if host == "localhost" or host.endswith(".localhost"):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_host(host: str) -> None:
    """Refuse an address that is not this machine's (the server could never listen on it).

    The name is resolved and each address is bound, on a free port, for a moment: binding
    succeeds exactly for this machine's own addresses (and the wildcard ones, 0.0.0.0 and ::).
    """
    shown = echo(host)
    allowed = "127.0.0.1, 0.0.0.0 (every interface), ::, or an address of this machine"
    try:
        infos = socket.getaddrinfo(host, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, socket.gaierror) else str(exc)
        raise ConfigError(
            f"--host: {shown} cannot be resolved: {cut(str(reason))}; use an address of this "
            "machine, e.g. 127.0.0.1 or 0.0.0.0; allowed: 127.0.0.1, 0.0.0.0, :: or this "
            "machine's own addresses"
        ) from None
    for family, kind, proto, _, address in infos:
        try:
            with socket.socket(family, kind, proto) as sock:
                sock.bind((address[0], 0, *address[2:]))
            return
        except OSError:
            continue
    addresses = ", ".join(sorted({str(i[4][0]) for i in infos}))
    if addresses != host:
        shown += f" ({echo(addresses)})"
    raise ConfigError(
        f"--host: {shown} is not an address of this machine, so the "
        f"dashboard cannot listen on it; allowed: {allowed}"
    )


def lan_address() -> str:
    """This machine's address on its network (the one a packet to the outside would leave
    from; no packet is sent), or 127.0.0.1 without a network."""
    with contextlib.suppress(OSError), socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.connect(("192.0.2.1", 9))  # TEST-NET-1: routing only
        return str(sock.getsockname()[0])
    return "127.0.0.1"
