"""Reading a session file: every field checked, one line naming the file and the field if not.

The format is described in :mod:`rehab_dashboard.library.io`. A file that is not JSON, is not an
object, lacks a required field, has a field of the wrong type, or was written with a newer schema
than this version reads is refused with :class:`~rehab_dashboard.library.session.SessionFileError`;
nothing is returned then, so what a caller holds stays as it is.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from rehab_dashboard._version import __version__
from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.library.recording import RecordedRepetition, Recording
from rehab_dashboard.library.session import (
    FORMAT,
    KINDS,
    MAX_FILE_BYTES,
    SCHEMA_VERSION,
    SavedSession,
    SessionFileError,
    check_name,
)
from rehab_dashboard.library.strict_read import decode_text, parse_json, read_limited
from rehab_dashboard.library.summary import SUMMARY_COUNTS, SUMMARY_KEYS, SUMMARY_RUNS

__all__ = ["MAX_NOTE", "check_summary", "load_session", "session_from_bytes"]

_FIELDS = (
    "format",
    "schema_version",
    "software_version",
    "kind",
    "name",
    "note",
    "created",
    "config",
    "summary",
    "results_sha256",
    "recording",
)
"""The fields of a session file (any other is refused, by name)."""

MAX_NOTE = 4 * 2**20
"""The longest note a session may carry (4,194,304 characters)."""

_SIGNALS = ("t", "q1", "q2", "qdot1", "qdot2", "F1", "F2")
_OPTIONAL_SIGNALS = ("Fkd1", "Fkd2")


def load_session(path: str | Path) -> SavedSession:
    """Read and check the session file ``path``; :class:`SessionFileError` names what is wrong."""
    p = Path(path)
    data = read_limited(p, MAX_FILE_BYTES, "session file", SessionFileError)
    return session_from_bytes(data, source=str(p))


def session_from_bytes(data: bytes | str, *, source: str = "session file") -> SavedSession:
    """Parse and check the text ``data`` of a session file (an upload, a library row, a file),
    named ``source`` in messages."""
    if isinstance(data, bytes):
        if len(data) > MAX_FILE_BYTES:
            raise SessionFileError(
                f"{source}: over the limit; allowed: at most {MAX_FILE_BYTES // 2**20} MB"
            )
        text = decode_text(data, source, SessionFileError)
    else:
        text = data.removeprefix("\ufeff")
    doc = parse_json(text, source, SessionFileError)
    return _from_document(doc, source)


def _type_name(v: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean"}.get(
        type(v), "null" if v is None else "a number"
    )


def _field(doc: Mapping[str, Any], key: str, kind: type | tuple[type, ...], source: str) -> Any:
    if key not in doc:
        raise SessionFileError(f"{source}: missing field {key!r}; allowed: a session file's fields")
    v = doc[key]
    wanted = {str: "a string", dict: "an object", int: "an integer", bool: "a boolean"}
    if not isinstance(v, kind) or (kind is int and isinstance(v, bool)):
        what = wanted.get(kind, "a value") if isinstance(kind, type) else "a value"
        raise SessionFileError(f"{source}: field {key!r} is {_type_name(v)}; allowed: {what}")
    return v


def _from_document(doc: Any, source: str) -> SavedSession:
    if not isinstance(doc, dict):
        raise SessionFileError(
            f"{source}: a session file holds a JSON object, got {_type_name(doc)}"
        )
    if "format" in doc and doc["format"] != FORMAT:
        raise SessionFileError(
            f"{source}: format {_short(doc['format'])} is not allowed; allowed: {FORMAT!r}"
        )
    if "schema_version" not in doc:
        raise SessionFileError(
            f"{source}: missing field 'schema_version' (not a session file?); allowed: a session "
            "file"
        )
    unknown = sorted(set(doc) - set(_FIELDS))
    if unknown:
        raise SessionFileError(
            f"{source}: unknown field {_short(unknown[0])}; allowed: {', '.join(_FIELDS)}"
        )
    version = _field(doc, "schema_version", int, source)
    software = _field(doc, "software_version", str, source)
    if version > SCHEMA_VERSION:
        raise SessionFileError(
            f"{source}: schema version {version} (written by rehab-dashboard {software}) is newer "
            f"than this version {__version__} reads (up to {SCHEMA_VERSION}); upgrade to open it"
        )
    if version < 1:
        raise SessionFileError(
            f"{source}: schema version {version} is not valid; allowed: 1 or more"
        )
    name = check_name(_field(doc, "name", str, source), f"{source}: field 'name'")
    note = _field(doc, "note", str, source)
    if len(note) > MAX_NOTE:
        raise SessionFileError(
            f"{source}: field 'note' has {len(note)} characters; allowed: at most {MAX_NOTE}"
        )
    created = _field(doc, "created", str, source)
    try:
        datetime.fromisoformat(created)
    except ValueError:
        raise SessionFileError(
            f"{source}: field 'created' {_short(created)} is not allowed; allowed: an ISO 8601 time"
        ) from None
    raw = _field(doc, "config", dict, source)
    try:
        config = Config.from_mapping(raw)
    except ConfigError as exc:
        raise SessionFileError(f"{source}: field 'config': {exc}") from None
    kind = doc.get("kind", "simulation")
    if kind not in KINDS:
        raise SessionFileError(
            f"{source}: field 'kind' {_short(kind)} is not allowed; allowed: {', '.join(KINDS)}"
        )
    summary = check_summary(doc.get("summary", {}), f"{source}: summary")
    digest = doc.get("results_sha256")
    if digest is not None and not isinstance(digest, str):
        raise SessionFileError(
            f"{source}: field 'results_sha256' is not allowed; allowed: a string"
        )
    recording = None
    if kind == "recording":
        recording = _recording_from(_field(doc, "recording", dict, source), f"{source}: recording")
    return SavedSession(
        name=name,
        config=config,
        note=note,
        created=created,
        kind=kind,
        recording=recording,
        software_version=software,
        schema_version=version,
        summary=summary,
        results_sha256=digest,
    )


def _numbers(rep: Mapping[str, Any], key: str, where: str, n: int | None) -> np.ndarray:
    if key not in rep:
        raise SessionFileError(f"{where}: missing field {key!r}; allowed: a list of numbers")
    v = rep[key]
    if not isinstance(v, list) or any(
        isinstance(x, bool) or not isinstance(x, int | float) or not abs(x) <= 1e300 for x in v
    ):
        raise SessionFileError(
            f"{where}: field {key!r} must be a list of numbers; allowed: finite numbers, "
            "|x| ≤ 1e300"
        )
    a = np.asarray(v, dtype=float)
    if n is not None and a.size != n:
        raise SessionFileError(
            f"{where}: field {key!r} has {a.size} samples; allowed: as many as 't' ({n})"
        )
    return a


def _recording_from(doc: Mapping[str, Any], where: str) -> Recording:
    source = _field(doc, "source", str, where)
    sha = _field(doc, "source_sha256", str, where)
    units = _field(doc, "units", dict, where)
    qdot_recorded = _field(doc, "qdot_recorded", bool, where)
    raw_reps = doc.get("repetitions")
    if not isinstance(raw_reps, list) or not raw_reps:
        raise SessionFileError(
            f"{where}: field 'repetitions' is not allowed; allowed: a non-empty list"
        )
    reps = []
    for i, r in enumerate(raw_reps):
        w = f"{where}: repetitions[{i}]"
        if not isinstance(r, dict):
            raise SessionFileError(f"{w}: is not allowed; allowed: an object")
        k = _field(r, "k", int, w)
        first_row = _field(r, "first_row", int, w)
        t = _numbers(r, "t", w, None)
        if t.size < 2:
            raise SessionFileError(f"{w}: field 't' has {t.size} samples; allowed: at least 2")
        cols = {key: _numbers(r, key, w, t.size) for key in _SIGNALS[1:]}
        has_fkd = all(key in r for key in _OPTIONAL_SIGNALS)
        fkd = None
        if has_fkd:
            f1, f2 = (_numbers(r, key, w, t.size) for key in _OPTIONAL_SIGNALS)
            fkd = np.stack([f1, f2], axis=1)
        reps.append(
            RecordedRepetition(
                k=k,
                t=t,
                q=np.stack([cols["q1"], cols["q2"]], axis=1),
                qdot=np.stack([cols["qdot1"], cols["qdot2"]], axis=1),
                F=np.stack([cols["F1"], cols["F2"]], axis=1),
                Fkd=fkd,
                first_row=first_row,
            )
        )
    return Recording(
        source=source,
        source_sha256=sha,
        units={str(k): str(v) for k, v in units.items()},
        qdot_recorded=qdot_recorded,
        repetitions=tuple(reps),
    )


def check_summary(summary: Any, where: str) -> dict[str, Any]:
    """``summary`` if it has the shape :func:`summarise` writes, else SessionFileError naming
    ``where``.

    An object of runs (``ilic``, ``impedance``, ``recorded``), each an object of headline values:
    finite numbers or null; ``k``, ``iterations`` and ``diverged_at`` whole numbers ≥ 0.
    """
    if not isinstance(summary, dict):
        raise SessionFileError(f"{where} is {_type_name(summary)}; allowed: an object")
    for run, row in summary.items():
        if run not in SUMMARY_RUNS:
            raise SessionFileError(
                f"{where}: unknown run {_short(run)}; allowed: {', '.join(SUMMARY_RUNS)}"
            )
        if not isinstance(row, dict):
            raise SessionFileError(f"{where}.{run} is {_type_name(row)}; allowed: an object")
        for key, value in row.items():
            if key not in SUMMARY_KEYS and key not in SUMMARY_COUNTS:
                raise SessionFileError(
                    f"{where}.{run}: unknown key {_short(key)}; allowed: "
                    f"{', '.join((*SUMMARY_KEYS, *SUMMARY_COUNTS))}"
                )
            if value is None:
                continue
            whole = key in SUMMARY_COUNTS
            ok = (
                isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 10**6
                if whole
                else isinstance(value, int | float)
                and not isinstance(value, bool)
                and math.isfinite(value)
                and abs(value) <= 1e300
            )
            if not ok:
                allowed = "a whole number in [0, 1000000] or null" if whole else "a number or null"
                raise SessionFileError(
                    f"{where}.{run}.{key}: {_short(value)} is not allowed; allowed: {allowed}"
                )
    return summary


def _short(value: Any, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"
