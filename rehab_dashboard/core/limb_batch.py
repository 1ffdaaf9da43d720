"""The limb's interaction torque over many samples at once, for fitting a limb to a recording.

The torque of every sample comes from :func:`~rehab_dashboard.core.limb.interaction_torque`, the
one implementation of design section 4, called in a compiled loop: a fit evaluates the model tens
of thousands of times per repetition, too many for a call from Python per sample.
"""

from __future__ import annotations

import numpy as np

from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.limb import Limb, interaction_torque

__all__ = ["limb_torques"]


@njit()
def limb_torques(
    q: np.ndarray,
    qdot: np.ndarray,
    qd: np.ndarray,
    qd_dot: np.ndarray,
    f0: np.ndarray,
    spasm: np.ndarray,
    limb: Limb,
) -> np.ndarray:
    """F ``(n, 2)`` [N·m] of ``limb`` at every sample (design section 4).

    ``q``, ``qd`` ``(n, 2)`` [rad] (measured and desired), ``qdot``, ``qd_dot`` ``(n, 2)``
    [rad/s], ``f0`` ``(n,)`` the nominal target F_0d [N·m] and ``spasm`` ``(n,)`` the spasm's
    raised-cosine weight w(t) (used only when ``limb.spasm`` is set).
    """
    n = q.shape[0]
    out = np.empty((n, 2))
    for i in range(n):
        f1, f2 = interaction_torque(
            q[i, 0], qdot[i, 0], q[i, 1], qdot[i, 1], qd[i, 0], qd[i, 1], qd_dot[i, 0],
            qd_dot[i, 1], f0[i], spasm[i], limb,
        )  # fmt: skip
        out[i, 0] = f1
        out[i, 1] = f2
    return out
