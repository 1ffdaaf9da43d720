"""A parsed URDF's two-link arm in the model's coordinates (design section 2a).

:func:`read_arm` takes the robot yourdfpy parsed and places every link at q = 0 in the frame of
the tree's root link (every joint's origin composed, the fixed mounts above the shoulder
included); gravity acts along −z of that frame, as in ROS and MuJoCo. From there:

* the plane of motion is normal to the shoulder's axis n; its tilt from vertical is
  β = atan2(|n_z|, |n_xy|), and the gravity in it g·cos β (``robot.gravity_tilt``);
* in the plane, "up" is the projection of +z and "horizontal" h = up × n, so a positive angle
  of the shoulder raises the arm (s1 = +1); φ1 is the angle of the elbow's axis from h at
  q = 0 (with no gravity in the plane, β = π/2, h is link 1 itself: φ1 = 0);
* link 2's line runs from the elbow's axis to its centre of mass (the hand, or its geometry,
  when that sits on the axis); φ2 is its angle from link 1 at q = 0 and s2 = ±1 the sense of
  the elbow's axis against the shoulder's;
* each body is every link rigidly attached to the joint's child (fixed joints composed):
  m its total mass, lc its centre of mass along its line, I its inertia about the parallel axis
  through the centre of mass, so that m lc² + I is the inertia about the joint axis exactly.

Offsets along the axes do not enter a planar model and are ignored. What a file rounds (axes
parallel to 1e-4 rad, a centre of mass or a hand on its line to 1e-5 m) is taken as exact and
listed in :attr:`ArmReading.notes`; beyond that the file is refused (:class:`Refusal`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rehab_dashboard.core.config.groups import I_FLOOR

__all__ = ["ANGLE_TOL", "LENGTH_TOL", "ArmReading", "Refusal", "read_arm"]

ANGLE_TOL = 1e-4
"""The largest angle [rad] between the joint axes taken as parallel (a rounded rpy is ~4e-6)."""
LENGTH_TOL = 1e-5
"""The largest distance [m] of a centre of mass or a hand from its link's line taken as on it."""
_NOISE = 1e-9
"""Below this (rad or m) a deviation is float noise and not reported."""


class Refusal(Exception):
    """A file that does not describe the model's arm; the message says why, in one line."""


@dataclass
class ArmReading:
    """What :func:`read_arm` found: the ``robot.*`` values and what a person should know."""

    values: dict[str, Any]
    """``robot.*`` values (``robot.l2`` only when the file gives it)."""
    notes: list[str] = field(default_factory=list)
    """One line per rounding or element ignored (logged as a warning)."""
    l2_source: str = ""
    """Where ``robot.l2`` came from: the hand frame, link 2's shapes or the config."""
    joints: tuple[str, str] = ("", "")
    """The names of the (shoulder, elbow) joints."""
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    """Rows h, −n, up: the root frame turned so the model's horizontal is +x, the shoulder's
    axis −y and up +z (the 3D view's convention)."""
    shoulder: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """The shoulder joint's position in the root frame [m]."""


def _unit(v: Any, what: str) -> np.ndarray:
    a = np.asarray(v if v is not None else (1.0, 0.0, 0.0), dtype=float)
    if a.shape != (3,):
        raise Refusal(f"{what} has {a.size} numbers; allowed: 3 (x y z)")
    n = float(np.linalg.norm(a))
    if not np.isfinite(n) or n == 0.0:
        raise Refusal(f"{what} has no direction; allowed: three finite numbers, not all 0")
    return a / n


def _origin(m: Any, what: str) -> np.ndarray:
    t = np.eye(4) if m is None else np.asarray(m, dtype=float)
    if t.shape != (4, 4) or not np.isfinite(t).all():
        raise Refusal(f"the origin of {what} is not 3 finite numbers xyz and 3 rpy")
    return t


