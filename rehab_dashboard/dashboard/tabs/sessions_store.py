"""The session library of the *Sessions* tab: how the server sets it, and what one tab may do.

:class:`LibrarySettings` is what ``serve --store PATH --library MODE --library-warn-mb MB``
chose, passed from :func:`~rehab_dashboard.dashboard.app.serve.serve` through
:class:`~rehab_dashboard.dashboard.app.dashboard.Dashboard` to every tab it builds.
:class:`TabLibrary` is one tab's library: its file (opened, and created, when first needed; a
``per-tab`` library a file of its own), the mode's rules (nothing written in a ``read-only``
library; in a shared one a student changes only what their tab saved), and the name a person
reads in place of the server's paths. A per-tab library lives in a RAM-backed folder when the
system has one (``/dev/shm``), else in the temporary folder.
"""

from __future__ import annotations

import atexit
import os
import shutil
import sqlite3
import tempfile
import threading
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.library.store import SessionStore, StoreError, default_store_path

if TYPE_CHECKING:
    from rehab_dashboard.dashboard.session import SessionState
    from rehab_dashboard.library.io import SavedSession
    from rehab_dashboard.library.store import StoredSession

__all__ = [
    "LIBRARY_MODES",
    "LibrarySettings",
    "TabLibrary",
    "memory_dir",
    "snapshot",
    "tab_library",
    "writable_dir",
]

LIBRARY_MODES = ("shared", "per-tab", "read-only")
"""How tabs share the session library (``serve --library``)."""

_WHERE = {
    "shared": "the shared library",
    "per-tab": "this tab's library",
    "read-only": "the library (read-only)",
}


def writable_dir(path: Path) -> bool:
    """Whether files can be made in the folder ``path``."""
    return os.access(path, os.W_OK | os.X_OK)


def memory_dir() -> str | None:
    """A RAM-backed folder for per-tab libraries when the system has one."""
    shm = Path("/dev/shm")
    return str(shm) if shm.is_dir() and writable_dir(shm) else None


_TAB_LIBRARIES: dict[tuple[str, str], Path] = {}
"""The per-tab libraries of tabs with a key, by (role, key): kept while the server runs, so that
a reload of the tab finds its library again (removed when the process ends)."""
_TAB_LIBRARIES_LOCK = threading.Lock()


def _remove_tab_libraries() -> None:
    for path in _TAB_LIBRARIES.values():
        shutil.rmtree(path.parent, ignore_errors=True)


atexit.register(_remove_tab_libraries)


def tab_library(tab: object, state: SessionState) -> Path:
    """The file of a per-tab library: the tab key's own (found again on a reload), or one that
    goes with ``tab`` when it has no key."""
    if state.tab is None:
        private = Path(tempfile.mkdtemp(prefix="rehab-tab-", dir=memory_dir()))
        weakref.finalize(tab, shutil.rmtree, private, True)
        return private / "library.sqlite"
    with _TAB_LIBRARIES_LOCK:
        key = (state.role, state.tab)
        if key not in _TAB_LIBRARIES:
            private = Path(tempfile.mkdtemp(prefix="rehab-tab-", dir=memory_dir()))
            _TAB_LIBRARIES[key] = private / "library.sqlite"
        return _TAB_LIBRARIES[key]


