"""The session library: saved sessions in one SQLite file (standard library ``sqlite3``).

Each row holds a whole session file (:mod:`rehab_dashboard.library.io`) beside the columns a list
shows::

    CREATE TABLE sessions (
        id               INTEGER PRIMARY KEY AUTOINCREMENT,
        name             TEXT NOT NULL UNIQUE COLLATE NOCASE,
        note             TEXT NOT NULL,
        created          TEXT NOT NULL,   -- when the session was made (ISO 8601)
        saved            TEXT NOT NULL,   -- when it was last written to the library
        scenario         TEXT NOT NULL,
        kind             TEXT NOT NULL,   -- simulation | recording
        iterations       INTEGER NOT NULL,
        schema_version   INTEGER NOT NULL,
        software_version TEXT NOT NULL,
        summary          TEXT NOT NULL,   -- JSON: headline metrics per run
        document         TEXT NOT NULL,   -- the session file (see below)
        sha256           TEXT NOT NULL    -- of the session file's text
    );

Since library version 2 ``document`` is a BLOB: the session file's UTF-8 text compressed with
zlib, written with an empty ``note`` (the note is kept once, in the ``note`` column, and put back
when the session is loaded); ``sha256`` is of the uncompressed text. Rows written by version 1
(the whole file as TEXT, note included) are read as they are, and rewritten in the new form when
they are renamed or their note is set. Limits: a session's note at most
:data:`~rehab_dashboard.library.session_read.MAX_NOTE` characters; a document at most
:data:`~rehab_dashboard.library.session.MAX_FILE_BYTES` uncompressed.

The library's own version is ``PRAGMA user_version``. The default file is
``sessions.sqlite3`` in ``platformdirs.user_data_dir("rehab-dashboard")`` (or the path in the
environment variable ``REHAB_DASHBOARD_STORE``).

Every write is one ``BEGIN IMMEDIATE`` transaction on its own connection, in WAL mode with
``synchronous=FULL``: a process killed during a save leaves the library as it was before the save
or after it, and writers from several processes or threads (two dashboard tabs) wait for each other
(up to :data:`BUSY_TIMEOUT` s) and all land. Names are unique, ignoring case.
"""

from __future__ import annotations

import hashlib
import json
import logging
import sqlite3
import zlib
from collections.abc import Iterator
from contextlib import closing, contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

from rehab_dashboard.core.config.fields import echo
from rehab_dashboard.library.session import (
    MAX_FILE_BYTES,
    SavedSession,
    SessionFileError,
    now_iso,
)
from rehab_dashboard.library.session_read import MAX_NOTE, session_from_bytes
from rehab_dashboard.library.store_rows import (
    BUSY_TIMEOUT,
    COLUMNS,
    CONFLICTS,
    ENV_STORE,
    SCHEMA,
    STORE_VERSION,
    StoredSession,
    StoreError,
    check_store_name,
    check_store_path,
    default_store_path,
    row_entry,
)

log = logging.getLogger(__name__)

MAX_ID = 2**63 - 1
"""The largest id SQLite can hold."""

__all__ = [
    "BUSY_TIMEOUT",
    "CONFLICTS",
    "ENV_STORE",
    "MAX_ID",
    "STORE_VERSION",
    "SessionStore",
    "StoreError",
    "StoredSession",
    "default_store_path",
]


