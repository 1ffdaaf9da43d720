"""A cohort run's (or a tuning's) progress: a tqdm bar on a terminal, else a line every 10 %."""

from __future__ import annotations

import math
import os
import time
from typing import IO, Any

__all__ = ["Progress"]


def _width(stream: IO[str]) -> dict[str, Any]:
    """Follow the terminal's width; one that reports no size (0 × 0) gets 100 × 24."""
    try:
        columns = os.get_terminal_size(stream.fileno()).columns
    except (OSError, ValueError, AttributeError):
        columns = 0
    return {"dynamic_ncols": True} if columns > 0 else {"ncols": 100, "nrows": 24}


class Progress:
    """Patients done (``done`` at the start) of ``total``, rate and time left on ``stream``.

    A tqdm bar when ``bar`` (the stream is a terminal and not quiet); otherwise one line each
    time another 10 % is done. ``unit`` names what is counted (``patient``, ``trial``) and
    ``desc`` the run (``cohort``, ``tune``).
    """

    def __init__(
        self, total: int, done: int, *, bar: bool, stream: IO[str], unit: str = "patient",
        desc: str = "cohort",
    ) -> None:  # fmt: skip
        self.total, self.done, self.stream = total, done, stream
        self.unit, self.desc = unit, desc
        self._start_done, self._t0 = done, time.perf_counter()
        self._printed = 10 * done // total
        self._bar: Any = None
        if bar:
            from tqdm import tqdm

            tqdm.monitor_interval = 0  # no monitor thread: worker processes fork cleanly
            self._bar = tqdm(
                total=total, initial=done, unit=unit, file=stream, smoothing=0.1,
                desc=desc, **_width(stream),
            )  # fmt: skip

    def update(self, n: int) -> None:
        """``n`` more patients are done."""
        self.done += n
        if self._bar is not None:
            self._bar.update(n)
            return
        tenth = 10 * self.done // self.total
        if tenth > self._printed:
            self._printed = tenth
            self.stream.write(self.line() + "\n")
            self.stream.flush()

    def line(self) -> str:
        """``cohort: 40 % (4000/10000 patients), 312 patients/s, 19 s left``."""
        elapsed = time.perf_counter() - self._t0
        rate = (self.done - self._start_done) / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        pct = 100 * self.done // self.total
        eta = f"{left:.0f} s left" if math.isfinite(left) else "time left unknown"
        units = f"{self.unit}s"
        return (
            f"{self.desc}: {pct} % ({self.done}/{self.total} {units}), {rate:.1f} {units}/s, {eta}"
        )

    def close(self) -> None:
        """End the bar."""
        if self._bar is not None:
            self._bar.close()
