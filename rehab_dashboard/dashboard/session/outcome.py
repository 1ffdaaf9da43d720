"""What one recompute of a dashboard session produced (:class:`Outcome`), and how it ended.

:func:`classify` reads a result's status line: fine, a run that diverged, or the torque safety
flag exceeded. No viser or plotly here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import CONTROLLER_SPECS
from rehab_dashboard.core.simulation import SessionResult

__all__ = ["Compute", "Outcome", "Status", "classify"]

Status = Literal["done", "diverged", "limit", "error"]
"""How a recompute ended: fine, a run diverged, the torque safety limit was exceeded, or failed."""

Compute = Callable[[Config], SessionResult]


@dataclass(frozen=True)
class Outcome:
    """What one recompute produced, and what the dashboard should show now."""

    generation: int
    """The edit counter of the config that was computed (1 for the first config)."""
    config: Config
    """The config that was computed."""
    status: Status
    message: str
    """One line for the status bar (``done in 7 ms``, ``ILIC diverged at iteration 3 ...``)."""
    result: SessionResult | None
    """The result computed (also when it diverged); None when the computation failed."""
    shown: SessionResult | None
    """What to show: the new result when it is usable, else the last good one."""
    superseded: bool
    """Whether a newer edit was already waiting when this one finished."""
    rolled_back: dict[str, tuple[Any, Any]] = field(default_factory=dict)
    """``{key: (value tried, value put back)}`` when the config was rolled back to the one of
    the result on screen (a run that diverged or failed); empty otherwise."""
    live: bool = False
    """Whether it is the result of a value still being typed (a live edit not yet finished):
    shown, but not yet announced."""

    @property
    def ok(self) -> bool:
        """Whether the new result replaced the one on screen."""
        return self.status in ("done", "limit")


def classify(result: SessionResult, shown: Sequence[str] | None = None) -> tuple[Status, str]:
    """The status and status-line message of a result.

    Args:
        result: The session computed.
        shown: The controllers on screen (Controller ▸ Show), None for all. A controller that
            diverged or passed the safety limit is named whether shown or not (the danger is
            real either way), those on screen first; one not on screen is said to be hidden, so
            the line never reads as if it were about the traces drawn.
    """
    names = list(result.runs)
    if shown is not None:
        names.sort(key=lambda n: n not in shown)

    def who(name: str) -> str:
        hidden = shown is not None and name not in shown
        return CONTROLLER_SPECS[name].display_name + (" (not shown)" if hidden else "")

    for name in names:
        run = result.runs[name]
        if run.diverged:
            return "diverged", f"{who(name)} diverged at iteration {run.diverged_at}"
    limit = result.config.session.torque_limit
    for name in names:
        run = result.runs[name]
        for m in run.metrics:
            if m.torque_limit_exceeded:
                peak = max(x.peak_torque for x in run.metrics)
                return "limit", (
                    f"safety limit exceeded: {who(name)} |τ| reaches {peak:.0f} N·m "
                    f"> {limit:g} N·m from iteration {m.k}"
                )
    if result.elapsed_s is None:
        return "done", "done"
    return "done", f"done in {result.elapsed_s * 1000:.0f} ms"
