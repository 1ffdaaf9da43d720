"""Limits on every upload of a client, applied before viser buffers a file.

viser 1.1.1 assembles an upload from parts in memory and only then calls the button's
callback, so a limit checked there comes after a 200 MB file has been held whole (the server's
RSS went to 834 MB for one). The browser announces every upload with a
``FileTransferStartUpload`` message that declares its size before any part is sent; viser
offers no hook on it, so :func:`limit_uploads` wraps, once per client GUI, the handlers that
GUI registered for that message and for ``FileTransferPart`` (an :class:`UploadGuard`):

* **each upload**: an announced size over the button's limit (:class:`UploadLimit`; any other
  input of the GUI takes :data:`DEFAULT_MAX_BYTES`) is refused at once: viser never opens the
  transfer, so the parts that follow are dropped unbuffered (viser ignores parts of a transfer
  it does not know), and ``on_refused`` says so to the user;
* **each client**: the uploads one client has open at a time may announce at most
  :data:`CLIENT_MAX_BYTES` together; one more is refused the same way;
* **the truth**: a client that declares a size and then sends more bytes is cut off as soon as
  the parts received pass what it declared: that part is not buffered, and the transfer viser
  had opened is dropped with what it held;
* **abandoned transfers**: one that receives no part for :data:`IDLE_S` seconds is dropped with
  what it held (viser itself drops a client's transfers only when it disconnects).

:func:`library_warning` is the Sessions tab's line when the library file grows over the size
set with ``serve --library-warn-mb``.
"""

from __future__ import annotations

import asyncio
import html
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import viser
from viser import _messages

__all__ = [
    "CLIENT_MAX_BYTES",
    "DEFAULT_MAX_BYTES",
    "IDLE_S",
    "UploadGuard",
    "UploadLimit",
    "library_warning",
    "limit_uploads",
    "too_large",
]

log = logging.getLogger(__name__)

DEFAULT_MAX_BYTES = 50 * 2**20
"""The limit of an upload to an input that has none of its own (the largest button's)."""
CLIENT_MAX_BYTES = 64 * 2**20
"""What the uploads one client has open at a time may announce together [bytes]."""
IDLE_S = 30.0
"""A transfer that receives no part for this long is dropped [s]."""


@dataclass(frozen=True)
class UploadLimit:
    """The limit of one upload button: at most ``max_bytes``, ``what`` names it to the user."""

    max_bytes: int
    what: str


def too_large(what: str, name: str, size: int, max_bytes: int) -> str:
    """The refusal of a file of ``size`` bytes (one line, the name shortened)."""
    return (
        f"{what} {_shown(name)} is {size / 2**20:.1f} MB; allowed: up to "
        f"{max_bytes / 2**20:g} MB (as on the command line)"
    )


def _shown(name: str) -> str:
    return repr(name if len(name) <= 60 else name[:60] + "…")


@dataclass
class _Transfer:
    limit: UploadLimit
    name: str
    declared: int
    received: int
    seen: float
    refuse: Callable[[str], None]


