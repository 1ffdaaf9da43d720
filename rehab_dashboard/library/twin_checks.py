"""What a recording must be for a limb to be fitted to it; a refusal in one line says why.

Refused (:class:`TwinError`): a non-finite sample, too few samples or too short a recording,
an arm that did not move or a torque that never changed, angles outside the exercise's range or
a range of motion far too small for it (angles in the wrong unit by 180/π, either way), and
recorded speeds that are not the rate of change of the recorded angles (the same).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.library.recording import Recording

__all__ = [
    "MIN_FIT_SAMPLES",
    "MIN_FIT_SECONDS",
    "Q_LIMIT",
    "Q_MIN_SPAN",
    "SPEED_RATIO",
    "TwinError",
    "check_for_fit",
]

MIN_FIT_SAMPLES = 50
"""The fewest samples a fit reads (and at least ten per parameter)."""
MIN_FIT_SECONDS = 0.5
"""The shortest recording a fit reads [s]: half a repetition of the exercise."""
Q_LIMIT = math.pi
"""Recorded angles must stay within ±this [rad]: the exercise's q_d spans ±1 rad."""
Q_MIN_SPAN = 0.2
"""Each joint must move through at least this [rad] (the exercise moves through 2 rad)."""
SPEED_RATIO = (0.5, 2.0)
"""Recorded q̇ over the rate of change of the recorded q, RMS against RMS, must lie here."""

_DEG = 180.0 / math.pi


class TwinError(ConfigError):
    """A recording a twin cannot be fitted to, or a fit asked for wrongly: one line says why."""


def _finite(rec: Recording) -> None:
    for rep in rec.repetitions:
        for name, x in (("t", rep.t[:, None]), ("q", rep.q), ("qdot", rep.qdot), ("F", rep.F)):
            bad = np.argwhere(~np.isfinite(x))
            if bad.size:
                i, j = (int(v) for v in bad[0])
                col = name if name == "t" else f"{name}{j + 1}"
                raise TwinError(
                    f"{rec.source}: line {rep.first_row + i}: {col} is {float(x[i, j])!r}; "
                    "allowed: finite numbers"
                )


def _unit_hint(kind: str, factor: float) -> str:
    if kind == "angle":
        unit = "deg" if factor > 1 else "rad"
        return (
            f"angles in {'degrees read as radians' if factor > 1 else 'radians read as degrees'}"
            f"? state the unit in the header (q1 [{unit}]) or --angle-unit {unit}"
        )
    unit = "deg/s" if factor > 1 else "rad/s"
    return (
        f"speeds in the wrong unit? state it in the header (qdot1 [{unit}]) or --speed-unit {unit}"
    )


def _angles(rec: Recording) -> None:
    for j in range(2):
        peak, where = 0.0, (rec.repetitions[0], 0)
        for rep in rec.repetitions:
            i = int(np.argmax(np.abs(rep.q[:, j])))
            if abs(rep.q[i, j]) > peak:
                peak, where = abs(float(rep.q[i, j])), (rep, i)
        if peak > Q_LIMIT:
            rep, i = where
            hint = f" ({_unit_hint('angle', _DEG)})" if peak / _DEG <= Q_LIMIT else ""
            raise TwinError(
                f"{rec.source}: line {rep.first_row + i}: q{j + 1} = {rep.q[i, j]:.4g} rad is "
                f"outside the exercise's range; allowed: within ±{Q_LIMIT:.4g} rad (q_d spans "
                f"±1 rad){hint}"
            )
        span = max(float(np.ptp(r.q[:, j])) for r in rec.repetitions)
        if span < Q_MIN_SPAN:
            hint = f" ({_unit_hint('angle', 1 / _DEG)})" if span * _DEG >= Q_MIN_SPAN else ""
            raise TwinError(
                f"{rec.source}: q{j + 1} moves through {span:.3g} rad where the exercise moves "
                f"through 2 rad; allowed: at least {Q_MIN_SPAN:g} rad{hint}"
            )


def _speeds(rec: Recording) -> None:
    if not rec.qdot_recorded:
        return
    for j in range(2):
        num = den = 0.0
        for rep in rec.repetitions:
            if rep.t.size < 3:
                continue
            rate = np.gradient(rep.q[:, j], rep.t)
            num += float(np.sum(rep.qdot[:, j] ** 2))
            den += float(np.sum(rate**2))
        if den <= 0:
            continue
        ratio = math.sqrt(num / den)
        lo, hi = SPEED_RATIO
        if not lo <= ratio <= hi:
            near = abs(math.log(ratio / _DEG)) < 0.3 or abs(math.log(ratio * _DEG)) < 0.3
            hint = f" ({_unit_hint('speed', ratio)})" if near else ""
            raise TwinError(
                f"{rec.source}: qdot{j + 1} is {ratio:.3g}× the rate of change of q{j + 1}; "
                f"allowed: {lo:g}–{hi:g}×{hint}"
            )


def check_for_fit(rec: Recording, keys: Sequence[str]) -> None:
    """Refuse (:class:`TwinError`, one line) a recording ``rec`` no limb can be fitted to, or
    too short for the ``keys`` to estimate."""
    _finite(rec)
    n = sum(rep.t.size for rep in rec.repetitions)
    need = max(MIN_FIT_SAMPLES, 10 * len(keys))
    if n < need:
        raise TwinError(
            f"{rec.source}: {n} samples; a fit of {len(keys)} parameters needs at least {need}"
        )
    seconds = sum(float(rep.t[-1] - rep.t[0]) for rep in rec.repetitions)
    if seconds < MIN_FIT_SECONDS:
        raise TwinError(
            f"{rec.source}: {seconds:.3g} s recorded; a fit needs at least {MIN_FIT_SECONDS:g} s "
            "(half a repetition of the exercise)"
        )
    angles = np.concatenate([rep.q for rep in rec.repetitions])
    if float(np.max(np.ptp(angles, axis=0))) < 1e-9:
        raise TwinError(
            f"{rec.source}: q1 and q2 never change (the arm did not move); a fit needs the "
            "exercise's movement"
        )
    forces = np.concatenate([rep.F for rep in rec.repetitions])
    if float(np.max(np.ptp(forces, axis=0))) < 1e-9:
        raise TwinError(
            f"{rec.source}: F1 and F2 never change ({forces[0, 0]:g}, {forces[0, 1]:g} N·m "
            "throughout): the torque holds nothing to fit the limb to"
        )
    _angles(rec)
    _speeds(rec)
