"""The CSV log format's vocabulary: column names, their units, and how to read a log.

The format itself is described in :mod:`rehab_dashboard.library.importer`; the reading is
:mod:`rehab_dashboard.library.csv_read`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from rehab_dashboard.core.config import ConfigError

__all__ = [
    "ALIASES",
    "ANGLE_UNITS",
    "COLUMN_KIND",
    "MAX_BYTES",
    "MIN_SAMPLES",
    "PAIRS",
    "RATE_TOLERANCE",
    "REQUIRED",
    "SPEED_UNITS",
    "TIME_UNITS",
    "TORQUE_UNITS",
    "CSVImportError",
    "ImportOptions",
    "canonical_name",
    "normal_unit",
    "split_header",
    "unit_factor",
]

MAX_BYTES = 50 * 1024 * 1024
"""The default size limit of an imported file [bytes]."""
MIN_SAMPLES = 10
"""The fewest samples a repetition may have."""
RATE_TOLERANCE = 0.01
"""A sampling step may differ from the median step of the first repetition by this fraction."""

TIME_UNITS = {"s": 1.0, "ms": 1e-3}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
SPEED_UNITS = {"rad/s": 1.0, "deg/s": math.pi / 180.0}
TORQUE_UNITS = {"N·m": 1.0, "N·cm": 1e-2, "N·mm": 1e-3}

REQUIRED = ("t", "q1", "q2", "F1", "F2")
"""The columns a log must have."""
PAIRS = (("qdot1", "qdot2"), ("Fkd1", "Fkd2"))
"""Optional columns that come in pairs: both or neither."""
COLUMN_KIND = {
    "t": "time",
    "q1": "angle",
    "q2": "angle",
    "qdot1": "speed",
    "qdot2": "speed",
    "F1": "torque",
    "F2": "torque",
    "Fkd1": "torque",
    "Fkd2": "torque",
}
"""The quantity of each signal column, which says the units it may be in."""
ALIASES = {
    "t": "t",
    "time": "t",
    "q1": "q1",
    "q2": "q2",
    "qdot1": "qdot1",
    "qdot2": "qdot2",
    "dq1": "qdot1",
    "dq2": "qdot2",
    "f1": "F1",
    "f2": "F2",
    "fkd1": "Fkd1",
    "fkd2": "Fkd2",
    "repetition": "repetition",
    "rep": "repetition",
    "k": "repetition",
    "iteration": "repetition",
}
"""The names a header may give a column (lower case, without blanks, ``_`` or ``-``)."""


def split_header(cell: str) -> tuple[str, str | None] | None:
    """The header ``cell`` ``name [unit]`` or ``name (unit)`` as ``(name, unit)`` (unit None when it
    states none), or None when the cell opens a bracket it does not close at its end.

    One pass over the cell: a header of any length costs time in proportion to it.
    """
    text = cell.strip()
    cut = min((i for i in (text.find("["), text.find("(")) if i >= 0), default=-1)
    if cut < 0:
        return text, None
    name, rest = text[:cut].rstrip(), text[cut + 1 :]
    if not rest.endswith(("]", ")")) or "]" in rest[:-1] or ")" in rest[:-1]:
        return None
    return name, rest[:-1].strip() or None


class CSVImportError(ConfigError):
    """A CSV log that cannot be imported; the message names the line and the column."""


@dataclass(frozen=True)
class ImportOptions:
    """How to read a log: units of columns whose header states none, and limits."""

    time_unit: str = "s"
    """``s`` or ``ms``."""
    angle_unit: str = "rad"
    """``rad`` or ``deg`` (for q)."""
    speed_unit: str | None = None
    """``rad/s`` or ``deg/s`` (for q̇); None: the angle unit per second."""
    torque_unit: str = "N·m"
    """``N·m``, ``N·cm`` or ``N·mm`` (for F and F_kd)."""
    period: float | None = None
    """Without a repetition column, cut the file into repetitions of this length [s]."""
    max_bytes: int = MAX_BYTES
    """Refuse larger files."""

    def __post_init__(self) -> None:
        unit_factor("time", self.time_unit, "--time-unit")
        unit_factor("angle", self.angle_unit, "--angle-unit")
        if self.speed_unit is not None:
            unit_factor("speed", self.speed_unit, "--speed-unit")
        unit_factor("torque", self.torque_unit, "--torque-unit")
        if self.period is not None and not (math.isfinite(self.period) and self.period > 0):
            raise CSVImportError(f"--period: {self.period!r} must be a positive number of seconds")
        if self.max_bytes <= 0:
            raise CSVImportError(f"--max-mb: {self.max_bytes!r} must be positive")

    def default_unit(self, kind: str) -> str:
        """The unit assumed for a column of ``kind`` (time, angle, speed, torque)."""
        if kind == "speed":
            return self.speed_unit or f"{self.angle_unit}/s"
        return {"time": self.time_unit, "angle": self.angle_unit, "torque": self.torque_unit}[kind]


def normal_unit(unit: str) -> str:
    """``unit`` as the unit tables spell it (``Nm`` → ``N·m``, ``°`` → ``deg``)."""
    u = unit.strip().replace(" ", "")
    for dot in ("*", ".", "⋅", "-"):
        u = u.replace(dot, "·")
    u = {"Nm": "N·m", "Ncm": "N·cm", "Nmm": "N·mm", "sec": "s", "degree": "deg", "°": "deg"}.get(
        u, u
    )
    return u.replace("°/s", "deg/s")


def unit_factor(kind: str, unit: str, where: str) -> float:
    """The factor to SI of ``unit`` for a ``kind`` of column (``time``, ``angle``, ``speed``,
    ``torque``); CSVImportError, naming the column ``where``, if not known."""
    table = {"time": TIME_UNITS, "angle": ANGLE_UNITS, "speed": SPEED_UNITS, "torque": TORQUE_UNITS}
    units = table[kind]
    u = normal_unit(unit)
    if u not in units:
        raise CSVImportError(
            f"{where}: {kind} unit {unit!r} is not known; allowed: {', '.join(units)}"
        )
    return units[u]


def canonical_name(name: str) -> str | None:
    """The column the header ``name`` gives (``q̇1``, ``dq1`` → ``qdot1``), or None if none."""
    n = name.strip().lower().replace("\u0307", "dot").replace("_", "").replace(" ", "")
    n = n.replace("-", "")
    return ALIASES.get(n)
