"""The impaired limb strapped to the robot, and the interaction torque it produces.

Not in the paper, which needs F to exist but leaves its origin open (design section 4):

    F(t) = K_eff(t) (q_h − q) + B (q̇_h − q̇) + e F_0d(t),   q_h = q_c + rom (q_d − q_c)

q_h is the path the patient can make, ``rom`` the fraction of the range of motion they reach, e
their voluntary effort relative to the nominal target F_0d. A recovery level r ∈ [0, 1] sets
rom = 0.4 + 0.6 r and e = r, and may run linearly over the iterations. During a spasm window
[t_s, t_s + d] of one iteration the stiffness is K (1 + (gain − 1) w(t)) with w a raised cosine.
F is the torque the limb applies to the robot (the sensor's sign), per joint, in N·m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rehab_dashboard.core.config import LimbParams
from rehab_dashboard.core.jit import njit

__all__ = [
    "Limb",
    "LimbState",
    "interaction_torque",
    "limb_model",
    "limb_state",
    "recovery_level",
    "spasm_active",
    "spasm_weight",
    "spasm_weights",
]


class Limb(NamedTuple):
    """The limb of one iteration as the compiled code reads it (:func:`limb_model`)."""

    stiffness: float
    """K per joint [N·m/rad]."""
    damping: float
    """B per joint [N·m·s/rad]."""
    rom: float
    """Fraction of the range of motion reached [1]."""
    effort: float
    """Voluntary effort relative to the nominal target [1]."""
    spasm: bool
    """Whether this iteration has a spasm (:func:`spasm_active`)."""
    spasm_start: float
    """Start t_s of the spasm window [s]."""
    spasm_duration: float
    """Length d of the spasm window [s]."""
    spasm_gain: float
    """Stiffness multiplier at the height of the spasm [1]."""
    qc1: float
    """Rest posture q_c of joint 1 [rad] (``limb.rest1``, 0 by default)."""
    qc2: float
    """Rest posture q_c of joint 2 [rad] (``limb.rest2``)."""


@dataclass(frozen=True)
class LimbState:
    """The limb as it is in one iteration."""

    recovery: float | None
    """Recovery level r of this iteration, or None when rom and effort are set directly."""
    rom: float
    """Fraction of the range of motion reached."""
    effort: float
    """Voluntary effort relative to the nominal target."""
    spasm: bool
    """Whether this iteration has a spasm."""


def recovery_level(p: LimbParams, k: int, iterations: int) -> float | None:
    """r of iteration ``k`` (1-based) of ``iterations``: constant, or linear from ``recovery`` to
    ``recovery_end`` of the limb group ``p`` (None when neither is set).

    Design section 4.
    """
    if p.recovery is None:
        return None
    if p.recovery_end is None or iterations <= 1:
        return p.recovery
    return p.recovery + (p.recovery_end - p.recovery) * (k - 1) / (iterations - 1)


def spasm_active(p: LimbParams, k: int) -> bool:
    """Whether iteration ``k`` (1-based) has a spasm, for the limb group ``p`` (design section 4).

    It does when ``limb.spasm_iteration`` is k (0 is none), the window has a positive length and
    the gain is not 1 (a gain of 1 changes nothing). The kernel, the 3D view and the figures all
    ask this function.
    """
    return k >= 1 and p.spasm_iteration == k and p.spasm_duration > 0 and p.spasm_gain != 1.0


def limb_state(p: LimbParams, k: int, iterations: int) -> LimbState:
    """rom, effort and spasm of iteration ``k`` (1-based) of ``iterations``, for the limb group
    ``p``.

    Design section 4: rom = 0.4 + 0.6 r, e = r.
    """
    r = recovery_level(p, k, iterations)
    rom, effort = (p.rom, p.effort) if r is None else (0.4 + 0.6 * r, r)
    return LimbState(recovery=r, rom=rom, effort=effort, spasm=spasm_active(p, k))


def limb_model(p: LimbParams, state: LimbState) -> Limb:
    """The kernel's record of the limb group ``p`` in one iteration, as :func:`limb_state` gives
    its ``state`` (rest posture q_c from ``limb.rest1/2``).

    Design section 4.
    """
    return Limb(
        stiffness=float(p.stiffness),
        damping=float(p.damping),
        rom=float(state.rom),
        effort=float(state.effort),
        spasm=bool(state.spasm),
        spasm_start=float(p.spasm_start),
        spasm_duration=float(p.spasm_duration),
        spasm_gain=float(p.spasm_gain),
        qc1=float(p.rest1),
        qc2=float(p.rest2),
    )


@njit()
def spasm_weight(t: float, t0: float, d: float) -> float:
    """Raised cosine w(t): 0 outside [t0, t0 + d], rising to 1 at the middle.

    Design section 4; ``t``, ``t0`` (start), ``d`` (duration) [s].
    """
    if d <= 0.0 or t < t0 or t > t0 + d:
        return 0.0
    return 0.5 * (1.0 - math.cos(2.0 * math.pi * (t - t0) / d))


@njit()
def spasm_weights(t: np.ndarray, t0: float, d: float) -> np.ndarray:
    """:func:`spasm_weight` at every time of ``t`` (the kernel's time table, the 3D view).

    Design section 4; ``t``, ``t0``, ``d`` [s].
    """
    out = np.empty(t.shape[0])
    for i in range(t.shape[0]):
        out[i] = spasm_weight(t[i], t0, d)
    return out


@njit()
def interaction_torque(
    q1: float,
    qd1: float,
    q2: float,
    qd2: float,
    d1: float,
    d2: float,
    dd1: float,
    dd2: float,
    f0: float,
    spasm: float,
    limb: Limb,
) -> tuple[float, float]:
    """F per joint [N·m] given the time-dependent inputs at one instant.

    ``d``/``dd`` are q_d and q̇_d, ``f0`` the nominal target F_0d(t), ``spasm`` the raised-cosine
    weight w(t) of the spasm window (used only when this iteration has a spasm), ``limb`` the
    kernel's record of the limb (:func:`limb_model`).

    Design section 4; ``q1``, ``q2``, ``d1``, ``d2`` [rad], ``qd1``, ``qd2``, ``dd1``, ``dd2``
    [rad/s], ``f0`` [N·m].
    """
    rom = limb.rom
    k = limb.stiffness
    if limb.spasm:
        k *= 1.0 + (limb.spasm_gain - 1.0) * spasm
    h1 = limb.qc1 + rom * (d1 - limb.qc1)
    h2 = limb.qc2 + rom * (d2 - limb.qc2)
    e = limb.effort * f0
    b = limb.damping
    return k * (h1 - q1) + b * (rom * dd1 - qd1) + e, k * (h2 - q2) + b * (rom * dd2 - qd2) + e
