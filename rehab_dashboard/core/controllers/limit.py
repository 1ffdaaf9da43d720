"""The actuator limit on the torques (design section 7; not in the paper), shared by every
controller."""

from __future__ import annotations

from rehab_dashboard.core.jit import njit

__all__ = ["saturate"]


@njit()
def saturate(tau: float, limit: float) -> tuple[float, bool]:
    """(τ clipped to ±limit, whether it was beyond); ``limit = inf`` is no limit.

    A non-finite τ passes through unchanged (the kernel then stops the iteration as diverged).

    The actuator limit on the torques of design section 7 (not in the paper); ``tau``, ``limit``
    [N·m].
    """
    if tau > limit:
        return limit, True
    if tau < -limit:
        return -limit, True
    return tau, False
