"""The geometry of the 3D view: the plane of motion in world coordinates, colours, torque arcs and
the per-sample arrays one iteration plays (:class:`Motion`).

Pure numpy; :mod:`rehab_dashboard.dashboard.scene.arm` draws them with viser.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.limb import spasm_weights
from rehab_dashboard.core.simulation import Trace

__all__ = [
    "ALONG_X",
    "ALONG_Y",
    "ARC_MAX_SWEEP",
    "ARC_RADII",
    "ARC_SEGMENTS",
    "CUFF_BLUE",
    "DESIRED_GREY",
    "GHOST_BLUE",
    "MOTOR_GREY",
    "OTHER_ORANGE",
    "ROBOT_DEPTH",
    "ROBOT_GREY",
    "SHOULDER_HEIGHT",
    "SKIN",
    "SPASM_RED",
    "TORQUE_DEPTH",
    "TRAIL_POINTS",
    "TRAIL_PURPLE",
    "Motion",
    "error_colour",
    "joint_wxyz",
    "motion_from_traces",
    "plane_to_world",
    "segments",
    "torque_arc",
]

SHOULDER_HEIGHT = 1.1
"""Height of the shoulder (joint 1) above the ground grid [m]."""

ROBOT_DEPTH = 0.1
"""Offset of the robot's links behind the limb [m]."""

TORQUE_DEPTH = -0.075
"""Plane of the torque arcs, in front of the limb [m]."""

ARC_SEGMENTS = 24
ARC_RADII = (0.13, 0.1)
ARC_MAX_SWEEP = math.radians(300.0)
TRAIL_POINTS = 200

SKIN = np.array([233, 190, 160])
SPASM_RED = np.array([220, 40, 40])
ROBOT_GREY = (150, 156, 168)
MOTOR_GREY = (70, 72, 82)
CUFF_BLUE = (40, 70, 140)
GHOST_BLUE = (80, 160, 255)
TRAIL_PURPLE = (120, 60, 200)
OTHER_ORANGE = (255, 127, 14)
DESIRED_GREY = (90, 90, 90)

ALONG_X = (math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0)  # cylinder axis z → x
ALONG_Y = (math.cos(math.pi / 4), -math.sin(math.pi / 4), 0.0, 0.0)  # cylinder axis z → y


def joint_wxyz(angle: float) -> tuple[float, float, float, float]:
    """The rotation by ``angle`` in the plane of motion: about −y, so +x turns towards +z."""
    return (math.cos(angle / 2), 0.0, -math.sin(angle / 2), 0.0)


def plane_to_world(p: NDArray[Any], depth: float = 0.0) -> NDArray[np.float64]:
    """``(..., 2)`` points ``[horizontal, up]`` of the plane of motion as ``(..., 3)`` world
    points relative to the shoulder."""
    p = np.asarray(p, dtype=float)
    return np.stack([p[..., 0], np.full(p.shape[:-1], depth), p[..., 1]], axis=-1)


def error_colour(error: float, scale: float) -> tuple[int, int, int]:
    """Colour of a torque arc for ``error = F_kd − F``: green on target; towards red when the
    limb pushes too little (error > 0), towards blue when it pushes too much (error < 0); the
    full colour at ``|error| = scale``."""
    r = min(abs(error) / scale, 1.0) if scale > 0 else 1.0
    green = np.array([40, 180, 90])
    mid, far = (
        (np.array([240, 190, 40]), np.array([220, 40, 40]))
        if error > 0
        else (np.array([40, 200, 220]), np.array([40, 80, 230]))
    )
    c = green + (mid - green) * (r / 0.5) if r < 0.5 else mid + (far - mid) * ((r - 0.5) / 0.5)
    return (int(c[0]), int(c[1]), int(c[2]))


def torque_arc(
    centre: NDArray[Any], start: float, torque: float, reference: float, radius: float
) -> NDArray[np.float64]:
    """``(ARC_SEGMENTS + 2, 2, 2)`` plane segments of an arc around ``centre`` from angle
    ``start``, sweeping ``|torque| / (2 reference)`` of :data:`ARC_MAX_SWEEP` (at most) in the
    direction of the torque's sign, with a two-stroke arrowhead at its end."""
    ratio = min(abs(torque) / (2.0 * reference), 1.0) if reference > 0 else 0.0
    sweep = math.copysign(ratio * ARC_MAX_SWEEP, torque)
    a = start + np.linspace(0.0, sweep, ARC_SEGMENTS + 1)
    pts = centre + radius * np.stack([np.cos(a), np.sin(a)], axis=-1)
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    end = pts[-1]
    tangent = np.array([-math.sin(a[-1]), math.cos(a[-1])]) * math.copysign(1.0, sweep or 1.0)
    normal = np.array([math.cos(a[-1]), math.sin(a[-1])])
    size = 0.035 * min(1.0, 0.3 + ratio)
    back = end - tangent * size
    head = np.stack(
        [np.stack([end, back + normal * size * 0.6]), np.stack([end, back - normal * size * 0.6])]
    )
    return np.concatenate([segs, head])


@dataclass(frozen=True)
class Motion:
    """What the scene plays: one iteration's samples as plain arrays."""

    t: NDArray[np.float64]
    """Sample times ``(n,)`` [s]."""
    q: NDArray[np.float64]
    """Joint angles of the arm drawn solid ``(n, 2)`` [rad]."""
    qd: NDArray[np.float64]
    """Desired joint angles ``(n, 2)`` [rad] (the ghost)."""
    F: NDArray[np.float64]
    """Interaction torque ``(n, 2)`` [N·m]."""
    Fkd: NDArray[np.float64]
    """Its target ``(n, 2)`` [N·m]."""
    spasm: NDArray[np.float64]
    """Spasm weight w(t) ∈ [0, 1] ``(n,)`` (0 without a spasm)."""
    amplitude: float
    """Nominal target amplitude [N·m]: sets the size and colour scales of the torque arcs."""
    q_other: NDArray[np.float64] | None = None
    """Joint angles of the other controller ``(n, 2)`` (the stick arm), or None."""

    def index(self, t: float) -> int:
        """The sample at time ``t`` (clamped to the iteration)."""
        if len(self.t) < 2:
            return 0
        dt = float(self.t[1] - self.t[0])
        return int(min(max(round((t - float(self.t[0])) / dt), 0), len(self.t) - 1))


def motion_from_traces(
    main: Trace, other: Trace | None, config: Config, k: int, *, spasm: bool
) -> Motion:
    """The :class:`Motion` of iteration ``k`` from the trace drawn solid and, optionally, the
    other controller's trace (cut to the shorter of the two)."""
    n = len(main.t) if other is None else min(len(main.t), len(other.t))
    lp = config.limb
    w = (
        spasm_weights(np.ascontiguousarray(main.t[:n], dtype=float), lp.spasm_start,
                      lp.spasm_duration) if spasm else np.zeros(n)
    )  # fmt: skip
    return Motion(
        t=main.t[:n],
        q=main.q[:n],
        qd=main.qd[:n],
        F=main.F[:n],
        Fkd=main.Fkd[:n],
        spasm=w,
        amplitude=config.exercise.amplitude,
        q_other=None if other is None else other.q[:n],
    )


def segments(points: NDArray[Any]) -> NDArray[np.float32]:
    p = np.asarray(points, dtype=np.float32)
    return np.stack([p[:-1], p[1:]], axis=1)
