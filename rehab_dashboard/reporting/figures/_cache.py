"""Chart data built once per result: every tab that shows the same result gets the same arrays.

A :class:`~rehab_dashboard.core.results.SessionResult` does not change once it is made, so what a
chart draws from it (given the same iteration, controllers, joint and cursor) is the same for every
tab that shows it: a classroom's thirty followers show the teacher's result, and before this each
of them built its traces and convergence data again. :func:`per_result` keeps what a builder
returned for a result object for as long as that object lives (it goes with the result, never
outlives it), with at most :data:`MAX_PER_RESULT` entries per result (a playing cursor makes new
arguments at every frame). The arrays it hands out are read-only, so no caller can change what
another tab is shown.
"""

from __future__ import annotations

import functools
import threading
import weakref
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

__all__ = ["MAX_PER_RESULT", "per_result"]

MAX_PER_RESULT = 256
"""The most argument sets kept per result (the rest are built each time)."""

F = TypeVar("F", bound=Callable[..., Any])
_MISSING = object()


def _frozen(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        value.setflags(write=False)
    elif isinstance(value, tuple):
        for item in value:
            _frozen(item)
    return value


def per_result(builder: F) -> F:
    """``builder(result, *args, **kwargs)`` memoised per result object (see the module
    docstring); a call with ``result`` None, with unhashable arguments, or with a result that
    takes no weak reference is not kept."""
    lock = threading.RLock()  # a result freed while the lock is held calls forget() at once
    kept: dict[int, tuple[weakref.ref[Any], dict[Any, Any]]] = {}

    def _forget(rid: int, ref: weakref.ref[Any]) -> None:
        with lock:
            entry = kept.get(rid)
            if entry is not None and entry[0] is ref:
                del kept[rid]

    @functools.wraps(builder)
    def cached(result: Any, *args: Any, **kwargs: Any) -> Any:
        if result is None:
            return builder(result, *args, **kwargs)
        key = (args, tuple(sorted(kwargs.items())))
        try:
            hash(key)
        except TypeError:
            return builder(result, *args, **kwargs)
        rid = id(result)
        with lock:
            entry = kept.get(rid)
            if entry is not None and entry[0]() is result:
                hit = entry[1].get(key, _MISSING)
                if hit is not _MISSING:
                    return hit
        value = _frozen(builder(result, *args, **kwargs))
        with lock:
            entry = kept.get(rid)
            if entry is None or entry[0]() is not result:
                try:
                    ref = weakref.ref(result, functools.partial(_forget, rid))
                except TypeError:  # an object that cannot say when it goes is not kept for
                    return value
                entry = kept[rid] = (ref, {})
            if len(entry[1]) < MAX_PER_RESULT:
                entry[1][key] = value
        return value

    cached.kept = kept  # type: ignore[attr-defined]  # tests: what is kept now
    return cached  # type: ignore[return-value]