def snapshot(path: Path) -> bytes:
    """A consistent copy of a SQLite library file (its backup API), as bytes."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "library.sqlite"
        src = sqlite3.connect(path)
        dst = sqlite3.connect(copy)
        try:
            src.backup(dst)
        finally:
            dst.close()
            src.close()
        return copy.read_bytes()


@dataclass(frozen=True)
class LibrarySettings:
    """How the *Sessions* tab of every browser tab uses the session library."""

    store_path: Path | None = None
    """The library's SQLite file (``serve --store``); None: the default one
    (:func:`~rehab_dashboard.library.store.default_store_path`), looked up when first needed."""
    mode: str = "shared"
    """``shared`` (every tab the same library), ``per-tab`` (each tab one of its own) or
    ``read-only`` (``serve --library``)."""
    warn_bytes: int | None = 500 * 2**20
    """Above this size [bytes] the tab warns that the library is large (None: never;
    ``serve --library-warn-mb``)."""

    def __post_init__(self) -> None:
        if self.mode not in LIBRARY_MODES:
            raise ConfigError(
                f"--library: {self.mode!r} is not a mode; allowed: {' | '.join(LIBRARY_MODES)}"
            )
        if self.warn_bytes is not None and self.warn_bytes <= 0:
            raise ConfigError(
                f"--library-warn-mb: {self.warn_bytes} bytes is out of range; allowed: more than 0"
            )
        if self.store_path is not None:
            object.__setattr__(self, "store_path", Path(self.store_path))

    @classmethod
    def from_options(
        cls,
        *,
        store: str | Path | None = None,
        library: str = "shared",
        warn_mb: float | None = 500.0,
    ) -> LibrarySettings:
        """The settings of ``serve --store STORE --library LIBRARY --library-warn-mb WARN_MB``.

        Args:
            store: The library's file (None or empty: the default one).
            library: The mode (:data:`LIBRARY_MODES`).
            warn_mb: The size above which the tab warns [MB] (None: never).
        """
        warn = int(warn_mb * 2**20) if warn_mb is not None else None
        return cls(Path(store) if store else None, library, warn)

    def path(self) -> Path:
        """The library file every tab that shares it uses."""
        return self.store_path if self.store_path is not None else default_store_path()


class TabLibrary:
    """One tab's session library (see the module docstring).

    Args:
        settings: The server's library settings.
        state: The tab's session (its role, the sessions it saved, its key for a per-tab one).
        owner: What the tab's own library goes with (a ``per-tab`` library of a tab without a
            key is removed with it).
        store: A library to use in place of the settings' file.
    """

    def __init__(
        self,
        settings: LibrarySettings,
        state: SessionState,
        *,
        owner: object,
        store: SessionStore | None = None,
    ) -> None:
        self.settings = settings
        self.mode = settings.mode
        self._state = state
        if self.mode == "per-tab" and store is None:
            store = SessionStore(tab_library(owner, state))
        self.store: SessionStore | None = store
        """The library, opened (and created) when first needed."""
        self.path = store.path if store is not None else settings.path()
        """The library's file."""

    @property
    def where(self) -> str:
        """The library as a person reads its name (never a server path)."""
        return _WHERE[self.mode]

    @property
    def exists(self) -> bool:
        """Whether the library is open or its file is there (nothing is made before a save)."""
        return self.store is not None or self.path.exists()

    def need(self) -> SessionStore:
        """The library, opened now if it was not."""
        if self.store is None:
            self.store = SessionStore(self.path)
        return self.store

    def entries(self, search: str = "") -> list[StoredSession]:
        """The saved sessions matching ``search`` (none while there is no library file)."""
        return self.need().list(search) if self.exists else []

    @property
    def skipped(self) -> list[str]:
        """The damaged rows the last listing skipped."""
        return self.store.skipped if self.store is not None else []

    def writable(self, what: str) -> SessionStore:
        """The library, for an action that writes (``what`` names it in a refusal)."""
        if self.mode == "read-only":
            raise StoreError(f"{what}: the library is read-only here (serve --library read-only)")
        return self.need()

    def may_change(self, what: str, sid: int) -> SessionStore:
        """The library, when this tab may rename or delete session ``sid``: a student's tab only
        what it saved (in a shared library), the teacher's everything."""
        store = self.writable(what)
        state = self._state
        if state.role == "student" and self.mode == "shared" and sid not in state.owned:
            raise StoreError(
                f"{what}: #{sid} was not saved from this tab; a student may rename or delete "
                "only the sessions their own tab saved"
            )
        return store

    def load(self, sid: int | None) -> SavedSession:
        """Saved session ``sid``."""
        if sid is None:
            raise StoreError("pick a saved session first")
        try:
            return self.need().load(sid)
        except StoreError:
            raise StoreError(f"session #{sid} is no longer in the library") from None

    def scrub(self, text: str) -> str:
        """``text`` with the server's paths replaced by the library's name."""
        for path in (self.path, self.path.parent, Path.home()):
            text = text.replace(str(path), self.where if path == self.path else "…")
        return text
