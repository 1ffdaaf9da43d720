"""One notification at a time per browser tab: a new one replaces the one on screen.

Every part of a tab's dashboard (the sidebar's edits, the *Sessions* and *Cohort* tabs) says
what it has to say through the tab's :class:`Notifier` (:func:`notifier`), which removes the
notification it showed before showing the next: notifications never stack up over the 3D view,
however fast the edits come. A notification that cannot be delivered (the tab has gone) is
dropped with a line in the log.
"""

from __future__ import annotations

import logging
import threading
import weakref
from typing import Any

__all__ = ["AUTO_CLOSE_S", "Notifier", "notifier"]

log = logging.getLogger(__name__)

AUTO_CLOSE_S = {"red": 12.0}
"""Seconds a notification stays, by colour (8 s for the others)."""


class Notifier:
    """The notification slot of one client (see the module docstring)."""

    def __init__(self, client: Any) -> None:
        self._client = weakref.ref(client)
        self._lock = threading.Lock()
        self._handle: Any = None
        self.said: list[tuple[str, str]] = []
        """``(title, body)`` of every notification shown, in order (for tests and logs)."""
        self.closed = False
        """Set when the tab's dashboard closes: nothing more is said."""

    def say(self, title: str, body: str, colour: str = "green") -> None:
        """Show ``title`` and ``body``, in place of the notification on screen."""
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


_NOTIFIERS: weakref.WeakKeyDictionary[Any, Notifier] = weakref.WeakKeyDictionary()
_REGISTRY_LOCK = threading.Lock()


def notifier(client: Any) -> Notifier:
    """The :class:`Notifier` of ``client`` (made at its first use, gone with the client)."""
    with _REGISTRY_LOCK:
        found = _NOTIFIERS.get(client)
        if found is None:
            found = _NOTIFIERS[client] = Notifier(client)
        return found