class UploadGuard:
    """The limits of one client GUI's uploads (see the module docstring); made by
    :func:`limit_uploads`, which adds each button's limit to it."""

    def __init__(self, gui: viser.GuiApi) -> None:
        self._states = gui._current_file_upload_states
        self._limits: dict[str, tuple[UploadLimit, Callable[[str], None]]] = {}
        self.transfers: dict[str, _Transfer] = {}
        """The transfers open now (tests)."""
        self.idle_s = IDLE_S
        self.client_max_bytes = CLIENT_MAX_BYTES
        handlers = gui._websock_interface._incoming_handlers
        for cls, wrap in (
            (_messages.FileTransferStartUpload, self._wrap_start),
            (_messages.FileTransferPart, self._wrap_part),
        ):
            registered = handlers.get(cls)
            if not registered:
                raise RuntimeError(f"viser registered no {cls.__name__} handler: uploads unguarded")
            for i, inner in enumerate(list(registered)):
                registered[i] = wrap(inner)

    def add(self, handle: Any, limit: UploadLimit, on_refused: Callable[[str], None]) -> None:
        """Limit uploads to ``handle`` to ``limit``; refusals go to ``on_refused``."""
        self._limits[handle._impl.uuid] = (limit, on_refused)

    def _limit_of(self, uuid: Any) -> tuple[UploadLimit, Callable[[str], None]]:
        found = self._limits.get(uuid)
        if found is not None:
            return found
        fallback = next(iter(self._limits.values()), None)
        notify = fallback[1] if fallback is not None else _log_only
        return UploadLimit(DEFAULT_MAX_BYTES, "upload"), notify

    def _drop(self, transfer_uuid: str) -> None:
        self.transfers.pop(transfer_uuid, None)
        self._states.pop(transfer_uuid, None)  # what viser buffered goes too

    def sweep(self, now: float | None = None) -> int:
        """Drop the transfers idle for :attr:`idle_s`; how many were dropped."""
        now = time.monotonic() if now is None else now
        idle = [u for u, t in self.transfers.items() if now - t.seen >= self.idle_s]
        for u in idle:
            t = self.transfers[u]
            self._drop(u)
            log.info("upload %s dropped: no part for %.0f s", _shown(t.name), self.idle_s)
            _deliver(t.refuse, f"{t.limit.what} {_shown(t.name)}: the transfer stopped; dropped")
        return len(idle)

    def _later(self) -> None:
        try:
            asyncio.get_running_loop().call_later(self.idle_s + 0.5, self.sweep)
        except RuntimeError:  # not on the event loop (a direct call): the next message sweeps
            pass

    def _wrap_start(self, inner: Any) -> Any:
        def start(client_id: int, message: _messages.FileTransferStartUpload) -> Any:
            self.sweep()
            limit, refuse = self._limit_of(message.source_component_uuid)
            size = message.size_bytes
            name = str(message.filename)
            if not isinstance(size, int) or isinstance(size, bool) or size < 0:
                _deliver(refuse, f"{limit.what} {_shown(name)}: no size announced; refused")
                return None
            if size > limit.max_bytes:
                _deliver(refuse, too_large(limit.what, name, size, limit.max_bytes))
                return None
            open_bytes = sum(t.declared for t in self.transfers.values())
            if open_bytes + size > self.client_max_bytes:
                _deliver(
                    refuse,
                    f"{limit.what} {_shown(name)}: {size / 2**20:.1f} MB more than the "
                    f"{open_bytes / 2**20:.1f} MB being uploaded; allowed: up to "
                    f"{self.client_max_bytes / 2**20:g} MB at a time",
                )
                return None
            self.transfers[message.transfer_uuid] = _Transfer(
                limit, name, size, 0, time.monotonic(), refuse
            )
            self._later()
            result = inner(client_id, message)
            if message.transfer_uuid not in self._states:  # finished at once (0 bytes)
                self.transfers.pop(message.transfer_uuid, None)
            return result

        return start

    def _wrap_part(self, inner: Any) -> Any:
        def part(client_id: int, message: _messages.FileTransferPart) -> Any:
            t = self.transfers.get(message.transfer_uuid)
            if t is None:  # refused, dropped or unknown: viser would ignore it too
                self._states.pop(message.transfer_uuid, None)
                return None
            t.received += len(message.content)
            t.seen = time.monotonic()
            if t.received > t.declared:
                self._drop(message.transfer_uuid)
                _deliver(
                    t.refuse,
                    f"{t.limit.what} {_shown(t.name)}: the browser sent more than the "
                    f"{t.declared} bytes it announced; refused (allowed: up to "
                    f"{t.limit.max_bytes / 2**20:g} MB)",
                )
                return None
            result = inner(client_id, message)
            if message.transfer_uuid not in self._states:  # finished (or dropped by viser)
                self.transfers.pop(message.transfer_uuid, None)
            return result

        return part


def _log_only(message: str) -> None:
    log.warning("upload refused: %s", message)


def _deliver(on_refused: Callable[[str], None], message: str) -> None:
    try:
        on_refused(message)
    except Exception:  # a client already gone
        log.debug("upload refusal not delivered", exc_info=True)


def limit_uploads(
    gui: viser.GuiApi,
    limits: Sequence[tuple[Any, UploadLimit]],
    on_refused: Callable[[str], None],
) -> UploadGuard:
    """Refuse uploads to the buttons in ``limits`` (``(upload handle, limit)`` pairs) that exceed
    their limit; every other upload of ``gui`` is limited too (see the module docstring).

    The first call on a GUI installs its :class:`UploadGuard`; later calls add their buttons to
    it. ``on_refused(message)`` runs on viser's event loop: it must not block (queue a
    notification).
    """
    guard = getattr(gui, "_rehab_upload_guard", None)
    if guard is None:
        guard = UploadGuard(gui)
        gui._rehab_upload_guard = guard  # type: ignore[attr-defined]
    for handle, limit in limits:
        guard.add(handle, limit, on_refused)
    return guard


def library_warning(path: Path, warn_bytes: int | None) -> str:
    """The tab's warning when the library file is over ``warn_bytes`` ("" when it is not)."""
    if warn_bytes is None:
        return ""
    try:
        size = path.stat().st_size
    except OSError:
        return ""
    if size <= warn_bytes:
        return ""
    return (
        "<p id='rehab-library-warning' style='font-size:12px;color:#8a4b00;background:#fff3e0;"
        "padding:4px 6px;border-radius:4px'>"
        + html.escape(
            f"The library is {size / 2**20:.0f} MB, over the {warn_bytes / 2**20:.3g} MB set "
            "(serve --library-warn-mb): download and delete sessions you no longer need."
        )
        + "</p>"
    )
