"""Recorded repetitions in: a CSV log of a real robot, evaluated like a simulated session.

The file has a header row and one row per sample::

    t [s],q1 [rad],q2 [rad],qdot1 [rad/s],qdot2 [rad/s],F1 [N·m],F2 [N·m],Fkd1 [N·m],Fkd2 [N·m],rep
    0.0,0.0012,1.0003,0.021,-0.004,0.013,0.998,0.0,1.0,1
    0.001,0.0075,1.0001,6.27,-0.041,0.019,1.001,0.0063,1.0,1
    ...

Required columns: ``t``, ``q1``, ``q2``, ``F1``, ``F2``. Optional: ``qdot1``/``qdot2`` (else q̇ is
differentiated from q), ``Fkd1``/``Fkd2`` (the target each repetition ran at; without them a
target must be stated, see :mod:`~rehab_dashboard.library.recorded_target`), ``repetition``
(an integer per row; rows of one repetition are consecutive; without it the file is one
repetition, or is cut into periods with ``period``).
Names are case-insensitive (``q̇1``, ``dq1``, ``F_kd1``, ``rep``, ``time`` are understood); other
columns are ignored. A unit in brackets after a name (``t [ms]``, ``q1 [deg]``, ``F1 [N·mm]``)
is used; columns without one are read in the units of :class:`ImportOptions`.

Within a repetition time must increase; every sampling step of the file must be the same (within
:data:`RATE_TOLERANCE`); every cell must be a finite number. Refusals name the line (1 is the
header) and the column.

Each repetition then gets the recovery evaluation of design section 9: TTR = Σ‖q̇‖ / Σ‖q̇_d‖ with
q_d the exercise's trajectory from the repetition's first sample, F̄ = mean |F|, the fuzzy
recommendation ε and the next target amplitude, with the target the file says
(:func:`~rehab_dashboard.library.recorded_target.recorded_target`).

The parts: :mod:`~rehab_dashboard.library.csv_format` (names, units, options),
:mod:`~rehab_dashboard.library.csv_read` (reading and checking) and
:mod:`~rehab_dashboard.library.evaluation` (the evaluation); this module imports a log as a
session and writes a run in the same format.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from rehab_dashboard.library.csv_format import (
    MAX_BYTES,
    MIN_SAMPLES,
    RATE_TOLERANCE,
    CSVImportError,
    ImportOptions,
    split_header,
)
from rehab_dashboard.library.csv_read import parse_recording, read_recording
from rehab_dashboard.library.evaluation import RECORDED, evaluate_recording, next_target
from rehab_dashboard.library.files import write_csv_atomic
from rehab_dashboard.library.recorded_target import (
    MissingTarget,
    RecordedTarget,
    recorded_target,
    with_stated_target,
)
from rehab_dashboard.library.session import SavedSession, session_from_result

if TYPE_CHECKING:
    from rehab_dashboard.core.config import Config
    from rehab_dashboard.core.simulation import ControllerRun, SessionResult
    from rehab_dashboard.library.recording import Recording

__all__ = [
    "MAX_BYTES",
    "MIN_SAMPLES",
    "RATE_TOLERANCE",
    "RECORDED",
    "CSVImportError",
    "ImportOptions",
    "MissingTarget",
    "RecordedTarget",
    "evaluate_recording",
    "import_bytes",
    "import_csv",
    "next_target",
    "parse_recording",
    "read_recording",
    "recorded_target",
    "split_header",
    "write_recording_csv",
]


def import_csv(
    path: str | Path,
    cfg: Config,
    *,
    name: str | None = None,
    note: str = "",
    options: ImportOptions | None = None,
    target: tuple[str, float] | None = None,
) -> tuple[SavedSession, SessionResult]:
    """Read, check and evaluate the log at ``path``; the session to save and its evaluation.

    The session is named ``name`` (None: after the file) with the ``note``; ``options`` say how to
    read the log (:class:`~rehab_dashboard.library.csv_format.ImportOptions`). ``cfg`` gives the
    fuzzy rules and the robot; the target is the file's F_kd, else ``target`` =
    (profile, amplitude [N·m]) stated by the user, else :class:`MissingTarget`.
    """
    recording = read_recording(path, options)
    return _finish(recording, cfg, name or Path(path).stem, note, target)


def import_bytes(
    data: bytes,
    cfg: Config,
    *,
    source: str,
    name: str | None = None,
    note: str = "",
    options: ImportOptions | None = None,
    target: tuple[str, float] | None = None,
) -> tuple[SavedSession, SessionResult]:
    """As :func:`import_csv` (``cfg``, ``name``, ``note``, ``options``, ``target``), for the bytes
    ``data`` of an upload named ``source``."""
    recording = parse_recording(data, source=source, options=options)
    return _finish(recording, cfg, name or Path(source).stem, note, target)


def _finish(
    recording: Recording,
    cfg: Config,
    name: str,
    note: str,
    target: tuple[str, float] | None,
) -> tuple[SavedSession, SessionResult]:
    cfg = with_stated_target(recording, cfg, target)
    cfg = cfg.with_overrides({"session.iterations": len(recording.repetitions)})
    result = evaluate_recording(recording, cfg)
    saved = session_from_result(result, name, note=note, recording=recording)
    return saved, result


# -- writing (the same format, e.g. from a simulated run) ------------------------------------------
def write_recording_csv(run: ControllerRun, path: str | Path) -> Path:
    """Write the iterations of ``run`` to ``path`` in the import format, SI units stated in the
    header."""
    header = [
        "t [s]", "q1 [rad]", "q2 [rad]", "qdot1 [rad/s]", "qdot2 [rad/s]",
        "F1 [N·m]", "F2 [N·m]", "Fkd1 [N·m]", "Fkd2 [N·m]", "repetition",
    ]  # fmt: skip

    def write(w: Any) -> None:
        w.writerow(header)
        for it in run.iterations:
            tr = it.trace
            cols = [tr.t, tr.q[:, 0], tr.q[:, 1], tr.qdot[:, 0], tr.qdot[:, 1],
                    tr.F[:, 0], tr.F[:, 1], tr.Fkd[:, 0], tr.Fkd[:, 1]]  # fmt: skip
            for i in range(tr.t.size):
                w.writerow([*(repr(float(c[i])) for c in cols), it.k])

    return write_csv_atomic(path, write, "CSV log")
