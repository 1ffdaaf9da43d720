"""The robot as URDF: a user's two-link arm read into the ``robot.*`` parameters.

:func:`urdf_values` parses a URDF with ``yourdfpy`` and returns the values of the model of paper
section 3 (eq. 4; design sections 2 and 2a) it describes, through
:func:`~rehab_dashboard.library.urdf_arm.read_arm`:

* ``robot.m1 m2 l1 lc1 lc2 I1 I2``: each body's mass (every link fixed to a moving joint's child
  counts), link 1's length (shoulder axis to elbow axis), each centre of mass along its link
  and the inertia about the axis through it parallel to the joint axis;
* ``robot.l2``: to the hand, a frame fixed on link 2's line (a leaf link, or Drake's
  ``<frame>``), else the far end of link 2's box, cylinder or sphere shapes, else not set (the
  config's value stays; the dynamics do not need it);
* ``robot.gravity_tilt`` β, ``robot.joint_offsets`` φ and ``robot.joint_signs`` s: where the
  plane of motion lies (gravity g·cos β in it) and how the file's joint angles map onto the
  model's, q = s·q_file + φ. Fixed joints above the shoulder (a mount under ``world``, turned or
  not) are composed; gravity acts along −z of the root link, as in ROS and MuJoCo.

``continuous`` joints are revolute joints without limits (the model reads no limits). What the
file rounds is taken as exact and logged as one warning line; what goes beyond the tolerances,
and anything else the model cannot be (a third moving joint, a prismatic one, axes not
parallel), is refused with one line naming the joint or link. A ``.xacro`` file is expanded
first (:mod:`~rehab_dashboard.library.urdf_xacro`, with ``robot.xacro_args``).

``robot.urdf`` records the file the values came from (its absolute path). Reading is the I/O
layer's job (:mod:`rehab_dashboard.library.loaders`); the config holds the values.
"""

from __future__ import annotations

import contextlib
import io
import logging
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.library.files import check_path, read_regular
from rehab_dashboard.library.urdf_arm import ArmReading, Refusal, read_arm
from rehab_dashboard.library.urdf_meshes import mesh_resolver
from rehab_dashboard.library.urdf_xacro import expand_xacro, is_xacro

