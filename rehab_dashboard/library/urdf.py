"""The robot as URDF: a user's two-link arm read into the ``robot.*`` parameters.

:func:`urdf_values` parses a URDF with ``yourdfpy`` and returns the values of the model of paper
section 3 (eq. 4; design section 2) it describes:

* ``robot.m1``, ``robot.m2``: the masses of the links moved by the first and second joint;
* ``robot.l1``: the distance from the first joint's axis to the second's (the second joint's
  origin), ``robot.l2``: from the second joint's axis to the hand (the origin of the one fixed
  joint that hangs from the second link);
* ``robot.lc1``, ``robot.lc2``: the distance from each joint's axis to its link's centre of mass
  (the inertial origin), measured along the link;
* ``robot.I1``, ``robot.I2``: each link's moment of inertia about the axis through its centre of
  mass parallel to its joint axis (``aᵀ R I Rᵀ a`` with the inertial frame's rotation R), which is
  what the model's m11 = m1 lc1² + I1 + ... needs (the inertia about the joint axis itself is
  I + m lc², by the parallel-axis theorem).

Gravity stays ``robot.g``: URDF does not carry it; it acts along −z of the base frame, as in ROS
and MuJoCo. Components along a joint axis (offsets out of the plane of motion) do not enter the
planar model and are ignored.

The model is a planar two-link arm with angles from the horizontal, so a file is refused, with one
line saying why, unless it has exactly two revolute joints (other movable joints are refused) in a
chain, with parallel axes pointing the same way and horizontal; both links horizontal at q = 0
and the second continuing the first; a positive angle raising the arm; both links with an
inertial, a positive mass and non-negative inertia; each centre of mass on its link's line; one
fixed joint marking the hand, and no mass beyond the second link.

``robot.urdf`` records the file the values came from (its absolute path). Reading is the I/O
layer's job (:mod:`rehab_dashboard.library.loaders`); the config holds the values.
"""

from __future__ import annotations

import io
import logging
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.library.files import check_path, read_regular
from rehab_dashboard.library.urdf_meshes import mesh_resolver

__all__ = [
    "DEFAULT_URDF",
    "MAX_SHAPES",
    "MAX_URDF_BYTES",
    "ArmModel",
    "UrdfError",
    "load_arm_model",
    "read_urdf",
    "urdf_values",
]

DEFAULT_URDF = Path(__file__).parent.parent / "assets" / "robot" / "arm.urdf"
"""The paper's arm (design section 2), shipped with the package."""

MAX_URDF_BYTES = 1024 * 1024
"""The largest URDF read, from a file or an upload (1 MB; the paper's arm is 2.4 KB). Meshes are
files of their own and do not count."""

log = logging.getLogger(__name__)

MAX_SHAPES = 64
"""The most visual shapes a URDF may ask the dashboard to draw (the paper's arm has 4; 8,000
took 1.8 s to build here, and every one is a scene node sent to each browser)."""
_TOL = 1e-6
"""Tolerance of the geometric checks (parallel axes, horizontal links) [1 or m]."""


class UrdfError(ConfigError):
    """A URDF that does not describe the planar two-link arm; the message says why."""


def read_urdf(path: str | Path) -> dict[str, Any]:
    """The ``robot.*`` values of the URDF file at ``path`` (with ``robot.urdf`` set to it)."""
    p = check_path(path, "robot.urdf", UrdfError)
    data = read_regular(p, MAX_URDF_BYTES, "robot.urdf: file", UrdfError)
    values = urdf_values(data, source=str(path))
    values["robot.urdf"] = str(p.resolve())
    return values


def urdf_values(data: bytes, *, source: str = "URDF") -> dict[str, Any]:
    """The ``robot.*`` values (masses, lengths, centres of mass, inertias) of the URDF text
    ``data``.

    Raises :class:`UrdfError` naming ``robot.urdf``, the ``source`` and the reason; a text over
    :data:`MAX_URDF_BYTES` is refused before it is parsed.
    """
    if len(data) > MAX_URDF_BYTES:
        raise UrdfError(
            f"robot.urdf: {source}: {len(data) / 2**20:.1f} MB; allowed: at most "
            f"{MAX_URDF_BYTES / 2**20:g} MB"
        )
    robot = _parse(data, source)
    try:
        return _arm_values(robot)
    except _Refusal as exc:
        raise UrdfError(f"robot.urdf: {source}: {exc}") from None


class _Refusal(Exception):
    pass


@dataclass(frozen=True)
class ArmModel:
    """A checked URDF ready to draw: the yourdfpy model and where its shoulder goes."""

    urdf: Any
    """The yourdfpy model, with its scene graph."""
    rotation: np.ndarray
    """Turns the URDF's base frame so that link 1 at q = 0 points along +x and the shoulder's
    axis along −y (the scene's convention), ``(3, 3)``."""
    shoulder: np.ndarray
    """The shoulder joint's position in the base frame, ``(3,)`` [m]."""
    joints: tuple[str, str]
    """The names of (shoulder, elbow)."""


