"""Work of a session on the machine's two cores (design section 8).

The controllers of a session are independent, and the compiled kernel and measures release the
GIL, so a session may run its second controller on a helper thread while the first runs on the
caller's (:func:`each`). :data:`CORES` is the cores this process may run on, which the
fuzzy surface's parallel loop reads too.

Only the standard library.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence
from typing import TypeVar

__all__ = ["CORES", "each"]

CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
"""The cores this process may run on."""

_T = TypeVar("_T")
_R = TypeVar("_R")


def each(run: Callable[[_T], _R], items: Sequence[_T], parallel: bool) -> list[_R]:
    """``run`` of each of ``items``, in order. With ``parallel`` (and more than one item and one
    core) the first runs on this thread and the others on a helper thread started for them and
    joined before returning, so the process keeps no thread of its own (a cohort's pool may
    still fork); an exception on the helper is raised here.

    Design section 8.
    """
    if not (parallel and len(items) > 1 and CORES > 1):
        return [run(item) for item in items]
    later: list[_R] = []
    failed: list[BaseException] = []

    def helper() -> None:
        try:
            later.extend(run(item) for item in items[1:])
        except BaseException as exc:  # raised again on the caller's thread
            failed.append(exc)

    thread = threading.Thread(target=helper, name="rehab-session", daemon=True)
    thread.start()
    try:
        first = run(items[0])
    finally:
        thread.join()
    if failed:
        raise failed[0]
    return [first, *later]
