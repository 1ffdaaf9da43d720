"""One notification at a time per browser tab, and the guard every callback of the tab runs in.

* :class:`Notifier`: the tab's one notification slot. Every part of a tab's dashboard (the
  sidebar, the *Sessions*, *Cohort* and *Classroom* tabs) is handed the same one and says what it
  has to say through it; it removes the notification it showed before showing the next, so
  notifications never stack up over the 3D view, however fast the edits come. A notification that
  cannot be delivered (the tab has gone) is dropped with a line in the log.
* :class:`Guard`: runs a callback so that whatever it raises is said once in that slot and the
  server goes on. A refusal (:data:`REFUSALS`: the package's own errors, a value or a file that
  cannot be used) is said as *Not done* with its message; anything else is a fault, logged with
  its traceback and said as *Failed* with its type and message. viser would print the traceback
  of a callback that raises and say nothing to the person who clicked.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import weakref
from collections.abc import Callable
from typing import Any, ParamSpec

from rehab_dashboard.core.errors import RehabError

__all__ = ["AUTO_CLOSE_S", "REFUSALS", "Guard", "Notifier"]

log = logging.getLogger(__name__)

_P = ParamSpec("_P")

AUTO_CLOSE_S = {"red": 12.0}
"""Seconds a notification stays, by colour (8 s for the others)."""

REFUSALS: tuple[type[Exception], ...] = (RehabError, ValueError, OSError)
"""What a callback raises to refuse (said as *Not done*); anything else is a fault."""


class Notifier:
    """The notification slot of one client (see the module docstring).

    Args:
        client: The viser client (held weakly: the slot never keeps a tab alive). A server in
            its place (tests) shows nothing; what would be said is logged and kept in
            :attr:`said`.
    """

    def __init__(self, client: Any) -> None:
        self._client = weakref.ref(client)
        self._lock = threading.Lock()
        self._handle: Any = None
        self.said: list[tuple[str, str]] = []
        """``(title, body)`` of every notification shown, in order (for tests and logs)."""
        self.closed = False
        """Set when the tab's dashboard closes: nothing more is said."""

    @property
    def shown(self) -> tuple[str, str] | None:
        """``(title, body)`` of the notification on screen now (None: none was delivered)."""
        with self._lock:
            handle = self._handle
        if handle is None:
            return None
        return str(handle.title), str(handle.body)

    def say(self, title: str, body: str, colour: str = "green") -> None:
        """Show ``title`` and ``body``, in place of the notification on screen.

        Args:
            title: The notification's title.
            body: What it says.
            colour: Its colour (viser's names: ``green``, ``red``, ``orange``, ``blue``).
        """
        client = self._client()
        if self.closed or client is None:
            return
        add = getattr(client, "add_notification", None)
        with self._lock:
            self.said.append((title, body))
            if add is None:  # a server stands in for a client (tests): no notifications
                log.info("%s: %s", title, body)
                return
            old, self._handle = self._handle, None
            try:
                if old is not None:
                    old.remove()
                self._handle = add(
                    title, body, color=colour, auto_close_seconds=AUTO_CLOSE_S.get(colour, 8.0)
                )
            except Exception:  # the client may be gone
                log.debug("notification not delivered", exc_info=True)


class Guard:
    """Runs one tab's callbacks so that nothing they raise is lost or stops the server.

    Args:
        notes: The tab's notification slot.
        lock: Held while a callback runs (a tab whose callbacks must not overlap); None: none.
        scrub: Rewrites a message before it is shown (a tab that hides the server's paths).
        name: Names the tab in the log.
    """

    def __init__(
        self,
        notes: Notifier,
        *,
        lock: threading.RLock | None = None,
        scrub: Callable[[str], str] | None = None,
        name: str = "dashboard",
    ) -> None:
        self.notes = notes
        self._lock = lock
        self._scrub = scrub or (lambda text: text)
        self._name = name

    def run(self, action: Callable[[], object]) -> bool:
        """Run ``action()``; what it raises is said once (and a fault logged), never raised.

        Args:
            action: The work of the callback.

        Returns:
            Whether it finished without raising.
        """
        try:
            with self._lock if self._lock is not None else contextlib.nullcontext():
                action()
        except REFUSALS as exc:
            self.notes.say("Not done", self._scrub(str(exc)), "red")
            return False
        except Exception as exc:  # a fault: logged whole, said in one line, the server goes on
            log.exception("%s: a callback failed", self._name)
            self.notes.say("Failed", self._scrub(f"{type(exc).__name__}: {exc}"), "red")
            return False
        return True

    def wrap(self, fn: Callable[_P, object]) -> Callable[_P, None]:
        """``fn`` as a guarded callback that takes the same arguments (:meth:`run`).

        Args:
            fn: The callback.
        """

        def guarded(*args: _P.args, **kwargs: _P.kwargs) -> None:
            self.run(lambda: fn(*args, **kwargs))

        return guarded

    def on_event(self, action: Callable[[], object]) -> Callable[[Any], None]:
        """A viser event callback (its event unused) that runs ``action()`` guarded.

        Args:
            action: The work of the callback (looked up when the event comes, if it is a lambda
                naming a method).
        """

        def guarded(_event: Any) -> None:
            self.run(action)

        return guarded
