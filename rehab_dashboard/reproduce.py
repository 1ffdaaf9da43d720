"""The paper's section 4, measured: each claim beside the value this model gives and a verdict.

Both experiments of the paper's section 3 are run as the named scenarios
``paper-constant-force`` (figures 2–3) and ``paper-variable-force`` (figures 4–13), plus the law as
printed (``controller.law = printed``) for the theorem's claim of convergence. Verdicts:

- **reproduced**: the measured value meets the paper's within the stated tolerance;
- **ordering reproduced, value not**: ILIC beats the traditional controller (or the error falls
  over the iterations) as the paper says, but the numbers differ;
- **not reproduced**: not even the ordering holds.

The reason given for a difference is the one the design (``DESIGN.md``) works out; the design's
section 11 says plainly that the ordering reproduces and the paper's numbers do not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .config import Config
from .simulation import ControllerRun, SessionResult, run_session

__all__ = [
    "NOT_REPRODUCED",
    "ORDERING_ONLY",
    "REPRODUCED",
    "VERDICTS",
    "Claim",
    "Reproduction",
    "run_reproduction",
    "steady_state_error",
]

REPRODUCED = "reproduced"
ORDERING_ONLY = "ordering reproduced, value not"
NOT_REPRODUCED = "not reproduced"
VERDICTS = (REPRODUCED, ORDERING_ONLY, NOT_REPRODUCED)

STEADY_FROM = 0.5
"""The steady-state error is taken over t ≥ this [s] of the last iteration."""
ABOUT = 1.5
"""'About x' is met by values within a factor of this of x."""
BAND_TOLERANCE = 0.25
"""A force band '±x' is met within this fraction of x."""
FALLS_TO = 0.2
"""An error 'tends to zero' when its last iteration is at most this fraction of its first."""


@dataclass(frozen=True)
class Claim:
    """One claim of the paper's section 4 and what was measured."""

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


@dataclass(frozen=True)
class Reproduction:
    """The sessions run and the claims judged."""

    constant: SessionResult
    """``paper-constant-force`` (figures 2–3)."""
    variable: SessionResult
    """``paper-variable-force`` (figures 4–13)."""
    printed: SessionResult
    """``paper-variable-force`` with the law as printed."""
    undisturbed: SessionResult
    """``paper-variable-force`` with the disturbance off (to explain the speed error)."""
    claims: tuple[Claim, ...]


def steady_state_error(run: ControllerRun) -> float:
    """Mean |F_kd − F| over t ≥ 0.5 s of the last iteration, both joints [N·m]."""
    tr = run.iterations[-1].trace
    m = tr.t >= STEADY_FROM
    return float(np.mean(np.abs(tr.Fkd[m] - tr.F[m])))


def _last(run: ControllerRun, name: str) -> float | None:
    v = getattr(run.iterations[-1].metrics, name)
    return None if v is None or not math.isfinite(v) else float(v)


def _about(value: float | None, paper: float) -> bool:
    return value is not None and paper / ABOUT <= value <= paper * ABOUT


def _s(v: float | None, unit: str = "s", spec: str = ".3f") -> str:
    return "never settles" if v is None else f"{v:{spec}} {unit}"


def _verdict(values_met: bool, ordering: bool) -> str:
    if values_met and ordering:
        return REPRODUCED
    return ORDERING_ONLY if ordering else NOT_REPRODUCED


def _settling(c: SessionResult) -> Claim:
    il, im = _last(c.ilic, "settling_time"), _last(c.impedance, "settling_time")
    ordering = il is not None and (im is None or il < im)
    met = il is not None and il < 0.06 and _about(im, 0.09)
    return Claim(
        key="settling_time",
        figures="2–3",
        quantity="constant force: settling time (last entry into ±5 %)",
        paper="ILIC < 0.06 s; traditional ≈ 0.09 s",
        measured=f"ILIC {_s(il)} (k = 8); traditional {_s(im)}",
        tolerance=f"ILIC below 0.06 s; traditional within ×{ABOUT:g} of 0.09 s",
        verdict=_verdict(met, ordering),
        reason=(
            "The constant case starts at q̇1(0) = 0 while q̇_d1(0) = 2π, so the paper's resetting "
            "condition is broken and a start-up transient is unavoidable (design section 3); the "
            "traditional controller, with a fixed target and no learning, never settles."
        ),
        values={"ilic": il, "traditional": im},
    )


