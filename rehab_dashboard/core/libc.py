"""The process's C library (:func:`c_library`), and how much of what the process frees its heap
keeps for the next session.

A session's arrays (the samples of every iteration, some 1.1 MB per controller, and the
measures' working arrays) are just below glibc's first mmap threshold of 128 KiB, so they come
from the heap; when they are freed, glibc gives the top of the heap back to the system as soon as
more than 128 KiB of it is free (its trim threshold), and the next session's arrays start on
fresh pages again, each one a page fault (costly in a virtual machine). glibc raises both
thresholds by itself only when it frees a block that had pages of its own, which a session's
blocks never have; left alone, every session pays for the faults.

:func:`keep_freed_memory` (done when :mod:`.simulation` is imported) sets them where glibc's own
rule would take them at most: large blocks from :data:`MMAP_THRESHOLD` on get pages of their own,
and the heap keeps up to :data:`TRIM_THRESHOLD` free at its top. A process that runs sessions
then holds up to that much freed memory, and a session costs about half as much
(``benchmarks/bench_core.py``). A process whose environment sets glibc's malloc options
(``MALLOC_TRIM_THRESHOLD_``, ``MALLOC_MMAP_THRESHOLD_``, ``MALLOC_TOP_PAD_`` or a ``glibc.malloc``
tunable in ``GLIBC_TUNABLES``) keeps its own; the dashboard's server sets smaller ones, so that
what closed tabs free goes back to the system.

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

MMAP_THRESHOLD = 32 * 1024 * 1024
"""Allocations from this size on get pages of their own [bytes]: the largest mmap threshold
glibc's dynamic rule reaches on a 64-bit machine."""
TRIM_THRESHOLD = 2 * MMAP_THRESHOLD
"""The free memory the heap keeps at its top [bytes]: twice the mmap threshold, as glibc's rule
sets it."""

_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameter numbers (malloc.h)
_OPTIONS = ("MALLOC_TRIM_THRESHOLD_", "MALLOC_MMAP_THRESHOLD_", "MALLOC_TOP_PAD_")


def c_library() -> Any:
    """The process's C library (``ctypes.CDLL(None)``, errno kept for each call), or None where
    there is none to load; a caller checks for the function it needs.

    The process that runs the sessions of design section 8.
    """
    try:
        return ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None


_LIBC = c_library()


def heap_options_from_environment(environ: Any = None) -> bool:
    """Whether the environment ``environ`` (``os.environ`` by default) sets glibc's heap
    options: then a process keeps those.

    The heap of the sessions of design section 8.
    """
    env = os.environ if environ is None else environ
    return any(name in env for name in _OPTIONS) or "glibc.malloc." in env.get("GLIBC_TUNABLES", "")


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
    process, or None (glibc's own rule then moves them).

    The heap of the sessions of design section 8.
    """
    return _SET[-1] if _SET else None


def keep_freed_memory() -> bool:
    """:func:`set_heap_thresholds` at :data:`MMAP_THRESHOLD` and :data:`TRIM_THRESHOLD`, unless
    the environment sets glibc's heap options (:func:`heap_options_from_environment`) or this
    process has set thresholds already (the dashboard's server sets its own before it may first
    import the simulation); whether they were set.

    The heap of the sessions of design section 8.
    """
    if heap_options_from_environment() or _SET:
        return False
    return set_heap_thresholds(MMAP_THRESHOLD, TRIM_THRESHOLD)