def load_arm_model(data: bytes, *, source: str = "URDF", mesh_dir: str = "") -> ArmModel:
    """:func:`urdf_values`' checks of ``data`` (named ``source``), then the model with its scene
    graph for drawing; meshes are read only from ``mesh_dir`` (:func:`mesh_resolver`; none for
    an upload)."""
    urdf_values(data, source=source)
    robot = _parse(data, source)
    shapes = sum(len(link.visuals or ()) for link in robot.links)
    if shapes > MAX_SHAPES:
        raise UrdfError(
            f"robot.urdf: {source}: {shapes} visual shapes to draw; allowed: at most {MAX_SHAPES}"
        )
    a, b = (j for j in robot.joints if j.type != "fixed")
    if a.parent == b.child:
        a, b = b, a
    t_b1 = _origin(a.origin)
    axis = _unit(a.axis, "axis")
    ax1 = t_b1[:3, :3] @ axis
    elbow = _origin(b.origin)[:3, 3]
    d1 = t_b1[:3, :3] @ (elbow - (elbow @ axis) * axis)
    d1 = d1 / np.linalg.norm(d1)
    source_frame = np.stack([d1, -ax1, np.cross(d1, -ax1)], axis=1)
    import yourdfpy

    quiet = logging.getLogger("yourdfpy")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            model = yourdfpy.URDF(
                robot=robot,
                build_scene_graph=True,
                load_meshes=True,
                filename_handler=mesh_resolver(mesh_dir),
            )
    except Exception as exc:  # a geometry or colour trimesh cannot build
        raise UrdfError(f"robot.urdf: {source}: cannot be drawn: {exc}") from None
    finally:
        quiet.setLevel(level)
    return ArmModel(model, source_frame.T, t_b1[:3, 3].copy(), (a.name, b.name))


