"""What a browser tab had when it went, found again when it comes back.

A reload, or a connection that drops and comes back, makes viser see a new client. Each tab's
page is served at its own address (``/TOKEN/t/KEY/``, see
:mod:`~rehab_dashboard.dashboard.server.access`), and a reload asks for the same address, so the
tab's key names its work: :class:`Recall` keeps, by role and key, the config (with its unsaved
edits), the iteration and time on screen and the camera, for the newest :data:`CAPACITY` tabs
for :data:`KEEP_S` seconds. Nothing is written to disk; a server restart forgets it.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

from rehab_dashboard.core.config import Config

__all__ = ["CAPACITY", "KEEP_S", "Recall", "TabMemory"]

CAPACITY = 256
"""How many tabs' work is kept (the oldest goes first)."""
KEEP_S = 12 * 3600.0
"""How long a tab's work is kept after it went [s]."""


@dataclass(frozen=True)
class TabMemory:
    """One tab's work as it went."""

    config: Config
    iteration: int = 1
    time: float = 0.0
    camera: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    """``(position, look_at)`` of the 3D view [m], None when the tab never reported one."""
    extra: dict[str, Any] = field(default_factory=dict)
    """What other parts of the tab keep (the classroom's name and following, ...)."""


class Recall:
    """Tabs' work by ``(role, key)``, thread-safe (see the module docstring)."""

    def __init__(self, capacity: int = CAPACITY, keep_s: float = KEEP_S) -> None:
        self._capacity = capacity
        self._keep_s = keep_s
        self._lock = threading.Lock()
        self._kept: OrderedDict[tuple[str, str], tuple[float, TabMemory]] = OrderedDict()

    def __len__(self) -> int:
        with self._lock:
            return len(self._kept)

    def put(self, role: str, key: str, memory: TabMemory) -> None:
        """Keep a tab's work (replacing what that tab had before)."""
        with self._lock:
            self._kept.pop((role, key), None)
            self._kept[(role, key)] = (time.monotonic(), memory)
            while len(self._kept) > self._capacity:
                self._kept.popitem(last=False)

    def get(self, role: str, key: str) -> TabMemory | None:
        """A tab's work, or None when it was never kept, is too old or was pushed out."""
        with self._lock:
            entry = self._kept.get((role, key))
            if entry is None:
                return None
            if time.monotonic() - entry[0] > self._keep_s:
                del self._kept[(role, key)]
                return None
            return entry[1]
