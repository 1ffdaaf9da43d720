"""The process's C library (:func:`c_library`), and how much of what the process frees its heap
keeps for the next session.

A session's arrays (the samples of every iteration, 16 kB an iteration for each of nine
signals and each controller, and the measures' working arrays) are blocks of 128 kB to 1 MB for
sessions of 8 to 62 iterations. Left alone, glibc gives the top of its heap back to the system as
soon as twice its mmap threshold is free there, and that threshold only rises when a block with
pages of its own is freed: in most processes the next session's arrays came on fresh pages again,
each one a page fault, costly in a virtual machine (ten sessions after three, 8 iterations: 2
faults a session in 2 processes of 6, 400–690 in the others; 20 iterations: 970–1 680 in all).

:func:`keep_freed_memory` (done when :mod:`.simulation` is imported) fixes glibc's thresholds:
blocks from :data:`MMAP_THRESHOLD` on get pages of their own, given back when freed, and each
heap arena keeps up to :data:`TRIM_THRESHOLD` free at its top. A later session then faults in a
few pages (2–48), and a process that runs sessions keeps up to that much freed memory at the top
of each arena (its blocks below 1 MiB may leave holes lower down, as glibc's heap always may). A
process whose environment sets glibc's thresholds (``MALLOC_TRIM_THRESHOLD_``,
``MALLOC_MMAP_THRESHOLD_``, ``MALLOC_TOP_PAD_``, ``MALLOC_MMAP_MAX_``, or those tunables in
``GLIBC_TUNABLES``) keeps its own, as does one that set them before; whoever sets them last
wins: the dashboard's server sets its own after its import (``dashboard/server/guards``).

Not glibc (macOS, musl): nothing is set.
"""

from __future__ import annotations

import ctypes
import os
from typing import Any

__all__ = [
    "MMAP_THRESHOLD",
    "TRIM_THRESHOLD",
    "c_library",
    "heap_options_from_environment",
    "heap_thresholds",
    "keep_freed_memory",
    "set_heap_thresholds",
]

MMAP_THRESHOLD = 1024 * 1024
"""Allocations from this size on get pages of their own, given back when freed [bytes]: above a
session's blocks up to 62 one-second iterations at 1 kHz, below a large figure's (plotly's
script, 4.8 MB), which would otherwise stay on the heap."""
TRIM_THRESHOLD = 16 * 1024 * 1024
"""The free memory each heap arena keeps at its top [bytes]: what a session of up to 62
iterations frees, both controllers' samples and measures (2–5 page faults a later session)."""

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameter numbers (malloc.h)
_OPTIONS = (
    "MALLOC_TRIM_THRESHOLD_",
    "MALLOC_MMAP_THRESHOLD_",
    "MALLOC_TOP_PAD_",
    "MALLOC_MMAP_MAX_",
)
_TUNABLES = ("glibc.malloc.trim_threshold", "glibc.malloc.mmap_threshold", "glibc.malloc.top_pad",
             "glibc.malloc.mmap_max")  # fmt: skip


def c_library() -> Any:
    """The process's C library (``ctypes.CDLL(None)``, errno kept for each call), or None where
    there is none to load (not a POSIX system); a caller checks for the function it needs.

    The process that runs the sessions of design section 8.
    """
    if os.name != "posix":
        return None
    try:
        return ctypes.CDLL(None, use_errno=True)
    except (OSError, TypeError):
        return None


_LIBC = c_library()


def heap_options_from_environment(environ: Any = None) -> bool:
    """Whether the environment ``environ`` (``os.environ`` by default) sets glibc's heap
    thresholds (:data:`_OPTIONS`, or those tunables in ``GLIBC_TUNABLES``): then a process keeps
    those.

    The heap of the sessions of design section 8.
    """
    env = os.environ if environ is None else environ
    tunables = env.get("GLIBC_TUNABLES", "")
    return any(name in env for name in _OPTIONS) or any(t in tunables for t in _TUNABLES)


_SET: list[tuple[int, int]] = []
"""The thresholds :func:`set_heap_thresholds` set in this process, in order."""


def set_heap_thresholds(mmap_threshold: int, trim_threshold: int) -> bool:
    """Fix glibc's mmap threshold at ``mmap_threshold`` and its trim threshold at
    ``trim_threshold`` [bytes] (which also stops glibc moving them); whether it could (False
    where malloc is not glibc's).

    The heap of the sessions of design section 8.
    """
    if _LIBC is None or not hasattr(_LIBC, "mallopt"):
        return False
    mmap = _LIBC.mallopt(_M_MMAP_THRESHOLD, int(mmap_threshold))
    done = bool(mmap and _LIBC.mallopt(_M_TRIM_THRESHOLD, int(trim_threshold)))
    if done:
        _SET.append((int(mmap_threshold), int(trim_threshold)))
    return done


def heap_thresholds() -> tuple[int, int] | None:
    """The (mmap, trim) thresholds [bytes] that :func:`set_heap_thresholds` set last in this
    process, or None (none was set: glibc's, or the environment's).

    The heap of the sessions of design section 8.
    """
    return _SET[-1] if _SET else None


def keep_freed_memory() -> bool:
    """:func:`set_heap_thresholds` at :data:`MMAP_THRESHOLD` and :data:`TRIM_THRESHOLD`, unless
    the environment sets glibc's thresholds (:func:`heap_options_from_environment`) or this
    process has set them already; whether they were set.

    The heap of the sessions of design section 8.
    """
    if heap_options_from_environment() or _SET:
        return False
    return set_heap_thresholds(MMAP_THRESHOLD, TRIM_THRESHOLD)
