"""The vocabulary of a reproduction: the paper, the verdicts and tolerances, a :class:`Claim`,
and the measures the claims share.

The claims themselves are in :mod:`~rehab_dashboard.reporting.reproduce.constant`,
:mod:`~rehab_dashboard.reporting.reproduce.variable`,
:mod:`~rehab_dashboard.reporting.reproduce.theorem` and
:mod:`~rehab_dashboard.reporting.reproduce.checks`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rehab_dashboard.core.dynamics import mass, robot_array
from rehab_dashboard.core.simulation import ControllerRun, SessionResult
from rehab_dashboard.core.words import agree, numbered

__all__ = [
    "ABOUT",
    "BAND_TOLERANCE",
    "CAUGHT_UP",
    "CHECK_VERDICTS",
    "EARLY",
    "FALLS_TO",
    "LIMIT_RMS_TOLERANCE",
    "MET",
    "MONOTONE_RTOL",
    "NOT_MET",
    "NOT_REPRODUCED",
    "ORDERING_ONLY",
    "PAPER",
    "PAPER_BAND",
    "PAPER_OVERSHOOT",
    "PAPER_SETTLING",
    "PEAK_FLAT",
    "REPRODUCED",
    "STEADY_FROM",
    "TORQUE_LIMIT",
    "VERDICTS",
    "Claim",
    "about",
    "energy_share",
    "k_last",
    "last_value",
    "series",
    "settled_count",
    "shown",
    "start_error",
    "start_sentence",
    "steady_state_error",
    "summary",
    "verdict_of",
]

PAPER = {
    "title": "Iterative Learning Impedance Control Based on Physical Recovery Condition Elevation",
    "authors": None,
    "venue": None,
}
"""The paper reproduced. The text this package follows gives the title only: its authors and its
venue are not in it, so they are left unknown (None) rather than guessed."""

PAPER_BAND = {"ilic": 0.03, "impedance": 0.1}
"""The paper's force error bands at k = 8 of the variable-force experiment (figures 7, 9) [N·m]:
±0.03 for ILIC, ±0.1 for traditional impedance control."""
PAPER_SETTLING = {"ilic": 0.06, "impedance": 0.09}
"""The paper's settling times of the constant-force experiment (figures 2–3) [s]: ILIC below
0.06, traditional about 0.09."""
PAPER_OVERSHOOT = {"ilic": 5.0, "impedance": 20.0}
"""The paper's overshoots of the constant-force experiment (figures 2–3) [%]: about 5 and 20."""

REPRODUCED = "reproduced"
ORDERING_ONLY = "ordering reproduced, value not"
NOT_REPRODUCED = "not reproduced"
VERDICTS = (REPRODUCED, ORDERING_ONLY, NOT_REPRODUCED)
MET, NOT_MET = "met", "not met"
CHECK_VERDICTS = (MET, NOT_MET)

STEADY_FROM = 0.5
"""The steady-state error is taken over t ≥ this [s] of the last iteration."""
ABOUT = 1.5
"""'About x' is met by values within a factor of this of x."""
BAND_TOLERANCE = 0.25
"""A force band '±x' is met within this fraction of x."""
FALLS_TO = 0.2
"""An error 'tends to zero' when its last iteration is at most this fraction of its first."""
MONOTONE_RTOL = 1e-6
"""E_k 'does not grow' when E_{k+1} ≤ (1 + this) E_k at every k."""
EARLY = 0.1
"""The start-up window [s] whose share of E_k the energy claim reports."""
TORQUE_LIMIT = 60.0
"""The actuator limit of the check of the constant case [N·m]."""
LIMIT_RMS_TOLERANCE = 0.25
"""With the limit, the last force RMS is within this fraction of the unlimited one (the aim)."""
CAUGHT_UP = 0.5
"""Joint 1 has caught up with the desired speed when its speed error is below this [rad/s]."""
PEAK_FLAT = 0.10
"""The bumpless start keeps ILIC's last peak |τ| within this fraction of the first."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper's section 4 (or one check of this model) and what was measured."""

    key: str
    figures: str
    quantity: str
    paper: str
    measured: str
    tolerance: str
    verdict: str
    reason: str
    values: dict[str, Any] = field(default_factory=dict)
    """The measured numbers (JSON-ready)."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON form written by ``reproduce``."""
        return {
            "key": self.key,
            "figures": self.figures,
            "quantity": self.quantity,
            "paper": self.paper,
            "measured": self.measured,
            "tolerance": self.tolerance,
            "verdict": self.verdict,
            "reason": self.reason,
            "values": self.values,
        }