def _overshoot(c: SessionResult) -> Claim:
    il, im = _last(c.ilic, "overshoot_pct"), _last(c.impedance, "overshoot_pct")
    ordering = il is not None and (im is None or il < im)
    met = _about(il, 5.0) and _about(im, 20.0)
    return Claim(
        key="overshoot",
        figures="2–3",
        quantity="constant force: overshoot beyond the target",
        paper="ILIC ≈ 5 %; traditional ≈ 20 %",
        measured=f"ILIC {_s(il, '%', '.1f')} (k = 8); traditional {_s(im, '%', '.0f')}",
        tolerance=f"each within ×{ABOUT:g} of the paper's value",
        verdict=_verdict(met, ordering),
        reason=(
            "The learned feedforward removes the repeating part of the transient, hence the small "
            "ILIC overshoot; the traditional controller never settles (design section 11), and "
            "the paper gives no limb model, which sets these values (design section 4)."
        ),
        values={"ilic": il, "traditional": im},
    )


def _steady(c: SessionResult) -> Claim:
    il, im = steady_state_error(c.ilic), steady_state_error(c.impedance)
    ordering = il < im
    met = il <= FALLS_TO * im
    return Claim(
        key="steady_state_error",
        figures="2–3",
        quantity=f"constant force: steady-state error, mean |F_kd − F| for t ≥ {STEADY_FROM} s",
        paper="ILIC much smaller than traditional (no numbers)",
        measured=f"ILIC {il:.4f} N·m; traditional {im:.3f} N·m (k = 8)",
        tolerance=f"ILIC at most {FALLS_TO:g} × traditional",
        verdict=_verdict(met, ordering),
        reason="" if met else "The learned feedforward did not remove the steady error.",
        values={"ilic": il, "traditional": im},
    )


def _band(v: SessionResult) -> Claim:
    il, im = _last(v.ilic, "force_band"), _last(v.impedance, "force_band")
    ordering = il is not None and im is not None and il < im
    met = (
        il is not None
        and im is not None
        and abs(il - 0.03) <= BAND_TOLERANCE * 0.03
        and abs(im - 0.1) <= BAND_TOLERANCE * 0.1
    )
    return Claim(
        key="force_band",
        figures="7, 9",
        quantity="variable force: force error band max |F_kd − F| for t ≥ 0.1 s",
        paper="ILIC ±0.03 N (k = 8); traditional ±0.1 N",
        measured=f"ILIC ±{il:.3f} N·m (k = 8); traditional ±{im:.2f} N·m",
        tolerance=f"each within {BAND_TOLERANCE:.0%} of the paper's value",
        verdict=_verdict(met, ordering),
        reason=(
            "The error band mostly reflects the limb model, which the paper does not give: with a "
            "passive limb the band falls from 0.44 to 0.08 N·m as the limb stiffness goes from 10 "
            "to 300 N·m/rad (design section 11); the traditional band varies 0.5–1.4 over seeds."
        ),
        values={"ilic": il, "traditional": im},
    )


def _falls(run: ControllerRun, metric: str) -> tuple[float, float, bool, bool]:
    vals = run.metric(metric)
    first, last = float(vals[0]), float(vals[-1])
    return first, last, last < first, last <= FALLS_TO * first


def _convergence(v: SessionResult) -> Claim:
    first, last, falls, met = _falls(v.ilic, "force_rms")
    return Claim(
        key="force_convergence",
        figures="4–8",
        quantity="variable force: ILIC force error over the iterations",
        paper="large after one iteration, nearly zero at the eighth",
        measured=f"force error RMS {first:.3f} → {last:.4f} N·m (k = 1 → 8)",
        tolerance=f"k = 8 at most {FALLS_TO:g} × k = 1",
        verdict=_verdict(met, falls),
        reason="",
        values={"k1": first, "k8": last},
    )


