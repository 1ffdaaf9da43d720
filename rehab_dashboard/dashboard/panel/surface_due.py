"""When the control surface is drawn after an edit of the fuzzy system (its rules or terms).

A fuzzy edit changes the surface at once and, with fuzzy adaptation on, the session's path over
it once the recompute is done (a few milliseconds later). Drawn at each of the two moments, the
page would redraw the plotly heatmap twice, tens of milliseconds each on its one thread, and the
path would arrive only with the result's second part. So with a path on screen the surface waits
up to :data:`SURFACE_WAIT_S` for the result and is drawn once, with the new path, in a message
window of its own ahead of the result's plots (:meth:`SurfaceDue.take`); a recompute that takes
longer gets the surface drawn at :data:`SURFACE_WAIT_S` with the path on screen, and the new
path follows with its result. Without a path (adaptation off) the surface is drawn at once.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

__all__ = ["SURFACE_WAIT_S", "SurfaceDue"]

SURFACE_WAIT_S = 0.05
"""The longest a fuzzy edit's surface waits for its session's new path [s]."""


class SurfaceDue:
    """Whether a fuzzy edit's control surface still waits to be drawn.

    Args:
        draw: Draws the surface of the config that runs, with the path on screen (and sends it).
        wait_s: The longest the surface waits for the result [s].
    """

    def __init__(self, draw: Callable[[], None], wait_s: float = SURFACE_WAIT_S) -> None:
        self._draw = draw
        self._wait_s = wait_s
        self._lock = threading.Lock()
        self._timer: threading.Timer | None = None
        self._due = False

    def edited(self, *, wait: bool) -> None:
        """A fuzzy edit ran: draw its surface now or, when ``wait``, with its result (at the
        latest :attr:`wait_s` from now)."""
        with self._lock:
            self._stop_timer()
            self._due = wait
            if wait:
                self._timer = threading.Timer(self._wait_s, self._late)
                self._timer.daemon = True
                self._timer.start()
        if not wait:
            self._draw()

    def take(self) -> bool:
        """A result is being drawn: whether the surface is due with it (it then no longer is).

        Returns:
            True when the caller draws the surface now.
        """
        with self._lock:
            due, self._due = self._due, False
            self._stop_timer()
        return due

    def cancel(self) -> None:
        """Draw nothing more (the tab closes)."""
        with self._lock:
            self._due = False
            self._stop_timer()

    def _late(self) -> None:
        with self._lock:
            if not self._due:
                return
            self._due, self._timer = False, None
        self._draw()

    def _stop_timer(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
