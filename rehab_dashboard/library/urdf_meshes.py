"""The meshes a URDF names, resolved for drawing only inside a folder the person serving chose.

A URDF's ``<mesh filename="...">`` can name any file on the machine (``/etc/passwd``,
``/proc/self/environ``, another user's model); yourdfpy's own lookup tries the name as given,
relative to the folder, and relative to each parent folder. :func:`mesh_resolver` is the one
lookup the package uses instead.
"""

from __future__ import annotations

import logging
import os
import stat
from collections.abc import Callable

__all__ = ["MAX_MESH_BYTES", "MESH_SUFFIXES", "mesh_resolver"]

log = logging.getLogger(__name__)

MAX_MESH_BYTES = 32 * 2**20
"""The largest mesh file read for drawing a URDF (32 MB)."""
MESH_SUFFIXES = (".stl", ".ply", ".off")
"""The mesh formats drawn: ones that cannot refer to other files (OBJ materials, COLLADA and glTF
can name any file on the machine, so they are not read)."""


def mesh_resolver(mesh_dir: str | None) -> Callable[[str], str]:
    """yourdfpy's filename handler for the meshes a URDF names: a mesh resolves only to a regular
    file inside ``mesh_dir`` (symbolic links followed, so a link out of it is refused), of a
    format in :data:`MESH_SUFFIXES` and at most :data:`MAX_MESH_BYTES`; anything else (an
    absolute path elsewhere, ``../``, ``/proc/self/environ``) resolves to nothing and is not
    read. ``package://PKG/rest`` is looked up as ``PKG/rest`` and ``rest`` in ``mesh_dir``. With
    no ``mesh_dir`` (an upload) nothing resolves."""
    root = os.path.realpath(mesh_dir) if mesh_dir else None

    def resolve(fname: str) -> str:
        if root is None or not isinstance(fname, str) or "\x00" in fname:
            return ""
        name = fname.removeprefix("file://")
        names = [name]
        if name.startswith("package://"):
            rest = name.removeprefix("package://")
            names = [rest, rest.partition("/")[2]]
        for candidate in names:
            real = os.path.realpath(os.path.join(root, candidate))
            if os.path.commonpath([root, real]) != root:
                continue
            if not real.lower().endswith(MESH_SUFFIXES):
                continue
            try:
                st = os.stat(real)
            except OSError:
                continue
            if stat.S_ISREG(st.st_mode) and st.st_size <= MAX_MESH_BYTES:
                return real
        log.info("mesh %r is not drawn: not a file of %s inside the URDF's folder", fname, root)
        return ""

    return resolve