class SessionStore:
    """The session library file ``path`` (None: :func:`default_store_path`); every method
    opens, uses and closes its own connection."""

    def __init__(self, path: str | Path | None = None) -> None:
        self.path = check_store_path(path if path is not None else default_store_path())
        self.skipped: list[str] = []
        """The damaged rows the last :meth:`list` passed over, each with its id and why."""
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot create its folder: {exc.strerror}") from None
        self._init()

    # -- connections -------------------------------------------------------------------------------
    @contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        try:
            con = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT, isolation_level=None)
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot open the library: {exc}") from None
        with closing(con):
            try:
                con.execute("PRAGMA synchronous=FULL")
                yield con
            except sqlite3.Error as exc:
                raise StoreError(f"{self.path}: {exc}") from None

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction: all of it lands, or none."""
        with self._connect() as con:
            con.execute("BEGIN IMMEDIATE")
            try:
                yield con
            except BaseException:
                con.execute("ROLLBACK")
                raise
            con.execute("COMMIT")

    def _init(self) -> None:
        with self._connect() as con:
            try:
                mode = con.execute("PRAGMA journal_mode=WAL").fetchone()[0]
            except sqlite3.DatabaseError as exc:
                raise StoreError(f"{self.path}: not a session library ({exc})") from None
            if str(mode).lower() != "wal":  # pragma: no cover - e.g. a read-only medium
                raise StoreError(f"{self.path}: the library needs WAL journaling, got {mode}")
            version = con.execute("PRAGMA user_version").fetchone()[0]
            if version > STORE_VERSION:
                raise StoreError(
                    f"{self.path}: library version {version} is newer than this version reads "
                    f"({STORE_VERSION}); upgrade rehab-dashboard"
                )
            if version < STORE_VERSION:
                con.execute("BEGIN IMMEDIATE")
                try:
                    con.execute(SCHEMA)
                    con.execute(f"PRAGMA user_version={STORE_VERSION}")
                except BaseException:
                    con.execute("ROLLBACK")
                    raise
                con.execute("COMMIT")

    # -- reading -----------------------------------------------------------------------------------
    def list(self, search: str = "") -> list[StoredSession]:
        """Saved sessions, newest first; ``search`` filters on name, note and scenario."""
        sql = f"SELECT {COLUMNS} FROM sessions"
        args: tuple[Any, ...] = ()
        if search.strip():
            like = "%" + search.strip().replace("\\", "\\\\").replace("%", "\\%") + "%"
            like = like.replace("_", "\\_")
            sql += (
                " WHERE name LIKE ? ESCAPE '\\' OR note LIKE ? ESCAPE '\\'"
                " OR scenario LIKE ? ESCAPE '\\'"
            )
            args = (like, like, like)
        sql += " ORDER BY saved DESC, id DESC"
        entries: list[StoredSession] = []
        skipped: list[str] = []
        with self._connect() as con:
            for r in con.execute(sql, args):
                try:
                    entries.append(row_entry(r))
                except (TypeError, ValueError) as exc:
                    skipped.append(f"id {r[0]!r}: {exc}")
        self.skipped = skipped
        for why in skipped:
            log.warning("%s: skipped a damaged row, %s", self.path, why)
        return entries

    def entry(self, ref: str | int) -> StoredSession:
        """The row of the session named ``ref`` (or with id ``ref``)."""
        with self._connect() as con:
            return row_entry(self._find(con, ref, COLUMNS))

    def load(self, ref: str | int) -> SavedSession:
        """The session file of the session named ``ref`` (or with id ``ref``)."""
        with self._connect() as con:
            row = self._find(con, ref, "id, name, note, document, sha256")
        return self._unpack(*row)

    def _unpack(self, sid: int, name: str, note: str, document: Any, sha: str) -> SavedSession:
        """The session of a row, in either form (see the module's docstring)."""
        damaged = StoreError(f"{self.path}: session {name!r} (id {sid}) is damaged")
        if isinstance(document, bytes):
            try:
                inflate = zlib.decompressobj()
                data = inflate.decompress(document, MAX_FILE_BYTES + 1)
            except zlib.error:
                raise damaged from None
            if len(data) > MAX_FILE_BYTES or inflate.unconsumed_tail:
                raise damaged
        elif isinstance(document, str):
            data = document.encode("utf-8")
        else:
            raise damaged
        if hashlib.sha256(data).hexdigest() != sha:
            raise damaged
        try:
            session = session_from_bytes(data, source=f"library session {name!r}")
        except SessionFileError as exc:
            raise StoreError(str(exc)) from None
        if isinstance(document, bytes):
            if not isinstance(note, str) or len(note) > MAX_NOTE:
                raise damaged
            session = replace(session, note=note)
        return session

    def __contains__(self, ref: object) -> bool:
        if not isinstance(ref, str | int):
            return False
        try:
            self.entry(ref)
        except StoreError:
            return False
        return True

    def __bool__(self) -> bool:
        return True  # an empty library is still a library (``store or default`` must not skip it)

    def __len__(self) -> int:
        with self._connect() as con:
            return int(con.execute("SELECT count(*) FROM sessions").fetchone()[0])

    def _find(self, con: sqlite3.Connection, ref: str | int, columns: str) -> tuple[Any, ...]:
        if isinstance(ref, str):
            row = con.execute(f"SELECT {columns} FROM sessions WHERE name = ?", (ref.strip(),))
            found = row.fetchone()
            if found is not None:
                return tuple(found)
            text = ref.strip().removeprefix("#")
            if not (text.isascii() and text.isdigit()):
                raise StoreError(f"no saved session named {echo(ref)} in {self.path}")
            if len(text) > len(str(MAX_ID)):
                raise StoreError(
                    f"id {echo(text)} is out of range; allowed: ids 1 to {MAX_ID} (or a name)"
                )
            ref = int(text)
        if not 0 <= ref <= MAX_ID:
            raise StoreError(f"id {echo(ref)} is out of range; allowed: ids 1 to {MAX_ID}")
        found = con.execute(f"SELECT {columns} FROM sessions WHERE id = ?", (ref,)).fetchone()
        if found is None:
            raise StoreError(f"no saved session with id {ref} in {self.path}")
        return tuple(found)

    # -- writing -----------------------------------------------------------------------------------
    def save(self, session: SavedSession, *, on_conflict: str = "error") -> StoredSession:
        """Store ``session`` under its name, in one transaction.

        ``on_conflict`` when the name is taken: ``error`` refuses, ``replace`` overwrites that
        session (keeping its id), ``rename`` stores it as ``name (2)``, ``name (3)``, ...
        """
        if on_conflict not in CONFLICTS:
            raise ValueError(f"on_conflict: {on_conflict!r}; allowed: {', '.join(CONFLICTS)}")
        saved_at = now_iso()
        name = check_store_name(session.name)
        with self._write() as con:
            taken = con.execute("SELECT id FROM sessions WHERE name = ?", (name,)).fetchone()
            if taken is not None and on_conflict == "error":
                raise StoreError(
                    f"a session named {name!r} is already saved (id {taken[0]}); "
                    "choose another name or replace it"
                )
            if taken is not None and on_conflict == "rename":
                name = _free_name(con, name)
                taken = None
            _check_note(session.note)
            doc, sha = _pack(replace(session, name=name))
            values = {
                "name": name,
                "note": session.note,
                "created": session.created,
                "saved": saved_at,
                "scenario": session.config.scenario,
                "kind": session.kind,
                "iterations": session.config.session.iterations,
                "schema_version": session.schema_version,
                "software_version": session.software_version,
                "summary": json.dumps(dict(session.summary), allow_nan=False),
                "document": doc,
                "sha256": sha,
            }
            if taken is not None:
                sets = ", ".join(f"{k} = :{k}" for k in values)
                con.execute(f"UPDATE sessions SET {sets} WHERE id = :id", values | {"id": taken[0]})
                sid = int(taken[0])
            else:
                keys = ", ".join(values)
                marks = ", ".join(f":{k}" for k in values)
                cur = con.execute(f"INSERT INTO sessions ({keys}) VALUES ({marks})", values)
                sid = int(cur.lastrowid or 0)
            return _get(con, sid)

    def rename(self, ref: str | int, new_name: str) -> StoredSession:
        """Give the saved session ``ref`` (a name or an id) the name ``new_name`` (the session
        file inside is updated too)."""
        new = check_store_name(new_name)
        with self._write() as con:
            row = self._find(con, ref, "id, name, note, document, sha256")
            sid = row[0]
            other = con.execute(
                "SELECT id FROM sessions WHERE name = ? AND id != ?", (new, sid)
            ).fetchone()
            if other is not None:
                raise StoreError(f"a session named {new!r} is already saved (id {other[0]})")
            doc, sha = _pack(replace(self._unpack(*row), name=new))
            con.execute(
                "UPDATE sessions SET name = ?, document = ?, sha256 = ? WHERE id = ?",
                (new, doc, sha, sid),
            )
            return _get(con, sid)

    def set_note(self, ref: str | int, note: str) -> StoredSession:
        """Replace the note of the saved session ``ref`` (a name or an id) by ``note``."""
        _check_note(note)
        with self._write() as con:
            row = self._find(con, ref, "id, name, note, document, sha256")
            sid = row[0]
            if isinstance(row[3], bytes):  # the note is kept in its column only
                con.execute("UPDATE sessions SET note = ? WHERE id = ?", (note, sid))
            else:  # a row of library version 1: rewritten in the new form
                doc, sha = _pack(self._unpack(*row))
                con.execute(
                    "UPDATE sessions SET note = ?, document = ?, sha256 = ? WHERE id = ?",
                    (note, doc, sha, sid),
                )
            return _get(con, sid)

    def delete(self, ref: str | int) -> StoredSession:
        """Remove the saved session ``ref`` (a name or an id); returns the row removed."""
        with self._write() as con:
            row = row_entry(self._find(con, ref, COLUMNS))
            con.execute("DELETE FROM sessions WHERE id = ?", (row.id,))
            return row

    def integrity_check(self) -> str:
        """SQLite's ``PRAGMA integrity_check`` (``ok`` when the file is sound)."""
        with self._connect() as con:
            return "; ".join(str(r[0]) for r in con.execute("PRAGMA integrity_check"))


def _pack(session: SavedSession) -> tuple[bytes, str]:
    """The stored form of a session: its file without the note, compressed; and its hash."""
    data = replace(session, note="").to_json().encode("utf-8")
    if len(data) > MAX_FILE_BYTES:
        raise StoreError(
            f"session {session.name!r}: {len(data) / 2**20:.0f} MB; allowed: at most "
            f"{MAX_FILE_BYTES // 2**20} MB"
        )
    return zlib.compress(data, 1), hashlib.sha256(data).hexdigest()  # level 1: 3.7x, 30 MB/s


def _check_note(note: str) -> None:
    if len(note) > MAX_NOTE:
        raise StoreError(f"note: {len(note)} characters; allowed: at most {MAX_NOTE} characters")


def _get(con: sqlite3.Connection, sid: int) -> StoredSession:
    return row_entry(con.execute(f"SELECT {COLUMNS} FROM sessions WHERE id = ?", (sid,)).fetchone())


def _free_name(con: sqlite3.Connection, name: str) -> str:
    n = 2
    while True:
        candidate = f"{name} ({n})"
        if con.execute("SELECT 1 FROM sessions WHERE name = ?", (candidate,)).fetchone() is None:
            return candidate
        n += 1
