"""The plotly figures of one client's dashboard, added after its first result.

The first plotly figure a page receives brings plotly's 4.8 MB script, which the page takes
about a second to receive and run (benchmarks/bench_dashboard.py). Sent with the first result,
it held up the page's first drawing. So the plotly figures (the control surface, the membership
functions, the Sessions and Cohort tabs' figures) are added :data:`PLOTLY_AFTER_S` after the
first result was sent, or :data:`PLOTLY_LATEST_S` after the page connected if no result came by
then. The controls and the uPlot charts need not wait, and a hidden tab's figure is drawn only
when the tab is opened.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable

from rehab_dashboard.dashboard.panel.notices import Guard

__all__ = ["PLOTLY_AFTER_S", "PLOTLY_LATEST_S", "LaterPlots"]

PLOTLY_AFTER_S = 2.0
"""Seconds from the first result sent to the plotly figures added."""

PLOTLY_LATEST_S = 8.0
"""The latest time after connecting at which the plotly figures are added [s]."""


class LaterPlots:
    """Adders of plotly figures, run once (see the module docstring; ``lock`` guards the
    decision), within ``context()`` (the dashboard's guard for a client that just left), each by
    ``guard`` (one that fails is said and the others still run)."""

    def __init__(
        self,
        lock: threading.RLock,
        *,
        guard: Guard,
        after_s: float = PLOTLY_AFTER_S,
        latest_s: float = PLOTLY_LATEST_S,
        context: Callable[[], contextlib.AbstractContextManager[None]] = contextlib.nullcontext,
        closed: Callable[[], bool] = lambda: False,
    ) -> None:
        self._lock = lock
        self._guard = guard
        self._after_s = after_s
        self._context = context
        self._closed = closed
        self.adders: list[Callable[[], object]] = []
        """What adds the figures, in order."""
        self._started = self._done = False
        self._timer = self._start(latest_s)

    @property
    def done(self) -> bool:
        """Whether every figure has been added."""
        return self._done

    def result_sent(self) -> None:
        """The page got a result: add the figures :data:`PLOTLY_AFTER_S` from now (once)."""
        with self._lock:
            if not self._started and self._timer.interval > self._after_s:
                self._timer.cancel()
                self._timer = self._start(self._after_s)

    def cancel(self) -> None:
        """Add nothing (the client left)."""
        self._timer.cancel()

    def run(self) -> None:
        """Add the figures now, unless they were added or the client left.

        ``lock`` is held only to decide: each adder takes the locks it needs itself. An
        extension tab's adder takes its tab's lock, and a tab's callback that holds that lock
        may wait for the sidebar's (a recording loaded puts a result on screen): holding the
        sidebar's lock around the adders deadlocked the two.
        """
        with self._lock:
            if self._started or self._closed():
                return
            self._started = True
            self._timer.cancel()
        with self._context():
            for add in self.adders:
                self._guard.run(add)
        self._done = True

    def _start(self, seconds: float) -> threading.Timer:
        timer = threading.Timer(seconds, self.run)
        timer.daemon = True
        timer.start()
        return timer
