"""A recording in the player: a saved recording as the session result the dashboard plays.

The dashboard's player, plots and 3D view show a
:class:`~rehab_dashboard.core.simulation.SessionResult`: per iteration, its traces (q, q̇, F,
F_kd, …) and its measures. :func:`play_recording` makes one of a saved recording: the one
evaluation of :func:`~rehab_dashboard.library.evaluation.evaluate_recording` (its ``recorded``
run: each repetition's trace holds the recorded t, q, q̇ and F as they were read, and F_kd from
the file's columns, or the stated target where the file has none; its measures are the
repetition's evaluation, design section 9), wrapped in :class:`RecordedResult`, which carries what
a person must be told: that it is a recording, its name and file, and where its target came from.

What a recording does not have stays unknown and is said so: no robot torque τ, no learning
state, no spasm (a log does not say when one was; the player shows none, whatever the config's
``limb.spasm_iteration``).

Example::

    shown = play_recording(store.load(sid))
    shown.status_line()   # "recording 'clinic-sample': 12 repetitions from clinic-sample.csv …"
"""

from __future__ import annotations

from dataclasses import dataclass

from rehab_dashboard.core.controllers import LEARNER
from rehab_dashboard.core.reference import PERIOD
from rehab_dashboard.core.simulation import ControllerRun, SessionResult
from rehab_dashboard.core.words import numbered
from rehab_dashboard.library.evaluation import RECORDED, evaluate_recording
from rehab_dashboard.library.recorded_target import (
    RecordedTarget,
    describe_rules,
    recorded_target,
)
from rehab_dashboard.library.session import SavedSession
from rehab_dashboard.library.store_rows import StoreError

__all__ = [
    "RECORDED",
    "SESSION_PERIOD",
    "RecordedResult",
    "fkd_label",
    "is_recording",
    "judged_run",
    "play_recording",
    "played_period",
]


SESSION_PERIOD = PERIOD
"""The period of a simulated session's iterations (:data:`~rehab_dashboard.core.reference.PERIOD`)
[s]."""


def played_period(result: SessionResult | None) -> float:
    """How long one iteration of ``result`` plays: a recording's longest repetition, else the
    session's period :data:`SESSION_PERIOD` [s]."""
    return result.period if isinstance(result, RecordedResult) else SESSION_PERIOD


@dataclass(frozen=True, eq=False)
class RecordedResult(SessionResult):
    """A recording as the player shows it: the evaluation's result, and what it is."""

    saved: SavedSession
    """The recording as saved (name, note, file, repetitions, the config that judged it)."""
    target: RecordedTarget
    """Where its target came from (its own F_kd columns, or the one stated for it)."""

    @property
    def name(self) -> str:
        """The recording's name in the library."""
        return self.saved.name

    @property
    def period(self) -> float:
        """The longest repetition's duration: what the player plays of each [s] (a log cut into
        repetitions of any length; a simulated session's are 1 s)."""
        longest = 0.0
        for it in self.runs[RECORDED].iterations:
            t = it.trace.t
            if len(t) >= 2:
                longest = max(longest, float(t[-1] - t[0] + (t[-1] - t[-2])))
        return longest if longest > 0.0 else SESSION_PERIOD

    def status_line(self) -> str:
        """What the status line says while it is on screen: a recording, not a simulation."""
        rec = self.saved.recording
        n = len(self.runs[RECORDED].iterations)
        source = f" from {rec.source}" if rec is not None else ""
        return (
            f"recording {self.name!r}: {numbered(n, 'repetition')}{source}, played as recorded "
            "(no controller was simulated)"
        )

    def judged_by(self) -> str:
        """Its target and rules in one sentence (the line under the status)."""
        return f"{self.target.describe()}; judged by {describe_rules(self.config)}"


def play_recording(saved: SavedSession) -> RecordedResult:
    """The result the player shows for a saved recording (see the module docstring).

    Args:
        saved: a session of kind ``recording`` (from the library or a session file).

    Raises:
        StoreError: ``saved`` is a simulated session (it is recomputed, not played back).
    """
    if saved.kind != "recording" or saved.recording is None:
        raise StoreError(f"{saved.name!r} is a simulated session, not a recording")
    result = evaluate_recording(saved.recording, saved.config)
    return RecordedResult(
        config=result.config,
        runs=result.runs,
        elapsed_s=None,
        saved=saved,
        target=recorded_target(saved.recording, saved.config),
    )


def is_recording(result: SessionResult | None) -> bool:
    """Whether ``result`` is a recording's evaluation (its run is ``recorded``), not a
    simulation."""
    return result is not None and RECORDED in result.runs


def judged_run(result: SessionResult | None) -> ControllerRun | None:
    """The run of ``result`` whose iterations the fuzzy rules judged, in order (design
    section 9): a recording's repetitions, else ILIC's iterations when the adaptation is on;
    None otherwise."""
    if result is None:
        return None
    if RECORDED in result.runs:
        return result.runs[RECORDED]
    return result.runs.get(LEARNER) if result.config.fuzzy.enabled else None


def fkd_label(result: SessionResult | None) -> str:
    """What the F_kd line of ``result`` is: a recording's own, or the target stated for a log
    without one (``F_kd`` for a simulation, whose target is the exercise's)."""
    if isinstance(result, RecordedResult):
        return "F_kd in the file" if result.target.from_file else "F_kd stated"
    return "F_kd"
