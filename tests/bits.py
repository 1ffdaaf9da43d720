"""The tests' comparison to the bit (equal values of the same type, NaN equal to NaN), and the
sessions they compare: one of each path a session's iterations take."""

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


CASES = [
    ("paper-constant-force", {}),  # a constant target: settling time and overshoot
    ("paper-variable-force", {"sensing.encoder_noise": 1e-4, "controller.stop_tol": 0.05}),
    ("recovering-patient", {}),  # the fuzzy adapter: the interpreter's loop
    ("recovering-patient", {"fuzzy.enabled": False, "robot.torque_max": 40.0}),
    ("paper-variable-force", {"session.integrator": "semi-implicit-euler",
                              "session.substeps": 3, "controller.law": "sliding"}),
]  # fmt: skip
"""``(scenario, overrides)`` of the sessions compared to the bit: a constant target, noise with a
learning stop, the adapter, a torque limit, semi-implicit Euler with substeps and the sliding law.
"""
