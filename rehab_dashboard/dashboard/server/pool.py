"""One pool of recompute threads shared by every client of a dashboard server, taken in turns.

A server on two cores must not let one client hold them: before this pool every browser tab had
its own worker thread, so twenty tabs meant twenty threads competing for two cores and one
student's burst of edits slowed everyone. Now every
:class:`~rehab_dashboard.dashboard.session.SessionState` of a server hands its work to one
:class:`RecomputePool` that computes on as many threads at a time as this process may use cores:

* **one entry per client**: a client that edits while it waits does not queue a second job, it
  only makes its waiting entry's config newer (the latest edit wins, and a burst of a hundred
  edits costs one recompute);
* **in turns**: a due entry is taken in the order its client started waiting, and a client whose
  recompute is running waits behind every client that was already waiting, so no client's burst
  delays another by more than one recompute per worker;
* **one at a time per client**: a client's next recompute starts only after its last one ended,
  so results are published in the order of the edits;
* **nothing per client**: the threads belong to the pool, so a client that disconnects leaves no
  thread behind (:meth:`cancel` drops its entry).

* **as many computing as there are cores**: the pool has :data:`THREADS_PER_WORKER` threads per
  core, but only ``workers`` of them compute at a time (:meth:`computing`, taken in the order
  they asked); the others show a result that is done (the plots, the status, the pauses between
  the page's message windows) meanwhile, so a client's result on its way to the page never
  holds a core that another client's recompute could use.

The numba kernel releases the GIL (``nogil=True``), so threads, not processes, use the cores.

**The cost of one recompute is bounded** (:func:`check_steps`): a config whose session would run
more than ``max_steps`` integrator steps (``serve --max-steps``, default
:data:`DEFAULT_MAX_STEPS`) is refused when it is asked for, like a value out of range
(``session.dt=1e-4`` with 100 sub-steps and 100 iterations is 2·10⁸ steps, which held a worker
for 64 s; two such tabs made every new tab wait a minute for its first result).
"""

from __future__ import annotations

import contextlib
import logging
import os
import threading
import time
from collections import deque
from collections.abc import Iterator
from typing import Protocol

from rehab_dashboard.core.config import Config, ConfigError

__all__ = [
    "DEFAULT_MAX_STEPS",
    "THREADS_PER_WORKER",
    "RecomputePool",
    "Worker",
    "check_steps",
    "default_workers",
]

log = logging.getLogger(__name__)

DEFAULT_MAX_STEPS = 10_000_000
"""The integrator steps one recompute may run unless ``serve --max-steps`` says otherwise (about
3 s of one core of the 2-core machine measured, at 3–4 million steps a second; the shipped
scenarios take 16,000 to 24,000)."""


def check_steps(config: Config, max_steps: int | None) -> None:
    """Refuse ``config`` when one recompute of it runs more than ``max_steps`` integrator steps
    (None: no bound), naming the keys that set the cost."""
    if max_steps is None:
        return
    from rehab_dashboard.core.controllers import CONTROLLERS  # numba loads with the model only
    from rehab_dashboard.core.simulation import integrator_steps, samples_per_iteration

    steps = integrator_steps(config)
    if steps > max_steps:
        s = config.session
        raise ConfigError(
            f"session: {steps:.3g} integrator steps per recompute (session.iterations="
            f"{s.iterations} × {samples_per_iteration(config)} steps of session.dt={s.dt:g} s × "
            f"session.substeps={s.substeps} × {len(CONTROLLERS)} controllers); allowed: at most "
            f"{max_steps:.3g} (this server's --max-steps)"
        )


class Worker(Protocol):
    """What the pool runs: one recompute of the latest config of one client."""

    def run_pending(self) -> None:
        """Compute what is pending now (nothing if nothing is)."""


