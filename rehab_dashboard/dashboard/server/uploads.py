"""Size limits on the dashboard's upload buttons, applied before viser buffers a file.

viser 1.1.1 assembles an upload from parts in memory and only then calls the button's
callback, so a limit checked there comes after a 200 MB file has been held whole (the server's
RSS went to 834 MB for one). The browser announces every upload with a
``FileTransferStartUpload`` message that declares its size before any part is sent; viser
offers no hook on it, so :func:`limit_uploads` wraps the handlers that the client's GUI
registered for that message and for ``FileTransferPart``:

* an announced size over the limit is refused at once: viser never opens the transfer, so the
  parts that follow are dropped unbuffered (viser ignores parts of a transfer it does not know),
  and ``on_refused`` says so to the user;
* a client that declares a size and then sends more bytes is cut off as soon as the parts
  received pass what it declared: that part is not buffered, and the transfer viser had opened
  is dropped with what it held.

:func:`library_warning` is the Sessions tab's line when the library file grows over the size
set with ``serve --library-warn-mb``.
"""

from __future__ import annotations

import html
import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import viser
from viser import _messages

__all__ = ["UploadLimit", "library_warning", "limit_uploads", "too_large"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class UploadLimit:
    """The limit of one upload button: at most ``max_bytes``, ``what`` names it to the user."""

    max_bytes: int
    what: str


def too_large(what: str, name: str, size: int, max_bytes: int) -> str:
    """The refusal of a file of ``size`` bytes (one line, the name shortened)."""
    shown = name if len(name) <= 60 else name[:60] + "…"
    return (
        f"{what} {shown!r} is {size / 2**20:.1f} MB; allowed: up to {max_bytes / 2**20:g} MB "
        "(as on the command line)"
    )


def limit_uploads(
    gui: viser.GuiApi,
    limits: Sequence[tuple[Any, UploadLimit]],
    on_refused: Callable[[str], None],
) -> None:
    """Refuse uploads to the buttons in ``limits`` (``(upload handle, limit)`` pairs) that exceed
    their limit.

    ``on_refused(message)`` runs on viser's event loop: it must not block (queue a notification).
    """
    by_uuid = {handle._impl.uuid: limit for handle, limit in limits}
    handlers = gui._websock_interface._incoming_handlers
    transfers: dict[str, tuple[UploadLimit, str, int, int]] = {}
    """Each open transfer: (its limit, file name, bytes announced, bytes received so far)."""
    states = gui._current_file_upload_states

    def refuse(message: str) -> None:
        try:
            on_refused(message)
        except Exception:  # a client already gone
            log.debug("upload refusal not delivered", exc_info=True)

    def wrap_start(inner: Any) -> Any:
        def start(client_id: int, message: _messages.FileTransferStartUpload) -> Any:
            limit = by_uuid.get(message.source_component_uuid)
            if limit is not None:
                size = message.size_bytes
                if not isinstance(size, int) or size < 0 or size > limit.max_bytes:
                    name = str(message.filename)
                    refuse(too_large(limit.what, name, int(size or 0), limit.max_bytes))
                    return None
                transfers[message.transfer_uuid] = (limit, str(message.filename), size, 0)
            return inner(client_id, message)

        return start

    def wrap_part(inner: Any) -> Any:
        def part(client_id: int, message: _messages.FileTransferPart) -> Any:
            entry = transfers.get(message.transfer_uuid)
            if entry is not None:
                limit, name, declared, received = entry
                received += len(message.content)
                if received > declared:
                    transfers.pop(message.transfer_uuid, None)
                    states.pop(message.transfer_uuid, None)  # what viser buffered goes too
                    shown = name if len(name) <= 60 else name[:60] + "…"
                    refuse(
                        f"{limit.what} {shown!r}: the browser sent more than the {declared} "
                        f"bytes it announced; refused (allowed: up to "
                        f"{limit.max_bytes / 2**20:g} MB)"
                    )
                    return None
                transfers[message.transfer_uuid] = (limit, name, declared, received)
            result = inner(client_id, message)
            if message.transfer_uuid not in states:  # finished (or dropped by viser)
                transfers.pop(message.transfer_uuid, None)
            return result

        return part

    for cls, wrap in (
        (_messages.FileTransferStartUpload, wrap_start),
        (_messages.FileTransferPart, wrap_part),
    ):
        registered = handlers.get(cls, [])
        if not registered:
            raise RuntimeError(f"viser registered no {cls.__name__} handler to limit")
        for i, inner in enumerate(list(registered)):
            registered[i] = wrap(inner)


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
