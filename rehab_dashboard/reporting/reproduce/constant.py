"""The paper's claims on the constant-force experiment (figures 2–3): settling, overshoot,
steady-state error."""

from __future__ import annotations

from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.core.words import numbered
from rehab_dashboard.reporting.reproduce.verdicts import (
    ABOUT,
    FALLS_TO,
    PAPER_OVERSHOOT,
    PAPER_SETTLING,
    STEADY_FROM,
    Claim,
    about,
    k_last,
    last_value,
    settled_count,
    shown,
    start_sentence,
    steady_state_error,
    verdict_of,
)

__all__ = ["overshoot", "settling", "steady"]


def settling(c: SessionResult) -> Claim:
    """Constant force: the settling time of both controllers (figures 2–3)."""
    il, im = last_value(c.ilic, "settling_time"), last_value(c.impedance, "settling_time")
    ordering = il is not None and (im is None or il < im)
    ps, pm = PAPER_SETTLING["ilic"], PAPER_SETTLING["impedance"]
    met = il is not None and il < ps and about(im, pm)
    k = k_last(c.ilic)
    n_im = settled_count(c.impedance)
    reasons = [start_sentence(c)]
    if im is None:
        reasons.append(
            "The traditional controller, with a fixed target and no learning, settled in "
            f"{n_im} of {numbered(len(c.impedance.iterations), 'iteration')}."
        )
    return Claim(
        key="settling_time",
        figures="2–3",
        quantity="constant force: settling time (last entry into ±5 %)",
        paper=f"ILIC < {ps:g} s; traditional ≈ {pm:g} s",
        measured=f"ILIC {shown(il)} (k = {k}); traditional {shown(im)} (k = {k_last(c.impedance)})",
        tolerance=f"ILIC below {ps:g} s; traditional within ×{ABOUT:g} of {pm:g} s",
        verdict=verdict_of(met, ordering),
        reason="" if met and ordering else " ".join(reasons),
        values={"k": k, "ilic": il, "traditional": im, "traditional_settled": n_im},
    )


def overshoot(c: SessionResult) -> Claim:
    """Constant force: the overshoot of both controllers (figures 2–3)."""
    il, im = last_value(c.ilic, "overshoot_pct"), last_value(c.impedance, "overshoot_pct")
    ordering = il is not None and (im is None or il < im)
    po, pt = PAPER_OVERSHOOT["ilic"], PAPER_OVERSHOOT["impedance"]
    met = about(il, po) and about(im, pt)
    k = k_last(c.ilic)
    first = c.ilic.metrics[0].overshoot_pct
    reasons = []
    if first is not None and il is not None:
        reasons.append(
            f"ILIC's overshoot falls from {first:.1f} % at k = 1 to {il:.2f} % at k = {k}."
        )
    if im is None:
        reasons.append("The traditional controller never entered the ±5 % band.")
    elif not about(im, pt):
        reasons.append(
            f"The traditional controller's largest excursion after entering the band is "
            f"{im:.0f} % of the target: with a fixed target and no learning it does not hold it."
        )
    return Claim(
        key="overshoot",
        figures="2–3",
        quantity="constant force: overshoot, both sides of the target once in the band",
        paper=f"ILIC ≈ {po:g} %; traditional ≈ {pt:g} %",
        measured=f"ILIC {shown(il, '%', '.2f')} (k = {k}); traditional {shown(im, '%', '.0f')}",
        tolerance=f"each within ×{ABOUT:g} of the paper's value",
        verdict=verdict_of(met, ordering),
        reason="" if met and ordering else " ".join(reasons),
        values={"k": k, "ilic": il, "traditional": im},
    )


def steady(c: SessionResult) -> Claim:
    """Constant force: the steady-state error of both controllers (figures 2–3)."""
    il, im = steady_state_error(c.ilic), steady_state_error(c.impedance)
    ordering = il < im
    met = il <= FALLS_TO * im
    k = k_last(c.ilic)
    return Claim(
        key="steady_state_error",
        figures="2–3",
        quantity=f"constant force: steady-state error, mean |F_kd − F| for t ≥ {STEADY_FROM} s",
        paper="ILIC much smaller than traditional (no numbers)",
        measured=f"ILIC {il:.4f} N·m; traditional {im:.3f} N·m (k = {k})",
        tolerance=f"ILIC at most {FALLS_TO:g} × traditional",
        verdict=verdict_of(met, ordering),
        reason=""
        if met
        else f"ILIC's steady error is {il / im:.2f} × the traditional one at k = {k}.",
        values={"k": k, "ilic": il, "traditional": im},
    )