def steady_state_error(run: ControllerRun) -> float:
    """Mean |F_kd − F| over t ≥ 0.5 s of the last iteration, both joints [N·m]."""
    tr = run.iterations[-1].trace
    m = tr.t >= STEADY_FROM
    return float(np.mean(np.abs(tr.Fkd[m] - tr.F[m])))


def energy_share(result: SessionResult, run: ControllerRun, k: int, until: float) -> float:
    """The fraction of E_k accumulated over t < ``until`` in iteration k, from its traces.

    The integrand ½(wᵀK_P w + ẇᵀM(q)ẇ) is that of the kernel's E_k (M at the measured q).
    """
    tr = run.iterations[k - 1].trace
    kp = result.config.controller.kp
    p = robot_array(result.config.robot)
    m11, m12, m22 = np.array([mass(float(q2), p) for q2 in tr.q[:, 1]]).T
    w, wd = tr.w, tr.wdot
    dens = 0.5 * (
        kp * (w**2).sum(axis=1)
        + m11 * wd[:, 0] ** 2
        + 2.0 * m12 * wd[:, 0] * wd[:, 1]
        + m22 * wd[:, 1] ** 2
    )
    total = float(dens.sum())
    return float(dens[tr.t < until].sum()) / total if total > 0 else math.nan


def last_value(run: ControllerRun, name: str) -> float | None:
    """A metric of the run's last iteration, None when not finite."""
    v = getattr(run.iterations[-1].metrics, name)
    return None if v is None or not math.isfinite(v) else float(v)


def k_last(run: ControllerRun) -> int:
    """The number of the run's last iteration."""
    return run.iterations[-1].k


def about(value: float | None, paper: float) -> bool:
    """Whether ``value`` is 'about' the paper's (within a factor :data:`ABOUT`)."""
    return value is not None and paper / ABOUT <= value <= paper * ABOUT


def shown(v: float | None, unit: str = "s", spec: str = ".3f") -> str:
    """A settling time (or another value) as printed in a claim; None never settles."""
    return "never settles" if v is None else f"{v:{spec}} {unit}"


def verdict_of(values_met: bool, ordering: bool) -> str:
    """The verdict: reproduced, ordering reproduced only, or not reproduced."""
    if values_met and ordering:
        return REPRODUCED
    return ORDERING_ONLY if ordering else NOT_REPRODUCED


def series(vals: np.ndarray, spec: str) -> str:
    """Values as a comma-separated list."""
    return ", ".join(format(float(v), spec) for v in vals)


def settled_count(run: ControllerRun) -> int:
    """The iterations of a run that settled."""
    return sum(m.settling_time is not None for m in run.metrics)


def start_error(c: SessionResult) -> tuple[float, float]:
    """(q̇1(0), q̇_d1(0)) of the first ILIC iteration [rad/s]."""
    tr = c.ilic.iterations[0].trace
    return float(tr.qdot[0, 0]), float(tr.qd_dot[0, 0])


def start_sentence(c: SessionResult) -> str:
    """The sentence on how the iterations start against the desired speed."""
    v, vd = start_error(c)
    if abs(v - vd) < 1e-9:
        return f"Every iteration starts on the desired speed (q̇1(0) = {v:.3f} rad/s)."
    return (
        f"Every iteration starts at q̇1(0) = {v:.3f} rad/s while q̇_d1(0) = {vd:.3f} rad/s: the "
        "paper's resetting condition is broken, and this start-up error repeats whatever is "
        "learned."
    )


def summary(claims: tuple[Claim, ...]) -> str:
    """One sentence derived from the verdicts of the paper's claims."""
    n = {v: [c.key for c in claims if c.verdict == v] for v in VERDICTS}
    good, order, bad = (len(n[v]) for v in (REPRODUCED, ORDERING_ONLY, NOT_REPRODUCED))
    parts = [f"{good} of {numbered(len(claims), 'claim')} {agree(good, 'reproduces', 'reproduce')}"]
    if order:
        verb = agree(order, "reproduces", "reproduce")
        parts.append(f"{order} {verb} in ordering but not in value")
    if bad:
        parts.append(f"{bad} {agree(bad, 'does', 'do')} not ({', '.join(n[NOT_REPRODUCED])})")
    return "; ".join(parts) + "."