def default_workers() -> int:
    """The number of cores this process may run on (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on Linux
        return max(1, os.cpu_count() or 1)


THREADS_PER_WORKER = 4
"""Threads of the pool per computing worker: one computes, the others publish results."""


class RecomputePool:
    """Threads that run due recomputes of many clients in turns (see the module docstring).

    ``workers`` recomputes at a time (default: :func:`default_workers`), on ``workers`` ×
    :data:`THREADS_PER_WORKER` threads that start at once and run until :meth:`close`.
    """

    def __init__(self, workers: int | None = None, *, name: str = "recompute") -> None:
        self.workers = workers if workers is not None else default_workers()
        if self.workers < 1:
            raise ValueError(f"workers: {self.workers} is out of range; allowed: 1 or more")
        self._slots = threading.Lock()
        self._free = self.workers
        self._queue: deque[threading.Event] = deque()
        self._cond = threading.Condition()
        self._waiting: dict[Worker, tuple[int, float]] = {}
        """Each waiting client: (its place in the turn order, when it is due)."""
        self._running: set[Worker] = set()
        self._turn = 0
        self._closed = False
        self._threads = [
            threading.Thread(target=self._loop, name=f"{name}-{i}", daemon=True)
            for i in range(self.workers * THREADS_PER_WORKER)
        ]
        for thread in self._threads:
            thread.start()

    @property
    def threads(self) -> tuple[threading.Thread, ...]:
        """The pool's threads (tests)."""
        return tuple(self._threads)

    @contextlib.contextmanager
    def computing(self) -> Iterator[None]:
        """Hold one of the ``workers`` compute slots for the block (waiting, in the order asked,
        while all are taken)."""
        with self._slots:
            if self._free > 0 and not self._queue:
                self._free -= 1
                turn = None
            else:
                turn = threading.Event()
                self._queue.append(turn)
        if turn is not None:
            turn.wait()
        try:
            yield
        finally:
            with self._slots:
                if self._queue:
                    self._queue.popleft().set()  # the slot passes on to the next in line
                else:
                    self._free += 1

    def schedule(self, worker: Worker, due: float) -> None:
        """Have ``worker.run_pending()`` called once ``time.monotonic()`` reaches ``due``.

        A worker already waiting keeps its place in the turn order and takes the new ``due``."""
        with self._cond:
            if self._closed:
                return
            entry = self._waiting.get(worker)
            if entry is None:
                self._turn += 1
                self._waiting[worker] = (self._turn, due)
            else:
                self._waiting[worker] = (entry[0], due)
            self._cond.notify_all()

    def cancel(self, worker: Worker) -> None:
        """Forget ``worker``'s waiting entry (a recompute already running still finishes)."""
        with self._cond:
            self._waiting.pop(worker, None)

    def is_running(self, worker: Worker) -> bool:
        """Whether a recompute of ``worker`` runs now."""
        with self._cond:
            return worker in self._running

    def wait_not_running(self, worker: Worker, timeout: float) -> bool:
        """Wait until no recompute of ``worker`` runs; False on timeout."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while worker in self._running:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return True

    @property
    def pending(self) -> int:
        """How many clients wait for a recompute."""
        with self._cond:
            return len(self._waiting)

    def close(self, timeout: float = 5.0) -> None:
        """Stop the threads (running recomputes finish first; waiting ones are dropped)."""
        with self._cond:
            self._closed = True
            self._waiting.clear()
            self._cond.notify_all()
        current = threading.current_thread()
        for thread in self._threads:
            if thread is not current:
                thread.join(timeout)

    def _next(self) -> Worker | None:
        """Block until some waiting worker is due and not running; None once closed."""
        with self._cond:
            while not self._closed:
                now = time.monotonic()
                best: tuple[int, Worker] | None = None
                soonest = float("inf")
                for worker, (turn, due) in self._waiting.items():
                    if worker in self._running:
                        continue
                    if due <= now:
                        if best is None or turn < best[0]:
                            best = (turn, worker)
                    else:
                        soonest = min(soonest, due)
                if best is not None:
                    chosen = best[1]
                    del self._waiting[chosen]
                    self._running.add(chosen)
                    return chosen
                # No local may hold a client while waiting (it would keep a disconnected
                # client's session alive until the next recompute).
                worker = best = None  # type: ignore[assignment]
                self._cond.wait(None if soonest == float("inf") else soonest - now)
            return None

    def _loop(self) -> None:
        while True:
            worker = self._next()
            if worker is None:
                return
            try:
                worker.run_pending()
            except Exception:  # a failing client must not stop the pool
                log.exception("recompute failed")
            finally:
                with self._cond:
                    self._running.discard(worker)
                    self._cond.notify_all()
                del worker  # see _next