def _parse(data: bytes, source: str) -> Any:
    from lxml import etree

    try:
        root = etree.fromstring(data, parser=etree.XMLParser(resolve_entities=False))
    except etree.XMLSyntaxError as exc:
        raise UrdfError(f"robot.urdf: {source}: not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise UrdfError(f"robot.urdf: {source}: the root element is <{root.tag}>, not <robot>")
    import yourdfpy

    quiet = logging.getLogger("yourdfpy")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")  # NaN origins: refused by the checks that follow
            urdf = yourdfpy.URDF.load(
                io.BytesIO(data), build_scene_graph=False, load_meshes=False, mesh_dir=""
            )
    except Exception as exc:  # yourdfpy raises many kinds on malformed elements
        raise UrdfError(f"robot.urdf: {source}: not a readable URDF: {exc}") from None
    finally:
        quiet.setLevel(level)
    return urdf.robot


def _unit(v: Any, what: str) -> np.ndarray:
    a = np.asarray(v if v is not None else (1.0, 0.0, 0.0), dtype=float)
    if a.shape != (3,):
        raise _Refusal(f"{what} has {a.size} numbers; allowed: 3 (x y z)")
    n = float(np.linalg.norm(a))
    if not np.isfinite(n) or n == 0.0:
        raise _Refusal(f"{what} has no direction; allowed: three finite numbers, not all 0")
    return a / n


def _origin(m: Any) -> np.ndarray:
    t = np.eye(4) if m is None else np.asarray(m, dtype=float)
    if t.shape != (4, 4) or not np.isfinite(t).all():
        raise _Refusal("an origin is not 3 finite numbers xyz and 3 rpy; allowed: finite numbers")
    return t


def _arm_values(robot: Any) -> dict[str, Any]:
    joints = list(robot.joints)
    links: Mapping[str, Any] = {link.name: link for link in robot.links}
    movable = [j for j in joints if j.type != "fixed"]
    other = [j for j in movable if j.type != "revolute"]
    if other:
        j = other[0]
        raise _Refusal(f"joint {j.name!r} is {j.type}; the arm has two revolute joints only")
    if len(movable) != 2:
        raise _Refusal(
            f"{len(movable)} revolute joints; the arm needs exactly two (shoulder, elbow)"
        )
    a, b = movable
    if a.parent == b.child:
        a, b = b, a
    if b.parent != a.child:
        raise _Refusal(
            f"joints {a.name!r} and {b.name!r} are not a chain: {b.name!r} hangs from "
            f"{b.parent!r}, not from {a.child!r}"
        )
    link1, link2 = links.get(a.child), links.get(b.child)
    if link1 is None or link2 is None:
        raise _Refusal(f"link {a.child if link1 is None else b.child!r} is not defined")

    t_b1 = _origin(a.origin)  # base → link 1 frame at q = 0
    t_12 = _origin(b.origin)  # link 1 → link 2 frame at q = 0
    r_b1, r_12 = t_b1[:3, :3], t_12[:3, :3]
    ax1 = _unit(a.axis, f"the axis of {a.name!r}")  # in link 1's frame
    ax2 = _unit(b.axis, f"the axis of {b.name!r}")  # in link 2's frame
    if np.linalg.norm(r_12 @ ax2 - ax1) > _TOL:
        raise _Refusal(
            f"the axes of {a.name!r} and {b.name!r} are not parallel (and the same way round); "
            "the arm moves in one plane"
        )
    up = np.array([0.0, 0.0, 1.0])
    if abs(float((r_b1 @ ax1) @ up)) > _TOL:
        raise _Refusal(
            f"the axis of {a.name!r} is not horizontal; the arm moves in a vertical plane "
            "(gravity along −z)"
        )

    def in_plane(v: np.ndarray, axis: np.ndarray) -> np.ndarray:
        return v - (v @ axis) * axis

    p1 = in_plane(t_12[:3, 3], ax1)
    l1 = float(np.linalg.norm(p1))
    if l1 <= _TOL:
        raise _Refusal(f"{b.name!r} sits on the axis of {a.name!r}: link 1 has no length")
    d1 = p1 / l1
    d1_world = r_b1 @ d1
    if abs(float(d1_world @ up)) > _TOL:
        raise _Refusal(
            f"at q = 0 link {link1.name!r} is not horizontal; angles are from the horizontal"
        )
    if float(np.cross(r_b1 @ ax1, d1_world) @ up) < 0:
        raise _Refusal(
            f"a positive angle of {a.name!r} lowers the arm; reverse its axis "
            "(angles rise from the horizontal)"
        )

    tips = [j for j in joints if j.type == "fixed" and j.parent == link2.name]
    if len(tips) != 1:
        raise _Refusal(
            f"link {link2.name!r} has {len(tips)} fixed child joints; it needs one, marking the "
            "hand (its origin gives l2)"
        )
    tip = tips[0]
    p2 = in_plane(_origin(tip.origin)[:3, 3], ax2)
    l2 = float(np.linalg.norm(p2))
    if l2 <= _TOL:
        raise _Refusal(
            f"the hand {tip.name!r} sits on the axis of {b.name!r}: link 2 has no length"
        )
    d2 = p2 / l2
    if np.linalg.norm(r_12 @ d2 - d1) > _TOL:
        raise _Refusal(
            f"at q = 0 link {link2.name!r} does not continue link {link1.name!r}; the elbow "
            "angle is relative to link 1"
        )
    _no_mass_beyond(joints, links, link2.name, tip.child)

    out: dict[str, Any] = {}
    for i, (link, axis, d, length) in enumerate(((link1, ax1, d1, l1), (link2, ax2, d2, l2)), 1):
        m, lc, inertia = _inertial(link, axis, d)
        out[f"robot.m{i}"] = m
        out[f"robot.l{i}"] = length
        out[f"robot.lc{i}"] = lc
        out[f"robot.I{i}"] = inertia
    return out


def _inertial(link: Any, axis: np.ndarray, direction: np.ndarray) -> tuple[float, float, float]:
    """(mass, distance of the centre of mass along the link, inertia about the parallel axis)."""
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        raise _Refusal(f"link {link.name!r} has no <inertial> (mass and inertia)")
    mass = float(inertial.mass)
    if not np.isfinite(mass) or mass <= 0:
        raise _Refusal(f"link {link.name!r} has mass {mass:g} kg; it must be positive")
    tensor = np.asarray(
        inertial.inertia if inertial.inertia is not None else np.zeros((3, 3)), dtype=float
    )
    if not np.all(np.isfinite(tensor)) or np.any(np.diag(tensor) < 0):
        raise _Refusal(
            f"link {link.name!r} has a negative inertia (ixx, iyy, izz = "
            f"{', '.join(f'{v:g}' for v in np.diag(tensor))} kg·m²)"
        )
    frame = _origin(inertial.origin)
    com = frame[:3, 3]
    com = com - (com @ axis) * axis
    lc = float(com @ direction)
    off = float(np.linalg.norm(com - lc * direction))
    if off > _TOL:
        raise _Refusal(
            f"the centre of mass of {link.name!r} is {off:g} m off the link's line; the model "
            "needs it on the line from joint to joint"
        )
    if lc < 0:
        raise _Refusal(
            f"the centre of mass of {link.name!r} is behind its joint (lc = {lc:g} m); "
            "allowed: on the link, lc >= 0"
        )
    rot = frame[:3, :3]
    about = float(axis @ (rot @ tensor @ rot.T) @ axis)
    if about < 0:
        raise _Refusal(f"link {link.name!r} has a negative inertia {about:g} kg·m² about its axis")
    return mass, lc, about


def _no_mass_beyond(joints: list[Any], links: Mapping[str, Any], link2: str, hand: str) -> None:
    """Refuse mass in the hand or in anything hanging from link 2 (the model has two bodies)."""
    children: dict[str, list[str]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j.child)
    todo = list(children.get(link2, []))
    while todo:
        name = todo.pop()
        link = links.get(name)
        inertial = link.inertial if link is not None else None
        if inertial is not None and inertial.mass is not None and float(inertial.mass) > 0:
            where = "the hand" if name == hand else "a link beyond link 2"
            raise _Refusal(
                f"{where} {name!r} carries {float(inertial.mass):g} kg; the model has two "
                f"bodies: put it into the inertial of {link2!r}"
            )
        todo.extend(children.get(name, []))