def _position(v: SessionResult) -> Claim:
    first, last, falls, met = _falls(v.ilic, "position_rms")
    return Claim(
        key="position_convergence",
        figures="10–11",
        quantity="variable force: ILIC position error over the iterations",
        paper="tends to zero with the iterative learning",
        measured=f"position error RMS {first:.4f} → {last:.5f} rad (k = 1 → 8)",
        tolerance=f"k = 8 at most {FALLS_TO:g} × k = 1",
        verdict=_verdict(met, falls),
        reason="",
        values={"k1": first, "k8": last},
    )


def _speed(v: SessionResult, quiet: SessionResult) -> Claim:
    first, last, falls, met = _falls(v.ilic, "speed_rms")
    q_first, q_last, _, _ = _falls(quiet.ilic, "speed_rms")
    return Claim(
        key="speed_convergence",
        figures="12–13",
        quantity="variable force: ILIC speed error over the iterations",
        paper="tends to zero with the iterative learning",
        measured=(
            f"speed error RMS {first:.4f} → {last:.4f} rad/s (k = 1 → 8); "
            f"without the disturbance {q_first:.4f} → {q_last:.4f} rad/s"
        ),
        tolerance=f"k = 8 at most {FALLS_TO:g} × k = 1",
        verdict=_verdict(met, falls),
        reason=(
            ""
            if met
            else "Only the part of the error that repeats from one iteration to the next can be "
            "learned (the feedforward of repair R4, design section 7), and the disturbance is "
            "drawn afresh at every control step (design section 2): with it off the speed error "
            "falls further."
        ),
        values={"k1": first, "k8": last, "undisturbed_k1": q_first, "undisturbed_k8": q_last},
    )


def _printed(p: SessionResult) -> Claim:
    run = p.ilic
    rms = run.metric("force_rms")
    sigma = [float(np.max(it.trace.sigma)) for it in run.iterations]
    peak = run.metric("peak_torque")
    converges = not run.diverged and bool(rms[-1] <= FALLS_TO * rms[0])
    falls = not run.diverged and bool(rms[-1] < rms[0]) and bool(np.all(np.diff(rms[2:]) <= 0))
    k_last = len(run.iterations)
    return Claim(
        key="printed_law",
        figures="theorem (section 2.2.3)",
        quantity="the law as printed (eqs. 5–6: φ = sgn, s = ẇ) converges",
        paper="lim w = ẇ = 0 and q̃ → 0 as k → ∞",
        measured=(
            f"force error RMS {rms[0]:.3f} → {rms[-1]:.3f} N·m, max σ̂ {sigma[0]:.0f} → "
            f"{sigma[-1]:.0f}, peak |τ| {peak[0]:.0f} → {peak[-1]:.0f} N·m (k = 1 → {k_last})"
            + (f"; diverged at k = {run.diverged_at}" if run.diverged else "")
        ),
        tolerance=f"k = 8 at most {FALLS_TO:g} × k = 1 and the error never grows after k = 2",
        verdict=_verdict(converges, falls),
        reason=(
            "As printed, σ̂ only grows, the switching chatters at the 1 kHz control rate and the "
            "torques climb towards 10³ N·m; a boundary layer, a bound on σ̂, the sliding variable "
            "s = ẇ + λw and the time-indexed feedforward make it converge (design section 7)."
        ),
        values={
            "force_rms": [float(x) for x in rms],
            "sigma_max": sigma,
            "peak_torque": [float(x) for x in peak],
        },
    )


def run_reproduction() -> Reproduction:
    """Run the paper's experiments (seed 0) and judge every claim of its section 4."""
    constant = run_session(Config.from_scenario("paper-constant-force"))
    base = Config.from_scenario("paper-variable-force")
    variable = run_session(base)
    printed = run_session(base.with_overrides({"controller.law": "printed"}), ("ilic",))
    quiet = run_session(base.with_overrides({"disturbance.amplitude": 0.0}), ("ilic",))
    claims = (
        _settling(constant),
        _overshoot(constant),
        _steady(constant),
        _convergence(variable),
        _band(variable),
        _position(variable),
        _speed(variable, quiet),
        _printed(printed),
    )
    return Reproduction(constant, variable, printed, quiet, claims)
