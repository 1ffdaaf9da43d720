"""One dashboard session: the config being edited, its last good result, and its recomputes.

Every browser tab owns one :class:`SessionState`. The GUI calls :meth:`SessionState.edit` from
viser's callback threads (they run concurrently); the state validates the edit at once (a bad value
raises :class:`~rehab_dashboard.core.config.ConfigError` and changes nothing) and asks a
:class:`~rehab_dashboard.dashboard.server.pool.RecomputePool` to recompute: the server's pool,
shared by every client in turns, or a one-thread pool of its own when it is given none. The state

* debounces: it waits until no edit has arrived for ``debounce_s`` (but never longer than
  ``max_delay_s`` after the first waiting edit, so a long slider drag still shows progress);
* computes the *latest* config only (latest edit wins; intermediate ones are skipped);
* publishes results in the order of the edits (a stale result never overwrites a newer one);
* keeps the last good result when a run diverges or fails, and says so in :class:`Outcome`;
* then rolls the config back to the one of the result on screen (when no newer edit waits), so
  the fields never describe a config other than the one shown: :attr:`Outcome.rolled_back` lists
  what was put back.
* takes *live* edits (a number as it is being typed): their results are shown but stay
  tentative, so a later roll-back goes to the last result of a finished edit, never to a
  half-typed value; an edit that is not live makes the config's result good (:meth:`edit`).

``max_iterations`` caps ``session.iterations`` for this client (``serve --max-iterations``): the
config allows 1000, and one client asking for 1000 would hold a core for seconds at every edit.
``max_steps`` bounds one recompute's integrator steps
(:func:`~rehab_dashboard.dashboard.pool.check_steps`): a config over it is refused like a value
out of range. A running recompute stops at its next iteration when a newer edit arrives or the
session closes (:class:`~rehab_dashboard.core.simulation.Cancelled`).

Listeners (:meth:`on_outcome`, :meth:`on_busy`, :meth:`on_config`) run on a pool thread, or on
the caller's thread for :meth:`load`; they must not block for long. After :meth:`close` none runs.
No viser or plotly here.

Example::

    state = SessionState(scenario_config("paper-variable-force"))
    state.on_outcome(lambda o: print(o.status, o.message))
    state.edit({"controller.kp": 12})
    state.wait_idle(5.0)
    state.close()
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.simulation import Cancelled, SessionResult, run_session
from rehab_dashboard.dashboard.server.pool import RecomputePool, check_steps
from rehab_dashboard.dashboard.session.outcome import Compute, Outcome, Status, classify

__all__ = ["SessionState"]

log = logging.getLogger(__name__)


class SessionState:
    """Thread-safe state of one dashboard session (see the module docstring)."""

    def __init__(
        self,
        config: Config,
        *,
        compute: Compute | None = None,
        debounce_s: float = 0.01,
        max_delay_s: float = 0.2,
        name: str = "session",
        pool: RecomputePool | None = None,
        max_iterations: int | None = None,
        role: str = "teacher",
        tab: str | None = None,
        max_steps: int | None = None,
    ) -> None:
        self._compute: Compute = compute or run_session
        self._cancellable = compute is None
        self.role = role
        """Who uses this session: ``teacher`` (all rights; every tab outside a classroom) or
        ``student``."""
        self.tab = tab
        """The key of its browser tab (its work is found again on a reload), None without."""
        self.owned: set[int] = set()
        """The ids of the library sessions this tab saved (a student may rename or delete only
        these)."""
        self._debounce_s = debounce_s
        self._max_delay_s = max_delay_s
        self.name = name
        self.max_iterations = max_iterations
        self.max_steps = max_steps
        self._check_iterations(config)
        self._cond = threading.Condition()
        self._config = config
        self._generation = 1
        self._pending = True
        self._first_pending = time.monotonic() - max_delay_s
        self._last_edit = self._first_pending
        self._busy = False
        self._closed = False
        self._published = 0
        self._good: SessionResult | None = None
        self._live: set[int] = set()
        """The generations of live edits (values still being typed), until finished."""
        self._tentative: SessionResult | None = None
        """The good result of the live generation, shown but not yet kept as good."""
        self._last: Outcome | None = None
        self._outcome_listeners: list[Callable[[Outcome], None]] = []
        self._busy_listeners: list[Callable[[bool], None]] = []
        self._config_listeners: list[Callable[[Config], None]] = []
        self.permit: Callable[[Mapping[str, Any]], str | None] | None = None
        """Asked before an edit or a load with the keys it changes: a message refuses them (a
        classroom's lock), None lets them through."""
        self._own_pool = pool is None
        self._pool = pool if pool is not None else RecomputePool(1, name=f"{name}-worker")
        with self._cond:
            self._pool.schedule(self, self._due())

    # -- reading ---------------------------------------------------------------------------
    @property
    def config(self) -> Config:
        """The config last accepted (what the widgets show; it may still be computing)."""
        with self._cond:
            return self._config

    @property
    def result(self) -> SessionResult | None:
        """The last good result (None until the first good one)."""
        with self._cond:
            return self._good

    @property
    def outcome(self) -> Outcome | None:
        """The last outcome published."""
        with self._cond:
            return self._last

    @property
    def generation(self) -> int:
        """The edit counter: it grows by one with every accepted change."""
        with self._cond:
            return self._generation

    @property
    def busy(self) -> bool:
        """Whether a recompute is waiting or running."""
        with self._cond:
            return self._pending or self._busy

    # -- listening -------------------------------------------------------------------------
    def on_outcome(
        self, listener: Callable[[Outcome], None], *, first: bool = False
    ) -> Callable[[Outcome], None]:
        """Call ``listener(outcome)`` after every recompute, in the order of the edits (before
        the others when ``first``: a classroom's followers before the teacher's own tab)."""
        self._outcome_listeners.insert(0 if first else len(self._outcome_listeners), listener)
        return listener

    def on_busy(self, listener: Callable[[bool], None]) -> Callable[[bool], None]:
        """Call ``listener(True)`` when a recompute starts and ``listener(False)`` after it."""
        self._busy_listeners.append(listener)
        return listener

    def on_config(self, listener: Callable[[Config], None]) -> Callable[[Config], None]:
        """Call ``listener(config)`` when :meth:`load` replaces the whole config."""
        self._config_listeners.append(listener)
        return listener

    # -- changing --------------------------------------------------------------------------
    def edit(self, overrides: Mapping[str, Any], *, live: bool = False) -> Config:
        """Apply ``{"group.key": value}`` and schedule a recompute; returns the new config.

        Raises :class:`~rehab_dashboard.core.config.ConfigError` for a bad value, changing nothing.
        An edit that leaves the config as it was schedules nothing. ``live`` marks a value still
        being typed: its result is shown but not kept as the good result to roll back to, until
        an edit that is not live (the same value once typing pauses, or any other) finishes it.
        """
        with self._cond:
            new = self._config.with_overrides(overrides)
            if new != self._config:
                self._check_iterations(new)
                self._check_permit(self._config.diff(new))
                self._accept(new)
                if live:
                    self._live.add(self._generation)
            elif not live and self._generation in self._live:
                self._live.discard(self._generation)  # the value typed is final: its result is good
                if self._tentative is not None and self._published == self._generation:
                    self._good = self._tentative
                    self._tentative = None
            return new

    def load(self, config: Config) -> None:
        """Replace the whole config (a preset, a saved session) and schedule a recompute.

        Raises :class:`~rehab_dashboard.core.config.ConfigError` when it asks for more iterations
        than this client may (``max_iterations``), changing nothing."""
        self._check_iterations(config)
        with self._cond:
            self._check_permit(self._config.diff(config))
            self._accept(config)
        for listener in list(self._config_listeners):
            listener(config)

    def adopt(self, outcome: Outcome) -> None:
        """Show what another session computed (a teacher's, on a follower's tab): its config and
        result become this session's, with no recompute; a recompute waiting here is dropped."""
        with self._cond:
            if self._closed:
                return
            self._pool.cancel(self)
            self._pending = False
            self._config = outcome.config
            self._generation += 1
            self._published = self._generation
            self._live.clear()
            self._tentative = None
            if outcome.shown is not None:
                self._good = outcome.shown
            mine = Outcome(
                generation=self._generation,
                config=outcome.config,
                status=outcome.status,
                message=outcome.message,
                result=outcome.result,
                shown=outcome.shown if outcome.shown is not None else self._good,
                superseded=False,
            )
            self._last = mine
            self._cond.notify_all()
        self._notify(self._config_listeners, outcome.config)
        self._notify(self._outcome_listeners, mine)

    def show(self, result: SessionResult, message: str) -> None:
        """Put a result made elsewhere on screen with no recompute (a recording played back):
        its config becomes this session's, refused as :meth:`load` refuses one."""
        self._check_iterations(result.config)
        with self._cond:
            self._check_permit(self._config.diff(result.config))
        self.adopt(Outcome(generation=0, config=result.config, status="done", message=message,
                           result=result, shown=result, superseded=False))  # fmt: skip

    def _check_permit(self, changes: Mapping[str, Any]) -> None:
        if changes and self.permit is not None:
            message = self.permit(changes)
            if message is not None:
                raise ConfigError(message)

    def recompute(self) -> None:
        """Schedule a recompute of the current config."""
        with self._cond:
            self._accept(self._config)

    def _check_iterations(self, config: Config) -> None:
        cap = self.max_iterations
        n = config.session.iterations
        if cap is not None and n > cap:
            raise ConfigError(
                f"session.iterations: {n} is out of range; allowed: [1, {cap}] "
                "(this server's --max-iterations)"
            )
        check_steps(config, self.max_steps)

    def _due(self) -> float:
        """When the pending recompute is due (debounced, but never later than ``max_delay_s``
        after the first waiting edit, so a long slider drag still shows progress)."""
        return min(self._last_edit + self._debounce_s, self._first_pending + self._max_delay_s)

    def _accept(self, config: Config) -> None:
        now = time.monotonic()
        self._config = config
        self._generation += 1
        if not self._pending:
            self._first_pending = now
        self._pending = True
        self._last_edit = now
        if not self._closed:
            self._pool.schedule(self, self._due())
        self._cond.notify_all()

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Wait until no recompute is waiting or running (and its listeners have run)."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while self._pending or self._busy:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return True

    def close(self, timeout: float = 5.0) -> None:
        """Stop recomputing: a waiting recompute is dropped, a running one finishes (waited for
        up to ``timeout`` seconds, unless called from the pool itself) and publishes nothing."""
        with self._cond:
            self._closed = True
            self._pending = False
            self._cond.notify_all()
        self._pool.cancel(self)
        if self._own_pool:
            self._pool.close(timeout)
        elif timeout > 0 and threading.current_thread() not in self._pool.threads:
            self._pool.wait_not_running(self, timeout)
        with self._cond:
            self._outcome_listeners.clear()
            self._busy_listeners.clear()
            self._config_listeners.clear()

    # -- the recompute (on a pool thread) ------------------------------------------------------
    def run_pending(self) -> None:
        """Compute the latest config if it is due (called by the pool)."""
        with self._cond:
            if self._closed or not self._pending:
                return
            due = self._due()
            if time.monotonic() < due:  # an edit came after the pool took this one: wait on
                self._pool.schedule(self, due)
                return
            self._pending = False
            self._busy = True
            config, generation = self._config, self._generation
        try:
            self._notify(self._busy_listeners, True)
            outcome = self._evaluate(config, generation)
            if outcome is not None and not self._closed:
                self._notify(self._outcome_listeners, outcome)
        finally:
            with self._cond:
                self._busy = False
                self._cond.notify_all()
            if not self._closed:
                self._notify(self._busy_listeners, False)

    def _evaluate(self, config: Config, generation: int) -> Outcome | None:
        result: SessionResult | None
        status: Status
        try:
            with self._pool.computing():  # a core of the server's; the result is shown after
                if self._cancellable:
                    result = run_session(config, should_stop=lambda: self._stale(generation))
                else:
                    result = self._compute(config)
            status, message = classify(result)
        except Cancelled:  # a newer edit (computed next) or the session closed
            return None
        except Exception as exc:  # a failure must not kill the worker or hide the last result
            log.exception("recompute failed")
            result, status, message = None, "error", f"error: {type(exc).__name__}: {exc}"
        with self._cond:
            if generation <= self._published:  # stale: a newer result is already out
                return None
            self._published = generation
            rolled: dict[str, tuple[Any, Any]] = {}
            shown = result
            live = generation in self._live
            self._live = {g for g in self._live if g >= generation}
            if status in ("done", "limit") and live:
                self._tentative = result
            elif status in ("done", "limit"):
                self._good, self._tentative = result, None
            elif self._good is not None:
                message += ": showing the last good result"
                if self._generation == generation:  # nothing newer waits: put the config back
                    rolled = config.diff(self._good.config)
                    self._config = self._good.config
                    self._generation += 1
                    self._published = self._generation
                shown = self._good
            outcome = Outcome(
                generation=generation,
                config=config,
                status=status,
                message=message,
                result=result,
                shown=shown,
                superseded=self._generation != generation and not rolled,
                rolled_back=rolled,
                live=live,
            )
            self._last = outcome
        return outcome

    def _stale(self, generation: int) -> bool:
        """Whether a recompute of ``generation`` is no longer wanted (read without the lock:
        two ints and a bool, asked between iterations)."""
        return self._closed or self._generation != generation

    @staticmethod
    def _notify(listeners: list[Callable[[Any], None]], value: Any) -> None:
        for listener in list(listeners):
            try:
                listener(value)
            except Exception:
                log.exception("session listener failed")
