"""The one setting of the compiler for every compiled function of the core.

``@njit(...)`` here is numba's ``njit`` with two options fixed for all of them:

- ``cache=True``: the machine code is kept beside the module, so a fresh process loads it;
- ``error_model="numpy"``: a division by zero gives ±inf or NaN, as IEEE 754 and numpy do,
  where numba's default ``"python"`` model tests every divisor and raises ``ZeroDivisionError``.
  The results are the same to the bit wherever no divisor is zero (the config's ranges keep
  every divisor of the model away from zero, ``tests/test_hardening.py``), and a non-finite
  value ends an iteration as diverged (:mod:`.kernel`). The tests on every division cost about
  7 % of the kernel's time (``benchmarks/bench_core.py``).

Other options (``nogil``, ``inline``) are passed through.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from numba import njit as _njit

__all__ = ["compiled_here", "njit"]

_F = TypeVar("_F", bound=Callable[..., Any])
_DISPATCHERS: list[Any] = []
"""Every function compiled through :func:`njit`, for :func:`compiled_here`."""


def njit(**options: Any) -> Callable[[_F], _F]:
    """numba's ``njit`` decorator with ``cache=True`` and ``error_model="numpy"`` and the other
    ``options`` given; the compiled function keeps the signature of its Python definition.

    The compiled code of design section 8 (the kernel) and of every other compiled function.
    """
    base = _njit(cache=True, error_model="numpy", **options)

    def decorate(fn: _F) -> _F:
        dispatcher: _F = base(fn)
        _DISPATCHERS.append(dispatcher)
        return dispatcher

    return decorate


def compiled_here() -> int:
    """How many machine codes of the core's compiled functions this process has compiled, not
    found in numba's cache (one per function and argument types): 0 once the cache is warm.

    Design section 8 (the kernel's compiled code).
    """
    return sum(sum(d.stats.cache_misses.values()) for d in _DISPATCHERS)
