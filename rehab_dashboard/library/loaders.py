"""Files named by config keys, turned into config values: ``robot.urdf`` and ``fuzzy.fis``.

The config holds values, never reads files. ``--set robot.urdf=PATH`` (and the dashboard's upload)
passes through :func:`expand_file_keys`, which reads the URDF (:mod:`rehab_dashboard.library.urdf`;
a ``.xacro`` expanded with ``robot.xacro_args``)
or the
MATLAB .fis (:mod:`rehab_dashboard.library.fis`) and puts the values it describes, with the path
recorded,
in place of the key. Keys set beside it win: ``--set robot.urdf=arm.urdf --set robot.m2=1.2``
takes the URDF's values but m2 = 1.2. An empty value clears the record and keeps the values.

A config or session file that has ``robot.urdf`` or ``fuzzy.fis`` already holds the values read
then; they are taken as they are and the file is not read again.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["FILE_KEYS", "expand_file_keys"]

FILE_KEYS = ("robot.urdf", "fuzzy.fis")
"""The config keys whose value names a file to read."""


def expand_file_keys(values: Mapping[str, Any]) -> dict[str, Any]:
    """The ``values`` ``{"group.key": value}`` with each ``robot.urdf`` / ``fuzzy.fis`` path
    replaced by the values read from that file (raises
    :class:`~rehab_dashboard.core.config.ConfigError`, one line)."""
    read: dict[str, Any] = {}
    for key in FILE_KEYS:
        path = values.get(key)
        if not isinstance(path, str) or not path.strip():
            continue
        if key == "robot.urdf":
            from rehab_dashboard.library.urdf import read_urdf

            args = values.get("robot.xacro_args")
            read.update(read_urdf(path.strip(), args if isinstance(args, str) else ""))
        else:
            from rehab_dashboard.library.fis import read_fis

            read.update(read_fis(path.strip()))
    rest = {k: v for k, v in values.items() if k not in read}
    return read | rest
