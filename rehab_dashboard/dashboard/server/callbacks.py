"""viser's callback threads given an end.

viser runs every GUI callback on one ``ThreadPoolExecutor`` of up to 32 threads that never exit:
twenty tabs that came and went left twenty threads (7 → 27) and their stacks and heap arenas
(313 → 525 MB) behind. :func:`elastic_callbacks` puts an :class:`ElasticExecutor` in its place,
whose threads end after :data:`IDLE_THREAD_S` without work; when the last one has ended the heap
is given back (:func:`~rehab_dashboard.dashboard.server.guards.release_memory`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import Executor, Future, ThreadPoolExecutor
from typing import Any

import viser

from rehab_dashboard.dashboard.server.guards import release_memory

__all__ = ["IDLE_THREAD_S", "ElasticExecutor", "elastic_callbacks"]

log = logging.getLogger(__name__)

IDLE_THREAD_S = 5.0
"""A callback thread with nothing to do for this long ends [s]."""

_Item = tuple[int, Future[Any], Callable[..., Any], tuple[Any, ...], dict[str, Any]]


class ElasticExecutor(Executor):
    """Up to ``max_workers`` daemon threads that run submitted calls in order and end after
    ``idle_s`` without work (a ``ThreadPoolExecutor`` keeps every thread it made).

    Args:
        max_workers: The most threads at once.
        idle_s: How long a thread waits for work before it ends [s].
        name: The threads' name prefix.
        on_idle: Runs when the last thread has ended (after a burst of work).
    """

    def __init__(
        self,
        max_workers: int = 32,
        *,
        idle_s: float = IDLE_THREAD_S,
        name: str = "callback",
        on_idle: Callable[[], None] | None = None,
    ) -> None:
        self.max_workers = max_workers
        self.idle_s = idle_s
        self._on_idle = on_idle
        self._name = name
        lock = threading.Lock()
        self._cond = threading.Condition(lock)
        self._finished = threading.Condition(lock)
        """Told when a call finishes (:meth:`wait_for_earlier`)."""
        self._items: deque[_Item] = deque()
        self._submitted = 0
        self._unfinished: dict[int, object] = {}
        """The calls not finished yet: their numbers (in the order of submission), each with the
        viser client it is for (its first argument's ``client_id``: a GUI event, a client)."""
        self._local = threading.local()
        self._idle = 0
        self._threads: set[threading.Thread] = set()
        self._made = 0
        self._shutdown = False

    @property
    def threads(self) -> int:
        """How many threads it has now."""
        with self._cond:
            return len(self._threads)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        """Run ``fn(*args, **kwargs)`` on one of the threads; its future."""
        future: Future[Any] = Future()
        with self._cond:
            if self._shutdown:
                raise RuntimeError("cannot schedule new futures after shutdown")
            self._submitted += 1
            self._unfinished[self._submitted] = (
                getattr(args[0], "client_id", None) if args else None
            )
            self._items.append((self._submitted, future, fn, args, kwargs))
            if self._idle < len(self._items) and len(self._threads) < self.max_workers:
                self._made += 1
                thread = threading.Thread(
                    target=self._work, name=f"{self._name}-{self._made}", daemon=True
                )
                self._threads.add(thread)
                thread.start()
            self._cond.notify()
        return future

    def _work(self) -> None:
        me = threading.current_thread()
        while True:
            with self._cond:
                deadline = time.monotonic() + self.idle_s
                while not self._items and not self._shutdown:
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    self._idle += 1
                    self._cond.wait(left)
                    self._idle -= 1
                if not self._items:  # idle for idle_s, or shut down
                    self._threads.discard(me)
                    last = not self._threads and not self._shutdown
                    break
                number, future, fn, args, kwargs = self._items.popleft()
            self._local.number = number
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(fn(*args, **kwargs))
                except BaseException as exc:  # the future carries it, as in the standard pool
                    future.set_exception(exc)
            self._done(number)
            del future, fn, args, kwargs  # hold nothing of a finished call while idle
        if last and self._on_idle is not None:
            try:
                self._on_idle()
            except Exception:  # a hook never kills the pool's last thread noisily
                log.exception("on_idle failed")

    def _done(self, number: int) -> None:
        with self._finished:
            self._unfinished.pop(number, None)
            self._local.number = None
            self._finished.notify_all()

    def wait_for_earlier(self, timeout: float, client_id: object = None) -> bool:
        """Wait until every call for ``client_id`` (every call, when None) submitted before the
        one running on this thread (before now, off the pool) has finished; False if some had
        not after ``timeout`` [s].

        viser submits a tab's GUI callbacks and its disconnect callback to this pool in the order
        their messages came: a disconnect callback that waits here sees the tab's last click.
        """
        deadline = time.monotonic() + timeout
        with self._finished:
            mine = getattr(self._local, "number", None) or self._submitted + 1
            while any(
                n < mine and (client_id is None or tag == client_id)
                for n, tag in self._unfinished.items()
            ):
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._finished.wait(left)
            return True

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop taking calls; the threads end once the queued ones ran.

        Args:
            wait: Wait for the threads to end.
            cancel_futures: Drop the calls still queued.
        """
        with self._cond:
            self._shutdown = True
            if cancel_futures:
                while self._items:
                    number, future, *_ = self._items.popleft()
                    future.cancel()
                    self._unfinished.pop(number, None)
                self._finished.notify_all()
            threads = list(self._threads)
            self._cond.notify_all()
        if wait:
            for thread in threads:
                if thread is not threading.current_thread():
                    thread.join()


def elastic_callbacks(
    server: viser.ViserServer, *, idle_s: float = IDLE_THREAD_S
) -> ElasticExecutor:
    """Put an :class:`ElasticExecutor` in the place of viser's callback pool, before a client
    connects (each client's GUI and scene take the server's pool when they are made).

    Args:
        server: A viser server no client has connected to yet.
        idle_s: How long an idle callback thread lives [s].

    Raises:
        RuntimeError: viser's pool is not where this expects it (a changed internal stops the
            server instead of leaving its threads unbounded), or a client is connected.
    """
    old = getattr(server, "_thread_executor", None)
    holders = [server.gui, server.scene]
    if not isinstance(old, ThreadPoolExecutor) or any(
        getattr(h, "_thread_executor", None) is not old for h in holders
    ):
        raise RuntimeError("viser's callback pool is not where expected: cannot bound its threads")
    if server.get_clients():
        raise RuntimeError("elastic_callbacks: call it before any client connects")
    executor = ElasticExecutor(
        getattr(old, "_max_workers", 32), idle_s=idle_s, on_idle=release_memory
    )
    server._thread_executor = executor  # type: ignore[assignment]
    for holder in holders:
        holder._thread_executor = executor  # type: ignore[attr-defined]
    old.shutdown(wait=False)
    return executor