__all__ = [
    "DEFAULT_URDF",
    "MAX_SHAPES",
    "MAX_URDF_BYTES",
    "ArmModel",
    "UrdfError",
    "load_arm_model",
    "read_description",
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
_XACRO_NS = "ros.org/wiki/xacro"
"""Elements in this namespace (``<xacro:property>``, ``<xacro:macro>``) are xacro's."""


class UrdfError(ConfigError):
    """A URDF that does not describe the planar two-link arm; the message says why."""


def read_description(path: str | Path, xacro_args: str = "") -> bytes:
    """The URDF text of the file at ``path``: as it is, or expanded when it is a ``.xacro``
    (with ``xacro_args``, ``robot.xacro_args``'s ``NAME:=VALUE`` pairs).

    Args:
        path: The URDF or xacro file.
        xacro_args: The xacro arguments (ignored for a URDF).
    """
    p = check_path(path, "robot.urdf", UrdfError)
    data = read_regular(p, MAX_URDF_BYTES, "robot.urdf: file", UrdfError)
    if not is_xacro(p):
        return data
    text = data.decode("utf-8", errors="replace")
    return expand_xacro(p, text, xacro_args, UrdfError)


def read_urdf(path: str | Path, xacro_args: str = "") -> dict[str, Any]:
    """The ``robot.*`` values of the URDF (or xacro) file at ``path``, with ``robot.urdf`` set to
    it (and ``robot.xacro_args`` to ``xacro_args`` for a xacro).

    Args:
        path: The URDF or xacro file.
        xacro_args: ``robot.xacro_args``, the arguments a xacro is expanded with.
    """
    data = read_description(path, xacro_args)
    values = urdf_values(data, source=str(path))
    values["robot.urdf"] = str(Path(path).resolve())
    if is_xacro(path):
        values["robot.xacro_args"] = xacro_args
    return values


def urdf_values(data: bytes, *, source: str = "URDF") -> dict[str, Any]:
    """The ``robot.*`` values (masses, lengths, centres of mass, inertias, the plane's tilt and
    the joints' offsets and senses) of a URDF text; what was rounded, ignored or chosen is
    logged in one warning line, and where l2 came from in another (an info line when the file
    marks the hand).

    Raises :class:`UrdfError` naming ``robot.urdf``, the ``source`` and the reason; a text over
    :data:`MAX_URDF_BYTES` is refused before it is parsed.

    Design section 2a.

    Args:
        data: The URDF text.
        source: The file's name, for messages.
    """
    reading = _reading(data, source)
    level = logging.INFO if "hand frame" in reading.l2_source else logging.WARNING
    log.log(level, "robot.urdf: %s: %s", source, reading.l2_source)
    if reading.notes:
        log.warning("robot.urdf: %s: rounded or ignored: %s", source, "; ".join(reading.notes))
    return dict(reading.values)


def _reading(data: bytes, source: str) -> ArmReading:
    if len(data) > MAX_URDF_BYTES:
        raise UrdfError(
            f"robot.urdf: {source}: {len(data) / 2**20:.1f} MB; allowed: at most "
            f"{MAX_URDF_BYTES / 2**20:g} MB"
        )
    robot, frames = _parse(data, source)
    try:
        return read_arm(robot, frames)
    except Refusal as exc:
        raise UrdfError(f"robot.urdf: {source}: {exc}") from None


@dataclass(frozen=True)
class ArmModel:
    """A checked URDF ready to draw: the yourdfpy model and where its shoulder goes."""

    urdf: Any
    """The yourdfpy model, with its scene graph."""
    rotation: np.ndarray
    """Turns the URDF's root frame so that the model's horizontal in the plane of motion is +x,
    the shoulder's axis −y and the plane's up +z (the scene's convention), ``(3, 3)``."""
    shoulder: np.ndarray
    """The shoulder joint's position in the base frame, ``(3,)`` [m]."""
    joints: tuple[str, str]
    """The names of (shoulder, elbow)."""
    offsets: tuple[float, float] = (0.0, 0.0)
    """The joints' offsets φ: q_file = s·(q − φ) (design section 2a) [rad]."""
    signs: tuple[float, float] = (1.0, 1.0)
    """The joints' senses s (+1 or −1) in that mapping."""


def load_arm_model(data: bytes, *, source: str = "URDF", mesh_dir: str = "") -> ArmModel:
    """:func:`urdf_values`' checks, then the model with its scene graph for drawing; meshes are
    read only from ``mesh_dir`` (:func:`mesh_resolver`; none for an upload).

    Args:
        data: The URDF text (a xacro expanded already, :func:`read_description`).
        source: The file's name, for messages.
        mesh_dir: The folder meshes are read from (empty: none).
    """
    reading = _reading(data, source)
    robot, _ = _parse(data, source)
    shapes = sum(len(link.visuals or ()) for link in robot.links)
    if shapes > MAX_SHAPES:
        raise UrdfError(
            f"robot.urdf: {source}: {shapes} visual shapes to draw; allowed: at most {MAX_SHAPES}"
        )
    import yourdfpy

    with _quiet():
        try:
            model = yourdfpy.URDF(
                robot=robot,
                build_scene_graph=True,
                load_meshes=True,
                filename_handler=mesh_resolver(mesh_dir),
            )
        except Exception as exc:  # a geometry or colour trimesh cannot build
            raise UrdfError(f"robot.urdf: {source}: cannot be drawn: {exc}") from None
    offsets = reading.values["robot.joint_offsets"]
    signs = reading.values["robot.joint_signs"]
    return ArmModel(model, reading.rotation, reading.shoulder, reading.joints,
                    (float(offsets[0]), float(offsets[1])),
                    (float(signs[0]), float(signs[1])))  # fmt: skip


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """yourdfpy logs and warns about what it skips; the checks here say what matters."""
    logger = logging.getLogger("yourdfpy")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            yield
    finally:
        logger.setLevel(level)


def _parse(data: bytes, source: str) -> tuple[Any, list[tuple[str, str, np.ndarray]]]:
    """yourdfpy's robot of a URDF text, and its Drake ``<frame>`` elements (name, link, pose).

    A default XML namespace (Drake's ``xmlns="http://drake.mit.edu"``) is dropped; a link that
    joints name but the file never declares (``world``) is declared, empty."""
    from lxml import etree

    try:
        root = etree.fromstring(data, parser=etree.XMLParser(resolve_entities=False))
    except etree.XMLSyntaxError as exc:
        raise UrdfError(f"robot.urdf: {source}: not well-formed XML: {exc}") from None
    for el in root.iter():
        if not isinstance(el.tag, str):
            continue
        if el.tag.startswith("{"):
            namespace, _, local = el.tag[1:].partition("}")
            if _XACRO_NS in namespace:
                raise UrdfError(
                    f"robot.urdf: {source}: holds xacro elements (<xacro:{local}>); allowed: "
                    "a URDF, or a .xacro file given by its path (it is expanded)"
                )
            el.tag = local
    if root.tag != "robot":
        raise UrdfError(f"robot.urdf: {source}: the root element is <{root.tag}>, not <robot>")
    etree.cleanup_namespaces(root)
    declared = {el.get("name") for el in root.findall("link")}
    for parent in root.findall("joint/parent"):
        name = parent.get("link")
        if name and name not in declared:
            etree.SubElement(root, "link", name=name)
            declared.add(name)
    frames = []
    for el in root.findall("frame"):
        import trimesh.transformations as tra

        try:
            xyz = [float(v) for v in (el.get("xyz") or "0 0 0").split()]
            rpy = [float(v) for v in (el.get("rpy") or "0 0 0").split()]
            pose = tra.compose_matrix(translate=xyz, angles=rpy)
        except ValueError:
            raise UrdfError(
                f"robot.urdf: {source}: frame {el.get('name')!r}: xyz and rpy are not 3 numbers "
                "each"
            ) from None
        frames.append((str(el.get("name")), str(el.get("link")), pose))
        root.remove(el)
    import yourdfpy

    with _quiet():
        try:
            urdf = yourdfpy.URDF.load(
                io.BytesIO(etree.tostring(root)),
                build_scene_graph=False,
                load_meshes=False,
                mesh_dir="",
            )
        except Exception as exc:  # yourdfpy raises many kinds on malformed elements
            raise UrdfError(f"robot.urdf: {source}: not a readable URDF: {exc}") from None
    return urdf.robot, frames
