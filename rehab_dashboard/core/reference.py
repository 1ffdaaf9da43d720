"""The exercise: desired joint trajectory and target interaction torque (paper section 3).

    q_d(t) = [sin 2πt, cos 2πt],  q̇_d = 2π [cos 2πt, −sin 2πt],  q̈_d = −4π² q_d
    F_kd(t) = A_k · p(t) on both joints, p(t) = 1 (constant) or sin 2πt (sinusoidal)

A_k is the target amplitude of iteration k (the nominal A_0 rescaled by the fuzzy adapter).
The kernel reads both from its time table (:func:`~rehab_dashboard.core.kernel.time_table`),
built from these functions, as are the plots, the metrics and the 3D view.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "CONSTANT",
    "PERIOD",
    "SINUSOIDAL",
    "desired_trajectory",
    "target_code",
    "target_profile",
    "target_trajectory",
]

PERIOD = 1.0
"""One repetition of the exercise [s]."""

CONSTANT, SINUSOIDAL = 0, 1
_TWO_PI = 2.0 * math.pi


def target_code(kind: str) -> int:
    """The kernel's code of the target profile ``kind`` (``constant`` or ``sinusoidal``).

    Design section 3.
    """
    return {"constant": CONSTANT, "sinusoidal": SINUSOIDAL}[kind]


def desired_trajectory(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q_d, q̇_d, q̈_d as ``(n, 2)`` arrays.

    Design section 3; ``t`` [s]; in rad, rad/s, rad/s².
    """
    s, c = np.sin(_TWO_PI * t), np.cos(_TWO_PI * t)
    qd = np.stack([s, c], axis=-1)
    qd_dot = _TWO_PI * np.stack([c, -s], axis=-1)
    return qd, qd_dot, -(_TWO_PI**2) * qd


def target_profile(t: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """The profile p(t) of F_kd = A_k p and its rate ṗ(t), ``(n,)`` each.

    1 and 0 for the ``kind`` ``constant``; sin 2πt and 2π cos 2πt for ``sinusoidal``.

    Design section 3; ``t`` [s].
    """
    if kind == "constant":
        return np.ones_like(t), np.zeros_like(t)
    return np.sin(_TWO_PI * t), _TWO_PI * np.cos(_TWO_PI * t)


def target_trajectory(t: np.ndarray, kind: str, amplitude: float) -> np.ndarray:
    """F_kd = A_k p(t) as an ``(n, 2)`` array, for the target ``kind`` (:func:`target_profile`).

    Design section 3; ``t`` [s], ``amplitude`` [N·m].
    """
    profile, _ = target_profile(t, kind)
    return np.repeat((amplitude * profile)[:, None], 2, axis=1)
