"""What the host gave a benchmark's run: the share of this machine's CPU time that a virtual
machine's host took for others ("steal" in ``/proc/stat``).

On a shared host a virtual machine's cores run at times at half their speed with the load
average near zero: the host runs other machines on the same physical cores. The load average
does not show it; the stolen share does, so each benchmark prints it beside its figures.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["Stolen"]


def _cpu_jiffies() -> tuple[int, int] | None:
    """(stolen, all) CPU time of every core since boot [1/100 s], None where unknown."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()
    except (OSError, IndexError):
        return None
    if fields[0] != "cpu" or len(fields) < 9:
        return None
    ticks = [int(x) for x in fields[1:9]]  # user nice system idle iowait irq softirq steal
    return ticks[7], sum(ticks)


class Stolen:
    """The stolen share of the CPU time from its creation on (:meth:`percent`)."""

    def __init__(self) -> None:
        self.start = _cpu_jiffies()

    def percent(self) -> float | None:
        """The stolen share since the start [%], None where ``/proc/stat`` has no steal."""
        end = _cpu_jiffies()
        if self.start is None or end is None or end[1] <= self.start[1]:
            return None
        return 100.0 * (end[0] - self.start[0]) / (end[1] - self.start[1])

    def text(self) -> str:
        """``"CPU stolen by the host 12.3 %"`` (or ``"unknown"``)."""
        p = self.percent()
        return f"CPU stolen by the host {'unknown' if p is None else f'{p:.1f} %'}"
