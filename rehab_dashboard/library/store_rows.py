"""The session library's table, its rows as :class:`StoredSession`, and where the file lives.

The library itself (transactions, the commands on it) is :mod:`rehab_dashboard.library.store`.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rehab_dashboard.core.controllers import LEARNER
from rehab_dashboard.core.errors import RehabError
from rehab_dashboard.library import files
from rehab_dashboard.library.session import MAX_NAME, SessionFileError
from rehab_dashboard.library.session_read import check_summary

__all__ = [
    "BUSY_TIMEOUT",
    "COLUMNS",
    "CONFLICTS",
    "ENV_STORE",
    "SCHEMA",
    "SIDECARS",
    "STORE_VERSION",
    "StoreError",
    "StoredSession",
    "check_store_name",
    "check_store_path",
    "default_store_path",
    "row_entry",
]

STORE_VERSION = 2
"""The library schema this version writes (``PRAGMA user_version``); 2 stores documents
compressed, without their note (version 1 rows are read too)."""
BUSY_TIMEOUT = 30.0
"""How long a write waits for another writer [s]."""
ENV_STORE = "REHAB_DASHBOARD_STORE"
"""Environment variable naming the library file (overrides the default)."""
CONFLICTS = ("error", "replace", "rename")
"""What :meth:`~rehab_dashboard.library.store.SessionStore.save` does with a name in use."""

SCHEMA = """
CREATE TABLE IF NOT EXISTS sessions (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    name             TEXT NOT NULL UNIQUE COLLATE NOCASE,
    note             TEXT NOT NULL,
    created          TEXT NOT NULL,
    saved            TEXT NOT NULL,
    scenario         TEXT NOT NULL,
    kind             TEXT NOT NULL,
    iterations       INTEGER NOT NULL,
    schema_version   INTEGER NOT NULL,
    software_version TEXT NOT NULL,
    summary          TEXT NOT NULL,
    document         TEXT NOT NULL,
    sha256           TEXT NOT NULL
)
"""
"""The library's one table."""
COLUMNS = "id, name, note, created, saved, scenario, kind, iterations, summary, length(document)"
"""The columns of a :class:`StoredSession`, in its order."""


class StoreError(RehabError):
    """A library operation that cannot be done (unknown name, name taken, unreadable file)."""


SIDECARS = ("-wal", "-shm", "-journal")
"""The files SQLite keeps beside a library file."""


def check_store_path(path: str | Path, what: str = "--store") -> Path:
    """``path`` as a library file: a regular file or a new path (its folder is made when
    missing), and so are SQLite's files beside it; a device node (``/dev/zero``), a FIFO, a
    directory is refused, naming ``what``, before SQLite opens anything (it would leave
    ``/dev/zero-journal``)."""
    p = files.check_path(path, what, StoreError)
    files.check_out_dir(p.parent, what, StoreError, writable=False)
    for suffix in ("", *SIDECARS):
        side = Path(str(p) + suffix)
        if os.path.lexists(side) or side.exists():
            files.check_target(side, what, StoreError)
    return p


def default_store_path() -> Path:
    """``$REHAB_DASHBOARD_STORE``, or ``sessions.sqlite3`` in the user's data directory."""
    env = os.environ.get(ENV_STORE)
    if env:
        return Path(env)
    import platformdirs

    return Path(platformdirs.user_data_dir("rehab-dashboard")) / "sessions.sqlite3"


@dataclass(frozen=True)
class StoredSession:
    """One row of the library, without the session file itself."""

    id: int
    """The row's id in the library."""
    name: str
    """The session's name (unique in the library)."""
    note: str
    """The therapist's note."""
    created: str
    """When the session was made, ISO 8601."""
    saved: str
    """When it was last written to the library, ISO 8601."""
    scenario: str
    """The scenario its config started from."""
    kind: str
    """``simulation`` or ``recording``."""
    iterations: int
    """``session.iterations`` of its config."""
    summary: dict[str, Any]
    """Headline metrics per run (:func:`~rehab_dashboard.library.summary.summarise`)."""
    size: int
    """Length of the stored session file [bytes, compressed; characters in a version 1 row]."""

    def headline(self, run: str | None = None) -> dict[str, Any]:
        """The last-iteration metrics of ``run`` (by default the first learning controller's,
        :data:`~rehab_dashboard.core.controllers.LEARNER`, or else the first run's: a
        recording's)."""
        name = run or (LEARNER if LEARNER in self.summary else next(iter(self.summary), ""))
        value = self.summary.get(name, {})
        return value if isinstance(value, dict) else {}


def check_store_name(name: str) -> str:
    """``name`` without surrounding blanks, or StoreError if it cannot name a saved session."""
    if not isinstance(name, str) or not name.strip():
        raise StoreError("a session needs a non-empty name")
    if len(name.strip()) > MAX_NAME or any(ord(c) < 32 for c in name):
        raise StoreError(f"{name!r}: at most {MAX_NAME} printable characters")
    return name.strip()


def row_entry(r: Any) -> StoredSession:
    """The row ``r`` as a :class:`StoredSession`; ValueError or TypeError for a damaged one. A
    summary that is not one :func:`~rehab_dashboard.library.io.check_summary` accepts reads as
    empty."""
    sid, name, note, created, saved, scenario, kind, iterations, summary, size = r
    for field_name, value in (
        ("name", name),
        ("note", note),
        ("created", created),
        ("scenario", scenario),
        ("kind", kind),
    ):
        if not isinstance(value, str):
            raise TypeError(f"column {field_name} is {type(value).__name__}, not text")
    try:
        parsed = check_summary(json.loads(summary), "summary")
    except (TypeError, json.JSONDecodeError, SessionFileError):
        parsed = {}
    return StoredSession(
        id=int(sid),
        name=name,
        note=note,
        created=created,
        saved=saved,
        scenario=scenario,
        kind=kind,
        iterations=int(iterations),
        summary=parsed if isinstance(parsed, dict) else {},
        size=int(size),
    )
