"""The verdict on the iteration on screen, in three lines a therapist reads: safety first, then how
well this patient is helped, then the comparison with traditional control.

:func:`verdict` is a pure function of a result, the iteration ``k`` and the controllers shown
(Controller ▸ Show); every number it quotes is one the summary card shows beside it, rounded as
the card rounds it:

1. **Safety** (design sections 7, 8, 10): each shown controller's peak motor torque |τ| against
   the safety flag ``session.torque_limit`` and the actuator limit ``robot.torque_max``, whether
   the run diverged, and the share of samples held at the actuator limit. ``alarm`` (red, and
   said first) when a peak passes the safety flag or a run diverged; ``caution`` when a peak
   comes within :data:`NEAR_LIMIT` of the flag or the motor spends time at its actuator limit.
2. **Help** (design section 10): how closely the first controller shown holds the interaction
   torque to its target (the force error band for t ≥ 0.1 s, as a share of the target's
   amplitude: :data:`CLOSE` and :data:`ROUGH` divide closely, roughly and loosely) and the arm
   to the exercise's path (position error RMS, in degrees), with the paper's figures of the same
   measure as the reference: the force bands of the variable-force experiment, the settling time
   of the constant-force one.
3. **Comparison**: the force and position errors and peak torque of each controller shown
   against the baseline's (:data:`~rehab_dashboard.core.controllers.BASELINE`, traditional
   control), as ratios; with the baseline or every other controller hidden, it says which is.

Each controller is named as its registry entry says (its label, its name in a sentence:
:class:`~rehab_dashboard.core.controllers.ControllerSpec`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from rehab_dashboard.core.controllers import BASELINE, CONTROLLER_SPECS, CONTROLLERS
from rehab_dashboard.core.simulation import IterationMetrics, SessionResult
from rehab_dashboard.reporting.reproduce.verdicts import PAPER_BAND, PAPER_SETTLING
from rehab_dashboard.reporting.style import run_name

__all__ = [
    "CLOSE",
    "NEAR_LIMIT",
    "ROUGH",
    "Level",
    "Verdict",
    "VerdictLine",
    "verdict",
]

Level = Literal["alarm", "caution", "ok", "info"]
"""How a line is drawn: red, orange, green, grey."""

NEAR_LIMIT = 0.8
"""A peak |τ| above this fraction of the safety flag is said to come close to it."""
CLOSE = 0.05
"""A force error band within this fraction of the target amplitude follows it closely."""
ROUGH = 0.20
"""... within this fraction, roughly; beyond it, loosely."""


@dataclass(frozen=True)
class VerdictLine:
    """One line of the verdict."""

    topic: Literal["safety", "help", "comparison"]
    level: Level
    text: str


@dataclass(frozen=True)
class Verdict:
    """The three lines, in the order they are read: safety, help, comparison."""

    lines: tuple[VerdictLine, VerdictLine, VerdictLine]

    @property
    def alarm(self) -> bool:
        """Whether the safety line is red."""
        return self.lines[0].level == "alarm"

    def line(self, topic: str) -> VerdictLine:
        """The line of ``topic`` (safety, help, comparison)."""
        return next(x for x in self.lines if x.topic == topic)


def _metrics(result: SessionResult, name: str, k: int) -> IterationMetrics | None:
    run = result.runs.get(name)
    if run is None or not 1 <= k <= len(run.iterations):
        return None
    return run.iterations[k - 1].metrics


def _ok(x: float | None) -> bool:
    return x is not None and math.isfinite(x)


def _and(parts: Sequence[str]) -> str:
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]


def _safety(result: SessionResult, k: int, names: Sequence[str]) -> VerdictLine:
    cfg = result.config
    flag, actuator = cfg.session.torque_limit, cfg.robot.torque_max
    alarms: list[str] = []
    cautions: list[str] = []
    peaks: list[str] = []
    for name in names:
        run, who = result.runs[name], run_name(name)
        if run.diverged_at is not None and run.diverged_at <= k:
            alarms.append(
                f"{who} diverged at iteration {run.diverged_at}: the motion ran away and the "
                "simulation stopped"
            )
            continue
        m = _metrics(result, name, k)
        if m is None:
            continue
        peak = m.peak_torque
        if not _ok(peak):
            alarms.append(f"{who}'s motor torque is not finite at iteration {k}")
            continue
        if peak > flag:
            unlimited = "; no actuator limit is set to stop it (robot.torque_max)"
            alarms.append(
                f"{who}'s peak motor torque is {peak:.1f} N·m, {peak / flag:.1f}× the "
                f"{flag:g} N·m safety flag (session.torque_limit)"
                + (unlimited if actuator is None else "")
            )
        elif peak > NEAR_LIMIT * flag:
            cautions.append(
                f"{who}'s peak motor torque is {peak:.1f} N·m, {100 * peak / flag:.0f} % of the "
                f"{flag:g} N·m safety flag (session.torque_limit)"
            )
        else:
            peaks.append(f"{who} {peak:.1f} N·m")
        if actuator is not None and m.saturation > 0:
            cautions.append(
                f"{who}'s motor is held at its {actuator:g} N·m actuator limit "
                f"(robot.torque_max) for {100 * m.saturation:.1f} % of the samples"
            )
    if alarms or cautions:
        level: Level = "alarm" if alarms else "caution"
        head = "Unsafe" if alarms else "Check"
        return VerdictLine("safety", level, f"{head}: {'; '.join(alarms + cautions)}.")
    limit = (
        f"the {actuator:g} N·m actuator limit is never reached"
        if actuator is not None
        else "no actuator limit is set (robot.torque_max)"
    )
    if not peaks:
        return VerdictLine("safety", "info", f"Safety: no iteration {k} to judge.")
    return VerdictLine(
        "safety",
        "ok",
        f"Safe: peak motor torque {_and(peaks)}, below the {flag:g} N·m safety flag; no "
        f"divergence; {limit}.",
    )


def _how_close(band: float, amplitude: float) -> str:
    share = band / amplitude if amplitude > 0 else math.inf
    if share <= CLOSE:
        return "closely"
    return "roughly" if share <= ROUGH else "loosely"


def _help(result: SessionResult, k: int, names: Sequence[str]) -> VerdictLine:
    name = next((n for n in names if _metrics(result, n, k) is not None), None)
    if name is None:
        return VerdictLine("help", "info", f"No completed iteration {k} to read.")
    m = _metrics(result, name, k)
    assert m is not None
    who, amp = run_name(name), m.target_amplitude
    band, pos = m.force_band, m.position_rms
    if not (_ok(band) and _ok(pos) and _ok(amp)):
        return VerdictLine("help", "info", f"{who}'s errors at iteration {k} are not finite.")
    how = _how_close(band, amp)
    share = band / amp if amp > 0 else math.inf
    level: Level = "ok" if how == "closely" else "caution"
    text = (
        f"Help: {who} holds the interaction torque {how} to the target, within ±{band:.3f} N·m "
        f"({100 * share:.0f} % of its {amp:.2f} N·m) after 0.1 s, and the arm "
        f"{math.degrees(pos):.2f}° ({pos:.4f} rad) RMS from the exercise's path"
    )
    if result.config.exercise.target == "sinusoidal" and name in PAPER_BAND:
        text += f" (paper, same measure: ±{PAPER_BAND[name]:g} N·m at iteration 8)"
    elif name in PAPER_SETTLING:
        settle = m.settling_time
        paper = PAPER_SETTLING[name]
        text += (
            f"; it settles within ±5 % after {settle:.2f} s (paper: {paper:g} s)"
            if _ok(settle)
            else f"; it does not settle within ±5 % of the target (paper: {paper:g} s)"
        )
    return VerdictLine("help", level, text + ".")


def _times(a: float, b: float, more: str, less: str) -> str:
    """``a`` against ``b`` in words: "5.2× smaller", "about the same"."""
    if not (_ok(a) and _ok(b)) or a <= 0 or b <= 0:
        return "not comparable"
    r = a / b
    if 1 / 1.05 <= r <= 1.05:
        return "about the same"
    return f"{r:.1f}× {more}" if r > 1 else f"{1 / r:.1f}× {less}"


def _against(who: str, il: IterationMetrics, im: IterationMetrics) -> str:
    """One controller's errors and peak torque (``il``) against the baseline's (``im``)."""
    force = _times(im.force_rms, il.force_rms, "smaller", "larger")
    position = _times(im.position_rms, il.position_rms, "smaller", "larger")
    torque = _times(il.peak_torque, im.peak_torque, "larger", "smaller")
    return (
        f"{who}'s torque error is {force} "
        f"({il.force_rms:.3f} vs {im.force_rms:.3f} N·m RMS), its position error {position} "
        f"({il.position_rms:.4f} vs {im.position_rms:.4f} rad), its peak motor torque "
        f"{torque} ({il.peak_torque:.1f} vs {im.peak_torque:.1f} N·m)"
    )


def _comparison(result: SessionResult, k: int, names: Sequence[str]) -> VerdictLine:
    others = [n for n in names if n != BASELINE]
    if BASELINE not in names or not others:
        first = next(n for n in CONTROLLERS if n != BASELINE)
        pair = {others[0] if others else first, BASELINE}
        hidden = CONTROLLER_SPECS[BASELINE if others else first].prose
        if not pair <= set(result.runs):
            return VerdictLine("comparison", "info", f"No run of {hidden} to compare with.")
        return VerdictLine(
            "comparison",
            "info",
            f"Comparison: {hidden} is hidden (Controller ▸ Show: both, to compare).",
        )
    im = _metrics(result, BASELINE, k)
    rows = [(n, _metrics(result, n, k)) for n in others]
    if im is None or any(m is None for _, m in rows):
        every = "both controllers" if len(names) == 2 else "every controller shown"
        return VerdictLine("comparison", "info", f"Iteration {k} did not complete for {every}.")
    parts = [_against(CONTROLLER_SPECS[n].prose, m, im) for n, m in rows if m is not None]
    return VerdictLine(
        "comparison", "info", f"Against {CONTROLLER_SPECS[BASELINE].prose}: {'; '.join(parts)}."
    )


def verdict(result: SessionResult, k: int, controllers: Sequence[str]) -> Verdict:
    """The verdict on iteration ``k`` of ``result`` for the ``controllers`` shown (see the module
    docstring); every number quoted is one of the iteration's measures (design section 10).

    Args:
        result: the session on screen.
        k: the iteration on screen (1-based).
        controllers: the controllers shown (Controller ▸ Show: all of
            :data:`~rehab_dashboard.core.controllers.CONTROLLERS` or one).
    """
    names = [n for n in CONTROLLERS if n in controllers and n in result.runs]
    return Verdict((_safety(result, k, names), _help(result, k, names),
                    _comparison(result, k, names)))  # fmt: skip
