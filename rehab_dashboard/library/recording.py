"""Recorded repetitions: what a session file keeps of a CSV log, in SI units.

The CSV format is read by :mod:`rehab_dashboard.library.csv_read`; a recording is evaluated by
:mod:`rehab_dashboard.library.evaluation`, written and read with the rest of a session file by
:mod:`rehab_dashboard.library.session` and :mod:`rehab_dashboard.library.session_read`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["RecordedRepetition", "Recording"]


@dataclass(frozen=True)
class RecordedRepetition:
    """One repetition of a recording, in SI units (s, rad, rad/s, N·m)."""

    k: int
    """The repetition's number, 1-based."""
    t: np.ndarray
    """Time from the repetition's first sample, ``(n,)`` [s]."""
    q: np.ndarray
    """Joint angles, ``(n, 2)`` [rad]."""
    qdot: np.ndarray
    """Joint speeds, ``(n, 2)`` [rad/s] (recorded, or differentiated from q)."""
    F: np.ndarray
    """Interaction torque, ``(n, 2)`` [N·m]."""
    Fkd: np.ndarray | None
    """Target interaction torque, ``(n, 2)`` [N·m], when the log has it."""
    first_row: int
    """The CSV line of the repetition's first sample (1 is the header)."""


@dataclass(frozen=True)
class Recording:
    """Recorded repetitions imported from a CSV file."""

    source: str
    """The file's name when it was imported."""
    source_sha256: str
    """SHA-256 of the file's bytes."""
    units: Mapping[str, str]
    """The unit each column was read in (``{"t": "ms", "q1": "deg", ...}``)."""
    qdot_recorded: bool
    """Whether q̇ came from the file (else from differences of q)."""
    repetitions: tuple[RecordedRepetition, ...]
    """The repetitions, in the file's order."""
