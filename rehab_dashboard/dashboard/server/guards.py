"""What the dashboard does about clients that send what a browser would not, and about memory
that closed sessions leave behind.

:func:`guard_gui_updates` drops a GUI update whose value cannot be the widget's (viser would
raise inside its handler, an unhandled traceback on the event loop); :func:`release_memory` gives
the heap that a closed session freed back to the system, and :func:`keep_heap_small` (at the
server's start) keeps large blocks out of the heap, where what is freed would stay.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import math
import threading
import time
from collections.abc import Iterator
from typing import Any

import viser
from viser import _messages

from rehab_dashboard.core.libc import c_library, set_heap_thresholds
from rehab_dashboard.dashboard.server.internals import speed_up_handles

__all__ = [
    "HEAP_ARENAS",
    "MMAP_THRESHOLD",
    "RELEASE_AFTER_S",
    "RELEASE_LATEST_S",
    "TRIM_THRESHOLD",
    "bound_heap",
    "closing_ok",
    "guard_gui_updates",
    "keep_heap_small",
    "release_memory",
    "tune_process",
]

log = logging.getLogger(__name__)

_SHOWN = 80
"""At most this many characters of a value a client sent go into the log."""


def _cast_ok(current: Any, value: Any) -> bool:
    """Whether viser's cast of ``value`` to the type of ``current`` succeeds (it calls
    ``type(current)(value)``, element by element for a tuple)."""
    try:
        if isinstance(current, tuple):
            if not isinstance(value, list | tuple) or len(current) == 0:
                return isinstance(value, list | tuple)
            typ = type(current[0])
            for x in value:
                _cast_one(typ, x)
        else:
            _cast_one(type(current), value)
    except (TypeError, ValueError, OverflowError):
        return False
    return True


def _cast_one(typ: type, value: Any) -> None:
    """Raise TypeError/ValueError/OverflowError unless ``value`` is one of ``typ``'s values."""
    if typ in (int, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise TypeError(f"{type(value).__name__} for a number")
        converted = typ(value)  # int(inf) and float(10**400) raise OverflowError
        if not math.isfinite(converted):
            raise ValueError("not a finite number")
    elif typ in (bool, str):
        if not isinstance(value, typ):
            raise TypeError(f"{type(value).__name__} for {typ.__name__}")
    else:
        typ(value)


def _libc() -> Any:
    libc = c_library()
    return libc if hasattr(libc, "malloc_trim") else None  # glibc only


_LIBC = _libc()

MMAP_THRESHOLD = 128 * 1024
"""Allocations from this size on get pages of their own, given back when freed [bytes]."""
TRIM_THRESHOLD = 4 * 1024 * 1024
"""Free memory at the top of a heap beyond this goes back to the system at once [bytes]: room
for what one session frees (some 2.4 MB of arrays, each below :data:`MMAP_THRESHOLD`), which the
next session's arrays then reuse instead of faulting in fresh pages."""


def keep_heap_small() -> bool:
    """Fix glibc's mmap threshold at :data:`MMAP_THRESHOLD` and its trim threshold at
    :data:`TRIM_THRESHOLD`; returns whether it could.

    By default glibc raises the mmap threshold to the size of every large block freed, up to
    32 MB, and the trim threshold to twice that: after a tab's first page (plotly's 4.8 MB
    script) every allocation below that size comes from the heap, where what is freed stays in
    the process. Measured with
    ``benchmarks/bench_load.py`` (thirty tabs): once they had all left, the server held 185 MB
    more than before they came; with the thresholds fixed, 36 MB more. A trim threshold of
    256 KiB gave a session's arrays back after every session, and each session faulted in some
    280–450 fresh pages (``tests/test_libc.py``); :data:`TRIM_THRESHOLD` keeps one session's worth,
    and :func:`release_memory` still trims it all once tabs have left."""
    return set_heap_thresholds(MMAP_THRESHOLD, TRIM_THRESHOLD)


_M_ARENA_MAX = -8
HEAP_ARENAS = 2
"""The most heap arenas glibc may make for the server's threads (by default 8 per core: with a
callback thread per tab, 20 tabs left 160 MB in freed but fragmented arenas)."""


def bound_heap(arenas: int = HEAP_ARENAS) -> bool:
    """Make the threads made from now on share at most ``arenas`` glibc heap arenas, so the heap
    that closed sessions free can go back to the system; False where malloc is not glibc's."""
    if _LIBC is None or not hasattr(_LIBC, "mallopt"):
        return False
    return bool(_LIBC.mallopt(_M_ARENA_MAX, arenas))


RELEASE_AFTER_S = 1.0
"""How long :func:`release_memory` waits for more tabs to leave before it collects [s]."""

RELEASE_LATEST_S = 5.0
"""The longest a collection asked for waits while tabs keep leaving [s]."""

_release_lock = threading.Lock()
_release_timer: threading.Timer | None = None
_release_asked = 0.0


def _release_now() -> None:
    global _release_timer
    with _release_lock:
        _release_timer = None
    gc.collect()
    if _LIBC is not None:
        _LIBC.malloc_trim(0)


def release_memory(*, wait: bool = False) -> None:
    """Collect what a closed session left in reference cycles and give the freed heap back to
    the system (glibc keeps it otherwise, so the server's RSS would stay at its peak).

    A full collection holds the GIL for a while (every tab's results are on the heap), so it
    runs once, :data:`RELEASE_AFTER_S` after the last of the calls that came close together (a
    class leaving at once costs one, not thirty; never more than :data:`RELEASE_LATEST_S` after
    the first), on a thread of its own; ``wait`` runs it now, in the caller's thread."""
    global _release_timer, _release_asked
    if wait:
        _release_now()
        return
    with _release_lock:
        now = time.monotonic()
        if _release_timer is not None:
            if now - _release_asked > RELEASE_LATEST_S - RELEASE_AFTER_S:
                return  # the one asked for runs soon enough
            _release_timer.cancel()
        else:
            _release_asked = now
        _release_timer = threading.Timer(RELEASE_AFTER_S, _release_now)
        _release_timer.name = "release-memory"
        _release_timer.daemon = True
        _release_timer.start()


def _label_of(handle: Any, default: str) -> str:
    try:
        return str(handle.label)
    except Exception:  # a widget without a label
        return default


def guard_gui_updates(gui: viser.GuiApi, label: str = "dashboard") -> None:
    """Drop GUI updates whose value cannot be what the widget holds, with one log line.

    viser casts an update's value with ``type(current)(value)`` inside its message handler; a
    client sending ``"abc"`` for a number makes that raise, and the exception ends up as an
    unhandled traceback on the event loop. This wraps the handler ``gui`` registered (viser
    offers no public hook) so such a message is refused before viser sees it; every update that
    passes goes to viser's own handler unchanged.
    """
    interface = gui._websock_interface
    handlers = interface._incoming_handlers.get(_messages.GuiUpdateMessage, [])
    inputs = gui._gui_input_handle_from_uuid
    if not handlers:
        raise RuntimeError("viser registered no GUI update handler to guard; refusing to serve")
    for i, inner in enumerate(list(handlers)):
        if getattr(inner, "_rehab_guarded", False):
            continue

        async def guarded(
            client_id: int, message: _messages.GuiUpdateMessage, _inner: Any = inner
        ) -> None:
            handle = inputs.get(message.uuid)
            if handle is not None:
                state = handle._impl
                updates = message.updates if isinstance(message.updates, dict) else {}
                for name, value in updates.items():
                    if not isinstance(name, str) or not hasattr(state, name):
                        log.warning(
                            "%s: client %s sent an unknown property; dropped", label, client_id
                        )
                        return
                    if name == "value" and not _cast_ok(state.value, value):
                        shown = repr(value)
                        if len(shown) > _SHOWN:
                            shown = shown[:_SHOWN] + "…"
                        log.warning(
                            "%s: client %s sent %s for %r, which holds a %s; dropped",
                            label,
                            client_id,
                            shown,
                            _label_of(handle, message.uuid),
                            type(state.value).__name__,
                        )
                        return
            try:
                await _inner(client_id, message)
            except Exception as exc:  # the server survives any message
                log.warning("%s: update from client %s failed: %s", label, client_id, exc)

        guarded._rehab_guarded = True  # type: ignore[attr-defined]
        handlers[i] = guarded  # type: ignore[assignment]


@contextlib.contextmanager
def closing_ok(client: viser.ClientHandle) -> Iterator[None]:
    """Within this block, messages queued to a client whose connection just closed are dropped
    quietly (viser warns about them otherwise)."""
    connection = getattr(client, "_websock_connection", None)
    buffer = connection.get_message_buffer() if connection is not None else None
    sanction = getattr(buffer, "sanctioned_dead_writes", None)
    if sanction is None:
        yield
        return
    with sanction():
        yield


def tune_process() -> None:
    """What a dashboard server sets once, before its first tab: :func:`keep_heap_small`,
    :func:`bound_heap`, and
    viser's handles doing once per class what they did at every assignment
    (:func:`~rehab_dashboard.dashboard.server.internals.speed_up_handles`)."""
    keep_heap_small()
    bound_heap()
    speed_up_handles()
