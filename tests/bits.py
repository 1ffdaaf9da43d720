"""The tests' comparison to the bit: equal values of the same type, NaN equal to NaN."""

from __future__ import annotations

import math
from typing import Any


def same(a: Any, b: Any) -> bool:
    """``a`` and ``b`` are equal and of the same type, NaN equal to NaN, dicts, lists and tuples
    element by element."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return (
            type(a) is type(b)
            and len(a) == len(b)
            and all(same(x, y) for x, y in zip(a, b, strict=True))
        )
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    return type(a) is type(b) and bool(a == b)
