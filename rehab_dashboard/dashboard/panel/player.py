"""The Session folder's player: iteration slider, play/pause, speed and time scrubber.

Playback runs on one thread per client at :data:`FPS` frames per second while playing, and sleeps
otherwise. Within an iteration the time runs from 0 to the period; with "Run through iterations"
on, it then moves to the next iteration (after the last, back to the first).
"""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Callable
from typing import Any

import viser

from rehab_dashboard.dashboard.panel.notices import Guard
from rehab_dashboard.library.replay import SESSION_PERIOD

__all__ = [
    "FPS",
    "PERIOD",
    "SCRUBBER_HZ",
    "Player",
]

FPS = 25.0
"""Frames per second of the 3D playback."""

PERIOD = SESSION_PERIOD
"""Length of one simulated iteration [s] (a recording's: :meth:`Player.set_period`)."""

SCRUBBER_HZ = 8.0
"""How often the time scrubber follows the playback."""


class Player:
    """The Session folder's playback widgets and the thread that plays."""

    def __init__(
        self,
        gui: viser.GuiApi,
        *,
        iterations: int,
        on_iteration: Callable[[int], None],
        on_time: Callable[[float, bool], None],
        guard: Guard,
    ) -> None:
        """``on_iteration(k)`` runs when the iteration changes, ``on_time(t, playing)`` when the
        time does (every frame while playing); ``guard`` runs the widgets' callbacks and each
        frame (a frame that fails pauses the playback: it is said once, not at every frame)."""
        self._guard = guard
        self._on_iteration = on_iteration
        self._on_time = on_time
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._quiet = threading.local()
        self.iteration: Any = gui.add_slider(
            "Iteration",
            min=1,
            max=max(iterations, 2),
            step=1,
            initial_value=1,
            hint="the iteration (repetition) shown",
        )
        self.buttons: Any = gui.add_button_group("Playback", options=("Play", "Pause"))
        self.speed: Any = gui.add_slider(
            "Speed [×]",
            min=0.1,
            max=2.0,
            step=0.05,
            initial_value=0.5,
            hint="playback speed relative to real time",
        )
        self.run_through: Any = gui.add_checkbox(
            "Run through iterations",
            initial_value=True,
            hint="after the end of an iteration, play the next",
        )
        self.time: Any = gui.add_slider(
            "Time [s]",
            min=0.0,
            max=PERIOD,
            step=0.01,
            initial_value=0.0,
            hint="time within the iteration",
        )
        self._iterations = iterations
        self._period = PERIOD
        self.iteration.disabled = iterations <= 1
        self._playing = False
        self._t = 0.0
        self.iteration.on_update(guard.wrap(self._iteration_changed))
        self.time.on_update(guard.wrap(self._time_changed))
        self.buttons.on_click(guard.wrap(self._clicked))
        self._thread = threading.Thread(target=self._run, name="player", daemon=True)
        self._thread.start()

    # -- state ----------------------------------------------------------------------------
    @property
    def playing(self) -> bool:
        """Whether playback runs."""
        return self._playing

    @property
    def t(self) -> float:
        """The playback time within the iteration [s]."""
        return self._t

    @property
    def k(self) -> int:
        """The iteration shown (1-based, at most the number of iterations)."""
        return max(1, min(int(self.iteration.value), self._iterations))

    def play(self) -> None:
        """Start playing."""
        self._playing = True
        self._wake.set()

    def pause(self) -> None:
        """Stop playing (the pose stays)."""
        self._playing = False
        self._on_time(self._t, False)

    def set_iterations(self, n: int) -> None:
        """Adapt the iteration slider to ``n`` iterations (the current one clamped, silently)."""
        self._iterations = n
        self._quiet.on = True
        try:
            self.iteration.max = max(n, 2)  # a slider needs min < max
            if self.iteration.value > n:
                self.iteration.value = n
            self.iteration.disabled = n <= 1
        finally:
            self._quiet.on = False

    @property
    def period(self) -> float:
        """How long one iteration plays [s]."""
        return self._period

    def set_period(self, period: float) -> None:
        """Play ``period`` seconds of each iteration (a recording's repetitions may be longer
        than the session's 1 s): the time slider's end, the time clamped, silently."""
        if period == self._period or not period > 0.0:
            return
        self._period = period
        self._quiet.on = True
        try:
            self.time.max = round(period, 2)
            if self._t > period:
                self._t = 0.0
                self.time.value = 0.0
        finally:
            self._quiet.on = False

    def close(self) -> None:
        """Stop the playback thread."""
        self._stop.set()
        self._wake.set()
        if threading.current_thread() is not self._thread:
            self._thread.join(2.0)

    # -- callbacks ------------------------------------------------------------------------
    def _is_quiet(self) -> bool:
        return getattr(self._quiet, "on", False)

    def _iteration_changed(self, _ev: Any) -> None:
        if self._is_quiet():
            return
        k = int(self.iteration.value)
        if k > self._iterations:
            # With one iteration the slider still reaches 2 (min < max): put it back.
            self._quiet.on = True
            try:
                self.iteration.value = self._iterations
            finally:
                self._quiet.on = False
            k = self._iterations
        self._on_iteration(k)

    def _time_changed(self, _ev: Any) -> None:
        if self._is_quiet():
            return
        t = float(self.time.value)
        if not 0.0 <= t <= self._period:  # a time outside the period: the nearest end of it
            t = min(max(t, 0.0), self._period)
            self._quiet.on = True
            try:
                self.time.value = t
            finally:
                self._quiet.on = False
        self._t = t
        self._on_time(self._t, self._playing)

    def _clicked(self, _ev: Any) -> None:
        if self.buttons.value == "Play":
            self.play()
        else:
            self.pause()

    # -- the playback thread ----------------------------------------------------------------
    def _run(self) -> None:
        frame = 1.0 / FPS
        scrubbed = [0.0]  # when the time scrubber last followed
        while not self._stop.is_set():
            if not self._playing:
                self._wake.wait()
                self._wake.clear()
                continue
            start = time.monotonic()
            if not self._guard.run(functools.partial(self._frame, frame, start, scrubbed)):
                self._playing = False  # said once; Play starts again
            self._stop.wait(max(frame - (time.monotonic() - start), 0.002))

    def _frame(self, frame: float, start: float, scrubbed: list[float]) -> None:
        """One frame of playback, and the time scrubber at :data:`SCRUBBER_HZ`."""
        self._step(frame * float(self.speed.value))
        if start - scrubbed[0] >= 1.0 / SCRUBBER_HZ:
            scrubbed[0] = start
            self._quiet.on = True
            try:
                self.time.value = round(self._t, 2)
            finally:
                self._quiet.on = False

    def _step(self, dt: float) -> None:
        t = self._t + dt
        if t >= self._period:
            t -= self._period
            if self.run_through.value and self._iterations > 1:
                k = self.k % self._iterations + 1
                self._t = t
                self.iteration.value = k  # fires _iteration_changed → the dashboard re-renders
        self._t = t
        self._on_time(t, True)
