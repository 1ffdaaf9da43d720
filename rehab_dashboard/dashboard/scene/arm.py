"""The 3D view: the two-link robot with the impaired limb strapped to it, in one viser scene.

The arm moves in a vertical plane. A point ``[horizontal, up]`` of that plane (the convention of
:func:`~rehab_dashboard.core.dynamics.forward_kinematics`) is drawn at world ``(x, y, z) =
(horizontal, depth, SHOULDER_HEIGHT + up)``, with +z up, so gravity points down the screen; the
human limb lies in the plane ``y = 0`` and the robot's links just behind it (``y = ROBOT_DEPTH``).

Node tree (every name below ``root``, ``/rehab`` by default)::

    stand, base                       the robot's column and foot
    robot/j1                          joint 1 frame, rotated by q1 about −y
        link, motor                   robot link 1 (length l1) and its motor
        upper, shoulder, cuff, strap  the upper arm capsule, its cuff and strap
        j2                            joint 2 frame at (l1, 0, 0), rotated by q2
            link, motor, fore, elbow, wrist, hand, cuff, strap
    ghost/j1[/j2]/…                   a wire-frame arm at the desired pose q_d(t)
    other/j1[/j2]/…                   a thin stick arm of the other controller (when both are shown)
    torque                            one arc per joint: sweep ∝ |F|, colour by F_kd − F
    trail, other_trail                hand paths of this iteration up to the playback time
    desired_path                      the hand path of q_d over a period
    spasm_label                       shown while a spasm stiffens the limb (which turns red)

:class:`ArmScene` owns these nodes and takes plain arrays (:class:`Motion`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import viser
from numpy.typing import NDArray

from rehab_dashboard.core.config import RobotParams
from rehab_dashboard.core.dynamics import file_angles, forward_kinematics, robot_array
from rehab_dashboard.core.reference import desired_trajectory
from rehab_dashboard.dashboard.scene.geometry import ALONG_X as _ALONG_X
from rehab_dashboard.dashboard.scene.geometry import ALONG_Y as _ALONG_Y
from rehab_dashboard.dashboard.scene.geometry import (
    ARC_RADII,
    ARC_SEGMENTS,
    CUFF_BLUE,
    DESIRED_GREY,
    GHOST_BLUE,
    MOTOR_GREY,
    OTHER_ORANGE,
    ROBOT_DEPTH,
    ROBOT_GREY,
    SHOULDER_HEIGHT,
    SKIN,
    SPASM_RED,
    TORQUE_DEPTH,
    TRAIL_POINTS,
    TRAIL_PURPLE,
    Motion,
    error_colour,
    motion_from_traces,
    plane_to_world,
    torque_arc,
)
from rehab_dashboard.dashboard.scene.geometry import joint_wxyz as _joint_wxyz
from rehab_dashboard.dashboard.scene.geometry import segments as _segments

__all__ = [  # the geometry's names stay importable from here
    "ROBOT_DEPTH",
    "SHOULDER_HEIGHT",
    "ArmScene",
    "Motion",
    "error_colour",
    "motion_from_traces",
    "plane_to_world",
    "torque_arc",
]


class ArmScene:
    """The scene nodes of robot, limb, ghost, torque arcs and paths (see the module docstring).

    Build it once per client; call :meth:`set_robot` when the robot's parameters change,
    :meth:`set_motion` when the iteration shown changes, and :meth:`show_time` to pose everything
    at a time of that iteration.
    """

    def __init__(self, scene: viser.SceneApi, robot: RobotParams, *, root: str = "/rehab") -> None:
        self._scene = scene
        self._root = root
        self._robot = robot
        self._p = robot_array(robot)
        self._motion: Motion | None = None
        self._tint = -1.0
        self._stride = 1
        self._hand: NDArray[np.float64] = np.zeros((1, 3))
        self._other_hand: NDArray[np.float64] | None = None
        self.time = 0.0
        """The playback time last shown [s]."""
        self.q: tuple[float, float] = (0.0, 1.0)
        """The joint angles last shown [rad]."""
        self.hand: tuple[float, float, float] = (0.0, 0.0, 0.0)
        """The world position of the hand last shown [m]."""
        self.urdf: Any = None
        """The ViserUrdf drawing the robot's links, when a URDF is set (:meth:`set_urdf`)."""
        self._urdf_order: tuple[int, int] = (0, 1)
        self._urdf_map: tuple[tuple[float, float], tuple[float, float]] = ((1.0, 1.0), (0.0, 0.0))
        """The drawn file's joint senses and offsets (q_file = s·(q − φ), design section 2a)."""
        self._build()
        self._layout()
        self.show_time(0.0)

    # -- building ---------------------------------------------------------------------------
    def _n(self, name: str) -> str:
        return f"{self._root}/{name}"

    def _build(self) -> None:
        sc, n = self._scene, self._n
        self.root = sc.add_frame(self._root, show_axes=False, position=(0, 0, SHOULDER_HEIGHT))
        self.stand = sc.add_box(n("stand"), color=MOTOR_GREY, dimensions=(0.07, 0.07, 1.0))
        self.base = sc.add_box(n("base"), color=MOTOR_GREY, dimensions=(0.45, 0.35, 0.03))
        self.j1 = sc.add_frame(n("robot/j1"), show_axes=False)
        self.j2 = sc.add_frame(n("robot/j1/j2"), show_axes=False)
        self.links = [
            sc.add_box(n(f"{f}/link"), color=ROBOT_GREY, dimensions=(1.0, 0.035, 0.03))
            for f in ("robot/j1", "robot/j1/j2")
        ]
        self.motors = [
            sc.add_cylinder(
                n(f"{f}/motor"),
                radius=0.045,
                height=0.05,
                color=MOTOR_GREY,
                wxyz=_ALONG_Y,
                position=(0, ROBOT_DEPTH, 0),
            )
            for f in ("robot/j1", "robot/j1/j2")
        ]
        skin = (int(SKIN[0]), int(SKIN[1]), int(SKIN[2]))
        self.upper = sc.add_cylinder(
            n("robot/j1/upper"), radius=0.045, height=1.0, color=skin, wxyz=_ALONG_X
        )
        self.fore = sc.add_cylinder(
            n("robot/j1/j2/fore"), radius=0.037, height=1.0, color=skin, wxyz=_ALONG_X
        )
        self.shoulder = sc.add_icosphere(n("robot/j1/shoulder"), radius=0.052, color=skin)
        self.elbow = sc.add_icosphere(n("robot/j1/j2/elbow"), radius=0.043, color=skin)
        self.wrist = sc.add_icosphere(n("robot/j1/j2/wrist"), radius=0.036, color=skin)
        self.hand_node = sc.add_icosphere(
            n("robot/j1/j2/hand"), radius=0.05, color=skin, scale=(1.3, 0.6, 0.9)
        )
        self.limb_parts: list[Any] = [
            self.upper,
            self.fore,
            self.shoulder,
            self.elbow,
            self.wrist,
            self.hand_node,
        ]
        self.cuffs = [
            sc.add_cylinder(n(f"{f}/cuff"), radius=r, height=0.05, color=CUFF_BLUE, wxyz=_ALONG_X)
            for f, r in (("robot/j1", 0.055), ("robot/j1/j2", 0.047))
        ]
        self.straps = [
            sc.add_box(
                n(f"{f}/strap"),
                color=CUFF_BLUE,
                dimensions=(0.03, ROBOT_DEPTH, 0.012),
                position=(0, ROBOT_DEPTH / 2, 0),
            )
            for f in ("robot/j1", "robot/j1/j2")
        ]
        self.ghost_j1 = sc.add_frame(n("ghost/j1"), show_axes=False)
        self.ghost_j2 = sc.add_frame(n("ghost/j1/j2"), show_axes=False)
        self.ghost = [
            sc.add_cylinder(
                n(f"{f}/segment"),
                radius=r,
                height=1.0,
                color=GHOST_BLUE,
                opacity=0.55,
                wireframe=True,
                radial_segments=10,
                wxyz=_ALONG_X,
                cast_shadow=False,
            )
            for f, r in (("ghost/j1", 0.06), ("ghost/j1/j2", 0.052))
        ]
        self.ghost_hand = sc.add_icosphere(
            n("ghost/j1/j2/hand"),
            radius=0.055,
            color=GHOST_BLUE,
            opacity=0.55,
            wireframe=True,
            subdivisions=1,
            cast_shadow=False,
        )
        self.other_j1 = sc.add_frame(n("other/j1"), show_axes=False, visible=False)
        self.other_j2 = sc.add_frame(n("other/j1/j2"), show_axes=False)
        self.other = [
            sc.add_cylinder(
                n(f"{f}/segment"),
                radius=0.009,
                height=1.0,
                color=OTHER_ORANGE,
                wxyz=_ALONG_X,
                position=(0, -0.07, 0),
            )
            for f in ("other/j1", "other/j1/j2")
        ]
        self.other_hand = sc.add_icosphere(n("other/j1/j2/hand"), radius=0.02, color=OTHER_ORANGE)
        segs = np.zeros((2 * (ARC_SEGMENTS + 2), 2, 3), dtype=np.float32)
        self.torque = sc.add_line_segments(
            n("torque"), points=segs, colors=(40, 180, 90), thickness=0.012
        )
        trail = np.zeros((TRAIL_POINTS - 1, 2, 3), dtype=np.float32)
        self.trail = sc.add_line_segments(
            n("trail"), points=trail, colors=TRAIL_PURPLE, thickness=0.008
        )
        self.other_trail = sc.add_line_segments(
            n("other_trail"), points=trail, colors=OTHER_ORANGE, thickness=0.006, visible=False
        )
        self.desired_path = sc.add_line_segments(
            n("desired_path"), points=trail, colors=DESIRED_GREY, thickness=0.003
        )
        self.spasm_label = sc.add_label(
            n("robot/j1/j2/spasm_label"), text="spasm", position=(0, 0, 0.08), visible=False
        )

    def _layout(self) -> None:
        """Size and place the links and limb segments from l1 and l2."""
        l1, l2 = self._robot.l1, self._robot.l2
        self.stand.dimensions = (0.07, 0.07, SHOULDER_HEIGHT)
        self.stand.position = (0.0, ROBOT_DEPTH + 0.05, -SHOULDER_HEIGHT / 2)
        self.base.position = (0.0, ROBOT_DEPTH + 0.05, -SHOULDER_HEIGHT + 0.015)
        for link, length in zip(self.links, (l1, l2), strict=True):
            link.dimensions = (length, 0.035, 0.03)
            link.position = (length / 2, ROBOT_DEPTH, 0.0)
        for frame in (self.j2, self.ghost_j2, self.other_j2):
            frame.position = (l1, 0.0, 0.0)
        self.upper.height = l1
        self.upper.position = (l1 / 2, 0.0, 0.0)
        fore = max(l2 - 0.09, 0.02)
        self.fore.height = fore
        self.fore.position = (fore / 2, 0.0, 0.0)
        self.wrist.position = (fore, 0.0, 0.0)
        self.hand_node.position = (min(fore + 0.055, l2), 0.0, 0.0)
        for cuff, strap, length in zip(self.cuffs, self.straps, (l1, fore), strict=True):
            cuff.position = (0.55 * length, 0.0, 0.0)
            strap.position = (0.55 * length, ROBOT_DEPTH / 2, 0.0)
        for seg, length in zip(self.ghost, (l1, l2), strict=True):
            seg.height = length
            seg.position = (length / 2, 0.0, 0.0)
        self.ghost_hand.position = (l2, 0.0, 0.0)
        for seg, length in zip(self.other, (l1, l2), strict=True):
            seg.height = length
            seg.position = (length / 2, -0.07, 0.0)
        self.other_hand.position = (l2, -0.07, 0.0)
        self._desired_path()

    def _desired_path(self) -> None:
        t = np.linspace(0.0, 1.0, TRAIL_POINTS)
        qd, _, _ = desired_trajectory(t)
        _, hand = forward_kinematics(qd, self._p)
        self.desired_path.points = _segments(plane_to_world(hand))

    # -- updating ---------------------------------------------------------------------------
    @property
    def robot(self) -> RobotParams:
        """The robot parameters the links are sized from."""
        return self._robot

    def set_robot(self, robot: RobotParams) -> None:
        """Resize the links and limb when the robot's parameters changed."""
        if robot == self._robot:
            return
        self._robot, self._p = robot, robot_array(robot)
        self._layout()
        self._paths()
        self.show_time(self.time)

    def set_urdf(self, model: Any) -> None:
        """Draw the robot's links from a URDF (:class:`~rehab_dashboard.library.urdf.ArmModel`) with
        viser's ``ViserUrdf``, in place of the plain boxes; ``None`` goes back to the boxes.

        The limb, the ghost, the other arm and the torque arcs stay as they are. The URDF's base
        frame is turned so that its shoulder axis is the scene's −y and placed so that its
        shoulder is the scene's, just behind the limb (``ROBOT_DEPTH``); its joints take the
        file's own angles q_file = s·(q − φ) (design section 2a)."""
        from rehab_dashboard.dashboard.scene.urdf import draw_urdf

        if self.urdf is not None:
            self.urdf.remove()
            self.urdf = None
            self._scene.remove_by_name(self._n("urdf"))
        for node in (*self.links, *self.motors):
            node.visible = model is None
        if model is None:
            return
        self.urdf, self._urdf_order = draw_urdf(self._scene, self._n("urdf"), model)
        self._urdf_map = (model.signs, model.offsets)
        self.show_time(self.time)

    @property
    def motion(self) -> Motion | None:
        """The motion being played (None: the arm rests at q_d(0))."""
        return self._motion

    def set_motion(self, motion: Motion | None) -> None:
        """Play ``motion`` from now on (the trail and the other arm follow it)."""
        self._motion = motion
        self.other_j1.visible = motion is not None and motion.q_other is not None
        self.other_trail.visible = motion is not None and motion.q_other is not None
        self.torque.visible = motion is not None
        self._paths()
        self.show_time(self.time)

    def _paths(self) -> None:
        m = self._motion
        if m is None:
            self._hand, self._other_hand = np.zeros((1, 3)), None
            return
        _, hand = forward_kinematics(m.q, self._p)
        self._hand = plane_to_world(hand)
        self._other_hand = None
        if m.q_other is not None:
            _, other = forward_kinematics(m.q_other, self._p)
            self._other_hand = plane_to_world(other, -0.07)
        self._stride = max(1, math.ceil(len(m.t) / TRAIL_POINTS))

    def show_time(self, t: float) -> None:
        """Pose the arm, ghost, arcs, trail and spasm colour at time ``t`` of the motion."""
        self.time = float(t)
        m = self._motion
        if m is None:
            q = qd = np.array([0.0, 1.0])
            self._pose(q, qd)
            self.trail.points = np.zeros((TRAIL_POINTS - 1, 2, 3), dtype=np.float32)
            self._set_tint(0.0)
            return
        i = m.index(t)
        q, qd = m.q[i], m.qd[i]
        self._pose(q, qd)
        if m.q_other is not None:
            self.other_j1.wxyz = _joint_wxyz(float(m.q_other[i, 0]))
            self.other_j2.wxyz = _joint_wxyz(float(m.q_other[i, 1]))
        self._arcs(q, m.F[i], m.Fkd[i], m.amplitude)
        self.trail.points = self._trail(self._hand, i)
        if self._other_hand is not None:
            self.other_trail.points = self._trail(self._other_hand, i)
        self._set_tint(float(m.spasm[i]))

    def _pose(self, q: NDArray[Any], qd: NDArray[Any]) -> None:
        self.q = (float(q[0]), float(q[1]))
        self.j1.wxyz = _joint_wxyz(self.q[0])
        self.j2.wxyz = _joint_wxyz(self.q[1])
        self.ghost_j1.wxyz = _joint_wxyz(float(qd[0]))
        self.ghost_j2.wxyz = _joint_wxyz(float(qd[1]))
        if self.urdf is not None:
            cfg = np.zeros(2)
            cfg[list(self._urdf_order)] = file_angles(self.q, *self._urdf_map)
            self.urdf.update_cfg(cfg)
        _, hand = forward_kinematics(np.asarray(q, dtype=float), self._p)
        h = plane_to_world(hand)
        self.hand = (float(h[0]), float(h[1]), float(h[2]) + SHOULDER_HEIGHT)

    def _arcs(self, q: NDArray[Any], F: NDArray[Any], Fkd: NDArray[Any], amp: float) -> None:
        elbow, _ = forward_kinematics(np.asarray(q, dtype=float), self._p)
        centres = (np.zeros(2), elbow)
        starts = (float(q[0]), float(q[0] + q[1]))
        segs, colours = [], []
        for j in range(2):
            arc = torque_arc(centres[j], starts[j], float(F[j]), amp, ARC_RADII[j])
            segs.append(plane_to_world(arc, TORQUE_DEPTH))
            c = error_colour(float(Fkd[j] - F[j]), 0.5 * amp)
            colours.append(np.broadcast_to(np.array(c, dtype=np.uint8), (len(arc), 2, 3)))
        self.torque.points = np.concatenate(segs).astype(np.float32)
        self.torque.colors = np.concatenate(colours)

    def _trail(self, path: NDArray[Any], i: int) -> NDArray[np.float32]:
        pts = path[: i + 1 : self._stride]
        if len(pts) < 2:
            pts = np.repeat(path[:1], 2, axis=0)
        pts = np.concatenate([pts, np.repeat(pts[-1:], TRAIL_POINTS - len(pts), axis=0)])
        return _segments(pts[:TRAIL_POINTS])

    def _set_tint(self, w: float) -> None:
        w = round(w * 10) / 10
        if w == self._tint:
            return
        self._tint = w
        c = SKIN + (SPASM_RED - SKIN) * w
        colour = (int(c[0]), int(c[1]), int(c[2]))
        for part in self.limb_parts:
            part.color = colour
        self.spasm_label.visible = w > 0

    @property
    def tint(self) -> float:
        """The spasm weight the limb's colour shows (0 skin, 1 red)."""
        return self._tint
