"""A xacro robot file expanded to URDF with ``xacrodoc`` (no ROS installation needed).

``$(find PKG)`` resolves to the nearest folder above the file that is named PKG or holds a
``package.xml`` naming it (the layout of a ROS package checked out anywhere); ``$(arg NAME)``
takes ``robot.xacro_args`` (``NAME:=VALUE`` pairs, as xacro's command line takes them), else the
file's default. xacrodoc keeps its package table in one module, so expansions take turns.
"""

from __future__ import annotations

import re
import threading
from pathlib import Path

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.text import echo

__all__ = ["XACRO_SUFFIXES", "expand_xacro", "is_xacro", "xacro_args"]

XACRO_SUFFIXES = (".xacro",)
"""File names expanded as xacro (``arm.xacro``, ``arm.urdf.xacro``)."""

_LOCK = threading.Lock()
_FIND = re.compile(r"\$\(find\s+([^)\s]+)\s*\)")
_ARG = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*):=(.*)$")


def is_xacro(path: str | Path) -> bool:
    """Whether ``path`` names a xacro file (by its suffix)."""
    return str(path).lower().endswith(XACRO_SUFFIXES)


def xacro_args(text: str) -> dict[str, str]:
    """``robot.xacro_args`` as a mapping: ``"a:=1 b:=x"`` → ``{"a": "1", "b": "x"}``.

    Raises :class:`~rehab_dashboard.core.config.ConfigError` naming the pair that is not
    ``NAME:=VALUE``.

    Args:
        text: Space-separated ``NAME:=VALUE`` pairs (may be empty).
    """
    out = {}
    for pair in text.split():
        m = _ARG.match(pair)
        if m is None:
            raise ConfigError(
                f"robot.xacro_args: {echo(pair)} is not NAME:=VALUE; allowed: NAME:=VALUE pairs "
                "separated by spaces"
            )
        out[m.group(1)] = m.group(2)
    return out


def _package(name: str, start: Path) -> str | None:
    for folder in [start, *start.parents]:
        if folder.name == name:
            return str(folder)
        manifest = folder / "package.xml"
        if manifest.is_file() and f"<name>{name}</name>" in manifest.read_text(errors="replace"):
            return str(folder)
    return None


def expand_xacro(path: Path, text: str, args: str, error: type[ConfigError]) -> bytes:
    """The URDF that the xacro ``text`` (read from ``path``) expands to with ``args``.

    Raises ``error`` naming ``robot.urdf``, the file and xacro's reason, in one line.

    Args:
        path: The xacro file (its folder anchors includes and ``$(find ...)``).
        text: Its contents.
        args: ``robot.xacro_args`` (:func:`xacro_args`).
        error: The exception type raised on failure.
    """
    mappings = xacro_args(args)
    import xacro
    from xacrodoc import packages  # its import points xacro's $(find) at this table, not ROS

    found = {}
    for name in sorted(set(_FIND.findall(text))):
        where = _package(name, path.resolve().parent)
        if where is None:
            raise error(
                f"robot.urdf: {path}: xacro: package {name!r} of $(find {name}) not found; "
                f"allowed: a folder named {name} (or with a package.xml naming it) above the file"
            )
        found[name] = where
    with _LOCK:
        packages.update_package_cache(found)
        try:
            urdf = xacro.process_file(str(path), mappings=mappings).toxml()
        except Exception as exc:  # xacro raises many kinds: undefined names, bad includes
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise error(f"robot.urdf: {path}: xacro: {reason}") from None
    return urdf.encode("utf-8")
