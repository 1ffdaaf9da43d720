"""The paper's claims on the variable-force experiment (figures 4–13): the force error band
and the convergence of the force, position and speed errors."""

from __future__ import annotations

from rehab_dashboard.core.simulation import ControllerRun, SessionResult
from rehab_dashboard.reporting.reproduce.verdicts import (
    BAND_TOLERANCE,
    FALLS_TO,
    PAPER_BAND,
    Claim,
    k_last,
    last_value,
    verdict_of,
)

__all__ = ["band", "band_quiet", "convergence", "position", "speed"]


_PI, _PM = PAPER_BAND["ilic"], PAPER_BAND["impedance"]
_PAPER_TEXT = f"ILIC ±{_PI:g} N (k = 8); traditional ±{_PM:g} N"


def _band_met(il: float | None, im: float | None) -> tuple[bool, bool]:
    ordering = il is not None and im is not None and il < im
    met = (
        il is not None
        and im is not None
        and abs(il - _PI) <= BAND_TOLERANCE * _PI
        and abs(im - _PM) <= BAND_TOLERANCE * _PM
    )
    return met, ordering


def band(v: SessionResult, quiet: SessionResult) -> Claim:
    """Variable force: the force error band of both controllers (figures 7, 9)."""
    il, im = last_value(v.ilic, "force_band"), last_value(v.impedance, "force_band")
    qi, qm = last_value(quiet.ilic, "force_band"), last_value(quiet.impedance, "force_band")
    met, ordering = _band_met(il, im)
    k = k_last(v.ilic)
    reason = ""
    if not met and qi is not None and qm is not None and il is not None and im is not None:
        reason = (
            f"With the disturbance off the k = {k} band is ILIC ±{qi:.3f} N·m and traditional "
            f"±{qm:.3f} N·m, so {1 - qi / il:.0%} of ILIC's band and {1 - qm / im:.0%} of the "
            "traditional one come from the disturbance drawn afresh at every 1 ms control step."
        )
    return Claim(
        key="force_band",
        figures="7, 9",
        quantity="variable force: force error band max |F_kd − F| for t ≥ 0.1 s",
        paper=_PAPER_TEXT,
        measured=f"ILIC ±{il:.3f} N·m (k = {k}); traditional ±{im:.3f} N·m",
        tolerance=f"each within {BAND_TOLERANCE:.0%} of the paper's value",
        verdict=verdict_of(met, ordering),
        reason=reason,
        values={"k": k, "ilic": il, "traditional": im},
    )


def band_quiet(quiet: SessionResult) -> Claim:
    """Variable force, disturbance off: the force error band (figures 7, 9)."""
    il, im = last_value(quiet.ilic, "force_band"), last_value(quiet.impedance, "force_band")
    met, ordering = _band_met(il, im)
    within = il is not None and im is not None and il <= _PI and im <= _PM
    k = k_last(quiet.ilic)
    reason = ""
    if not met:
        reason = (
            f"Both bands are inside the paper's figures (ILIC ±{il:.3f} ≤ ±{_PI:g}, traditional "
            f"±{im:.3f} ≤ ±{_PM:g} N·m) but not within {BAND_TOLERANCE:.0%} of them."
            if within
            else "Without the disturbance the bands still differ from the paper's."
        )
    return Claim(
        key="force_band_undisturbed",
        figures="7, 9",
        quantity="variable force, disturbance off: force error band for t ≥ 0.1 s",
        paper=_PAPER_TEXT,
        measured=f"ILIC ±{il:.3f} N·m (k = {k}); traditional ±{im:.3f} N·m",
        tolerance=f"each within {BAND_TOLERANCE:.0%} of the paper's value",
        verdict=verdict_of(met, ordering),
        reason=reason,
        values={"k": k, "ilic": il, "traditional": im, "inside_paper_figures": within},
    )


def _falls(run: ControllerRun, metric: str) -> tuple[float, float, bool, bool]:
    vals = run.metric(metric)
    first, last = float(vals[0]), float(vals[-1])
    return first, last, last < first, last <= FALLS_TO * first


def convergence(v: SessionResult) -> Claim:
    """Variable force: ILIC's force error over the iterations (figures 4–8)."""
    first, last, falls, met = _falls(v.ilic, "force_rms")
    k = k_last(v.ilic)
    return Claim(
        key="force_convergence",
        figures="4–8",
        quantity="variable force: ILIC force error over the iterations",
        paper="large after one iteration, nearly zero at the eighth",
        measured=f"force error RMS {first:.3f} → {last:.4f} N·m (k = 1 → {k})",
        tolerance=f"k = {k} at most {FALLS_TO:g} × k = 1",
        verdict=verdict_of(met, falls),
        reason="" if met else f"The error at k = {k} is {last / first:.2f} × that at k = 1.",
        values={
            "k": k,
            "k1": first,
            "last": last,
            "force_rms": list(map(float, v.ilic.metric("force_rms"))),
        },
    )


def position(v: SessionResult) -> Claim:
    """Variable force: ILIC's position error over the iterations (figures 10–11)."""
    first, last, falls, met = _falls(v.ilic, "position_rms")
    k = k_last(v.ilic)
    return Claim(
        key="position_convergence",
        figures="10–11",
        quantity="variable force: ILIC position error over the iterations",
        paper="tends to zero with the iterative learning",
        measured=f"position error RMS {first:.4f} → {last:.5f} rad (k = 1 → {k})",
        tolerance=f"k = {k} at most {FALLS_TO:g} × k = 1",
        verdict=verdict_of(met, falls),
        reason="" if met else f"The error at k = {k} is {last / first:.2f} × that at k = 1.",
        values={"k": k, "k1": first, "last": last},
    )


def speed(v: SessionResult, quiet: SessionResult) -> Claim:
    """Variable force: ILIC's speed error over the iterations (figures 12–13)."""
    first, last, falls, met = _falls(v.ilic, "speed_rms")
    q_first, q_last, _, q_met = _falls(quiet.ilic, "speed_rms")
    k = k_last(v.ilic)
    reason = ""
    if not met:
        reason = (
            f"The error at k = {k} is {last / first:.2f} × that at k = 1; with the disturbance "
            f"off it is {q_last / q_first:.2f} ×: "
            + (
                "the rest is the disturbance, drawn afresh at every control step, which no "
                "learning of a repeating error can remove."
                if q_met
                else "even without it the speed error does not fall that far."
            )
        )
    return Claim(
        key="speed_convergence",
        figures="12–13",
        quantity="variable force: ILIC speed error over the iterations",
        paper="tends to zero with the iterative learning",
        measured=(
            f"speed error RMS {first:.4f} → {last:.4f} rad/s (k = 1 → {k}); "
            f"without the disturbance {q_first:.4f} → {q_last:.4f} rad/s"
        ),
        tolerance=f"k = {k} at most {FALLS_TO:g} × k = 1",
        verdict=verdict_of(met, falls),
        reason=reason,
        values={
            "k": k,
            "k1": first,
            "last": last,
            "undisturbed_k1": q_first,
            "undisturbed_last": q_last,
        },
    )