def _poses(robot: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Every link's pose at q = 0 in the root's frame, and the joint above each link."""
    above = {j.child: j for j in robot.joints}
    poses: dict[str, np.ndarray] = {}

    def pose(name: str, depth: int = 0) -> np.ndarray:
        if name in poses:
            return poses[name]
        if depth > len(above):
            raise Refusal(f"link {name!r} is its own ancestor (a loop of joints)")
        j = above.get(name)
        t = np.eye(4) if j is None else pose(j.parent, depth + 1) @ _origin(j.origin, repr(j.name))
        poses[name] = t
        return t

    for link in robot.links:
        pose(link.name)
    return poses, above


def _chain(name: str, above: dict[str, Any]) -> list[Any]:
    out = []
    while name in above:
        out.append(above[name])
        name = above[name].parent
    return out


def _perp(v: np.ndarray, n: np.ndarray) -> np.ndarray:
    return v - (v @ n) * n


def _body(link: str, links: dict[str, Any], joints: Iterable[Any]) -> list[str]:
    """``link`` and every link hanging from it by fixed joints."""
    children: dict[str, list[Any]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    out, todo = [], [link]
    while todo:
        name = todo.pop()
        out.append(name)
        todo.extend(j.child for j in children.get(name, []) if j.type == "fixed")
    return [n for n in out if n in links] or [link]


def _inertia(names: list[str], links: dict[str, Any], poses: dict[str, np.ndarray],
             pivot: np.ndarray, n: np.ndarray) -> tuple[float, np.ndarray, float]:  # fmt: skip
    """(mass, centre of mass, inertia about the axis n through pivot) of the links ``names``."""
    mass, moment, about = 0.0, np.zeros(3), 0.0
    for name in names:
        inertial = links[name].inertial
        if inertial is None or inertial.mass is None:
            continue
        m = float(inertial.mass)
        tensor = np.asarray(
            inertial.inertia if inertial.inertia is not None else np.zeros((3, 3)), dtype=float
        )
        if not np.isfinite(m) or m < 0 or not np.isfinite(tensor).all():
            raise Refusal(f"link {name!r} has mass {m:g} kg; allowed: a finite mass >= 0")
        if np.any(np.diag(tensor) < 0):
            moments = ", ".join(f"{v:g}" for v in np.diag(tensor))
            raise Refusal(f"link {name!r} has a negative inertia (ixx, iyy, izz = {moments} kg·m²)")
        t = poses[name] @ _origin(inertial.origin, f"the inertial of {name!r}")
        rot, com = t[:3, :3], t[:3, 3]
        own = float(n @ (rot @ tensor @ rot.T) @ n)
        if own < 0:
            raise Refusal(f"link {name!r} has a negative inertia {own:g} kg·m² about its axis")
        r = _perp(com - pivot, n)
        mass, moment, about = mass + m, moment + m * com, about + own + m * float(r @ r)
    return mass, (moment / mass if mass > 0 else pivot), about


def _far_end(names: list[str], links: dict[str, Any], poses: dict[str, np.ndarray],
             pivot: np.ndarray, d: np.ndarray) -> tuple[float, str]:  # fmt: skip
    """How far along d from pivot the primitive shapes of ``names`` reach, and the link's name
    (0 when there are none: meshes are not read)."""
    far, where = 0.0, ""
    for name in names:
        link = links[name]
        for shape in [*(link.visuals or ()), *(link.collisions or ())]:
            geo = shape.geometry
            if geo is None:
                continue
            t = poses[name] @ _origin(shape.origin, f"a shape of {name!r}")
            rot, centre = t[:3, :3], t[:3, 3]
            local = rot.T @ d
            if geo.box is not None:
                reach = 0.5 * float(np.abs(local) @ np.asarray(geo.box.size, dtype=float))
            elif geo.cylinder is not None:
                along = abs(float(local[2]))
                reach = 0.5 * geo.cylinder.length * along
                reach += geo.cylinder.radius * math.sqrt(max(0.0, 1.0 - along * along))
            elif geo.sphere is not None:
                reach = float(geo.sphere.radius)
            else:
                continue
            end = float((centre - pivot) @ d) + reach
            if np.isfinite(end) and end > far:
                far, where = end, name
    return far, where


def _turns(j: Any, poses: dict[str, np.ndarray], n: np.ndarray) -> bool:
    """Whether fixed joint j turns the axis n (both frames in the root's)."""
    turn = poses[j.child][:3, :3] @ poses[j.parent][:3, :3].T
    return bool(np.linalg.norm(turn @ n - n) > _NOISE)


def _angle(a: np.ndarray, b: np.ndarray, n: np.ndarray) -> float:
    """The angle from a to b about n [rad]."""
    return math.atan2(float(n @ np.cross(a, b)), float(a @ b))


def read_arm(robot: Any, frames: Iterable[tuple[str, str, np.ndarray]] = ()) -> ArmReading:
    """The model's values of the two-link arm of ``robot`` (yourdfpy's parsed URDF); ``frames``
    are extra named frames (name, link, pose in the link) that may mark the hand (Drake's
    ``<frame>``). Raises :class:`Refusal` with one line naming the joint or link at fault.

    Design section 2a; the model of paper section 3 (eq. 4).
    """
    links = {link.name: link for link in robot.links}
    joints = list(robot.joints)
    movable = [j for j in joints if j.type != "fixed"]
    for j in movable:
        if j.type not in ("revolute", "continuous"):
            raise Refusal(f"joint {j.name!r} is {j.type}; the arm has two revolute joints only")
    if len(movable) != 2:
        raise Refusal(
            f"{len(movable)} revolute joints; the arm needs exactly two (shoulder, elbow)"
        )
    poses, above = _poses(robot)
    a, b = movable
    if a in _chain(b.parent, above):
        pass
    elif b in _chain(a.parent, above):
        a, b = b, a
    else:
        raise Refusal(
            f"joints {a.name!r} and {b.name!r} are not a chain: neither hangs from the other"
        )
    between = []
    for j in _chain(b.parent, above):
        if j is a:
            break
        between.append(j)
    for j in (a, b):
        if j.child not in links:
            raise Refusal(f"link {j.child!r} of joint {j.name!r} is not defined")
    notes: list[str] = []

    t_a, t_b = poses[a.child], poses[b.child]
    p_a, p_b = t_a[:3, 3], t_b[:3, 3]
    n = t_a[:3, :3] @ _unit(a.axis, f"the axis of {a.name!r}")
    n2 = t_b[:3, :3] @ _unit(b.axis, f"the axis of {b.name!r}")
    tilt = math.atan2(float(np.linalg.norm(np.cross(n, n2))), abs(float(n @ n2)))
    if tilt > ANGLE_TOL:
        turning = [j.name for j in between if _turns(j, poses, n)]
        via = f" (turned by fixed joint {turning[0]!r})" if turning else ""
        raise Refusal(
            f"the axes of {a.name!r} and {b.name!r} are {tilt:.3g} rad from parallel{via}; the "
            f"arm must move in one plane (allowed: {ANGLE_TOL:g} rad)"
        )
    if tilt > _NOISE:
        notes.append(f"the axes of {a.name!r} and {b.name!r}: {tilt:.2g} rad from parallel, "
                     "taken as parallel")  # fmt: skip
    sign2 = 1.0 if float(n @ n2) > 0 else -1.0

    horizontal = float(math.hypot(n[0], n[1]))
    beta = math.atan2(abs(float(n[2])), horizontal)
    elbow = _perp(p_b - p_a, n)
    l1 = float(np.linalg.norm(elbow))
    if l1 <= LENGTH_TOL:
        raise Refusal(f"joint {b.name!r} sits on the axis of {a.name!r}: link 1 has no length")
    d1 = elbow / l1
    up_raw = _perp(np.array([0.0, 0.0, 1.0]), n)
    if np.linalg.norm(up_raw) > 1e-12:
        up = up_raw / np.linalg.norm(up_raw)
        h = np.cross(up, n)
    else:
        h = d1
        up = np.cross(n, h)
    phi1 = _angle(h, d1, n)

    body1 = _body(a.child, links, joints)
    body2 = _body(b.child, links, joints)
    out: dict[str, Any] = {}
    m1, c1, j1 = _inertia(body1, links, poses, p_a, n)
    r1 = _perp(c1 - p_a, n)
    lc1 = float(r1 @ d1)
    off1 = float(np.linalg.norm(r1 - lc1 * d1))
    name1 = links[a.child].name
    if off1 > LENGTH_TOL:
        raise Refusal(
            f"the centre of mass of link {name1!r} is {off1:.3g} m off the line from joint "
            f"{a.name!r} to joint {b.name!r}; the model needs it on that line (allowed: "
            f"{LENGTH_TOL:g} m)"
        )
    if off1 > _NOISE:
        notes.append(
            f"the centre of mass of link {name1!r}: {off1:.2g} m off its line, taken as on it"
        )

    m2, c2, j2 = _inertia(body2, links, poses, p_b, n)
    r2 = _perp(c2 - p_b, n)
    name2 = links[b.child].name
    hands = [
        (f, poses[f]) for f in body2 if f != b.child and not any(j.parent == f for j in joints)
    ]
    hands += [(name, poses[link] @ pose) for name, link, pose in frames if link in body2]
    tips = [(name, _perp(t[:3, 3] - p_b, n)) for name, t in hands]
    lc2 = float(np.linalg.norm(r2))
    if lc2 > LENGTH_TOL:
        d2 = r2 / lc2
    else:
        far = max(tips, key=lambda x: float(np.linalg.norm(x[1])), default=None)
        d2 = far[1] / np.linalg.norm(far[1]) if far and np.linalg.norm(far[1]) > LENGTH_TOL else d1
        if lc2 > _NOISE:
            notes.append(f"the centre of mass of link {name2!r}: {lc2:.2g} m from the axis of "
                         f"{b.name!r}, taken as on it")  # fmt: skip
        lc2 = 0.0
    phi2 = _angle(d1, d2, n)
    on_line = []
    for name, r in tips:
        along = float(r @ d2)
        off = float(np.linalg.norm(r - along * d2))
        if along > LENGTH_TOL and off <= LENGTH_TOL:
            on_line.append((along, off, name))
    if on_line:
        l2, off, hand = max(on_line)
        out["robot.l2"] = l2
        info = f"l2 = {l2:.6g} m from the hand frame {hand!r}"
        if off > _NOISE:
            notes.append(f"the hand {hand!r}: {off:.2g} m off link 2's line, taken as on it")
    else:
        far_end, where = _far_end(body2, links, poses, p_b, d2)
        if far_end > LENGTH_TOL:
            out["robot.l2"] = far_end
            info = (f"l2 = {far_end:.6g} m from the far end of link {where!r}'s shapes (no "
                    "frame on link 2's line marks the hand)")  # fmt: skip
        else:
            info = ("l2 from robot.l2: no frame on link 2's line marks the hand and its shapes "
                    "are meshes or none")  # fmt: skip

    for i, (name, m, j_axis, lc) in enumerate(((name1, m1, j1, lc1), (name2, m2, j2, lc2)), 1):
        if m <= 0:
            raise Refusal(
                f"link {name!r} (with what is fixed to it) has no mass; the model needs it"
            )
        if lc < 0:
            raise Refusal(
                f"the centre of mass of link {name!r} is behind its joint (lc = {lc:.3g} m); "
                "allowed: on the link, lc >= 0"
            )
        inertia = j_axis - m * lc * lc
        if inertia < I_FLOOR:
            raise Refusal(
                f"link {name!r} has inertia {inertia:.3g} kg·m² about its centre of mass (about "
                f"its joint's axis); the model needs at least {I_FLOOR:g} kg·m²"
            )
        out |= {f"robot.m{i}": m, f"robot.lc{i}": lc, f"robot.I{i}": inertia}
    out["robot.l1"] = l1
    out["robot.gravity_tilt"] = beta
    out["robot.joint_offsets"] = (phi1, phi2)
    out["robot.joint_signs"] = (1.0, sign2)
    for j in (a, b):
        dyn = getattr(j, "dynamics", None)
        damping = float(dyn.damping or 0.0) if dyn is not None else 0.0
        friction = float(dyn.friction or 0.0) if dyn is not None else 0.0
        if damping or friction:
            notes.append(f"joint {j.name!r}: damping {damping:g} N·m·s/rad and friction "
                         f"{friction:g} N·m are not in the model (ignored)")  # fmt: skip
    rotation = np.stack([h, -n, up])
    return ArmReading(out, notes, info, (a.name, b.name), rotation, p_a.copy())
