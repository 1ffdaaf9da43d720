"""What one tab's dashboard says about edits and results, quietly: one notification per edit.

* A value typed is tried at every keystroke (:mod:`.bindings`); the results of those *live*
  edits are drawn (plots, scene, status line, verdict) but not announced. What there is to say
  about an edit (a refusal, a roll-back, a divergence, a safety limit) is said once, when the
  edit is finished: when typing pauses, or at once for any other control.
* It is said in the tab's one notification slot (:mod:`.notices`): the next notification replaces
  it, so they never stack up.
* A refused value is also said on the line under its field, where it stays until that field
  takes a value (:meth:`~.bindings.Bindings.show_refusal`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from rehab_dashboard.dashboard.panel.bindings import Bindings
from rehab_dashboard.dashboard.panel.notices import Notifier
from rehab_dashboard.dashboard.panel.status import rollback_message, status_html
from rehab_dashboard.dashboard.session import Outcome

__all__ = ["Feedback"]


class Feedback:
    """The status line, the notification slot and the refusal lines of one tab."""

    def __init__(self, notes: Notifier, status: Any, bindings: Bindings) -> None:
        """``notes``: the tab's notification slot; ``status``: the status line's handle;
        ``bindings``: the controls whose fields show a refusal."""
        self.notes = notes
        self._status = status
        self._bindings = bindings
        self._announced = 0
        """The generation of the last outcome announced (each is announced once)."""

    def close(self) -> None:
        """Say nothing more (the tab is going)."""
        self.notes.closed = True

    def refused(self, message: str, keys: Sequence[str]) -> None:
        """A value refused: in the status line, under its field, and in a notification."""
        self._status.content = status_html(f"not accepted: {message}", "error")
        self._bindings.show_refusal(keys, message)
        self.notes.say("Value not accepted", message, "red")

    def accepted(self, keys: Sequence[str]) -> None:
        """The fields of ``keys`` took a value: their refusal lines go."""
        self._bindings.clear_refusals(keys)

    def result(self, outcome: Outcome) -> None:
        """A result arrived (the status line is drawn by the caller): announce what it calls
        for, unless it is a live edit's (announced by :meth:`finished`) or a roll-back while
        typing goes on (put back and said once typing pauses)."""
        if outcome.live or (outcome.rolled_back and self._bindings.pending):
            return
        self._announce(outcome)

    def finished(self, outcome: Outcome | None, generation: int) -> None:
        """A typed value was read for good without changing the config: announce the result
        of its live edit, if it is the one on screen."""
        if outcome is not None and outcome.live and outcome.generation == generation:
            self._announce(outcome)

    def _announce(self, outcome: Outcome) -> None:
        if outcome.generation <= self._announced:
            return
        self._announced = outcome.generation
        if outcome.rolled_back:
            self.notes.say("Edit undone: " + outcome.status, rollback_message(outcome), "red")
        elif outcome.status in ("diverged", "error"):
            self.notes.say("Simulation " + outcome.status, outcome.message, "red")
        elif outcome.status == "limit":
            self.notes.say("Safety limit exceeded", outcome.message, "orange")
