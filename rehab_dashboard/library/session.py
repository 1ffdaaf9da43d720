"""A session file's content and its writing: :class:`SavedSession`, :func:`save_session`.

The format is described in :mod:`rehab_dashboard.library.io`; reading and checking a file is
:mod:`rehab_dashboard.library.session_read`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rehab_dashboard._version import __version__
from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.library.files import write_text_atomic
from rehab_dashboard.library.recording import Recording
from rehab_dashboard.library.summary import json_safe, results_digest, summarise

if TYPE_CHECKING:
    from rehab_dashboard.core.simulation import SessionResult

__all__ = [
    "FORMAT",
    "KINDS",
    "MAX_FILE_BYTES",
    "MAX_NAME",
    "SCHEMA_VERSION",
    "SavedSession",
    "SessionFileError",
    "check_name",
    "now_iso",
    "recording_document",
    "save_session",
    "session_from_result",
]

FORMAT = "rehab-dashboard-session"
"""The value of a session file's ``format`` field."""
SCHEMA_VERSION = 1
"""The schema this version writes, and the newest one it reads."""
KINDS = ("simulation", "recording")
"""``simulation``: recomputed from the config; ``recording``: repetitions imported from a CSV."""
MAX_FILE_BYTES = 200 * 1024 * 1024
"""Larger session files are refused before they are read."""
MAX_NAME = 120
"""The longest session name [characters]."""


class SessionFileError(ConfigError):
    """A session file that cannot be used; the message names the file and the field."""


def now_iso() -> str:
    """The current UTC time, ISO 8601 to the second (``2025-03-03T09:12:44+00:00``)."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def check_name(name: Any, where: str) -> str:
    """``name`` without surrounding blanks, or SessionFileError naming ``where`` if it is not a
    session's name: a non-empty string of at most :data:`MAX_NAME` characters, none of them a
    control one."""
    if not isinstance(name, str) or not name.strip():
        raise SessionFileError(f"{where}: a session needs a non-empty name")
    if len(name) > MAX_NAME:
        raise SessionFileError(f"{where}: {len(name)} characters; at most {MAX_NAME}")
    if any(ord(c) < 32 for c in name):
        raise SessionFileError(f"{where}: {name!r} holds a control character")
    return name.strip()


@dataclass(frozen=True)
class SavedSession:
    """The content of a session file."""

    name: str
    """The session's name (:func:`check_name`)."""
    config: Config
    """The config it ran (or judged a recording with)."""
    note: str = ""
    """The therapist's note."""
    created: str = field(default_factory=now_iso)
    """When the session was made, ISO 8601."""
    kind: str = "simulation"
    """``simulation`` or ``recording``."""
    recording: Recording | None = None
    """The recorded repetitions of a ``recording`` session (None for a simulation)."""
    software_version: str = __version__
    """The version of rehab-dashboard that wrote the file."""
    schema_version: int = SCHEMA_VERSION
    """The version of the file's layout (:data:`SCHEMA_VERSION`)."""
    summary: Mapping[str, Any] = field(default_factory=dict)
    """Headline metrics per run (see :func:`~rehab_dashboard.library.summary.summarise`)."""
    results_sha256: str | None = None
    """Fingerprint of the computed numbers when saved (see
    :func:`~rehab_dashboard.library.summary.results_digest`)."""

    def result(self) -> SessionResult:
        """Compute the session: run the config, or evaluate the recorded repetitions."""
        if self.kind == "recording":
            from rehab_dashboard.library.evaluation import evaluate_recording

            if self.recording is None:  # pragma: no cover - refused when reading
                raise SessionFileError(f"{self.name}: a recording without repetitions")
            return evaluate_recording(self.recording, self.config)
        from rehab_dashboard.core.simulation import run_session

        return run_session(self.config)

    def reproduces(self, result: SessionResult | None = None) -> bool | None:
        """Whether ``result`` (computed if None) has the stored fingerprint (None: none stored)."""
        if self.results_sha256 is None:
            return None
        return results_digest(result or self.result()) == self.results_sha256

    def with_result(self, result: SessionResult) -> SavedSession:
        """A copy whose summary and fingerprint are those of ``result``."""
        return replace(self, summary=summarise(result), results_sha256=results_digest(result))

    def to_document(self) -> dict[str, Any]:
        """The JSON object written to a file."""
        doc: dict[str, Any] = {
            "format": FORMAT,
            "schema_version": self.schema_version,
            "software_version": self.software_version,
            "kind": self.kind,
            "name": self.name,
            "note": self.note,
            "created": self.created,
            "config": self.config.to_mapping(),
            "summary": json_safe(self.summary),
        }
        if self.results_sha256 is not None:
            doc["results_sha256"] = self.results_sha256
        if self.recording is not None:
            doc["recording"] = recording_document(self.recording)
        return doc

    def to_json(self) -> str:
        """The file's text (UTF-8, indented, no NaN)."""
        return json.dumps(self.to_document(), indent=1, ensure_ascii=False, allow_nan=False) + "\n"


def session_from_result(
    result: SessionResult,
    name: str,
    *,
    note: str = "",
    created: str | None = None,
    recording: Recording | None = None,
) -> SavedSession:
    """A session file named ``name`` for the computed session ``result``, with its summary and
    fingerprint; ``note`` and ``created`` (None: now) as in :class:`SavedSession`, and the
    ``recording`` it evaluated, if any."""
    saved = SavedSession(
        name=check_name(name, "name"),
        config=result.config,
        note=note,
        created=created or now_iso(),
        kind="recording" if recording is not None else "simulation",
        recording=recording,
    )
    return saved.with_result(result)


def recording_document(rec: Recording) -> dict[str, Any]:
    """The ``recording`` object of a session file for ``rec``: the repetitions' samples as
    lists."""
    reps = []
    for r in rec.repetitions:
        d: dict[str, Any] = {"k": r.k, "first_row": r.first_row, "t": r.t.tolist()}
        for j in range(2):
            d[f"q{j + 1}"] = r.q[:, j].tolist()
            d[f"qdot{j + 1}"] = r.qdot[:, j].tolist()
            d[f"F{j + 1}"] = r.F[:, j].tolist()
            if r.Fkd is not None:
                d[f"Fkd{j + 1}"] = r.Fkd[:, j].tolist()
        reps.append(d)
    return {
        "source": rec.source,
        "source_sha256": rec.source_sha256,
        "units": dict(rec.units),
        "qdot_recorded": rec.qdot_recorded,
        "repetitions": reps,
    }


def save_session(session: SavedSession, path: str | Path) -> Path:
    """Write ``session`` to ``path`` atomically (a crash leaves the old file or the new one); the
    target must be a regular file or a new path (:mod:`rehab_dashboard.library.files`)."""
    return write_text_atomic(path, session.to_json(), "session file", SessionFileError)
